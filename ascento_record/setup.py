"""ament_python package ascento_record: builds with colcon on the robot and pip-installs into .venv."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ascento_record"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", sorted(glob("config/*.yaml"))),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="ascento-stack developers",
    maintainer_email="dev@ascento-stack.invalid",
    description="Records Ascento runs to rosbag2 (MCAP) and replays them against the simulated robot.",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": ["recorder_node = ascento_record.recorder:main"],
        "ascento.commands": ["record = ascento_record.recorder:add_parser", "replay = ascento_record.replay:add_parser"],
    },
)
