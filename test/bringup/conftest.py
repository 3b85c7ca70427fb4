import pytest

from ascento_train.export import export_random_actor


@pytest.fixture(scope="session")
def untrained_actor(tmp_path_factory):
    """An exported actor with random weights and valid metadata (it will not climb anything)."""
    folder = tmp_path_factory.mktemp("actor") / "untrained"
    export_random_actor(folder)
    return folder
