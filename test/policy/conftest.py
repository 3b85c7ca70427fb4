import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from policy_actors import write_actor  # noqa: E402


@pytest.fixture(scope="session")
def torchscript_actor(tmp_path_factory):
    return write_actor(tmp_path_factory.mktemp("ts_actor"), "torchscript")


@pytest.fixture(scope="session")
def onnx_actor(tmp_path_factory):
    return write_actor(tmp_path_factory.mktemp("onnx_actor"), "onnx")


def pytest_configure(config):
    config.addinivalue_line("markers", "policy_overrides(dict): config overrides of the policy "
                            "node a test_node_ros harness starts")
