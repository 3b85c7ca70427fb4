"""ament_python package ascento_policy: builds with colcon on the robot and pip-installs into .venv."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ascento_policy"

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
    description="Runs the exported stair-climbing actor at 50 Hz behind a safety state machine.",
    license="BSD-3-Clause",
    entry_points={
        "ascento.commands": ["policy = ascento_policy.cli:add_parser"],
        "ascento.benchmarks": ["policy = ascento_policy.bench:add_parser"],
        "console_scripts": ["policy_node = ascento_policy.node:main"],
    },
)
