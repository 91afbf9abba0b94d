"""A child process's command line and environment: `node_command` (a node of nodes/ run with
this interpreter) and `child_environment` (what every child the project starts gets: local
discovery, unbuffered output, the wheel bootstrapper's flag only for this installation). The
process supervisor (cli/supervisor.py), the graph daemon's starter and the tests use them.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from idiotypic_robot.discovery import default_discovery_range

BOOTSTRAP_FLAG = "_ROS_WHEELS_BOOTSTRAP_COMPLETE"


def node_command(module: str, name: str | None = None, ros_args: Sequence[str] = ()) -> list[str]:
    """Command line starting `idiotypic_robot.nodes.<module>` with this interpreter."""
    argv = [sys.executable, "-m", f"idiotypic_robot.nodes.{module}"]
    extra = list(ros_args)
    if name:
        extra = ["-r", f"__node:={name}", *extra]
    if extra:
        argv += ["--ros-args", *extra]
    return argv


def _interpreter_of(argv0: str) -> Path | None:
    """The Python interpreter a command runs: itself, or a script's shebang interpreter."""
    import shutil

    found = shutil.which(argv0)
    if found is None:
        return None
    path = Path(found)
    if path.name.startswith("python"):
        return path
    try:
        with open(path, "rb") as handle:
            first = handle.readline(512)
    except OSError:
        return None
    if not first.startswith(b"#!"):
        return None
    words = first[2:].decode(errors="replace").split()
    if not words:
        return None
    if Path(words[0]).name == "env" and len(words) > 1:
        resolved = shutil.which(words[1])
        return Path(resolved) if resolved else None
    return Path(words[0])


def child_environment(
    argv: Sequence[str], base: Mapping[str, str] | None = None, extra: Mapping[str, str] = ()
) -> dict[str, str]:
    """The environment for one child.

    - ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless set;
    - unbuffered Python output so log lines arrive as they are written;
    - the wheel bootstrapper's "done" flag is dropped when the child runs another
      interpreter (another venv's library path must be computed by that interpreter), or
      one we cannot identify.
    """
    env = dict(os.environ if base is None else base)
    env.update(extra)
    default_discovery_range(env)
    env.setdefault("PYTHONUNBUFFERED", "1")
    interpreter = _interpreter_of(argv[0]) if argv else None
    # Same bin directory = same installation (python, python3, python3.11 are aliases).
    ours = Path(sys.executable).absolute().parent
    if interpreter is None or interpreter.absolute().parent != ours:
        env.pop(BOOTSTRAP_FLAG, None)
    return env
