"""ament_python package ascento_bringup: builds with colcon on the robot and pip-installs into .venv."""
import os

from setuptools import find_packages, setup

PACKAGE = "ascento_bringup"
HERE = os.path.dirname(os.path.abspath(__file__))


def share_tree(folder):
    """data_files entries installing every file under ``folder`` into share/PACKAGE/folder."""
    entries = []
    for directory, _, files in os.walk(os.path.join(HERE, folder)):
        relative = os.path.relpath(directory, HERE)
        if files and "__pycache__" not in relative:
            entries.append((os.path.join("share", PACKAGE, relative),
                            [os.path.join(relative, f) for f in sorted(files)]))
    return entries


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        *share_tree("config"),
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
