"""Articulated tasks: affsim/Open-v0 and affsim/Push-v0 with the oracle and random policies.

Run: ``python -m affsim.benchmarks.articulated [--open-episodes 80] [--push-episodes 100]
[--random-episodes 40] [--cost-episodes 12] [--workers 2]`` (or ``run(ArticulatedConfig(...))``).

Every episode goes through ``gym.make`` and the policies of
:mod:`affsim.envs.policies`, as a user's would: the oracle plans on the
ground-truth region with the same planners as every model (a handle grasp
then a compliant pull on Open-v0, a probe stroke then a push on Push-v0).
Open-v0 runs ``--open-episodes`` per category (the reset option
``category``), Push-v0 ``--push-episodes``; episode ``i`` is ``reset(seed=i)``.

Reported: success per category and joint type with Wilson intervals (bars:
oracle >= 85% per Open-v0 category and >= 90% overall, Push-v0 >= 90%, random
<= 10%); the failures by why the motion stopped; blow-ups, NaNs and the
largest excursion past a joint's range over every oracle episode (bar: none,
and no joint more than 1 degree / 2 mm past its range); the cost of an
Open-v0 episode against a Grasp-v0 episode measured side by side in one
process (bar: <= 3x); and pictures of a door before and after an oracle
pull (``benchmarks/figures/open_door.png``).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from affsim.benchmarks.results import update_section
from affsim.io import write_json
from affsim.sim.scoring import wilson_interval

OPEN_BAR, OPEN_OVERALL_BAR, PUSH_BAR, RANDOM_BAR, COST_BAR = 0.85, 0.90, 0.90, 0.10, 3.0
MAX_EXCESS = {"hinge": float(np.deg2rad(1.0)), "slide": 0.002}  # past the range: rad, m
FIGURE = Path(__file__).with_name("figures") / "open_door.png"


@dataclass(frozen=True)
class Job:
    env_id: str
    policy: str  # "oracle" or "random"
    category: str
    seed: int


_ENVS: dict = {}


def _env(env_id: str):
    import gymnasium as gym

    import affsim.envs  # noqa: F401  (registers the ids)

    if env_id not in _ENVS:
        _ENVS[env_id] = gym.make(env_id)
    return _ENVS[env_id]


def run_job(job: Job) -> dict:
    """One episode -> a JSON-able record."""
    from affsim.envs.policies import OraclePolicy, RandomPolicy
    from affsim.sim.links import range_excess

    env = _env(job.env_id)
    policy = (OraclePolicy if job.policy == "oracle" else RandomPolicy)(env, seed=0)
    t0 = time.perf_counter()
    obs, info = env.reset(seed=job.seed, options={"category": job.category})
    policy.seed_episode(job.seed)
    action = policy(obs, info)
    _, _, _, _, info = env.step(action)
    scene = env.unwrapped.scene
    kinds = {j.name: j.kind for j in scene.obj.joints}
    excess = range_excess(scene)
    over = [n for n, e in excess.items() if e > MAX_EXCESS[kinds[n]]]
    return {
        "env": job.env_id,
        "policy": job.policy,
        "category": job.category,
        "seed": job.seed,
        "object_seed": info["object_seed"],
        "affordance": info["affordance"],
        "variant": str(scene.obj.params.get("variant", "")),
        "success": bool(info["success"]),
        "terms": info["terms"],
        "joint": info["joint"],
        "joint_kind": info["joint_kind"],
        "joint_motion": info["joint_motion"],
        "stop": info["stop"],
        "part": info["part"],
        "planned": bool(policy.last.planned),
        "blowup": info["blowup"],
        "nan": bool(not np.all(np.isfinite(scene.data.qpos))),
        "max_excess": {n: float(excess[n]) for n in excess},
        "past_range": over,
        "seconds": time.perf_counter() - t0,
    }


def cost_ratio(episodes: int) -> dict:
    """Open-v0 vs Grasp-v0 oracle episodes (reset + plan + step), interleaved in this process."""
    from affsim.envs.policies import OraclePolicy

    times: dict[str, list[float]] = defaultdict(list)
    for env_id in ("affsim/Grasp-v1", "affsim/Open-v0"):  # build and warm both first
        env = _env(env_id)
        env.reset(seed=10_000)
    for i in range(episodes):
        for env_id in ("affsim/Grasp-v1", "affsim/Open-v0"):
            env = _env(env_id)
            policy = OraclePolicy(env, seed=0)
            t0 = time.perf_counter()
            obs, info = env.reset(seed=20_000 + i)
            policy.seed_episode(20_000 + i)
            env.step(policy(obs, info))
            times[env_id].append(time.perf_counter() - t0)
    g, o = np.median(times["affsim/Grasp-v1"]), np.median(times["affsim/Open-v0"])
    return {"grasp_s": float(g), "open_s": float(o), "ratio": float(o / g), "episodes": episodes}


def door_figure(path: Path = FIGURE, seeds: range = range(40)) -> Path | None:
    """Before and after of the first Door episode the oracle opens, side by side (PNG)."""
    import gymnasium as gym
    from PIL import Image

    import affsim.envs  # noqa: F401
    from affsim.envs.policies import OraclePolicy

    env = gym.make("affsim/Open-v0", render_mode="rgb_array", render_width=480, render_height=360)
    policy = OraclePolicy(env, seed=0)
    try:
        for seed in seeds:
            obs, info = env.reset(seed=seed, options={"category": "Door", "affordance": "open"})
            before = env.render()
            policy.seed_episode(seed)
            _, _, _, _, step_info = env.step(policy(obs, info))
            if step_info["success"]:
                after = env.render()
                path.parent.mkdir(parents=True, exist_ok=True)
                tmp = path.with_suffix(".tmp.png")
                Image.fromarray(np.concatenate([before, after], axis=1)).save(tmp)
                tmp.replace(path)
                return path
    finally:
        env.close()
    return None


def _rate(rs: list[dict]) -> str:
    n, k = len(rs), sum(r["success"] for r in rs)
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} = {k / max(n, 1):.0%} | {lo:.0%}-{hi:.0%}"


def tables(records: list[dict]) -> tuple[str, dict[str, bool]]:
    """The RESULTS tables and which bars are met."""
    out, bars = [], {}
    by = defaultdict(list)
    for r in records:
        by[(r["env"], r["policy"], r["category"], r["joint_kind"] or "-")].append(r)
    out.append("| env | policy | category | joint | success | 95% CI | planned | stops (failures) |")
    out.append("|---|---|---|---|---|---|---|---|")
    for key in sorted(by):
        rs = by[key]
        stops = defaultdict(int)
        for r in rs:
            if not r["success"]:
                stops[r["stop"] or "-"] += 1
        stop_text = ", ".join(f"{s} {n}" for s, n in sorted(stops.items(), key=lambda x: -x[1])) or "-"
        planned = sum(r["planned"] for r in rs) / len(rs)
        out.append(f"| {' | '.join(key)} | {_rate(rs)} | {planned:.0%} | {stop_text} |")
    oracle_open = [r for r in records if r["env"] == "affsim/Open-v0" and r["policy"] == "oracle"]
    oracle_push = [r for r in records if r["env"] == "affsim/Push-v0" and r["policy"] == "oracle"]
    cats = defaultdict(list)
    for r in oracle_open:
        cats[r["category"]].append(r["success"])
    rate = lambda xs: sum(xs) / max(len(xs), 1)  # noqa: E731
    bars["open_per_category"] = bool(cats) and all(rate(v) >= OPEN_BAR for v in cats.values())
    bars["open_overall"] = rate([r["success"] for r in oracle_open]) >= OPEN_OVERALL_BAR
    bars["push"] = rate([r["success"] for r in oracle_push]) >= PUSH_BAR
    randoms = [r["success"] for r in records if r["policy"] == "random"]
    bars["random"] = rate(randoms) <= RANDOM_BAR
    oracle = oracle_open + oracle_push
    blowups = [r for r in oracle if r["blowup"] or r["nan"]]
    past = [r for r in oracle if r["past_range"]]
    worst = max((max(r["max_excess"].values(), default=0.0) for r in oracle), default=0.0)
    bars["no_blowup"] = not blowups and not past
    out.append("")
    out.append(
        f"Oracle overall: Open-v0 {_rate(oracle_open)}; Push-v0 {_rate(oracle_push)}; "
        f"random (both envs) {sum(randoms)}/{len(randoms)}."
    )
    out.append(
        f"Over {len(oracle)} oracle episodes: {len(blowups)} blow-ups or NaNs, {len(past)} with a joint "
        f"past its range by more than 1 degree / 2 mm (the largest excursion: {worst:.2g} rad or m)."
    )
    return "\n".join(out), bars


@dataclass(frozen=True)
class ArticulatedConfig:
    """``python -m affsim.benchmarks.articulated``."""

    open_episodes: int = 80  # oracle episodes per Open-v0 category
    push_episodes: int = 100  # oracle episodes on Push-v0
    random_episodes: int = 40  # random-policy episodes per env (spread over the categories)
    cost_episodes: int = 12  # interleaved Grasp-v1 / Open-v0 episodes for the cost ratio (0: skip)
    workers: int = 2
    figure: bool = True  # write the door's before/after picture
    out: Path = Path("reports") / "articulated.json"

    @property
    def command(self) -> str:
        return (
            f"python -m affsim.benchmarks.articulated --open-episodes {self.open_episodes} "
            f"--push-episodes {self.push_episodes} --random-episodes {self.random_episodes} "
            f"--cost-episodes {self.cost_episodes} --workers {self.workers}"
        )


def jobs(cfg: ArticulatedConfig) -> list[Job]:
    from affsim.envs.config import OPEN_PAIRS, PUSH_PAIRS

    out = [Job("affsim/Open-v0", "oracle", c, s) for c in OPEN_PAIRS for s in range(cfg.open_episodes)]
    out += [Job("affsim/Push-v0", "oracle", c, s) for c in PUSH_PAIRS for s in range(cfg.push_episodes)]
    for env_id, table in (("affsim/Open-v0", OPEN_PAIRS), ("affsim/Push-v0", PUSH_PAIRS)):
        cats = list(table)
        out += [Job(env_id, "random", cats[s % len(cats)], s) for s in range(cfg.random_episodes)]
    return out


def run(cfg: ArticulatedConfig, *, progress: bool = True) -> tuple[list[dict], str, dict]:
    """Run every episode (worker processes), the cost ratio and the figure; (records, body, bars)."""
    js = jobs(cfg)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(cfg.workers) as pool:
        records = list(
            tqdm(pool.imap(run_job, js, chunksize=4), total=len(js), desc="articulated episodes", disable=not progress)
        )
    write_json(cfg.out, records)
    body, bars = tables(records)
    if cfg.cost_episodes:
        c = cost_ratio(cfg.cost_episodes)
        bars["cost"] = c["ratio"] <= COST_BAR
        body += (
            f"\n\nCost, median of {c['episodes']} interleaved oracle episodes (reset + plan + step) in one "
            f"process: Grasp-v1 {c['grasp_s']:.2f} s, Open-v0 {c['open_s']:.2f} s: {c['ratio']:.2f}x "
            f"(bar <= {COST_BAR:.0f}x)."
        )
    if cfg.figure:
        fig = door_figure()
        body += (
            f"\n\nA door before and after an oracle pull: `benchmarks/figures/{fig.name}`."
            if fig
            else "\n\nNo door opened for the figure."
        )
    body += f"\n\nBars: {json.dumps(bars)}.  Per-episode records: `{cfg.out}`."
    return records, body, bars


def main(argv: list[str] | None = None) -> None:
    d = ArticulatedConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--open-episodes", type=int, default=d.open_episodes)
    p.add_argument("--push-episodes", type=int, default=d.push_episodes)
    p.add_argument("--random-episodes", type=int, default=d.random_episodes)
    p.add_argument("--cost-episodes", type=int, default=d.cost_episodes)
    p.add_argument("--workers", type=int, default=d.workers)
    p.add_argument("--no-figure", action="store_true")
    p.add_argument("--out", type=Path, default=d.out)
    p.add_argument("--no-results", action="store_true", help="do not write RESULTS.md")
    a = p.parse_args(argv)
    for name in ("open_episodes", "push_episodes", "random_episodes", "cost_episodes"):
        if getattr(a, name) < 0:
            p.error(f"--{name.replace('_', '-')} must be >= 0, got {getattr(a, name)}")
    if a.workers < 1:
        p.error(f"--workers must be >= 1, got {a.workers}")
    cfg = ArticulatedConfig(
        a.open_episodes, a.push_episodes, a.random_episodes, a.cost_episodes, a.workers, not a.no_figure, a.out
    )
    _, body, bars = run(cfg)
    print(body)
    if not a.no_results:
        update_section("articulated", "Articulated tasks: Open-v0 and Push-v0, oracle and random", cfg.command, body)
    print(json.dumps(bars))


if __name__ == "__main__":
    main()
