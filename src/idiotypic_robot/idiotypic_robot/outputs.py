"""Checked writes: every output file the project writes fails loudly, never half-written.

`checked_output(path)` yields the path to write into: for a new or regular file a sibling
`<stem>.partial<suffix>` (the suffix kept, so writers that pick a format by it still do),
flushed to the disk and renamed over `path` only when complete; for a device or FIFO (such as
/dev/full or /dev/null) `path` itself, which cannot be replaced. Any OSError while writing,
syncing or renaming (ENOSPC, EIO, EFBIG, a read-only folder) becomes one WriteError naming
`path` and the system's reason, and the partial file is removed. `write_output` writes text
or bytes through it. A writer that must stream to its final name (the recorder's live bag)
names the file as partial in its own error instead.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from idiotypic_robot.errors import InputError

PARTIAL = ".partial"


class WriteError(InputError):
    """An output that could not be written (full disk, I/O error, read-only folder): one line
    naming the file; the CLI prints it and exits with status 2, like bad input. `why`: the
    system's reason alone (so a caller can name its own target instead)."""

    def __init__(self, message: str, why: str = "") -> None:
        super().__init__(message)
        self.why = why


def reason(exc: OSError) -> str:
    """The system's words for an OSError (the errno's text when strerror was not set)."""
    if exc.strerror:
        return exc.strerror
    return os.strerror(exc.errno) if exc.errno else str(exc) or type(exc).__name__


def partial_path(path: Path) -> Path:
    """Where `path` is written before it is complete: `<stem>.partial<suffix>` beside it."""
    return path.with_name(f"{path.stem}{PARTIAL}{path.suffix}")


def _in_place(path: Path) -> bool:
    """A device or FIFO is written where it is: it cannot be replaced by a rename."""
    return path.exists() and not path.is_file() and not path.is_dir()


def _sync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def checked_output(path: str | Path, what: str = "output") -> Iterator[Path]:
    """Write `path` inside the block through the yielded path; see the module docstring."""
    target = Path(path)
    direct = _in_place(target)
    tmp = target if direct else partial_path(target)
    try:
        yield tmp
        if not direct:
            _sync(tmp)
            os.replace(tmp, target)
    except BaseException as exc:
        if not direct:
            with contextlib.suppress(OSError):
                tmp.unlink()
        gone = "" if direct else "; the partial file was removed"
        why = reason(exc) if isinstance(exc, OSError) else getattr(exc, "why", "")
        if why:  # the system's reason, from here or from a writer below
            raise WriteError(f"{target}: cannot write the {what} ({why}){gone}", why) from None
        if isinstance(exc, InputError) and not direct:
            # a writer's own error names the partial file: name the target
            raise InputError(str(exc).replace(str(tmp), str(target)) + gone) from None
        raise


def save_figure(fig: object, path: str | Path, dpi: int) -> Path:
    """A matplotlib figure saved to `path` (its format from the suffix) through
    `checked_output`."""
    with checked_output(path, "figure") as tmp:
        fig.savefig(tmp, dpi=dpi)  # type: ignore[attr-defined]
    return Path(path)


def write_output(path: str | Path, data: str | bytes, what: str = "output") -> Path:
    """`data` (text as UTF-8) written to `path` through `checked_output`; returns `path`."""
    blob = data.encode("utf-8") if isinstance(data, str) else data
    with checked_output(path, what) as tmp, open(tmp, "wb") as fh:
        fh.write(blob)
        fh.flush()  # inside the block: an error at the last write is the block's error
    return Path(path)
