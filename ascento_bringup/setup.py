"""ament_python package ascento_bringup: builds with colcon on the robot and pip-installs into .venv."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ascento_bringup"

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
    description="Bring-up of the Ascento stack: process supervisor, sim/robot stacks, the full-stack demo.",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": ["demo_operator_node = ascento_bringup.demo_node:main"],
        "ascento.commands": ["bringup = ascento_bringup.cli:add_bringup_parser",
                             "demo = ascento_bringup.cli:add_demo_parser"],
    },
)
