"""Kill and resume: ``affsim dataset build`` and ``affsim train`` killed with SIGKILL, then resumed.

Run: ``python -m affsim.benchmarks.faults [--trials 5] [--seed 0]``.

For each command an uninterrupted reference run is made first, while the
output folder is polled to time when its first file appears (``t_first``)
and when the command ends (``t_end``).  Then each trial starts the same
command in a fresh folder at the same path (paths are recorded in the
outputs, so every run happens at one path and is moved aside afterwards),
SIGKILLs it at a seeded random time drawn uniformly from
``[t_first, 0.95 * t_end]`` (so the kill lands while outputs are being
written), records what the folder held at the kill, runs the command again
to the end (the resume), and compares the sha256 of every file with the
reference.

Wall-clock records: ``metrics.jsonl`` of a training run stores ``wall_s``
(training seconds so far) in its step rows, so that one field legitimately
differs; the file is compared with ``wall_s`` removed from every row (every
other field and every other byte, the checkpoint included, must match).
The dataset build records no time.  Bar: 5 of 5 identical per command.
``--vector`` adds :mod:`affsim.benchmarks.vector_fault` (a vector-env worker
killed midway) to the section; it also writes its own.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

# Fields of a file's JSON lines that record wall-clock time (file name -> keys).
WALL_CLOCK_FIELDS = {"metrics.jsonl": ("wall_s",)}
POLL_S = 0.05
KILL_WINDOW = 0.95  # kills land in [t_first, KILL_WINDOW * t_end] of the reference run


@dataclass(frozen=True)
class FaultsConfig:
    trials: int = 5  # kill-and-resume trials per command
    seed: int = 0  # seed of the kill times
    work: str = ""  # scratch folder ("" = a new temporary folder, removed at the end)
    targets: tuple[str, ...] = ("dataset", "train")  # commands to kill
    # dataset build: categories x shapes, --workers 1
    categories: tuple[str, ...] = ("Mug", "Knife")
    shapes: int = 3
    points: int = 2048  # the CLI's defaults
    n_views: int = 4
    # train: steps of the tiny LLM backend (checkpoint every save_every steps)
    steps: int = 30
    save_every: int = 2
    timeout_s: float = 900.0  # per command run
    write_results: bool = True

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise ValueError(f"trials must be >= 1, got {self.trials!r}")
        bad = [t for t in self.targets if t not in ("dataset", "train")]
        if bad:
            raise ValueError(f"targets must be among dataset, train; got {bad}")


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "affsim.cli", *args]


def dataset_command(cfg: FaultsConfig, out: Path) -> list[str]:
    return _cli(
        "dataset",
        "build",
        "--out",
        str(out),
        "--categories",
        ",".join(cfg.categories),
        "--shapes-per-category",
        str(cfg.shapes),
        "--points",
        str(cfg.points),
        "--n-views",
        str(cfg.n_views),
        "--workers",
        "1",
    )


# The cheapest configuration that really trains and checkpoints (the tiny LLM
# of tests/model/test_train.py), validating and saving often so kills land
# between, inside and after saves.
TINY_BACKBONE = {"dims": [16, 32], "strides": [1, 4], "blocks": 1, "k": 8, "out_dim": 16}


def train_command(cfg: FaultsConfig, data: Path, out: Path) -> list[str]:
    return _cli(
        "train",
        "--data",
        str(data),
        "--out",
        str(out),
        "--llm",
        "tiny",
        "--no-rops",
        "--steps",
        str(cfg.steps),
        "--save-every",
        str(cfg.save_every),
        "--eval-every",
        "4",
        "--log-every",
        "1",
        "--batch-size",
        "2",
        "--warmup-steps",
        "1",
        "--views",
        "full",
        "--val-items",
        "4",
        "--point-groups",
        "8",
        "--point-group-size",
        "16",
        "--point-encoder-dim",
        "32",
        "--point-encoder-depth",
        "1",
        "--points",
        "256",
        "--threads",
        "1",
        "--backbone-overrides",
        json.dumps(TINY_BACKBONE),
    )


def file_digest(path: Path) -> str:
    """sha256 of a file; JSON-lines files with wall-clock fields are hashed without them."""
    keys = WALL_CLOCK_FIELDS.get(path.name)
    if keys is None:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    rows = []
    for line in path.read_text().splitlines():
        row = json.loads(line)
        for k in keys:
            row.pop(k, None)
        rows.append(json.dumps(row, sort_keys=True))
    return "nowall:" + hashlib.sha256("\n".join(rows).encode()).hexdigest()


def tree_digest(root: Path) -> dict[str, str]:
    """Relative path -> digest of every file under ``root`` (hidden files included)."""
    return {
        p.relative_to(root).as_posix(): file_digest(p)
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def compare(ref: dict[str, str], got: dict[str, str]) -> list[str]:
    """Human-readable differences between two tree digests ([] = identical)."""
    out = [f"missing {k}" for k in sorted(set(ref) - set(got))]
    out += [f"extra {k}" for k in sorted(set(got) - set(ref))]
    out += [f"differs {k}" for k in sorted(set(ref) & set(got)) if ref[k] != got[k]]
    return out


def _run_env() -> dict[str, str]:
    env = dict(os.environ)
    env.update(HF_HUB_OFFLINE="1", MUJOCO_GL=env.get("MUJOCO_GL", "egl"), OMP_NUM_THREADS="1")
    return env


def timed_run(cmd: list[str], out: Path, timeout_s: float) -> tuple[float, float]:
    """Run to the end, polling ``out``: (seconds to its first file, seconds to the end)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, env=_run_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    t_first = None
    while proc.poll() is None:
        if t_first is None and out.exists() and any(p.is_file() for p in out.rglob("*")):
            t_first = time.perf_counter() - t0
        if time.perf_counter() - t0 > timeout_s:
            proc.kill()
            raise TimeoutError(f"{' '.join(cmd)} ran past {timeout_s} s")
        time.sleep(POLL_S)
    t_end = time.perf_counter() - t0
    err = proc.stderr.read() if proc.stderr else ""
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{err[-2000:]}")
    return (t_first if t_first is not None else 0.0), t_end


def killed_at(cmd: list[str], delay_s: float, timeout_s: float) -> bool:
    """Start ``cmd`` and SIGKILL it after ``delay_s``; False if it ended first."""
    proc = subprocess.Popen(
        cmd, env=_run_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        proc.wait(timeout=delay_s)
        return False
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=timeout_s)
        return True


def folder_state(out: Path) -> str:
    """What a killed run left: shard count, checkpoint step, temporary leftovers."""
    if not out.exists():
        return "nothing"
    files = [p for p in out.rglob("*") if p.is_file()]
    parts = [f"{len(files)} files"]
    shards = [p for p in files if p.suffix == ".npz"]
    if shards or (out / "build_config.json").exists():
        parts.append(f"{len(shards)} shards")
        parts.append("manifest" if (out / "manifest.json").exists() else "no manifest")
    cfg = out / "checkpoint" / "config.json"
    if cfg.exists():
        try:
            parts.append(f"checkpoint step {json.loads(cfg.read_text())['step']}")
        except (ValueError, KeyError):
            parts.append("unreadable checkpoint config")
    elif any(p.name.startswith(".checkpoint") for p in out.iterdir()):
        parts.append("checkpoint only in a temporary folder")
    hidden = [p for p in out.rglob(".*")]
    if hidden:
        parts.append(f"{len(hidden)} temporary entries")
    return ", ".join(parts)


@dataclass(frozen=True)
class Trial:
    target: str
    trial: int
    kill_s: float  # seconds after the start the SIGKILL was sent
    killed: bool  # False: the command ended before the kill (not a kill trial)
    at_kill: str  # what the output folder held when killed
    resume_s: float  # wall time of the resuming run
    identical: bool
    differences: tuple[str, ...]


@dataclass(frozen=True)
class TargetResult:
    target: str
    command: str
    reference_s: float
    first_output_s: float
    files: int
    trials: tuple[Trial, ...]

    @property
    def identical(self) -> int:
        return sum(t.identical and t.killed for t in self.trials)


def kill_and_resume(
    target: str,
    make_cmd,
    run_dir: Path,
    keep: Path,
    cfg: FaultsConfig,
    rng: np.random.Generator,
    progress=None,
) -> TargetResult:
    """Reference run, then ``cfg.trials`` killed-and-resumed runs at ``run_dir``."""
    cmd = make_cmd(run_dir)
    if run_dir.exists():
        shutil.rmtree(run_dir)
    t_first, t_end = timed_run(cmd, run_dir, cfg.timeout_s)
    ref = tree_digest(run_dir)
    os.replace(run_dir, keep / f"{target}-reference")
    trials = []
    for k in range(cfg.trials):
        killed, delay, state = False, 0.0, ""
        for attempt in range(3):  # redraw if the command ended before the kill
            # ... in a window halved each time: on a shared machine a rerun can be
            # much faster than the reference run that timed the window
            hi = max(t_first, KILL_WINDOW * t_end * 0.5**attempt)
            delay = float(rng.uniform(t_first, hi))
            if run_dir.exists():
                shutil.rmtree(run_dir)
            killed = killed_at(cmd, delay, cfg.timeout_s)
            state = folder_state(run_dir)
            if killed:
                break
        t0 = time.perf_counter()
        timed_run(cmd, run_dir, cfg.timeout_s)
        resume_s = time.perf_counter() - t0
        diff = compare(ref, tree_digest(run_dir))
        trials.append(
            Trial(
                target,
                k + 1,
                round(delay, 2),
                killed,
                state,
                round(resume_s, 1),
                not diff,
                tuple(diff),
            )
        )
        os.replace(run_dir, keep / f"{target}-trial{k + 1}")
        if progress is not None:
            progress.update(1)
    shown = " ".join(a if " " not in a and "{" not in a else f"'{a}'" for a in cmd[3:])
    return TargetResult(
        target, "affsim " + shown, round(t_end, 1), round(t_first, 1), len(ref), tuple(trials)
    )


def build_training_data(out: Path) -> Path:
    """Mug and Knife, 5 shapes each, 256 points (the fixture of tests/model/test_train.py)."""
    from affsim.dataset.build import BuildConfig, build

    build(
        BuildConfig(
            out=str(out),
            shapes_per_category=5,
            categories=("Mug", "Knife"),
            views=("full", "partial"),
            n_points=256,
            n_views=1,
            split_fractions=(0.6, 0.2, 0.2),
        ),
        progress=False,
    )
    return out


def run(cfg: FaultsConfig) -> list[TargetResult]:
    """Kill-and-resume every target; the folders are kept under ``cfg.work`` if given."""
    from tqdm import tqdm

    rng = np.random.default_rng(cfg.seed)
    tmp = None
    if cfg.work:
        work = Path(cfg.work)
        if work.exists():
            shutil.rmtree(work)
        work.mkdir(parents=True)
    else:
        work = Path(tmp := tempfile.mkdtemp(prefix="affsim-faults-"))
    keep = work / "runs"
    keep.mkdir()
    results = []
    try:
        bar = tqdm(total=cfg.trials * len(cfg.targets), desc="kill and resume")
        for target in cfg.targets:
            if target == "dataset":
                make = lambda out: dataset_command(cfg, out)  # noqa: E731
            else:
                data = build_training_data(work / "train-data")
                make = lambda out, data=data: train_command(cfg, data, out)  # noqa: E731
            results.append(kill_and_resume(target, make, work / "run", keep, cfg, rng, bar))
        bar.close()
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return results


def report_body(results: list[TargetResult], cfg: FaultsConfig) -> str:
    lines = [
        "Each command: one uninterrupted reference run, then "
        f"{cfg.trials} runs SIGKILLed at a seeded random time (seed {cfg.seed}) drawn "
        f"uniformly between the reference's first output file and {KILL_WINDOW:.0%} of its "
        "wall time, each resumed by running the same command again; every file's sha256 is "
        "compared with the reference's.  Runs happen at one path (paths are recorded in "
        "the outputs).  Wall-clock exclusion: `metrics.jsonl` of a training run records "
        "`wall_s` (training seconds so far) in its step rows, so it is compared with that "
        "one field removed from every row; every other byte of every file (shards, "
        "manifest, build_config.json, checkpoint weights, train_state.pt, config.json, "
        "plots) must be identical.",
        "",
    ]
    for r in results:
        lines += [
            f"**{r.target}**: `{r.command}`: reference {r.reference_s} s "
            f"(first output at {r.first_output_s} s), {r.files} files; "
            f"**{r.identical} of {len(r.trials)} killed-and-resumed runs identical** "
            f"(bar: {len(r.trials)} of {len(r.trials)}).",
            "",
            "| trial | SIGKILL at (s) | folder at the kill | resume (s) | identical | differences |",
            "|---|---|---|---|---|---|",
        ]
        for t in r.trials:
            kill = f"{t.kill_s}" if t.killed else f"{t.kill_s} (ended first)"
            diff = "; ".join(t.differences[:4]) + (" ..." if len(t.differences) > 4 else "")
            lines.append(
                f"| {t.trial} | {kill} | {t.at_kill} | {t.resume_s} | "
                f"{'yes' if t.identical else 'NO'} | {diff or '-'} |"
            )
        lines.append("")
    return "\n".join(lines)


def load_results(path: Path) -> list[TargetResult]:
    """The results a run printed as JSON (``[asdict(TargetResult), ...]``)."""
    out = []
    for r in json.loads(path.read_text()):
        trials = tuple(
            Trial(**{**t, "differences": tuple(t["differences"])}) for t in r.pop("trials")
        )
        out.append(TargetResult(**r, trials=trials))
    return out


def main(argv: list[str] | None = None) -> None:
    d = FaultsConfig()
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    p.add_argument("--trials", type=int, default=d.trials)
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--work", default=d.work, help="scratch folder kept afterwards ('' = temporary)")
    p.add_argument("--targets", default=",".join(d.targets), help="comma list of dataset, train")
    p.add_argument("--steps", type=int, default=d.steps, help="training steps")
    p.add_argument(
        "--vector", action="store_true", help="also run the vector-env worker-kill cases"
    )
    p.add_argument("--no-results", action="store_true", help="do not write RESULTS.md")
    p.add_argument(
        "--report-only",
        default="",
        help="report the results JSON an earlier run printed (a file) instead of running",
    )
    a = p.parse_args(argv)
    cfg = FaultsConfig(
        trials=a.trials,
        seed=a.seed,
        work=a.work,
        targets=tuple(t for t in a.targets.split(",") if t),
        steps=a.steps,
        write_results=not a.no_results,
    )
    results = load_results(Path(a.report_only)) if a.report_only else run(cfg)
    body = report_body(results, cfg)
    if a.report_only:
        body += "\nThe tables are those of an earlier run of this command, re-reported from the JSON it printed.\n"
    if a.vector:
        from affsim.benchmarks.vector_fault import report_body as vector_body
        from affsim.benchmarks.vector_fault import run_all

        body += "\n" + vector_body(run_all())
    print(body)
    print(json.dumps([asdict(r) for r in results], indent=1))
    if cfg.write_results:
        from affsim.benchmarks.results import update_section

        command = f"python -m affsim.benchmarks.faults --trials {cfg.trials} --seed {cfg.seed}"
        if a.vector:
            command += " --vector"
        title = "Faults: killed and resumed" + (
            ", and a killed vector-env worker" if a.vector else ""
        )
        update_section("faults", title, command, body)


if __name__ == "__main__":
    main()
