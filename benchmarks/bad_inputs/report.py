"""The report: counts by group and outcome, and every input with what it got."""

from __future__ import annotations

from collections import Counter

from affsim.benchmarks.bad_inputs.base import GROUPS, OUTCOMES, PASS
from affsim.benchmarks.bad_inputs.runner import Result


def report_body(results: list[Result], timeout_s: float) -> str:
    counts = Counter(r.outcome for r in results)
    passed = sum(counts[o] for o in PASS)
    lines = [
        f"{len(results)} bad inputs, each in its own interpreter with a {timeout_s:.0f} s "
        "timeout (a hang or a crash is counted, not fatal).  Clear error: a user-facing "
        "exception type whose message names what the case expects (the field, option or "
        "file); for the CLI a non-zero exit with an `error` line and no traceback.  A "
        "traceback counts as a failure.  Bar: 100% clear error or correct behaviour; 0 "
        "hangs, 0 crashes, 0 silent wrong results.",
        "",
        f"**{passed} of {len(results)} ({passed / max(len(results), 1):.0%}) clear error or "
        f"correct behaviour**; " + ", ".join(f"{o}: {counts[o]}" for o in OUTCOMES) + ".",
        "",
        "| group | inputs | " + " | ".join(OUTCOMES) + " |",
        "|---|---|" + "---|" * len(OUTCOMES),
    ]
    for g in GROUPS:
        rs = [r for r in results if r.group == g]
        if not rs:
            continue
        c = Counter(r.outcome for r in rs)
        lines.append(f"| {g} | {len(rs)} | " + " | ".join(str(c[o]) for o in OUTCOMES) + " |")
    lines.append(
        f"| **all** | {len(results)} | " + " | ".join(str(counts[o]) for o in OUTCOMES) + " |"
    )
    lines += ["", "<details><summary>Every input and what it got</summary>", ""]
    lines += ["| group | input | outcome | what it got |", "|---|---|---|---|"]
    for r in results:
        d = r.detail.replace("|", "\\|").replace("\n", " ")
        lines.append(f"| {r.group} | {r.name} | {r.outcome} | {d} |")
    lines += ["", "</details>"]
    return "\n".join(lines)
