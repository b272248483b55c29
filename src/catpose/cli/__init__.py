"""The ``catpose`` command line: one command, many subcommands.

Each module in this package that defines ``register(subparsers)`` adds one subcommand
(``eval``, ``data``, ``synth``, ``train``, ``predict``, ``export``, ``demo`` ...). The
subcommand's parser gets ``func`` set to a callable taking the parsed namespace and returning an
exit code.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import pkgutil
import sys

from catpose.names import closest

log = logging.getLogger(__name__)


class CatposeError(Exception):
    """An error whose message is meant for the user (bad input, missing file ...)."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser that suggests the closest option for a typo."""

    def error(self, message: str):  # noqa: D401
        if "unrecognized arguments" in message or "invalid choice" in message:
            words = [w.strip("',") for w in message.split()[2:]]
            known = [o for a in self._actions for o in a.option_strings]
            for action in self._actions:
                if isinstance(action, argparse._SubParsersAction):
                    known += list(action.choices)
            hints = {w: closest(w, known) for w in words if w}
            hints = {w: m for w, m in hints.items() if m}
            if hints:
                message += "; did you mean " + ", ".join(f"{m!r} for {w!r}" for w, m in hints.items()) + "?"
        super().error(message)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="catpose",
        description="Category-level 6-DoF object pose estimation and tracking (CenterPose).",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows up here, not at interpreter exit
        return code
    except BrokenPipeError:  # before OSError, its base class
        # The reader of our output went away (``catpose data inspect --json | head``): stop
        # quietly. Python's recipe: point stdout at devnull so the final flush cannot fail.
        _silence_stdout()
        return 0
    except (CatposeError, OSError, ValueError) as exc:  # OSError: permission denied, disk full ...
        print(f"catpose {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"catpose {args.command}: interrupted", file=sys.stderr)
        return 130


def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # stdout without a file descriptor (tests capture it)
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
