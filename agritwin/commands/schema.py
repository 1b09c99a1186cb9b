"""`agritwin schema [--out FILE]`: the JSON Schema of scenario files, for editors to check them."""

from __future__ import annotations

import json
from pathlib import Path

from agritwin import cli_args
from agritwin.atomic import write_text_atomic


def scenario_schema() -> dict:
    from agritwin.scenario import Scenario

    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "agritwin scenario"
    return schema


def register(sub) -> None:
    p = sub.add_parser("schema", help="print the JSON Schema of scenario files")
    p.add_argument("--out", type=Path, help="write it to this file instead of printing it")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.out:
        cli_args.check_output_file(args.out, what="--out")
    text = json.dumps(scenario_schema(), indent=2, sort_keys=True) + "\n"
    if args.out:
        write_text_atomic(args.out, text)
    else:
        print(text, end="")
    return 0
