"""ament_python package ascento_train: builds with colcon on the robot and pip-installs into .venv."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ascento_train"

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
    description="Trains, exports and evaluates the stair-climbing actor in MuJoCo (the paper's method).",
    license="BSD-3-Clause",
    entry_points={
        "ascento.commands": [
            "train = ascento_train.train:add_parser",
            "eval = ascento_train.evaluate:add_parser",
            "export = ascento_train.export:add_parser",
            "select = ascento_train.snapshots:add_parser",
            "average = ascento_train.average:add_parser",
            "distill = ascento_train.distill:add_parser",
            "compare = ascento_train.compare:add_parser",
        ],
        "ascento.benchmarks": [
            "train = ascento_train.bench:add_parser",
            "eval = ascento_train.bench:add_eval_parser",
        ],
    },
)
