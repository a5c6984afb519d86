"""Oracle validation: ground-truth regions on partial-view clouds -> physical success.

Run: ``python -m affsim.benchmarks.oracle [--grasp-seeds 50] [--touch-seeds 20] [--workers 2]``.

For each episode an object is placed at a random pose on the table, observed
by the point-cloud sensor (3 cameras in the upper hemisphere: a partial view),
its ground-truth region of the asked affordance is given to the shared region
planner, and the best plan is executed once by the physics:

* grasp: success = lifted and held, every finger contact inside the region
  (bar: >= 90% per liftable category over 50 seeds);
* touch: success = the first probe contact is on a region part
  (bar: >= 95% for every (category, affordance) pair).

Episodes are pure functions of (category, affordance, seed), so the tables
are reproducible; they run in worker processes in parallel.  A draw whose
asked region is not visible at all (a closed appliance asked "contain") is
replaced by another object of the same seed; the "redrawn" column counts
those episodes.  Clouds have 4096 points (see ``CAMERAS``).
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
from affsim.envs.config import EnvConfig
from affsim.io import write_json
from affsim.objects import make_object
from affsim.sim.planner import plan_grasps, plan_touch
from affsim.sim.primitives import grasp, touch
from affsim.sim.scene import Scene
from affsim.sim.scoring import score_grasp, score_touch, wilson_interval
from affsim.sim.sensors import PointCloudSensor

# The liftable categories and their grasp-type affordances.
GRASP_PAIRS: dict[str, tuple[str, ...]] = {
    "Mug": ("grasp", "wrap_grasp"),
    "Bottle": ("grasp", "wrap_grasp"),
    "Knife": ("grasp",),
    "Scissors": ("grasp",),
    "Bowl": ("wrap_grasp",),
    "Vase": ("wrap_grasp",),
    "Bag": ("grasp", "lift"),
    "Hat": ("grasp",),
    "Earphone": ("grasp",),
}
GRASP_BAR, TOUCH_BAR = 0.90, 0.95
# The envs' default sensor (3 cameras at 25-70 degrees, 4096 points), so the
# oracle validates what Grasp-v0 and Touch-v0 observe.  At 2048 points a 45 cm
# bag's 5-12 mm straps got too few points for antipodal pairs.
CAMERAS = EnvConfig().camera_config()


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
    """Scene, rng, ground-truth scores, cloud and the number of redraws of one episode."""
    aff = vocab.AFFORDANCE_INDEX[ep.affordance]
    for redraw in range(MAX_REDRAWS + 1):
        obj = make_object(ep.category, ep.seed + redraw * REDRAW_STRIDE)
        rng = np.random.default_rng(
            [ep.seed, vocab.CATEGORY_INDEX[ep.category], aff, redraw]
            if redraw
            else [ep.seed, vocab.CATEGORY_INDEX[ep.category], aff]
        )
        scene = Scene(obj)
        scene.place_object(
            np.r_[rng.uniform(-0.05, 0.05, 2), 0.0], float(rng.uniform(0, 2 * np.pi))
        )
        cloud = PointCloudSensor(CAMERAS).observe(scene, rng)
        scores = cloud.labels[:, aff].astype(np.float32)
        if (scores >= 0.5).sum() >= MIN_VISIBLE_POINTS:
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


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grasp-seeds", type=int, default=50)
    p.add_argument("--touch-seeds", type=int, default=20)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--categories", default="", help="comma list (default: all)")
    p.add_argument(
        "--out", type=Path, default=None, help="records (default reports/oracle[-TASK].json)"
    )
    p.add_argument(
        "--tasks",
        choices=("both", "grasp", "touch"),
        default="both",
        help="one task alone writes its own RESULTS section (oracle-grasp / oracle-touch)",
    )
    a = p.parse_args()
    cats = tuple(c for c in a.categories.split(",") if c) or vocab.CATEGORIES
    if a.tasks == "grasp":
        a.touch_seeds = 0
    elif a.tasks == "touch":
        a.grasp_seeds = 0
    if a.out is None:
        a.out = Path(
            "reports/oracle.json" if a.tasks == "both" else f"reports/oracle-{a.tasks}.json"
        )
    eps = episodes(a.grasp_seeds, a.touch_seeds, cats)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(a.workers) as pool:
        records = list(
            tqdm(pool.imap(run_episode, eps, chunksize=4), total=len(eps), desc="oracle episodes")
        )
    write_json(a.out, records)
    g_md, g_ok = _table(records, "grasp", GRASP_BAR, by_affordance=False)
    t_md, t_ok = _table(records, "touch", TOUCH_BAR, by_affordance=True)
    parts = []
    if a.grasp_seeds:
        parts.append(
            f"Grasp: {a.grasp_seeds} seeds per (category, affordance); bar {GRASP_BAR:.0%} per "
            f"category ({'met' if g_ok else 'NOT met everywhere'}).\n\n{g_md}"
        )
    if a.touch_seeds:
        parts.append(
            f"Touch: {a.touch_seeds} seeds per (category, affordance); bar {TOUCH_BAR:.0%} per "
            f"pair ({'met' if t_ok else 'NOT met everywhere'}).\n\n{t_md}"
        )
    body = "\n\n".join([*parts, f"Per-episode records: `{a.out}`."])
    print(body)
    cmd = (
        f"python -m affsim.benchmarks.oracle --grasp-seeds {a.grasp_seeds} "
        f"--touch-seeds {a.touch_seeds} --workers {a.workers}"
    )
    if a.tasks != "both":
        cmd = f"python -m affsim.benchmarks.oracle --tasks {a.tasks} --workers {a.workers}" + (
            f" --grasp-seeds {a.grasp_seeds}"
            if a.tasks == "grasp"
            else f" --touch-seeds {a.touch_seeds}"
        )
    if a.categories:
        cmd += f" --categories {a.categories}"
    name, title = {
        "both": ("oracle", "Oracle validation: ground-truth regions, partial views, physics"),
        "grasp": ("oracle-grasp", "Oracle validation, grasps alone"),
        "touch": ("oracle-touch", "Oracle validation, touches alone"),
    }[a.tasks]
    update_section(name, title, cmd, body)
    print(
        json.dumps(
            {
                "grasp_bar_met": g_ok if a.grasp_seeds else None,
                "touch_bar_met": t_ok if a.touch_seeds else None,
            }
        )
    )


if __name__ == "__main__":
    main()
