"""Find a package's installed share directory (config/, model files) in every layout we ship.

Lookup order, first hit wins:
1. the ament index (``AMENT_PREFIX_PATH``), as after ``colcon build`` or an apt/robot install;
2. the source checkout: the folder holding the package's ``package.xml`` next to its Python
   module, as in this repository's editable ``.venv`` install (editable installs drop data_files).
Anything else is an error that lists what was tried.
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path


class ShareNotFoundError(FileNotFoundError):
    pass


def _from_ament_index(package: str) -> Path | None:
    if not os.environ.get("AMENT_PREFIX_PATH"):
        return None
    for prefix in os.environ["AMENT_PREFIX_PATH"].split(os.pathsep):
        if not prefix:
            continue
        marker = Path(prefix) / "share" / "ament_index" / "resource_index" / "packages" / package
        if marker.is_file():
            return Path(prefix) / "share" / package
    return None


def _from_source_tree(package: str, module: str) -> Path | None:
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        return None
    candidate = Path(spec.origin).resolve().parent.parent
    if (candidate / "package.xml").is_file():
        return candidate
    return None


def share_dir(package: str, module: str | None = None) -> Path:
    """Share directory of ROS package ``package`` whose Python module is ``module``."""
    module = module or package
    found = _from_ament_index(package)
    if found is not None:
        return found
    found = _from_source_tree(package, module)
    if found is not None:
        return found
    raise ShareNotFoundError(
        f"share directory of package '{package}' not found: not in the ament index "
        f"(AMENT_PREFIX_PATH={os.environ.get('AMENT_PREFIX_PATH', '<unset>')!r}) and module "
        f"'{module}' is not in a source checkout with a package.xml"
    )


def config_file(package: str, name: str, module: str | None = None) -> Path:
    path = share_dir(package, module) / "config" / name
    if not path.is_file():
        raise ShareNotFoundError(f"config file {path} does not exist")
    return path


def models_dir() -> Path:
    """The ``models/`` tree (robot twin, shipped actors), installed as package ascento_models."""
    override = os.environ.get("ASCENTO_MODELS_DIR")
    if override:
        path = Path(override)
        if not path.is_dir():
            raise ShareNotFoundError(f"ASCENTO_MODELS_DIR={override!r} is not a directory")
        return path
    return share_dir("ascento_models")


def robot_model_path() -> Path:
    return models_dir() / "ascento" / "ascento.xml"
