"""ament_python package ascento_sim_bridge: builds with colcon on the robot and pip-installs into .venv."""
import os

from setuptools import find_packages, setup

PACKAGE = "ascento_sim_bridge"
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
    description="MuJoCo simulated Ascento node with the real robot's ROS interfaces.",
    license="BSD-3-Clause",
    entry_points={
        "ascento.commands": [
            "sim = ascento_sim_bridge.cli:add_sim_parser",
        ],
        "ascento.benchmarks": ["sim = ascento_sim_bridge.cli:add_bench_parser"],
    },
)
