"""The one argparse parser class of the project's commands (`idiotypic` and its sub-commands,
the `python -m` tools).

- Bad options are one line and exit status 2, like every other bad input (no usage dump;
  `--help` shows it).
- Abbreviated options are refused (`--time 5` is not taken as `--timeout 5`).
- An unknown option names the closest known one (`--sytem`: did you mean --system?), also
  when it left a required argument missing (`--wrold maze`: the error names --wrold and
  suggests --world, not only that --world is required).

Sub-command parsers made with `add_subparsers().add_parser` inherit the class and its rules.
"""

from __future__ import annotations

import argparse
import difflib
import sys
from collections.abc import Sequence
from gettext import gettext
from typing import Any, NoReturn

SUGGEST_CUTOFF = 0.6  # difflib similarity below which no option is suggested
# How argparse's error for missing required arguments begins (it translates it by gettext).
REQUIRED_ERROR = gettext("the following arguments are required: %s").partition("%s")[0]


class Parser(argparse.ArgumentParser):
    """ArgumentParser with one-line errors, no abbreviations and suggestions for typos."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._given: list[str] = []  # the arguments of the latest parse, for `error`

    def error(self, message: str) -> NoReturn:
        # argparse reports missing required arguments before the unknown options, so a typo
        # of a required option would read as "required: --world" alone: name the typo first.
        typo = self.unknown_given() if message.startswith(REQUIRED_ERROR) else None
        if typo is not None:
            message = f"{self.unknown_option(typo)} ({message})"
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_known_args(self, args: Sequence[str] | None = None,
                         namespace: argparse.Namespace | None = None) -> Any:
        # Each parser checks the leftovers it was given itself: a sub-command's parser sees
        # its own unknown options first, so the suggestion comes from its options.
        self._given = [str(a) for a in (sys.argv[1:] if args is None else args)]
        parsed, extras = super().parse_known_args(args, namespace)
        for arg in extras:
            if arg.startswith("-") and len(arg) > 1 and not _is_number(arg):
                self.error(self.unknown_option(arg))
        return parsed, extras

    def unknown_option(self, arg: str) -> str:
        """'unrecognized option ...' with the closest known option, if one is close."""
        name = arg.split("=", 1)[0]
        close = self.closest_option(name)
        hint = f"; did you mean {close}?" if close else ""
        return f"unrecognized option {name!r}{hint}"

    def closest_option(self, name: str) -> str | None:
        """The known (shown) option closest to `name`, if one is close enough."""
        known = [s for action in self._actions for s in action.option_strings
                 if action.help is not argparse.SUPPRESS]
        close = difflib.get_close_matches(name, known, n=1, cutoff=SUGGEST_CUTOFF)
        return close[0] if close else None

    def unknown_given(self) -> str | None:
        """The first option of the latest parse's arguments that this parser does not know
        (the first with a close known option, if any has one); None if there is none."""
        unknown: list[str] = []
        for arg in self._given:
            if arg == "--":
                break
            if not arg.startswith("-") or len(arg) == 1 or _is_number(arg):
                continue
            name = arg.split("=", 1)[0]
            known = self._option_string_actions
            if name in known or (not arg.startswith("--") and arg[:2] in known):  # -n5
                continue
            unknown.append(name)
        close = [u for u in unknown if self.closest_option(u) is not None]
        return next(iter(close or unknown), None)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
