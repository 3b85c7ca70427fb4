"""ament_python package ascento_core: builds with colcon on the robot and pip-installs into .venv."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ascento_core"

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
    description="Pure core of ascento-stack: robot model constants, terrain, observation contract, configuration. No rclpy.",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": ["ascento = ascento_core.cli:main"],
    },
)
