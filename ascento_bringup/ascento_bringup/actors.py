"""Which shipped actor to run: the one ``models/actors/DEFAULT`` names, else the newest folder
under ``models/actors/`` with a metadata.json.

Why a named default: the actor with the best evaluation table is not always the one that does
best in the demo's one scenario (docs/training.md: ascento_stairs_v6 against v5), and a fresh
clone's file times say only in which order git wrote the files.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

# Export names first (ascento_train.export), then rsl_rl's own export names.
MODEL_FILE_PREFERENCE = ("actor.onnx", "actor.pt", "policy.onnx", "policy.pt")
METADATA = "metadata.json"
DEFAULT_FILE = "DEFAULT"  # one line: the folder name of the default actor under models/actors/


class ActorNotFoundError(LookupError):
    pass


@dataclass(frozen=True)
class ActorChoice:
    folder: Path
    model_path: Path
    metadata_path: Path


def actors_dir() -> Path:
    from ascento_core.paths import models_dir

    return models_dir() / "actors"


def model_file_in(folder: Path) -> Path:
    """The network file of an actor folder (ONNX preferred: no torch import in the policy)."""
    folder = Path(folder)
    for name in MODEL_FILE_PREFERENCE:
        if (folder / name).is_file():
            return folder / name
    networks = sorted(p for p in folder.iterdir() if p.suffix in (".onnx", ".pt") and p.is_file())
    if len(networks) == 1:
        return networks[0]
    raise ActorNotFoundError(f"{folder}: no actor network: expected one of "
                             f"{list(MODEL_FILE_PREFERENCE)} or a single .onnx/.pt file, found "
                             f"{[p.name for p in networks]}")


def actor_in(folder: Path) -> ActorChoice:
    folder = Path(folder)
    if not (folder / METADATA).is_file():
        raise ActorNotFoundError(f"{folder}: no {METADATA} (not an exported actor)")
    return ActorChoice(folder, model_file_in(folder), folder / METADATA)


def newest_actor(root: Path | None = None) -> ActorChoice | None:
    """The folder whose metadata.json was written last (an export writes it last); None if the
    tree has no actor. A folder with metadata but no network is an error, not skipped."""
    root = actors_dir() if root is None else Path(root)
    if not root.is_dir():
        return None
    candidates = [p for p in root.iterdir() if p.is_dir() and (p / METADATA).is_file()]
    if not candidates:
        return None
    newest = max(candidates, key=lambda p: ((p / METADATA).stat().st_mtime_ns, p.name))
    return actor_in(newest)


def default_actor(root: Path | None = None) -> ActorChoice | None:
    """The actor ``root/DEFAULT`` names (an error if that folder is not an actor), else
    :func:`newest_actor`."""
    root = actors_dir() if root is None else Path(root)
    named = root / DEFAULT_FILE
    if not named.is_file():
        return newest_actor(root)
    name = named.read_text().strip()
    if not name or "/" in name or name in (".", ".."):
        raise ActorNotFoundError(f"{named}: must hold one folder name under {root}, got {name!r}")
    folder = root / name
    if not folder.is_dir():
        raise ActorNotFoundError(f"{named} names {name!r}, but {folder} does not exist")
    return actor_in(folder)
