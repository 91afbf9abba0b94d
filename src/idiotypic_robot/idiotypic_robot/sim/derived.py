"""A content-addressed cache of what is derived from a world file: computed once per content.

Loading a world validates it (the goal's finish poses among other things, about a second on
Maze World) and proves it solvable (sim/world/solvability.py, another second). Both results
depend only on the file's bytes, the simulator parameters and the code that derives them, so
each is stored under a key hashed from exactly those:

- the file's bytes and `repr` of the parameters that matter (`SimParams` for both);
- `kind` and its version number, named by the caller (bump it when a derivation's result
  for the same input changes in a way the code hash below cannot see);
- `code_version()`: a hash of the source of every module of this package (sim/ and its
  subpackages), so any edit to the simulator or the world model derives again rather than
  reading a stale answer;
- `CACHE_VERSION`, the layout of the stored files.

The value is whatever the derivation returned (pickled), kept in this process (a run, a
sim_node, every run of an experiment worker) and on disk, one file per key under
`$IDIOTYPIC_CACHE_DIR` (default `$XDG_CACHE_HOME/idiotypic_robot` or
`~/.cache/idiotypic_robot`), so a new process does not derive the same file again. A cache that
cannot be read or written is ignored: the value is then simply computed. A derivation that
raises (a bad world file) stores nothing, so its error is raised again, naming the file.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import pickle
import tempfile
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, TypeVar

CACHE_VERSION = 1
CACHE_ENV = "IDIOTYPIC_CACHE_DIR"
SUFFIX = ".pickle"
MEMORY_MAX = 256  # entries kept in this process (oldest dropped first)

T = TypeVar("T")
_memory: dict[str, Any] = {}


def cache_dir() -> Path:
    base = os.environ.get(CACHE_ENV)
    if base:
        return Path(base)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "idiotypic_robot"


@cache
def code_version() -> str:
    """Hash of the source of every module in this package and its subpackages (paths relative
    to sim/ and bytes, sorted)."""
    h = hashlib.sha256()
    root = Path(__file__).parent
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        try:
            h.update(path.read_bytes())
        except OSError:
            h.update(b"unreadable")
        h.update(b"\0")
    return h.hexdigest()


def content_key(kind: str, version: int, data: bytes, params: object) -> str:
    """The key of `kind` (at `version`) derived from `data` with `params`."""
    h = hashlib.sha256()
    h.update(f"{kind} v{version} cache v{CACHE_VERSION}\0{code_version()}\0".encode())
    h.update(repr(params).encode())
    h.update(b"\0")
    h.update(data)
    return h.hexdigest()


def disk_path(kind: str, key: str) -> Path:
    return cache_dir() / kind / f"{key}{SUFFIX}"


def _read_disk(kind: str, key: str) -> tuple[bool, Any]:
    """(found, value); (False, None) when absent, unreadable or written for another key."""
    try:
        doc = pickle.loads(disk_path(kind, key).read_bytes())
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError,
            TypeError, ValueError, IndexError):
        return False, None
    if not isinstance(doc, dict) or doc.get("key") != key or "value" not in doc:
        return False, None
    return True, doc["value"]


def _write_disk(kind: str, key: str, value: Any) -> None:
    path = disk_path(kind, key)
    with contextlib.suppress(OSError, pickle.PicklingError, TypeError, AttributeError):
        blob = pickle.dumps({"key": key, "value": value}, protocol=pickle.HIGHEST_PROTOCOL)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=SUFFIX)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(blob)
            os.replace(tmp, path)
        except OSError:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def derived(kind: str, key: str, compute: Callable[[], T]) -> T:
    """`compute()`, or the value stored for `key` (this process first, then disk)."""
    memo = f"{kind}/{key}"
    if memo in _memory:
        return _memory[memo]
    found, value = _read_disk(kind, key)
    if not found:
        value = compute()
        _write_disk(kind, key, value)
    if len(_memory) >= MEMORY_MAX:
        _memory.pop(next(iter(_memory)))
    _memory[memo] = value
    return value


def clear_memory() -> None:
    """Forget the in-process values (tests, benchmarks of the disk cache)."""
    _memory.clear()
