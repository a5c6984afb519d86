"""Oracle validation: ground-truth regions on partial-view clouds -> physical success.

Run: ``python -m affsim.benchmarks.oracle [--grasp-seeds 50] [--touch-seeds 20] [--workers 2]
[--backend ray [--address auto]]`` (or ``run(OracleConfig(...)) -> OracleResult`` from Python).

For each episode an object is placed at a random pose on the table, observed
by the point-cloud sensor (3 cameras in the upper hemisphere: a partial view),
its ground-truth region of the asked affordance is given to the shared region
planner, and the best plan is executed once by the physics:

* grasp: success = lifted and held, every finger contact inside the region
  (bar: >= 90% per liftable category over 50 seeds);
* touch: success = the first probe contact is on a region part
  (bar: >= 95% for every (category, affordance) pair).

Episodes are pure functions of (category, affordance, seed), so the tables
are reproducible and the same whether they run in local worker processes or
as Ray tasks (``--backend ray``, tested).  A draw whose
asked region is not visible at all (a closed appliance asked "contain") is
replaced by another object of the same seed; the "redrawn" column counts
those episodes.  Clouds have 4096 points (see ``CAMERAS``).

The articulated tasks' oracle validation (affsim/Open-v0 and affsim/Push-v0,
per category and joint type, through the envs and their policies) is
:mod:`affsim.benchmarks.articulated`.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from affsim import vocab
from affsim.benchmarks.results import update_section
from affsim.envs.config import GRASP_PAIRS, EnvConfig
from affsim.envs.episodes import place_and_observe, region_points
from affsim.io import write_json
from affsim.objects import make_object
from affsim.ray_backend import BACKENDS, check_backend, ray_map
from affsim.sim.planner import plan_grasps, plan_touch
from affsim.sim.primitives import grasp, touch
from affsim.sim.scene import Scene
from affsim.sim.scoring import score_grasp, score_touch, wilson_interval
from affsim.sim.sensors import PointCloudSensor

GRASP_BAR, TOUCH_BAR = 0.90, 0.95
# The envs' default sensor (3 cameras at 25-70 degrees, 4096 points), so the
# oracle validates what Grasp-v0 and Touch-v0 observe.  At 2048 points a 45 cm
# bag's 5-12 mm straps got too few points for antipodal pairs.
CAMERAS = EnvConfig().camera_config()
PLACEMENT_RANGE = EnvConfig().placement_range  # m: the envs' default, 5 cm


@dataclass(frozen=True)
class Episode:
    task: str  # "grasp" or "touch"
    category: str
    affordance: str
    seed: int


# An episode whose asked region shows fewer of the 4096 observed points than this (a
# closed microwave asked "contain") tests nothing of the planner or the
# physics: no policy can see where to act.  Such a draw is replaced by the
# next object of the same episode seed, at most MAX_REDRAWS times, and the
# count is reported.
MIN_VISIBLE_POINTS = 20
MAX_REDRAWS = 20
REDRAW_STRIDE = 100_000  # object seed of redraw r: seed + r * REDRAW_STRIDE


def _setup(ep: Episode) -> tuple[Scene, np.random.Generator, np.ndarray, object, int]:
    """Scene, rng, ground-truth scores, cloud and the number of redraws of one episode.

    Placed and observed as the envs' episodes are
    (:func:`affsim.envs.episodes.place_and_observe`), from a generator of the
    episode's own (seed, category, affordance, redraw).
    """
    aff = vocab.AFFORDANCE_INDEX[ep.affordance]
    for redraw in range(MAX_REDRAWS + 1):
        obj = make_object(ep.category, ep.seed + redraw * REDRAW_STRIDE)
        rng = np.random.default_rng(
            [ep.seed, vocab.CATEGORY_INDEX[ep.category], aff, redraw]
            if redraw
            else [ep.seed, vocab.CATEGORY_INDEX[ep.category], aff]
        )
        scene = Scene(obj)
        _, _, cloud = place_and_observe(scene, rng, PLACEMENT_RANGE, PointCloudSensor(CAMERAS))
        scores = cloud.labels[:, aff].astype(np.float32)
        if region_points(cloud, ep.affordance) >= MIN_VISIBLE_POINTS:
            break
    return scene, rng, scores, cloud, redraw


def run_episode(ep: Episode) -> dict:
    """One oracle episode -> a JSON-able record."""
    scene, rng, scores, cloud, redraws = _setup(ep)
    rec = {
        "task": ep.task,
        "category": ep.category,
        "affordance": ep.affordance,
        "seed": ep.seed,
        "redraws": redraws,
    }
    if ep.task == "grasp":
        cands = plan_grasps(cloud.points, scores, rng=rng, viewpoints=cloud.camera_positions)
        if not cands:
            return {
                **rec,
                "success": False,
                "planned": False,
                "lifted_and_held": False,
                "in_region": 0.0,
                "blowup": "",
            }
        res = grasp(scene, cands[0].pose)
        sc = score_grasp(res, ep.affordance)
        return {
            **rec,
            "success": sc.success,
            "planned": True,
            "lifted_and_held": sc.lifted_and_held,
            "in_region": sc.contacts_in_region,
            "blowup": res.blowup,
        }
    cand = plan_touch(cloud.points, scores, rng=rng, viewpoints=cloud.camera_positions)
    if cand is None:
        return {**rec, "success": False, "planned": False, "hit": False, "blowup": ""}
    res = touch(scene, cand.start, cand.direction)
    return {
        **rec,
        "success": score_touch(res, ep.affordance),
        "planned": True,
        "hit": res.hit,
        "start_blocked": res.start_blocked,
        "blowup": res.blowup,
    }


def episodes(grasp_seeds: int, touch_seeds: int, categories: tuple[str, ...]) -> list[Episode]:
    eps = []
    for cat in categories:
        for aff in GRASP_PAIRS.get(cat, ()):
            eps += [Episode("grasp", cat, aff, s) for s in range(grasp_seeds)]
        for aff in vocab.category_affordances(cat):
            eps += [Episode("touch", cat, aff, s) for s in range(touch_seeds)]
    return eps


def _table(records: list[dict], task: str, bar: float, by_affordance: bool) -> tuple[str, bool]:
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in records:
        if r["task"] == task:
            key = (r["category"], r["affordance"]) if by_affordance else (r["category"],)
            groups[key].append(r)
    head = (
        "| category | affordance | episodes | success | 95% CI | planned | physical only | redrawn |"
        if by_affordance
        else "| category | episodes | success | 95% CI | planned | lifted and held | redrawn |"
    )
    lines = [head, "|" + "---|" * (8 if by_affordance else 7)]
    all_ok = True
    for key in sorted(groups):
        rs = groups[key]
        n, k = len(rs), sum(r["success"] for r in rs)
        lo, hi = wilson_interval(k, n)
        ok = k / n >= bar
        all_ok &= ok
        planned = sum(r["planned"] for r in rs) / n
        phys = sum(r.get("lifted_and_held", r.get("hit", False)) for r in rs) / n
        redrawn = sum(r.get("redraws", 0) > 0 for r in rs)
        name = " | ".join(key)
        if not by_affordance:
            affs = ", ".join(sorted({r["affordance"] for r in rs}))
            name = f"{key[0]} ({affs})"
        mark = "" if ok else " **below bar**"
        lines.append(
            f"| {name} | {n} | {k / n:.0%}{mark} | {lo:.0%}-{hi:.0%} | {planned:.0%} | {phys:.0%} | {redrawn} |"
        )
    return "\n".join(lines), all_ok


TASKS = ("both", "grasp", "touch")


@dataclass(frozen=True)
class OracleConfig:
    """``python -m affsim.benchmarks.oracle``."""

    grasp_seeds: int = 50  # episodes per grasp (category, affordance); 0 with tasks="touch"
    touch_seeds: int = 20  # episodes per touch (category, affordance); 0 with tasks="grasp"
    workers: int = 2  # worker processes, or the CPUs of a local Ray this starts
    categories: tuple[str, ...] = ()  # () = every category
    out: Path | None = None  # the records' JSON (None: reports/oracle[-TASK].json)
    # "both", or one task alone (its own RESULTS section: oracle-grasp / oracle-touch)
    tasks: str = "both"
    backend: str = "local"  # "local" (processes) or "ray" (chunks of episodes as Ray tasks)
    address: str | None = None  # ray: a running cluster ("auto", "ray://..."); None: start one

    def __post_init__(self) -> None:
        check_backend(self.backend, self.address, self.workers)
        if self.tasks not in TASKS:
            raise ValueError(f"tasks must be one of {TASKS}, got {self.tasks!r}")
        if self.grasp_seeds < 0 or self.touch_seeds < 0 or self.workers < 1:
            raise ValueError(f"seeds must be >= 0 and workers >= 1, got {self}")
        if self.tasks == "grasp":
            object.__setattr__(self, "touch_seeds", 0)
        elif self.tasks == "touch":
            object.__setattr__(self, "grasp_seeds", 0)
        if self.out is None:
            name = "oracle.json" if self.tasks == "both" else f"oracle-{self.tasks}.json"
            object.__setattr__(self, "out", Path("reports") / name)

    @property
    def command(self) -> str:
        """The command line that reproduces this run (for the RESULTS section)."""
        if self.tasks == "both":
            cmd = (
                f"python -m affsim.benchmarks.oracle --grasp-seeds {self.grasp_seeds} "
                f"--touch-seeds {self.touch_seeds} --workers {self.workers}"
            )
        else:
            cmd = (
                f"python -m affsim.benchmarks.oracle --tasks {self.tasks} --workers {self.workers}"
                + (
                    f" --grasp-seeds {self.grasp_seeds}"
                    if self.tasks == "grasp"
                    else f" --touch-seeds {self.touch_seeds}"
                )
            )
        if self.categories:
            cmd += f" --categories {','.join(self.categories)}"
        if self.backend != "local":
            cmd += f" --backend {self.backend}"
        if self.address:
            cmd += f" --address {self.address}"
        return cmd

    @property
    def section(self) -> tuple[str, str]:
        """The RESULTS section's (name, title)."""
        return {
            "both": ("oracle", "Oracle validation: ground-truth regions, partial views, physics"),
            "grasp": ("oracle-grasp", "Oracle validation, grasps alone"),
            "touch": ("oracle-touch", "Oracle validation, touches alone"),
        }[self.tasks]


@dataclass(frozen=True)
class OracleResult:
    """The per-episode records and their tables."""

    records: list[dict]
    grasp_table: str
    grasp_ok: bool | None  # every category meets GRASP_BAR (None: no grasp episodes)
    touch_table: str
    touch_ok: bool | None  # every pair meets TOUCH_BAR (None: no touch episodes)
    body: str  # the RESULTS section's text

    @property
    def bars(self) -> dict[str, bool | None]:
        """Whether each task's bar is met (None: the task did not run)."""
        return {"grasp_bar_met": self.grasp_ok, "touch_bar_met": self.touch_ok}


def run(cfg: OracleConfig, *, progress: bool = True) -> OracleResult:
    """Run every episode of ``cfg`` in worker processes or Ray tasks; write the records to ``cfg.out``."""
    cats = cfg.categories or vocab.CATEGORIES
    eps = episodes(cfg.grasp_seeds, cfg.touch_seeds, cats)
    bar = {"total": len(eps), "desc": "oracle episodes", "disable": not progress}
    if cfg.backend == "ray":
        records = list(
            tqdm(ray_map(run_episode, eps, workers=cfg.workers, address=cfg.address), **bar)
        )
    else:
        ctx = multiprocessing.get_context("spawn")
        with ctx.Pool(cfg.workers) as pool:
            records = list(tqdm(pool.imap(run_episode, eps, chunksize=4), **bar))
    write_json(cfg.out, records)
    g_md, g_ok = _table(records, "grasp", GRASP_BAR, by_affordance=False)
    t_md, t_ok = _table(records, "touch", TOUCH_BAR, by_affordance=True)
    parts = []
    if cfg.grasp_seeds:
        parts.append(
            f"Grasp: {cfg.grasp_seeds} seeds per (category, affordance); bar {GRASP_BAR:.0%} per "
            f"category ({'met' if g_ok else 'NOT met everywhere'}).\n\n{g_md}"
        )
    if cfg.touch_seeds:
        parts.append(
            f"Touch: {cfg.touch_seeds} seeds per (category, affordance); bar {TOUCH_BAR:.0%} per "
            f"pair ({'met' if t_ok else 'NOT met everywhere'}).\n\n{t_md}"
        )
    body = "\n\n".join([*parts, f"Per-episode records: `{cfg.out}`."])
    return OracleResult(
        records=records,
        grasp_table=g_md,
        grasp_ok=g_ok if cfg.grasp_seeds else None,
        touch_table=t_md,
        touch_ok=t_ok if cfg.touch_seeds else None,
        body=body,
    )


def main(argv: list[str] | None = None) -> None:
    d = OracleConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grasp-seeds", type=int, default=d.grasp_seeds)
    p.add_argument("--touch-seeds", type=int, default=d.touch_seeds)
    p.add_argument("--workers", type=int, default=d.workers)
    p.add_argument("--categories", default="", help="comma list (default: all)")
    p.add_argument(
        "--out", type=Path, default=None, help="records (default reports/oracle[-TASK].json)"
    )
    p.add_argument(
        "--tasks",
        choices=TASKS,
        default="both",
        help="one task alone writes its own RESULTS section (oracle-grasp / oracle-touch)",
    )
    p.add_argument("--backend", choices=BACKENDS, default="local", help="where episodes run")
    p.add_argument(
        "--address", default=None, help="--backend ray: a running cluster (auto, ray://...)"
    )
    a = p.parse_args(argv)
    cfg = OracleConfig(
        grasp_seeds=a.grasp_seeds,
        touch_seeds=a.touch_seeds,
        workers=a.workers,
        categories=tuple(c for c in a.categories.split(",") if c),
        out=a.out,
        tasks=a.tasks,
        backend=a.backend,
        address=a.address,
    )
    result = run(cfg)
    print(result.body)
    update_section(*cfg.section, cfg.command, result.body)
    print(json.dumps(result.bars))


if __name__ == "__main__":
    main()
