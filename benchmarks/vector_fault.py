"""A vector-env worker killed midway: what the user sees.

Run: ``python -m affsim.benchmarks.vector_fault`` (reported by
``python -m affsim.benchmarks.faults --vector``).

Cases, each in a child interpreter with a timeout (so a hang is caught and
reported as one):

* ``make_vec``: ``affsim.envs.make_vec("affsim/Touch-v0", 2, "async")``, reset,
  3 steps, SIGKILL worker 1, then ``step`` again: the exception (type and
  first line) and how long it took, then whether ``close()`` returns.
* ``gym_make_vec``: the same through the standard ``gym.make_vec(...,
  vectorization_mode="async")``.
* ``eval_policy``: ``affsim eval-policy --workers 2`` (random policy) with one
  env worker SIGKILLed after 10 records: exit code, the last stderr line, a
  traceback or not, and whether every finished record is kept (records in the
  JSONL, each valid JSON, all episodes done, or else done after ``--resume``).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ENV_KWARGS = {"n_points": 1024, "n_cameras": 1, "categories": ["Mug", "Knife"]}
CASES = ("make_vec", "gym_make_vec", "eval_policy")
TIMEOUT_S = 60.0


@dataclass(frozen=True)
class FaultOutcome:
    case: str
    outcome: str  # "clear error", "recovered", "hang", "crash", "no error"
    seconds: float  # from the kill to the error / the end
    message: str  # what the user sees (exception or last stderr line)
    detail: str  # close() / records / exit code


def _child_vec(standard: bool) -> dict:
    import gymnasium as gym
    import numpy as np

    import affsim.envs as envs

    if standard:
        venv = gym.make_vec("affsim/Touch-v0", num_envs=2, vectorization_mode="async", **ENV_KWARGS)
    else:
        venv = envs.make_vec("affsim/Touch-v0", 2, "async", **ENV_KWARGS)
    venv.reset(seed=0)
    act = np.zeros(venv.action_space.shape, np.float32)
    for _ in range(3):
        venv.step(act)
    os.kill(venv.processes[1].pid, signal.SIGKILL)
    t0 = time.perf_counter()
    try:
        venv.step(act)
        venv.step(act)
        err, msg = None, "two more steps returned without an error"
    except BaseException as e:
        err, msg = type(e).__name__, (str(e).strip().splitlines() or [""])[0]
    dt = time.perf_counter() - t0
    result = {"error": err, "message": msg, "seconds": round(dt, 2), "close": "close() hung"}
    # Printed before close(): if close() hangs, the parent still has the step's result.
    print(json.dumps(result), flush=True)
    t1 = time.perf_counter()
    try:
        venv.close()
        result["close"] = f"close() returned in {time.perf_counter() - t1:.1f} s"
    except BaseException as e:
        result["close"] = f"close() raised {type(e).__name__}: {str(e)[:120]}"
    return result


def run_vec_case(case: str, timeout_s: float = TIMEOUT_S) -> FaultOutcome:
    cmd = [sys.executable, "-m", "affsim.benchmarks.vector_fault", "--child", case]
    env = dict(os.environ, HF_HUB_OFFLINE="1", OMP_NUM_THREADS="1")
    env.setdefault("MUJOCO_GL", "egl")
    # Its own session, so a hang's workers are killed with it (by the group id).
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    try:
        stdout, stderr = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        stdout, stderr = proc.communicate()
        lines = [x for x in stdout.splitlines() if x.startswith("{")]
        if not lines:
            return FaultOutcome(case, "hang", timeout_s, f"no answer in {timeout_s:.0f} s", "")
        r = json.loads(lines[-1])
        return FaultOutcome(
            case,
            "hang" if not r["error"] else f"{_judge(r)}, then close() hangs",
            r["seconds"],
            f"{r['error']}: {r['message']}",
            f"close() did not return within {timeout_s:.0f} s (killed)",
        )
    lines = [x for x in stdout.splitlines() if x.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (stderr.strip().splitlines() or [""])[-1]
        return FaultOutcome(case, "crash", 0.0, tail, f"exit code {proc.returncode}")
    r = json.loads(lines[-1])
    outcome = _judge(r) if r["error"] else "no error"
    return FaultOutcome(case, outcome, r["seconds"], f"{r['error']}: {r['message']}", r["close"])


# What a dead worker's pipe raises: true, but it names neither the worker nor the cause.
LOW_LEVEL = ("ConnectionResetError", "BrokenPipeError", "EOFError", "ConnectionError")


def _judge(r: dict) -> str:
    """'clear error' if the exception says a worker died, else 'unclear error'."""
    said = re.search(r"worker|process|died|killed|exit", r["message"], re.I)
    return "unclear error" if r["error"] in LOW_LEVEL and not said else "clear error"


def _env_workers(pid: int) -> list[int]:
    """Spawned env worker processes among ``pid``'s children (not the resource tracker)."""
    out = []
    try:
        kids = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return out
    for k in kids:
        try:
            cmdline = Path(f"/proc/{k}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if "resource_tracker" not in cmdline:
            out.append(int(k))
    return out


def _records(path: Path) -> tuple[int, bool]:
    """(episode records in the JSONL, every line valid JSON)."""
    if not path.exists():
        return 0, True
    n, ok = 0, True
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except ValueError:
            ok = False
            continue
        n += "episode" in row
    return n, ok


def run_eval_policy_case(episodes: int = 40, timeout_s: float = TIMEOUT_S) -> FaultOutcome:
    work = Path(tempfile.mkdtemp(prefix="affsim-vecfault-"))
    out = work / "eval.json"
    jsonl = out.with_suffix(".jsonl")
    base = [
        sys.executable,
        "-m",
        "affsim.cli",
        "eval-policy",
        "--env",
        "affsim/Touch-v0",
        "--policy",
        "random",
        "--episodes",
        str(episodes),
        "--workers",
        "2",
        "--env-kwargs",
        json.dumps({k: v for k, v in ENV_KWARGS.items() if k != "categories"}),
        "--categories",
        ",".join(ENV_KWARGS["categories"]),
        "--no-progress",
        "-o",
        str(out),
    ]
    env = dict(os.environ, HF_HUB_OFFLINE="1", OMP_NUM_THREADS="1")
    env.setdefault("MUJOCO_GL", "egl")
    proc = subprocess.Popen(
        base, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    t_start = time.perf_counter()
    killed = None
    while proc.poll() is None and time.perf_counter() - t_start < timeout_s:
        if _records(jsonl)[0] >= 10:
            workers = _env_workers(proc.pid)
            if workers:
                killed = workers[-1]
                os.kill(killed, signal.SIGKILL)
                break
        time.sleep(0.1)
    t0 = time.perf_counter()
    try:
        stdout, stderr = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return FaultOutcome("eval_policy", "hang", timeout_s, f"no end in {timeout_s:.0f} s", "")
    dt = time.perf_counter() - t0
    n, valid = _records(jsonl)
    lines = [x for x in stderr.strip().splitlines() if x.strip() and "it/s" not in x]
    traceback = any(x.startswith("Traceback") for x in lines)
    last = lines[-1] if lines else (stdout.strip().splitlines() or [""])[-1]
    if killed is None:
        return FaultOutcome(
            "eval_policy",
            "not killed",
            dt,
            last,
            f"exit {proc.returncode}: no worker found to kill",
        )
    detail = f"exit code {proc.returncode}; {n} of {episodes} records kept, all valid JSON: {valid}"
    if proc.returncode == 0:
        outcome = "recovered" if n == episodes and valid else "silent wrong result"
        warn = [x for x in lines if "worker" in x.lower()]
        if warn:
            last = warn[-1]
    elif traceback or proc.returncode < 0:
        outcome = "crash"
    else:
        resumed = subprocess.run(
            [*base, "--resume"], env=env, capture_output=True, text=True, timeout=timeout_s
        )
        m, ok = _records(jsonl)
        detail += f"; --resume: exit {resumed.returncode}, {m} records, valid {ok}"
        outcome = "clear error" if resumed.returncode == 0 and m == episodes and ok else "crash"
    return FaultOutcome("eval_policy", outcome, round(dt, 2), last[:300], detail)


def run_all(cases: tuple[str, ...] = CASES) -> list[FaultOutcome]:
    out = []
    for case in cases:
        out.append(run_eval_policy_case() if case == "eval_policy" else run_vec_case(case))
    return out


def report_body(outcomes: list[FaultOutcome]) -> str:
    lines = [
        "**A vector-env worker SIGKILLed midway** (`python -m affsim.benchmarks.vector_fault`; "
        f"Touch-v0, 2 async workers, env kwargs `{json.dumps(ENV_KWARGS)}`; each case in a "
        f"child with a {TIMEOUT_S:.0f} s timeout):",
        "",
        "| case | outcome | seconds after the kill | what the user sees | then |",
        "|---|---|---|---|---|",
    ]
    for o in outcomes:
        msg = o.message.replace("|", "\\|")
        lines.append(f"| {o.case} | {o.outcome} | {o.seconds} | {msg} | {o.detail} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    p.add_argument("--cases", default=",".join(CASES), help=f"comma list of {', '.join(CASES)}")
    p.add_argument("--no-results", action="store_true", help="do not write RESULTS.md")
    p.add_argument("--child", default=None, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.child:
        print(json.dumps(_child_vec(standard=a.child == "gym_make_vec")), flush=True)
        return
    outcomes = run_all(tuple(c for c in a.cases.split(",") if c))
    for o in outcomes:
        print(json.dumps(asdict(o)))
    body = report_body(outcomes)
    print(body)
    if not a.no_results and a.cases == ",".join(CASES):
        from affsim.benchmarks.results import update_section

        update_section(
            "vector-fault",
            "Faults: a vector-env worker killed midway",
            "python -m affsim.benchmarks.vector_fault",
            body,
        )


if __name__ == "__main__":
    main()
