"""ament_python package ascento_teleop: builds with colcon on the robot and pip-installs into .venv."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ascento_teleop"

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
    description="Joystick teleop for Ascento: goal direction, heading, height, stair-mode toggle, e-stop, with a deadman.",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": ["teleop_node = ascento_teleop.node:main"],
        "ascento.commands": ["teleop = ascento_teleop.node:add_parser"],
    },
)
