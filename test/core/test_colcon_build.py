"""The packages build as standard ament_python packages with colcon, and installed lookups work.

This is the robot's build path (colcon against Jazzy); here colcon comes from PyPI. After the
build, config and model lookups must resolve through the ament index (AMENT_PREFIX_PATH), not the
source tree.
"""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WORKSPACE = ROOT / "ros2_ws"
PACKAGES = {"ascento_core", "ascento_models", "ascento_sim_bridge", "ascento_policy", "ascento_train",
            "ascento_teleop", "ascento_can", "ascento_record", "ascento_bringup"}


@pytest.fixture(scope="module")
def colcon_install(tmp_path_factory):
    colcon = shutil.which("colcon") or str(Path(sys.executable).parent / "colcon")
    if not Path(colcon).exists():
        pytest.fail("colcon is not installed in the venv (requirements.lock pins colcon-core)")
    out = tmp_path_factory.mktemp("colcon")
    result = subprocess.run(
        [colcon, "--log-base", str(out / "log"), "build", "--base-paths", "src",
         "--build-base", str(out / "build"), "--install-base", str(out / "install")],
        cwd=WORKSPACE, capture_output=True, text=True, timeout=240,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return out / "install"


def test_workspace_links_every_package():
    linked = {p.name for p in (WORKSPACE / "src").iterdir()}
    assert linked == {"ascento_core", "models", "ascento_sim_bridge", "ascento_policy", "ascento_train",
                      "ascento_teleop", "ascento_can", "ascento_record", "ascento_bringup"}
    for link in (WORKSPACE / "src").iterdir():
        assert (link / "package.xml").is_file(), link


def test_colcon_builds_all_packages_and_lookups_use_the_install(colcon_install):
    installed = {p.name for p in colcon_install.iterdir() if p.is_dir()}
    assert PACKAGES <= installed
    for package in PACKAGES:
        marker = colcon_install / package / "share/ament_index/resource_index/packages" / package
        assert marker.is_file(), f"{package}: ament index marker not installed"
        assert (colcon_install / package / "share" / package / "package.xml").is_file()
    assert (colcon_install / "ascento_models/share/ascento_models/ascento/ascento.xml").is_file()
    for link in (WORKSPACE / "src").iterdir():
        package = "ascento_models" if link.name == "models" else link.name
        for source in sorted((link / "config").glob("*.yaml")):
            installed = colcon_install / package / "share" / package / "config" / source.name
            assert installed.is_file(), f"{package}: {source.name} not installed"

    env = dict(os.environ)
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(str(colcon_install / p) for p in sorted(PACKAGES))
    env["PYTHONPATH"] = os.pathsep.join(
        str(colcon_install / p / "lib/python3.11/site-packages") for p in sorted(PACKAGES))
    env.pop("ASCENTO_MODELS_DIR", None)
    probe = (
        "import json, ascento_core, ascento_core.paths as p, ascento_core.robot as r;"
        "print(json.dumps({'module': ascento_core.__file__, 'model': str(p.robot_model_path()),"
        "'core_share': str(p.share_dir('ascento_core')), 'joints': r.load_robot().joint_names}))"
    )
    result = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,
                            cwd="/", timeout=60)
    assert result.returncode == 0, result.stderr
    found = json.loads(result.stdout)
    assert found["module"].startswith(str(colcon_install)), found
    assert found["model"].startswith(str(colcon_install / "ascento_models/share")), found
    assert found["core_share"] == str(colcon_install / "ascento_core/share/ascento_core")
    assert found["joints"][0] == "left_hip"


def test_source_tree_fallback_without_ament_index(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "ASCENTO_MODELS_DIR")}
    probe = "import ascento_core.paths as p; print(p.robot_model_path())"
    result = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,
                            cwd=tmp_path, timeout=60)
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()) == ROOT / "models/ascento/ascento.xml"
