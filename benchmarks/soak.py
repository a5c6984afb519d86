"""Soak: thousands of consecutive episodes in one process, watching RSS, fds and threads.

Run: ``python -m affsim.benchmarks.soak [--touch-episodes 10000] [--grasp-episodes 1000]``.

Each task runs its episodes through one ``gym.make`` env (reset, one random
action, step) and samples the process every ``--sample-every`` episodes:
resident memory (``VmRSS`` of ``/proc/self/status``), open file descriptors
(entries of ``/proc/self/fd``) and threads (``threading.active_count()`` and
the kernel's ``Threads`` line).  Samples go to a CSV as they are taken, so a
long run can be watched (and reported with ``--report-only`` if it was cut).

Growth per 1,000 episodes is the least-squares slope of RSS over the samples
after the warm-up (the first ``--warmup`` episodes of each task: the object and
instruction caches, MuJoCo's and the GL driver's first allocations fill
there).  Bar: <= 5 MB per 1,000 episodes; fds and threads constant after the
warm-up.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent
FIGURES = ROOT / "figures" / "soak"
RSS_BAR_MB = 5.0  # MB of RSS growth per 1,000 episodes after the warm-up

# Cheaper than the defaults so 10,000 episodes fit in under an hour on 2 cores,
# yet every episode still renders, samples, plans nothing and steps the physics:
# 4 categories x 3 objects = 12 objects against the 8 cached scenes, so about a
# third of the resets build a fresh object and scene (the allocating path).
TOUCH_KWARGS = {
    "n_points": 1024,
    "n_cameras": 1,
    "objects_per_split": 3,
    "categories": ["Mug", "Knife", "Door", "Chair"],
}
GRASP_KWARGS = {
    "n_points": 1024,
    "n_cameras": 1,
    "objects_per_split": 3,
    "categories": ["Mug", "Bottle", "Knife", "Scissors"],
}
FIELDS = ("task", "episode", "seconds", "rss_mb", "fds", "threads_py", "threads_os")


@dataclass(frozen=True)
class SoakConfig:
    touch_episodes: int = 10_000  # consecutive Touch-v0 episodes (0: skip)
    grasp_episodes: int = 1_000  # consecutive Grasp-v0 episodes (0: skip)
    sample_every: int = 100  # episodes between samples
    warmup: float = 0.1  # fraction of each task's episodes excluded from the growth fit
    seed: int = 0  # seed of the first reset of each env (and of the action space)
    touch_kwargs: dict = field(default_factory=lambda: dict(TOUCH_KWARGS))
    grasp_kwargs: dict = field(default_factory=lambda: dict(GRASP_KWARGS))
    csv_path: str = str(FIGURES / "soak.csv")  # samples, written as they are taken
    write_results: bool = True  # write the RESULTS.md section and the figure
    note: str = ""  # a sentence added to the RESULTS section (e.g. how the run was shared)

    def __post_init__(self) -> None:
        for name in ("touch_episodes", "grasp_episodes"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.sample_every < 1:
            raise ValueError(f"sample_every must be >= 1, got {self.sample_every!r}")
        if not 0.0 <= self.warmup < 1.0:
            raise ValueError(f"warmup must be in [0, 1), got {self.warmup!r}")


@dataclass(frozen=True)
class Sample:
    task: str
    episode: int  # episodes completed by this env when sampled
    seconds: float  # since this task's first episode
    rss_mb: float
    fds: int
    threads_py: int
    threads_os: int


def _status_field(name: str) -> str:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(name + ":"):
            return line.split(":", 1)[1].strip()
    raise KeyError(f"/proc/self/status has no {name!r} line")


def sample_process(task: str = "", episode: int = 0, seconds: float = 0.0) -> Sample:
    """This process's RSS (MB), open fds and threads, read from /proc."""
    rss_kb = int(_status_field("VmRSS").split()[0])
    return Sample(
        task=task,
        episode=episode,
        seconds=round(seconds, 3),
        rss_mb=round(rss_kb / 1024.0, 3),
        fds=len(os.listdir("/proc/self/fd")),
        threads_py=threading.active_count(),
        threads_os=int(_status_field("Threads")),
    )


@dataclass(frozen=True)
class Growth:
    task: str
    episodes: int  # episodes run
    warmup_episodes: int  # excluded from the fit
    rss_start_mb: float  # first sample after the warm-up
    rss_end_mb: float
    rss_max_mb: float
    rss_per_1000: float  # MB per 1,000 episodes: least-squares slope after the warm-up
    fds: tuple[int, int]  # min, max after the warm-up
    fds_all: tuple[int, int]  # min, max over every sample
    threads: tuple[int, int]  # kernel thread count, min, max after the warm-up
    threads_all: tuple[int, int]
    seconds: float  # wall time of the task's episodes
    passed: bool


def growth(samples: list[Sample], warmup_episodes: int) -> Growth:
    """Fit RSS growth per 1,000 episodes on the samples at or after ``warmup_episodes``."""
    if not samples:
        raise ValueError("no samples")
    after = [s for s in samples if s.episode >= warmup_episodes]
    if len(after) < 2:
        raise ValueError(
            f"need 2 samples at or after the warm-up ({warmup_episodes} episodes), got {len(after)}"
        )
    x = np.array([s.episode for s in after], dtype=np.float64)
    y = np.array([s.rss_mb for s in after], dtype=np.float64)
    slope = float(np.polyfit(x, y, 1)[0]) * 1000.0
    rng = lambda vals: (int(min(v := list(vals))), int(max(v)))  # noqa: E731
    fds, threads = rng(s.fds for s in after), rng(s.threads_os for s in after)
    return Growth(
        task=samples[0].task,
        episodes=samples[-1].episode,
        warmup_episodes=warmup_episodes,
        rss_start_mb=after[0].rss_mb,
        rss_end_mb=after[-1].rss_mb,
        rss_max_mb=max(s.rss_mb for s in samples),
        rss_per_1000=round(slope, 3),
        fds=fds,
        fds_all=rng(s.fds for s in samples),
        threads=threads,
        threads_all=rng(s.threads_os for s in samples),
        seconds=samples[-1].seconds,
        passed=slope <= RSS_BAR_MB and fds[0] == fds[1] and threads[0] == threads[1],
    )


def _append(path: Path, sample: Sample) -> None:
    new = not path.exists() or path.stat().st_size == 0
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        if new:
            w.writeheader()
        w.writerow(asdict(sample))
        f.flush()


def read_samples(path: Path) -> dict[str, list[Sample]]:
    """The CSV's samples grouped by task, in file order."""
    out: dict[str, list[Sample]] = {}
    with Path(path).open(newline="") as f:
        for row in csv.DictReader(f):
            s = Sample(
                task=row["task"],
                episode=int(row["episode"]),
                seconds=float(row["seconds"]),
                rss_mb=float(row["rss_mb"]),
                fds=int(row["fds"]),
                threads_py=int(row["threads_py"]),
                threads_os=int(row["threads_os"]),
            )
            out.setdefault(s.task, []).append(s)
    return out


def soak_task(
    env_id: str, episodes: int, kwargs: dict, cfg: SoakConfig, csv_path: Path | None
) -> list[Sample]:
    """Run ``episodes`` consecutive episodes of ``env_id`` and sample every ``cfg.sample_every``."""
    import gymnasium as gym
    from tqdm import tqdm

    import affsim.envs  # noqa: F401  (registers the ids)

    task = env_id.split("/")[-1].split("-")[0].lower()
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(cfg.seed)
    env.reset(seed=cfg.seed)
    t0 = time.perf_counter()
    samples = [sample_process(task, 0, 0.0)]
    if csv_path is not None:
        _append(csv_path, samples[-1])
    try:
        for ep in tqdm(range(1, episodes + 1), desc=f"soak {task}", mininterval=5.0):
            env.reset()
            env.step(env.action_space.sample())
            if ep % cfg.sample_every == 0 or ep == episodes:
                samples.append(sample_process(task, ep, time.perf_counter() - t0))
                if csv_path is not None:
                    _append(csv_path, samples[-1])
    finally:
        env.close()
    return samples


def plot(by_task: dict[str, list[Sample]], growths: dict[str, Growth], out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, len(by_task), figsize=(5 * len(by_task), 8), squeeze=False)
    for j, (task, samples) in enumerate(by_task.items()):
        x = [s.episode for s in samples]
        g = growths.get(task)
        for i, (attr, label) in enumerate(
            (("rss_mb", "RSS (MB)"), ("fds", "open fds"), ("threads_os", "threads"))
        ):
            ax = axes[i][j]
            ax.plot(x, [getattr(s, attr) for s in samples], marker=".", lw=1)
            if g is not None:
                ax.axvline(g.warmup_episodes, color="grey", ls="--", lw=0.8)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            if i == 0:
                title = f"{task}"
                if g is not None:
                    title += f": {g.rss_per_1000:+.2f} MB / 1,000 episodes after warm-up"
                ax.set_title(title, fontsize=9)
            if i == 2:
                ax.set_xlabel("episodes")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    from affsim.io import atomic_path

    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return out


def _rel(path: Path) -> str:
    try:
        return path.resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return path.as_posix()


def _fmt_range(r: tuple[int, int]) -> str:
    return f"{r[0]}" if r[0] == r[1] else f"{r[0]}-{r[1]}"


def report(by_task: dict[str, list[Sample]], cfg: SoakConfig, command: str) -> dict[str, Growth]:
    """Fit, plot and (if ``cfg.write_results``) write the RESULTS section."""
    from affsim.benchmarks.results import update_section
    from affsim.io import write_json

    growths = {}
    for task, samples in by_task.items():
        n = samples[-1].episode
        warm = round(cfg.warmup * n / cfg.sample_every) * cfg.sample_every
        growths[task] = growth(samples, warm)
    kw = {"touch": cfg.touch_kwargs, "grasp": cfg.grasp_kwargs}
    rows = [
        "| task | episodes | warm-up (excluded) | RSS after warm-up (MB) | RSS growth / 1,000 ep (MB) "
        "| fds after warm-up (all) | threads after warm-up (all) | wall time | bar |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for task, g in growths.items():
        rows.append(
            f"| {task} | {g.episodes:,} | {g.warmup_episodes:,} | {g.rss_start_mb:.0f} -> "
            f"{g.rss_end_mb:.0f} (max {g.rss_max_mb:.0f}) | {g.rss_per_1000:+.2f} "
            f"| {_fmt_range(g.fds)} ({_fmt_range(g.fds_all)}) "
            f"| {_fmt_range(g.threads)} ({_fmt_range(g.threads_all)}) "
            f"| {g.seconds / 60:.1f} min ({g.seconds / max(g.episodes, 1):.3f} s/ep) "
            f"| {'met' if g.passed else 'MISSED'} |"
        )
    out_dir = Path(cfg.csv_path).parent
    fig = plot(by_task, growths, out_dir / "soak.png")
    write_json(
        out_dir / "soak.json",
        {"config": asdict(cfg), "growth": {t: asdict(g) for t, g in growths.items()}},
    )
    if cfg.write_results:
        body = (
            "One process, one `gym.make` env per task, episodes back to back (reset, one "
            "random action, step); RSS (`VmRSS`), open fds (`/proc/self/fd`) and kernel "
            f"threads sampled every {cfg.sample_every} episodes.  Growth is the least-squares "
            f"slope of RSS over the samples after the warm-up (the first {cfg.warmup:.0%} of "
            f"each task's episodes).  Bar: <= {RSS_BAR_MB:g} MB per 1,000 episodes, fds and "
            "threads constant after the warm-up.\n\n"
            "Env kwargs (cheaper than the defaults so the counts fit the time; 12 objects "
            "against the 8 cached scenes, so about a third of the resets build a fresh "
            f"object and scene): Touch-v0 `{json.dumps(kw['touch'])}`, Grasp-v0 "
            f"`{json.dumps(kw['grasp'])}`.\n\n"
            + "\n".join(rows)
            + (f"\n\n{cfg.note}" if cfg.note else "")
            + f"\n\n![soak]({_rel(fig)})\n"
        )
        update_section(
            "soak", "Soak: RSS, fds and threads over consecutive episodes", command, body
        )
    return growths


def run(cfg: SoakConfig, command: str = "python -m affsim.benchmarks.soak") -> dict[str, Growth]:
    """Run the soak (appending to ``cfg.csv_path``) and report it."""
    csv_path = Path(cfg.csv_path)
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    if csv_path.exists():
        csv_path.unlink()
    by_task: dict[str, list[Sample]] = {}
    for env_id, n, kw in (
        ("affsim/Touch-v0", cfg.touch_episodes, cfg.touch_kwargs),
        ("affsim/Grasp-v0", cfg.grasp_episodes, cfg.grasp_kwargs),
    ):
        if n:
            samples = soak_task(env_id, n, kw, cfg, csv_path)
            by_task[samples[0].task] = samples
    return report(by_task, cfg, command)


def main(argv: list[str] | None = None) -> None:
    d = SoakConfig()
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    p.add_argument("--touch-episodes", type=int, default=d.touch_episodes)
    p.add_argument("--grasp-episodes", type=int, default=d.grasp_episodes)
    p.add_argument("--sample-every", type=int, default=d.sample_every)
    p.add_argument("--warmup", type=float, default=d.warmup, help="fraction excluded from the fit")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--csv", default=d.csv_path, help="samples, written as they are taken")
    p.add_argument("--report-only", action="store_true", help="report the samples already in --csv")
    p.add_argument("--no-results", action="store_true", help="do not write RESULTS.md")
    p.add_argument("--note", default="", help="a sentence added to the RESULTS section")
    a = p.parse_args(argv)
    cfg = SoakConfig(
        touch_episodes=a.touch_episodes,
        grasp_episodes=a.grasp_episodes,
        sample_every=a.sample_every,
        warmup=a.warmup,
        seed=a.seed,
        csv_path=a.csv,
        write_results=not a.no_results,
        note=a.note,
    )
    command = (
        f"python -m affsim.benchmarks.soak --touch-episodes {cfg.touch_episodes} "
        f"--grasp-episodes {cfg.grasp_episodes} --sample-every {cfg.sample_every}"
    )
    if cfg.warmup != d.warmup:
        command += f" --warmup {cfg.warmup:g}"
    if a.report_only:
        growths = report(read_samples(Path(cfg.csv_path)), cfg, command)
    else:
        growths = run(cfg, command)
    for g in growths.values():
        print(json.dumps(asdict(g)))


if __name__ == "__main__":
    main()
