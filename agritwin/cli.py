"""The `agritwin` command. Thin: it parses arguments and calls the library.

Each sub-command lives in `agritwin/commands/<name>.py` and exposes `register(subparsers)`, which adds its
parser and sets `func(args) -> int`. Modules are imported lazily so `agritwin rows` never loads PyBullet.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys

from agritwin.errors import AgritwinError

COMMANDS: dict[str, str] = {
    "field": "agritwin.commands.field",
    "render": "agritwin.commands.render",
    "rows": "agritwin.commands.rows",
    "run": "agritwin.commands.run",
    "regress": "agritwin.commands.regress",
    "bench": "agritwin.commands.bench",
    "schema": "agritwin.commands.schema",
    "hal": "agritwin.commands.hal",
    "plan": "agritwin.commands.plan",
    "weeds": "agritwin.commands.weeds",
    "mirror": "agritwin.commands.mirror",
    "central": "agritwin.commands.central",
    "robot": "agritwin.commands.robot",
}


def _available_commands() -> dict[str, str]:
    found = {}
    for name, module in COMMANDS.items():
        if importlib.util.find_spec(module) is not None:
            found[name] = module
    return found


class OneLineParser(argparse.ArgumentParser):
    """Usage mistakes are one line on stderr (the command and the problem) and exit status 2; --help has the rest."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(argv: list[str]) -> argparse.ArgumentParser:
    parser = OneLineParser(prog="agritwin", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    commands = _available_commands()
    wanted = next((a for a in argv if not a.startswith("-")), None)
    # Import only the requested command's module (all of them for --help).
    for name, module in commands.items():
        if wanted in commands and name != wanted:
            sub.add_parser(name)
            continue
        importlib.import_module(module).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except AgritwinError as exc:
        print(f"agritwin: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("agritwin: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
