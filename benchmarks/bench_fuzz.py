"""Fuzzing the input loaders for longer than `make test` does (test/fuzz_cases.py).

Each kind of input file (world, paratope, idiotope, antibody table, protocol, calibration,
evolution, params files) is mutated from the shipped file EXAMPLES times (calibration and
evolution files, which load every protocol, a tenth as often) with a fixed seed. Reported per
kind: cases tried, loaded, refused in one line, and the first failure (a traceback or a
refusal of more than one line) with its input, shrunk by hypothesis.

Run: .venv/bin/python -m benchmarks fuzz [--examples N] [--kinds world protocol ...]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

from idiotypic_robot.argparsing import Parser

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))  # the shared cases

from fuzz_cases import KINDS, check, mutation

EXAMPLES = 500
SLOW_KINDS = {"calibration", "evolution"}  # a tenth of the examples
SEED = 20


def _options(argv: list[str]) -> argparse.Namespace:
    p = Parser(prog="python -m benchmarks fuzz")
    p.add_argument("--examples", type=int, default=EXAMPLES, metavar="N",
                   help=f"cases per kind (default {EXAMPLES})")
    p.add_argument("--kinds", nargs="+", choices=KINDS, default=KINDS)
    args = p.parse_args(argv)
    if args.examples < 1:
        p.error("--examples must be >= 1")
    return args


def fuzz(kind: str, examples: int) -> tuple[Counter, str | None]:
    from hypothesis import HealthCheck, given, seed, settings

    counts: Counter = Counter()
    with tempfile.TemporaryDirectory(prefix="idiotypic-fuzz-") as tmp:
        @seed(SEED)
        @settings(max_examples=examples, database=None, deadline=None,
                  suppress_health_check=list(HealthCheck))
        @given(mutation(kind))
        def run(data: bytes) -> None:
            counts["tried"] += 1
            counts[check(kind, data, Path(tmp))] += 1

        try:
            run()
        except AssertionError as exc:
            return counts, str(exc).splitlines()[0][:600]
    return counts, None


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = _options(argv or [])
    figures: dict[str, Any] = {}
    total = Counter()
    failed = []
    for kind in args.kinds:
        n = max(1, args.examples // 10) if kind in SLOW_KINDS else args.examples
        started = time.perf_counter()
        counts, failure = fuzz(kind, n)
        total.update(counts)
        print(f"  {kind:16s} {counts['tried']:5d} cases: {counts['loaded']:5d} loaded, "
              f"{counts['refused']:5d} refused in one line; "
              f"{time.perf_counter() - started:6.1f} s{'' if failure is None else '; FAILED'}",
              flush=True)
        if failure is not None:
            failed.append(kind)
            print(f"    {failure}")
    print(f"fuzz: {total['tried']} cases over {len(args.kinds)} kinds of input file, "
          f"{total['loaded']} loaded, {total['refused']} refused in one line, failures in "
          f"{', '.join(failed) if failed else 'none'} (target none)")
    figures["fuzz cases tried"] = total["tried"]
    figures["fuzz kinds failing"] = len(failed)
    return figures


if __name__ == "__main__":
    main(sys.argv[1:])
