"""ament_python package ascento_sim_bridge: builds with colcon on the robot and pip-installs into .venv."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ascento_sim_bridge"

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
    description="MuJoCo simulated Ascento node with the real robot's ROS interfaces.",
    license="BSD-3-Clause",
    entry_points={
        "ascento.commands": [
            "sim = ascento_sim_bridge.cli:add_sim_parser",
        ],
        "ascento.benchmarks": ["sim = ascento_sim_bridge.cli:add_bench_parser"],
    },
)
