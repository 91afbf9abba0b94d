"""Run every benchmark module (or those named: python -m benchmarks core sim).

Options after the names (`python -m benchmarks soak --launches 5`) go to the named modules'
`main(argv)`; a module whose main takes no argument is given none. What the run prints is
also kept in build/bench/last.json (benchmarks/record.py), from which
`.venv/bin/python -m benchmarks.speed_table` writes the speed table of docs/speed.md and the
speed figures the other docs pages quote."""

import contextlib
import importlib
import inspect
import os
import pkgutil
import sys
import time

import benchmarks
from benchmarks import record

LABELS = ("whole process:", "in-run window:")  # how a summary figure says what it timed


def main(argv: list[str]) -> int:
    names = sorted(
        m.name for m in pkgutil.iter_modules(benchmarks.__path__) if m.name.startswith("bench_")
    )
    first_option = next((i for i, a in enumerate(argv) if a.startswith("-")), len(argv))
    argv, options = argv[:first_option], argv[first_option:]
    wanted = [f"bench_{a}" for a in argv] or names
    failed = 0
    figures: dict[str, object] = {}
    run = record.start(complete=set(wanted) == set(names) and not options)
    for name in wanted:
        print(f"== {name}", flush=True)
        start = time.perf_counter()
        kept, tee = record.section(run, name.removeprefix("bench_"))
        with contextlib.redirect_stdout(tee):
            try:
                entry = importlib.import_module(f"benchmarks.{name}").main
                takes = bool(inspect.signature(entry).parameters)
                figures.update((entry(options) if takes else entry()) or {})
            except Exception as exc:  # report and go on with the other benchmarks
                failed += 1
                kept.failed = True
                print(f"{name} FAILED: {type(exc).__name__}: {exc}", flush=True)
        kept.seconds = round(time.perf_counter() - start, 1)
        print(f"   ({kept.seconds:.1f} s)", flush=True)
    run.summary = dict(figures)
    print(f"kept in {record.finish(run).relative_to(record.ROOT)}", flush=True)
    if figures:  # the headline figures of this one run, side by side
        print(f"== summary ({time.strftime('%Y-%m-%d %H:%M')}, load average "
              f"{' '.join(f'{v:.1f}' for v in os.getloadavg())} on {os.cpu_count()} cores)")
        width = max(len(k) for k in figures)
        labelled = [k for k in figures if k.startswith(LABELS)]
        for key in [k for k in figures if k not in labelled]:
            print(f"  {key:<{width}}  {figures[key]}")
        if labelled:
            print("  -- the node graph: whole process (exec to exit, what a user waits for) "
                  "beside in-run windows (timed inside a running graph):")
        for label in LABELS:  # the whole-process figures first, then the windows
            for key in (k for k in labelled if k.startswith(label)):
                print(f"  {key:<{width}}  {figures[key]}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
