"""`idiotypic explain`: one selection step laid out like the paper's Table VI.

`--idiotope` takes a CSV (Table IV's format), or the idiotope a variable-idiotope run ended
with: a run summary JSON (`idiotypic run --json`, `idiotypic launch --json`, `bag report`'s
summary.json, or one results.jsonl line) by its `final_idiotope`, or an MCAP bag by the
idiotope of its last /arbiter/state.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from idiotypic_robot.cli.argtypes import param_help, param_type, paratope_file
from idiotypic_robot.core.antigens import dominant as dominant_of
from idiotypic_robot.core.config import network_params
from idiotypic_robot.core.network import SYSTEMS, Selection, select
from idiotypic_robot.core.tables import (
    N_ANTIBODIES,
    N_ANTIGENS,
    read_antibodies,
    read_antigens,
    read_idiotope,
    read_paratope,
    read_vector,
)
from idiotypic_robot.errors import InputError


def parse_antigens(text: str) -> np.ndarray:
    flags = np.zeros(N_ANTIGENS, dtype=bool)
    cells = [c.strip() for c in text.split(",") if c.strip()]
    if not cells:
        raise InputError("--antigens: give at least one antigen id, e.g. 1,3,5")
    for cell in cells:
        if not cell.isdigit() or int(cell) >= N_ANTIGENS:
            raise InputError(
                f"--antigens: unknown antigen id {cell!r} (ids are 0-{N_ANTIGENS - 1})"
            )
        flags[int(cell)] = True
    return flags


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "explain", help="show one selection step (T1, T2, T3, Tg, winners) like Table VI"
    )
    parser.add_argument("--paratope", required=True, type=paratope_file,
                        help="16 x 8 paratope: a name (P1: config/paratope/P1.csv) or a CSV")
    parser.add_argument("--idiotope", metavar="FILE",
                        help="16 x 8 idiotope CSV (default config/idiotope.csv), or the final "
                        "idiotope of a variable-idiotope run: its summary .json or its .mcap bag")
    parser.add_argument("--antigens", required=True, help="presenting antigen ids, e.g. 1,3,5")
    parser.add_argument("--dominant", type=int, help="dominant antigen (default: highest priority)")
    parser.add_argument("--system", choices=SYSTEMS, type=param_type("system"),
                        help="S1, S2 or S3 (default from params)")
    parser.add_argument("--k1", type=param_type("k1"), help=param_help("k1"))
    parser.add_argument("--b", type=param_type("b"), help=param_help("b"))
    parser.add_argument("--k2", type=param_type("k2"), help=param_help("k2"))
    parser.add_argument("--concentrations", help="CSV of 16 concentrations (default all 1)")
    parser.add_argument("--weak", action="store_true", help="weak learning's G rule")
    parser.add_argument("--params", help="network params YAML (default config/params/network.yaml)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = network_params(
        args.params, system=args.system, k1=args.k1, b=args.b, k2=args.k2, weak=args.weak
    )
    p = read_paratope(args.paratope)
    idiotope = load_idiotope(args.idiotope)
    flags = parse_antigens(args.antigens)
    d = dominant_of(flags, read_antigens()) if args.dominant is None else args.dominant
    if not (0 <= d < N_ANTIGENS and flags[d]):
        raise InputError(f"--dominant: antigen {d} is not presenting ({args.antigens})")
    if args.concentrations:
        c = read_vector(args.concentrations, N_ANTIBODIES)
        if c.sum() <= 0:
            raise InputError(f"{args.concentrations}: concentrations must not all be 0")
    else:
        c = np.ones(N_ANTIBODIES)
    selection = select(p, idiotope, flags, d, c, params)
    if args.json:
        print(json.dumps(as_json(selection, params.system)))
    else:
        print(as_table(selection, params.system, params.k1))
        if args.idiotope:
            print(f"idiotope: {args.idiotope}")
    return 0


def load_idiotope(source: str | None) -> np.ndarray:
    """The idiotope of `--idiotope`: CSV, a run summary's `final_idiotope` or a bag's last
    /arbiter/state idiotope (InputError naming the file if it has none)."""
    if source is None or Path(source).suffix.lower() not in (".json", ".mcap"):
        return read_idiotope(source)
    if Path(source).suffix.lower() == ".mcap":
        matrix = _bag_idiotope(source)
    else:
        from idiotypic_robot.params.files import read_text

        try:
            data = json.loads(read_text(source, what="run summary JSON"))
        except json.JSONDecodeError as exc:
            raise InputError(f"{source}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
        if isinstance(data, dict) and isinstance(data.get("result"), dict):
            data = data["result"]  # a results.jsonl record
        matrix = data.get("final_idiotope") if isinstance(data, dict) else None
        if matrix is None:
            raise InputError(f"{source}: no 'final_idiotope' (only a variable-idiotope run's "
                             "summary has one)")
    return _checked(source, matrix)


def _bag_idiotope(source: str) -> np.ndarray:
    from idiotypic_robot.bag.reader import BagReader
    from idiotypic_robot.topics.names import ARBITER_STATE
    from idiotypic_robot.topics.run import final_idiotope

    last = None
    with BagReader(source) as reader:
        for _raw, msg in reader.decoded([ARBITER_STATE]):
            last = msg
    if last is None:
        raise InputError(f"bag {source}: no {ARBITER_STATE} messages")
    matrix = final_idiotope(last)
    if matrix is None:
        raise InputError(f"bag {source}: its last {ARBITER_STATE} carries no variable idiotope "
                         "(a fixed-idiotope run, or recorded before idiotypic_interfaces 0.2.0)")
    return matrix


def _checked(source: str, matrix: object) -> np.ndarray:
    """16 x 8 numbers in [0, 1]; rows renormalised (a summary rounds them to 6 decimals)."""
    from idiotypic_robot.core.idiotope import normalise_rows

    try:
        m = np.asarray(matrix, dtype=float)
    except (TypeError, ValueError):
        m = np.zeros(0)
    if m.shape != (N_ANTIBODIES, N_ANTIGENS) or not np.isfinite(m).all() \
            or (m < 0).any() or (m > 1).any():
        raise InputError(f"{source}: the idiotope must be {N_ANTIBODIES} x {N_ANTIGENS} "
                         "numbers in [0, 1]")
    return normalise_rows(m)


def as_json(selection: Selection, system: str) -> dict:
    out = {
        "system": system,
        "presenting": list(selection.presenting),
        "dominant": selection.dominant,
        "T1": selection.t1.tolist(),
        "T2": selection.t2.tolist(),
        "T3": selection.t3.tolist(),
        "Tg": selection.tg.tolist(),
        "stage1_winner": selection.stage1_winner,
        "winner": selection.winner,
    }
    if system == "S3":
        out["concentrations"] = selection.concentrations.tolist()
        out["activation"] = selection.activation.tolist()
    return out


def why(selection: Selection, system: str, k1: float, names: tuple[str, ...]) -> str:
    w1, w = selection.stage1_winner, selection.winner
    if system == "S1":
        return f"S1 selects on T1 alone: {w1} ({names[w1]}) wins."
    if w == w1:
        return (
            f"The network keeps the stage-1 winner {w1} ({names[w1]}): no competitor's "
            f"{'activation' if system == 'S3' else 'Tg'} exceeds it."
        )
    t1, t2, t3, tg = (float(x[w]) for x in (selection.t1, selection.t2, selection.t3, selection.tg))
    line = (
        f"{w} ({names[w]}) overtakes stage-1 winner {w1} ({names[w1]}): stimulation "
        f"T3 = {t3:.4f} outweighs suppression k1*T2 = {k1 * t2:.4f}, so "
        f"Tg = {t1:.4f} - {k1 * t2:.4f} + {t3:.4f} = {tg:.4f} > T1({w1}) = {selection.t1[w1]:.4f}"
    )
    if system == "S3":
        line += f"; activation {selection.activation[w]:.4f} > {selection.activation[w1]:.4f}"
    return line + "."


def as_table(selection: Selection, system: str, k1: float) -> str:
    names = read_antibodies().names
    width = max(len(n) for n in names)
    head = f"{'id':>2}  {'antibody':<{width}}  {'T1':>8} {'T2':>8} {'T3':>8} {'Tg':>8}"
    if system == "S3":
        head += f" {'C new':>8} {'A':>8}"
    lines = [
        f"system {system}, presenting {list(selection.presenting)}, dominant {selection.dominant}",
        head,
        "-" * len(head),
    ]
    for i, name in enumerate(names):
        row = (
            f"{i:>2}  {name:<{width}}  {selection.t1[i]:8.4f} {selection.t2[i]:8.4f} "
            f"{selection.t3[i]:8.4f} {selection.tg[i]:8.4f}"
        )
        if system == "S3":
            row += f" {selection.concentrations[i]:8.4f} {selection.activation[i]:8.4f}"
        marks = []
        if i == selection.stage1_winner:
            marks.append("stage-1 winner")
        if i == selection.winner:
            marks.append("WINNER")
        if marks:
            row += "  <- " + ", ".join(marks)
        lines.append(row)
    lines.append(why(selection, system, k1, names))
    return "\n".join(lines)
