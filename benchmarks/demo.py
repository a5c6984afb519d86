"""``make demo``: the benchmark loop on the embedded defaults, in a few minutes.

instruction -> 3D affordance segmentation -> physical action -> task success,
for the committed default models (``model/checkpoints``), a random predictor,
the informed references (whole object, category prior) and the ground-truth
oracle, on held-out procedural objects, plus the real 3D AffordanceNet shapes
(``../shared/data/real/affordancenet``, evaluation only, a few questions per
pair) when they are present.  The task table is the suite's Touch-v1 and
Grasp-v1; the articulated envs get their own short part: a door before and
after an oracle pull on ``affsim/Open-v0``, and the oracle's and a random
policy's success on ``affsim/Open-v0`` and ``affsim/Push-v0`` over a few
episodes (``python -m affsim.benchmarks.articulated`` validates them, and the
task suite runs every model on them).  Writes a report
folder (``index.md`` with the tables, PNG pictures of predicted vs true
regions, of executed grasps and of the door, and with the ``video`` extra a
few-second MP4 of an executed oracle grasp, :mod:`affsim.benchmarks.clip`) and
prints the tables.

Run: ``python -m affsim.benchmarks.demo [--out reports/demo]`` (``make demo``).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from affsim.benchmarks import clip, real_shapes, segmentation, tasks
from affsim.io import atomic_path, write_text


@dataclass(frozen=True)
class DemoConfig:
    out: str = "reports/demo"
    seg_items: int = 32  # items per segmentation setting
    real_questions: int = 4  # questions per real (shape, affordance) pair (the suite asks all)
    episodes: int = 8  # episodes per (env, policy)
    pictures: int = 4  # predicted-vs-true pictures
    grasps: int = 2  # executed-grasp pictures
    clip: bool = True  # an MP4 of an executed oracle grasp (needs the video extra)
    # episodes per (Open-v0 or Push-v0, oracle or random) of the articulated line
    articulated_episodes: int = 4
    door_tries: int = 6  # Open-v0 door episodes tried for one the oracle opens (the picture)

    def __post_init__(self) -> None:
        for name in ("articulated_episodes", "door_tries"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")


def _save_rgb(rgb: np.ndarray, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        plt.imsave(tmp, rgb, format="png")
    return path


def region_pictures(cfg: DemoConfig, data: Path, predictors: dict, out: Path) -> list[Path]:
    """Predicted vs true regions on held-out partial views, one PNG per item."""
    from affsim.dataset.reader import IrasDataset
    from affsim.viz import draw_point_values

    ds = IrasDataset(
        data, "test", views=("partial",), instruction_split="closed", style="reasoning"
    )
    paths = []
    for k, item in enumerate(segmentation.subset(ds, cfg.pictures)):
        panels = [("ground truth", item.mask.astype(float))]
        for name, pred in predictors.items():
            if name != "Random":
                panels.append((name, pred.predict(item.points, item.question)))
        q = item.question if len(item.question) < 90 else item.question[:87] + "..."
        paths.append(
            draw_point_values(
                item.points,
                panels,
                out / f"region_{k}.png",
                title=f'{item.category} / {item.affordance}: "{q}"',
            )
        )
    return paths


def grasp_pictures(cfg: DemoConfig, predictor, out: Path) -> list[tuple[Path, dict]]:
    """Grasp-v1 episodes played by the 3D-ADLLM-guided planner, rendered after the grasp."""
    import gymnasium as gym

    from affsim import envs  # noqa: F401  (registers the ids)
    from affsim.envs.policies import PredictorPolicy

    env = gym.make(
        "affsim/Grasp-v1", render_mode="rgb_array", split="test", instruction_split="paraphrase"
    )
    policy = PredictorPolicy(env, predictor, seed=0)
    shots = []
    for i in range(cfg.grasps):
        obs, info = env.reset(seed=1000 + i)
        policy.seed_episode(1000 + i)  # as eval-policy plans: each episode its own draws
        _, _, _, _, step = env.step(policy(obs, info))
        path = _save_rgb(env.render(), out / f"grasp_{i}.png")
        shots.append(
            (
                path,
                {
                    "question": str(obs["instruction"]),
                    "success": bool(step["success"]),
                    "category": step["category"],
                    "part": step.get("part", ""),
                },
            )
        )
    env.close()
    return shots


ARTICULATED_ENV_IDS = ("affsim/Open-v0", "affsim/Push-v0")
DOOR_SEED = 3000  # the door picture's first episode seed (then DOOR_SEED + 1, ...)


def door_pictures(cfg: DemoConfig, out: Path) -> dict:
    """A door on ``affsim/Open-v0`` before and after an oracle pull (two PNGs).

    Tries up to ``cfg.door_tries`` door episodes (``reset(seed=DOOR_SEED + i)``,
    asked to open it) and keeps the first the oracle opens, else the last one.

    Returns:
        ``before``, ``after`` (the paths), ``question``, ``success``, ``seed``,
        ``joint_motion`` and ``required_motion`` (radians), ``stop``.
    """
    import gymnasium as gym

    from affsim import envs  # noqa: F401  (registers the ids)
    from affsim.envs.policies import OraclePolicy

    env = gym.make("affsim/Open-v0", render_mode="rgb_array", split="test")
    policy = OraclePolicy(env, seed=0)
    try:
        for i in range(cfg.door_tries):
            seed = DOOR_SEED + i
            obs, info = env.reset(seed=seed, options={"category": "Door", "affordance": "open"})
            before = env.render()
            policy.seed_episode(seed)  # as eval-policy plans: each episode its own draws
            _, _, _, _, step = env.step(policy(obs, info))
            if step["success"] or i == cfg.door_tries - 1:
                return {
                    "before": _save_rgb(before, out / "door_before.png"),
                    "after": _save_rgb(env.render(), out / "door_after.png"),
                    "question": str(obs["instruction"]),
                    "success": bool(step["success"]),
                    "seed": seed,
                    "joint_motion": float(step["joint_motion"]),
                    "required_motion": float(step["required_motion"]),
                    "stop": str(step["stop"]),
                }
    finally:
        env.close()
    raise AssertionError("unreachable: the last try returns")


def articulated_rates(cfg: DemoConfig, out: Path) -> dict[str, dict[str, dict]]:
    """Oracle and random success on Open-v0 and Push-v0: ``{env: {policy: summary}}``.

    ``cfg.articulated_episodes`` episodes each (eval-policy's, seeds 0..n-1 of the
    test objects), their reports under ``out``.
    """
    from affsim.envs.evaluate import EvalConfig
    from affsim.envs.evaluate import run as evaluate

    rates: dict[str, dict[str, dict]] = {}
    for env_id in ARTICULATED_ENV_IDS:
        rates[env_id] = {}
        for policy in ("oracle", "random"):
            r = evaluate(
                EvalConfig(
                    env=env_id,
                    policy=policy,
                    episodes=cfg.articulated_episodes,
                    split="test",
                    out=str(out / f"{env_id.split('/')[-1]}_{policy}.json"),
                    overwrite=True,  # a rerun of the demo replaces its own
                    progress=False,
                )
            )
            rates[env_id][policy] = {
                k: r.summary[k] for k in ("successes", "episodes", "success_rate")
            }
    return rates


def articulated_line(rates: dict[str, dict[str, dict]]) -> str:
    """One line: each env's oracle vs random successes."""
    parts = []
    for env_id, rows in rates.items():
        cells = [f"{p} {r['successes']}/{r['episodes']}" for p, r in rows.items()]
        parts.append(f"{env_id.split('/')[-1]} " + " vs ".join(cells))
    return "; ".join(parts)


def run(cfg: DemoConfig) -> Path:
    t0 = time.perf_counter()
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    steps = tqdm(total=7, desc="demo", unit="part")
    from affsim.gallery import GalleryConfig
    from affsim.gallery import run as gallery

    objects_index = gallery(GalleryConfig(out=out / "objects"))
    steps.update()
    seg_cfg = segmentation.SuiteConfig(
        shapes_per_category=2,
        items=cfg.seg_items,
        out=str(out / "segmentation"),
        results=False,
        real_questions=cfg.real_questions,
    )
    data = segmentation.ensure_eval_data(seg_cfg)
    seg = segmentation.run(seg_cfg, progress=False)
    steps.update()
    task = tasks.run(
        tasks.TasksConfig(
            episodes=cfg.episodes,
            out=str(out / "tasks"),
            results=False,
            envs=tasks.RIGID_ENV_IDS,  # Open/Push: the short part below
        )
    )
    steps.update()
    t_art = time.perf_counter()
    door = door_pictures(cfg, out)
    rates = articulated_rates(cfg, out / "articulated")
    art_seconds = time.perf_counter() - t_art
    steps.update()
    predictors = segmentation.models(seg_cfg.checkpoints)
    regions = region_pictures(cfg, data, predictors, out)
    steps.update()
    shots = []
    if "3D-ADLLM" in predictors:
        shots = grasp_pictures(cfg, predictors["3D-ADLLM"], out)
    steps.update()
    video = grasp_video(cfg, out)
    steps.update()
    steps.close()
    lines = [
        "# make demo: instruction -> segmentation -> grasp/touch -> success",
        "",
        f"Default models from `model/checkpoints`, held-out procedural objects; "
        f"{time.perf_counter() - t0:.0f} s on this machine.  Small samples: the "
        "confidence intervals are wide; `python -m affsim.benchmarks.segmentation` and "
        "`python -m affsim.benchmarks.tasks` run the full suites.",
        "",
        f"The procedural object library: [{objects_index.relative_to(out)}]({objects_index.relative_to(out)}).",
        "",
        "## Segmentation",
        "",
        segmentation.to_markdown({k: v for k, v in seg.items() if k != "real"}),
        "",
    ]
    if seg.get("real"):
        lines += ["## Real 3D AffordanceNet shapes", "", real_shapes.to_markdown(seg["real"]), ""]
    lines += [
        "## Task success",
        "",
        tasks.to_markdown(task),
        "",
        "## Predicted vs true regions (orange = region)",
        "",
    ]
    lines += [f"![region {k}]({p.name})" for k, p in enumerate(regions)]
    verdict = "opened" if door["success"] else "not opened"
    lines += [
        "",
        "## Articulated objects: Open-v0 and Push-v0 (oracle vs random)",
        "",
        f"Successes: {articulated_line(rates)} ({cfg.articulated_episodes} episodes each, "
        f"held-out objects; {art_seconds:.0f} s with the door).  "
        "`python -m affsim.benchmarks.articulated` validates the oracle; the task suite runs "
        "the models and references on them too.",
        "",
        f'A door on Open-v0 before and after the oracle\'s pull, "{door["question"]}" -> '
        f"{verdict} (it turned {door['joint_motion']:.2f} rad of the "
        f"{door['required_motion']:.2f} needed; the pull stopped: {door['stop']}):",
        "",
        f"![door before]({door['before'].name}) ![door after]({door['after'].name})",
    ]
    if shots:
        lines += ["", "## Executed grasps (3D-ADLLM-guided)", ""]
        for p, meta in shots:
            verdict = "success" if meta["success"] else "failure"
            lines += [
                f'**{meta["category"]}**: "{meta["question"]}" -> {verdict} (touched: {meta["part"] or "nothing"})',
                "",
                f"![grasp]({p.name})",
                "",
            ]
    if isinstance(video, clip.Clip):
        m = video.info
        verdict = "success" if m["success"] else "failure"
        lines += [
            "",
            "## An executed grasp, as a video (the oracle planner)",
            "",
            f'[{video.path.name}]({video.path.name}): **{m["category"]}**, "{m["question"]}" '
            f"-> {verdict} (lifted {100 * m['lift_height']:.1f} cm by the {m['part'] or 'nothing'}); "
            f"{video.frames} frames, {video.seconds:.1f} s to make",
        ]
    index = write_text(out / "index.md", "\n".join(lines) + "\n")
    print(segmentation.to_markdown(seg))
    print()
    print(tasks.to_markdown(task))
    print(f"Open-v0/Push-v0: {articulated_line(rates)} ({art_seconds:.0f} s with the door)")
    if isinstance(video, clip.Clip):
        print(f"video of an executed oracle grasp: {video.path} ({video.seconds:.1f} s)")
    elif video:
        print(video)
    print(f"report: {index}")
    return index


def grasp_video(cfg: DemoConfig, out: Path) -> clip.Clip | str:
    """The MP4 of an executed oracle grasp, or why there is none (a line to print)."""
    if not cfg.clip:
        return ""
    if not clip.video_available():
        return "no video: the video extra is not installed (pip install -e '.[video]')"
    return clip.record_grasp(clip.ClipConfig(out=str(out)))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default=DemoConfig.out)
    p.add_argument("--episodes", type=int, default=DemoConfig.episodes)
    p.add_argument("--seg-items", type=int, default=DemoConfig.seg_items)
    p.add_argument("--real-questions", type=int, default=DemoConfig.real_questions)
    p.add_argument("--no-clip", action="store_true", help="no MP4 of an executed grasp")
    p.add_argument(
        "--articulated-episodes",
        type=int,
        default=DemoConfig.articulated_episodes,
        help="episodes per (Open-v0 or Push-v0, oracle or random)",
    )
    a = p.parse_args(argv)
    run(
        DemoConfig(
            out=a.out,
            episodes=a.episodes,
            seg_items=a.seg_items,
            real_questions=a.real_questions,
            clip=not a.no_clip,
            articulated_episodes=a.articulated_episodes,
        )
    )


if __name__ == "__main__":
    main()
