"""What makes a launch trustworthy: its inputs checked before any process starts, a ROS
domain of its own, and a recording checked complete before it is called recorded.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from idiotypic_robot.params.table import MAX_DOMAIN_ID as DOMAIN_ID_MAX


def check_node_parameters(files: Sequence[str], nodes: Mapping[str, Mapping[str, Any]],
                          recorder: Mapping[str, Any] | None) -> None:
    """Every node's parameters through its own specs, before any process starts: the graph
    nodes get the params `files` and their -p `nodes[name]`; the recorder only its -p."""
    from idiotypic_robot.nodes.preflight import check_node_parameters as check

    for name, values in nodes.items():
        check(name, files, values)
    if recorder is not None:
        check("recorder_node", [], recorder)


def set_domain(choice: int | None) -> None:
    """--domain-id N: ROS_DOMAIN_ID for this launch and its nodes (None: the environment's)."""
    if choice is not None:
        os.environ["ROS_DOMAIN_ID"] = str(choice)


def start_look() -> Any:
    """The look at this launch's domain (ROS_DOMAIN_ID, set already), in this process (its
    nodes start gated while it looks: none creates its graph node before it has passed);
    `finish_look` waits for it, `look.cancel()` ends it, `look.context` is kept for the
    launcher's monitor."""
    from idiotypic_robot.nodes import isolation

    return isolation.LocalLook(current_domain(), isolation.settings().window)


def finish_look(look: Any) -> None:
    """InputError naming the domain and the foreign nodes if the look found another graph."""
    from idiotypic_robot.nodes import isolation

    domain = current_domain()
    isolation.refuse_conflicts(domain, look.result()[domain])


def use_domain(choice: int | str | None) -> Any:
    """Set ROS_DOMAIN_ID for this launch (--domain-id N | auto | None = the environment's) and
    refuse a domain another graph uses (nodes/isolation.py). Returns the lock of an
    auto-chosen domain (None otherwise), to be closed when the run is over."""
    from idiotypic_robot.nodes import isolation

    cfg = isolation.settings()
    lock = None
    if choice == "auto":
        lock = isolation.choose_domain(os.environ, cfg.window, cfg.auto_domains)
        os.environ["ROS_DOMAIN_ID"] = str(lock.domain)
        print(f"launch: using ROS_DOMAIN_ID {lock.domain} (--domain-id auto)", file=sys.stderr)
        return lock
    set_domain(choice)  # type: ignore[arg-type]
    isolation.check_domain(current_domain(), os.environ, cfg.window)
    return lock


def current_domain() -> int:
    from idiotypic_robot.errors import InputError

    text = os.environ.get("ROS_DOMAIN_ID", "") or "0"
    try:
        value = domain_id(text)
    except argparse.ArgumentTypeError as exc:
        raise InputError(f"ROS_DOMAIN_ID={text!r}: {exc}") from None
    if not isinstance(value, int):
        raise InputError(f"ROS_DOMAIN_ID={text!r}: not a domain id (use --domain-id auto)")
    return value


def domain_id(text: str) -> int | str:
    """--domain-id: 'auto' or an id in [0, DOMAIN_ID_MAX]."""
    if text == "auto":
        return text
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer or 'auto': {text!r}") from None
    if not 0 <= value <= DOMAIN_ID_MAX:
        raise argparse.ArgumentTypeError(f"must be in [0, {DOMAIN_ID_MAX}], got {text!r}")
    return value


def check_recording(log: Callable[..., None], path: str | None,
                    published: Mapping[str, int]) -> int:
    """With --record, after the recorder stopped: the bag's message count if it is complete
    (0 otherwise, with the reasons said through `log`); the bag of a run that never started
    is removed."""
    if not path:
        return 0
    from idiotypic_robot.bag.verify import verify_recording

    verdict = verify_recording(path, published)
    if verdict.complete:
        return verdict.messages
    if verdict.exists and verdict.clock_messages == 0:
        with contextlib.suppress(OSError):
            Path(path).unlink()
        log(f"[launch] removed {path}: the run never started", error=True)
        return 0
    if not verdict.exists:
        log(f"[launch] error: no bag was written at {path}", error=True)
        return 0
    hint = "" if verdict.finalised else (f"; `idiotypic bag recover {path}` writes a clean "
                                          "copy of what it holds")
    log(f"[launch] error: the bag {path} is incomplete: {'; '.join(verdict.problems)}{hint}",
        error=True)
    return 0
