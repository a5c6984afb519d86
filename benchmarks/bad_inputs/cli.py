"""The benchmark's command line: its arguments, and the child's ``--case`` entry."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

from affsim.benchmarks.bad_inputs.base import CASES
from affsim.benchmarks.bad_inputs.fixtures import prepare_fixtures
from affsim.benchmarks.bad_inputs.report import report_body
from affsim.benchmarks.bad_inputs.runner import run, run_child


def main(argv: list[str] | None = None) -> None:
    """``python -m affsim.benchmarks.bad_inputs``: run the cases, print and record the report
    (``--case``: inside a child, run one case and print its raw result)."""
    import affsim.benchmarks.bad_inputs as package

    p = argparse.ArgumentParser(
        prog="python -m affsim.benchmarks.bad_inputs",
        description=package.__doc__.splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--timeout", type=float, default=60.0, help="seconds per case")
    p.add_argument("--only", default="", help="comma list of groups (default: all)")
    p.add_argument("--grep", default="", help="only cases whose name contains this")
    p.add_argument("--list", action="store_true", help="list the cases and exit")
    p.add_argument("--no-results", action="store_true", help="do not write RESULTS.md")
    p.add_argument("--json", default="", help="also write every result to this JSON file")
    p.add_argument(
        "--fixtures",
        default="",
        help="folder for the tiny dataset and checkpoint, kept ('' = temporary)",
    )
    p.add_argument("--case", default=None, help=argparse.SUPPRESS)
    p.add_argument("--work", default=None, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.case is not None:
        print(json.dumps(run_child(a.case, Path(a.work))), flush=True)
        return
    groups = [g for g in a.only.split(",") if g]
    names = [
        n
        for n, c in CASES.items()
        if (not groups or c.group in groups) and (not a.grep or a.grep in n)
    ]
    if a.list:
        for n in names:
            print(f"{CASES[n].group}: {n}")
        return
    fixtures = prepare_fixtures(Path(a.fixtures)) if a.fixtures else None
    results = run(names, a.timeout, fixtures)
    for r in results:
        print(json.dumps(asdict(r)))
    body = report_body(results, a.timeout)
    print(body)
    if a.json:
        from affsim.io import write_json

        write_json(a.json, [asdict(r) for r in results])
    if not a.no_results and not groups and not a.grep:
        from affsim.benchmarks.results import update_section

        update_section(
            "bad-inputs",
            "Bad inputs: every one tried, and what it got",
            f"python -m affsim.benchmarks.bad_inputs --timeout {a.timeout:g}",
            body,
        )
