"""Where the project's data lives: a source checkout, or share/idiotypic_robot when installed.

A run may replace some config files by its own versions (`config_overlay`): every loader that
finds its file through `config_path` then reads the replacement. The calibration uses this to
run each trial with its own reward scales, thresholds and antibody table.
"""

import contextlib
import os
import tempfile
from collections.abc import Iterator, Mapping
from contextvars import ContextVar
from functools import cache
from pathlib import Path
from typing import Any

import yaml

PACKAGE = "idiotypic_robot"
# A world or paratope named as protocols and the CLI name them: `maze` is worlds/maze.yaml,
# `P1` is config/paratope/P1.csv (params.files.resolve_named).
WORLD_SUFFIX = ".yaml"
PARATOPE_SUFFIX = ".csv"

# relative path under config/ ("params/learning.yaml") -> the file to read instead. A context
# variable, not a global: each thread (a Dask worker runs tasks in threads) sees its own.
_OVERLAY: ContextVar[Mapping[str, Path] | None] = ContextVar("config_overlay", default=None)


@cache
def share_dir() -> Path:
    """Folder holding `config/` and `worlds/`.

    Order: $IDIOTYPIC_ROBOT_SHARE, the source checkout this module sits in, the ament index.
    """
    env = os.environ.get("IDIOTYPIC_ROBOT_SHARE")
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parents[3]
    if (checkout / "config").is_dir() and (checkout / "worlds").is_dir():
        return checkout
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(PACKAGE))


def config_path(*parts: str) -> Path:
    overlay = _OVERLAY.get()
    replaced = overlay.get("/".join(parts)) if overlay else None
    return replaced if replaced is not None else share_dir().joinpath("config", *parts)


def world_path(*parts: str) -> Path:
    return share_dir().joinpath("worlds", *parts)


@contextlib.contextmanager
def config_overlay(documents: Mapping[str, Any] | None) -> Iterator[Path | None]:
    """Within the block, config files named relative to config/ read as the given YAML documents.

    Each document is written to a private temporary folder (removed afterwards), so loaders
    read and validate it exactly as they read the file it replaces. Yields that folder (None
    when there is nothing to replace).
    """
    if not documents:
        yield None
        return
    with tempfile.TemporaryDirectory(prefix="idiotypic-config-") as tmp:
        files: dict[str, Path] = {}
        for relative, document in documents.items():
            path = Path(tmp, relative)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(yaml.safe_dump(document, sort_keys=False))
            files[str(Path(relative).as_posix())] = path
        token = _OVERLAY.set({**(_OVERLAY.get() or {}), **files})
        try:
            yield Path(tmp)
        finally:
            _OVERLAY.reset(token)
