"""ament_python package ascento_can: builds with colcon on the robot and pip-installs into .venv."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ascento_can"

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
    description="SocketCAN (python-can) driver for the Ascento MIT-mode motors: the robot side of joint_commands / joint_states.",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": ["can_driver_node = ascento_can.node:main"],
        "ascento.commands": ["can = ascento_can.node:add_parser"],
    },
)
