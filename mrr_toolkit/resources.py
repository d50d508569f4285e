"""Where the packaged module templates, catalog and robot configurations live.

In a wheel they are installed as ``mrr_toolkit/urdf``; in an editable install or a source checkout
they are the repository's top-level ``urdf/``.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path


def urdf_dir() -> Path:
    """The folder holding ``catalog.yaml``, ``modules/`` and ``robots/``."""
    packaged = Path(str(importlib.resources.files("mrr_toolkit"))) / "urdf"
    if (packaged / "catalog.yaml").is_file():
        return packaged
    checkout = Path(__file__).resolve().parent.parent / "urdf"
    if (checkout / "catalog.yaml").is_file():
        return checkout
    raise FileNotFoundError(f"mrr-toolkit templates not found in {packaged} or {checkout}")


def catalog_path() -> Path:
    return urdf_dir() / "catalog.yaml"


def templates_dir() -> Path:
    return urdf_dir() / "modules"


def robots_dir() -> Path:
    return urdf_dir() / "robots"


DEFAULT_ROBOT = "paper_planar3"


def builtin_robots() -> list[str]:
    """Names of the robot configurations shipped with the toolkit."""
    return sorted(p.stem for p in robots_dir().glob("*.yaml"))


def resolve_config(name_or_path: str | None) -> Path:
    """A path for a configuration argument: a file path, or the name of a built-in robot."""
    if name_or_path is None:
        return robots_dir() / f"{DEFAULT_ROBOT}.yaml"
    path = Path(name_or_path)
    if len(str(name_or_path)) > 4096 or any(len(part) > 255 for part in path.parts):
        from .errors import InputFileError  # noqa: PLC0415

        raise InputFileError(str(name_or_path)[:60] + "...", "the path is too long (at most 255 "
                                                            "characters a name, 4096 in all)")
    if path.exists() or path.suffix:
        return path
    builtin = robots_dir() / f"{name_or_path}.yaml"
    return builtin if builtin.is_file() else path
