"""Running the cases: each in a child interpreter with a timeout, and what it
got classified into one of ``OUTCOMES`` (a hang or a crash is counted, never
taken for a pass)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from affsim.benchmarks.bad_inputs.base import CASES, CLEAR_TYPE_NAMES, Case
from affsim.benchmarks.bad_inputs.cli_arguments import prepare_cli_work
from affsim.benchmarks.bad_inputs.fixtures import prepare_fixtures


@dataclass(frozen=True)
class Result:
    name: str
    group: str
    outcome: str
    detail: str  # the error line or the check's message
    seconds: float


def run_child(name: str, work: Path) -> dict:
    """Inside the child: run one case, return its raw result."""
    c = CASES[name]
    try:
        ok, detail = c.fn(work)
        return {"status": "returned", "ok": bool(ok), "detail": detail}
    except BaseException as e:
        names = [t.__name__ for t in type(e).__mro__]
        msg = str(e).strip() or repr(e)
        return {
            "status": "raised",
            "type": type(e).__name__,
            "mro": names,
            "message": msg[:2000],
            "where": traceback.format_exc(limit=-2)[-600:],
        }


def classify(c: Case, raw: dict) -> tuple[str, str]:
    """(outcome, detail) of a Python case's raw result."""
    if raw["status"] == "returned":
        return ("correct behaviour" if raw["ok"] else "silent wrong result"), raw["detail"]
    first = raw["message"].splitlines()[0] if raw["message"] else ""
    detail = f"{raw['type']}: {first}"[:300]
    clear_type = any(n in CLEAR_TYPE_NAMES for n in raw["mro"]) and not any(
        n in ("KeyError", "IndexError", "AttributeError") for n in raw["mro"]
    )
    named = c.match is None or re.search(c.match, raw["message"], re.I) is not None
    if clear_type and named:
        return "clear error", detail
    why = "an internal exception type" if not clear_type else f"does not name /{c.match}/"
    return "unclear error", f"{detail} ({why})"


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    env.update(HF_HUB_OFFLINE="1", OMP_NUM_THREADS="1", PYTHONHASHSEED="0")
    env.setdefault("MUJOCO_GL", "egl")
    return env


def run_case(c: Case, fixtures: Path, scratch: Path, timeout_s: float) -> Result:
    """Run one case in a child interpreter and classify what happened."""
    work = Path(tempfile.mkdtemp(prefix="case-", dir=scratch))
    env = _child_env()
    env["AFFSIM_BAD_INPUTS_FIXTURES"] = str(fixtures)
    timeout_s = c.timeout_s or timeout_s
    if c.fn is None:
        prepare_cli_work(work, fixtures)
        argv = [a.replace("{work}", str(work)).replace("{fixtures}", str(fixtures)) for a in c.argv]
        cmd = list(c.command) or [sys.executable, "-m", "affsim.cli", *argv]
    else:
        cmd = [
            sys.executable,
            "-m",
            "affsim.benchmarks.bad_inputs",
            "--case",
            c.name,
            "--work",
            str(work),
        ]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(
            cmd, capture_output=True, text=True, timeout=timeout_s, env=env, cwd=work
        )
    except subprocess.TimeoutExpired:
        return Result(c.name, c.group, "hang", f"no result in {timeout_s:.0f} s", timeout_s)
    finally:
        dt = time.perf_counter() - t0
    shutil.rmtree(work, ignore_errors=True)
    if c.fn is None:
        return _classify_cli(c, p, dt)
    lines = [x for x in p.stdout.splitlines() if x.startswith('{"status"')]
    if p.returncode < 0 or not lines:
        tail = (p.stderr.strip().splitlines() or [""])[-1][:200]
        return Result(c.name, c.group, "crash", f"exit {p.returncode}: {tail}", dt)
    outcome, detail = classify(c, json.loads(lines[-1]))
    return Result(c.name, c.group, outcome, detail, dt)


def _classify_cli(c: Case, p: subprocess.CompletedProcess, dt: float) -> Result:
    err = [x for x in p.stderr.strip().splitlines() if x.strip()]
    last = err[-1][:300] if err else ""
    if p.returncode < 0:
        return Result(c.name, c.group, "crash", f"signal {-p.returncode}: {last}", dt)
    if any(x.startswith("Traceback") for x in err):
        return Result(c.name, c.group, "traceback", f"exit {p.returncode}: {last}", dt)
    if p.returncode == 0:
        out = (p.stdout.strip().splitlines() or [""])[-1][:200]
        if c.ok_stdout is not None and re.search(c.ok_stdout, p.stdout):
            return Result(c.name, c.group, "correct behaviour", f"exit 0: {out}", dt)
        return Result(c.name, c.group, "silent wrong result", f"exit 0: {out}", dt)
    if not last or "error" not in last.lower():
        return Result(c.name, c.group, "unclear error", f"exit {p.returncode}: {last!r}", dt)
    return Result(c.name, c.group, "clear error", f"exit {p.returncode}: {last}", dt)


def run(
    names: list[str], timeout_s: float = 60.0, fixtures: Path | None = None, progress: bool = True
) -> list[Result]:
    """Run the named cases (each in its own interpreter)."""
    from tqdm import tqdm

    scratch = Path(tempfile.mkdtemp(prefix="affsim-bad-inputs-"))
    try:
        needs = any(
            CASES[n].group in ("checkpoints", "dataset folders", "CLI arguments") for n in names
        )
        if fixtures is None and needs:
            fixtures = prepare_fixtures(scratch / "fixtures")
        fixtures = fixtures or scratch
        out = []
        for n in tqdm(names, desc="bad inputs", disable=not progress):
            out.append(run_case(CASES[n], fixtures, scratch, timeout_s))
        return out
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
