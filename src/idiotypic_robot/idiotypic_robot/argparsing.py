"""The one argparse parser class of the project's commands (`idiotypic` and its sub-commands,
the `python -m` tools).

- Bad options are one line and exit status 2, like every other bad input (no usage dump;
  `--help` shows it).
- Abbreviated options are refused (`--time 5` is not taken as `--timeout 5`).
- An unknown option names the closest known one (`--sytem`: did you mean --system?).

Sub-command parsers made with `add_subparsers().add_parser` inherit the class and its rules.
"""

from __future__ import annotations

import argparse
import difflib
from collections.abc import Sequence
from typing import Any, NoReturn

SUGGEST_CUTOFF = 0.6  # difflib similarity below which no option is suggested


class Parser(argparse.ArgumentParser):
    """ArgumentParser with one-line errors, no abbreviations and suggestions for typos."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_known_args(self, args: Sequence[str] | None = None,
                         namespace: argparse.Namespace | None = None) -> Any:
        # Each parser checks the leftovers it was given itself: a sub-command's parser sees
        # its own unknown options first, so the suggestion comes from its options.
        parsed, extras = super().parse_known_args(args, namespace)
        for arg in extras:
            if arg.startswith("-") and len(arg) > 1 and not _is_number(arg):
                self.error(self.unknown_option(arg))
        return parsed, extras

    def unknown_option(self, arg: str) -> str:
        """'unrecognized option ...' with the closest known option, if one is close."""
        name = arg.split("=", 1)[0]
        known = [s for action in self._actions for s in action.option_strings
                 if action.help is not argparse.SUPPRESS]
        close = difflib.get_close_matches(name, known, n=1, cutoff=SUGGEST_CUTOFF)
        hint = f"; did you mean {close[0]}?" if close else ""
        return f"unrecognized option {name!r}{hint}"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
