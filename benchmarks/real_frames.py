"""Frame probe on the real shapes: does a model's mask follow a part's shape or its place in the frame?

Run: ``python -m affsim.benchmarks.real_frames [--questions 4]``.

The real-shape suite (``benchmarks/real_shapes.py``) reads every file as it
is stored (y up).  This probe asks the same (shape, affordance) pairs, with
the same questions and threshold, in other frames of the same cloud: turned
upside down (180 degrees about the file's x axis, still read as y up) and
read as z up (the stored long axis of a knife then lies horizontal, as
procedural knives lie).  A model that finds a part by its shape scores alike
in every frame; one that finds it by where it sits does not.

Evaluation only, like the suite: no frame is chosen from these numbers, and
the predictors keep the suite's y-up default.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from affsim.benchmarks.real_shapes import (
    KNIFE_GRASP,
    REAL_DIR,
    ROOT,
    load_shapes,
    pair_ious,
    pair_questions,
    summarise,
)
from affsim.benchmarks.results import update_section
from affsim.io import write_json, write_text

UPSIDE_DOWN = np.diag([1.0, -1.0, -1.0]).astype(np.float32)  # 180 degrees about x: a rotation
FRAMES: tuple[tuple[str, str, np.ndarray | None], ...] = (
    ("as stored (y up)", "y", None),
    ("upside down (y down)", "y", UPSIDE_DOWN),
    ("read as z up", "z", None),
)
"""(name, the up axis the predictor is told, rotation applied to the stored points)."""

MODELS = ("3D-ADLLM", "OpenAD (DGCNN)")


@dataclass(frozen=True)
class FramesConfig:
    folder: str = str(REAL_DIR)
    checkpoints: str = str(ROOT / "model" / "checkpoints")
    questions_per_pair: int = 4  # evenly spaced over the pair's open + paraphrase questions
    out: str = "reports/real_frames"
    results: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.questions_per_pair, int) or self.questions_per_pair < 0:
            raise ValueError(
                f"questions_per_pair must be >= 0 (0 = all), got {self.questions_per_pair!r}"
            )


def frame_shape(shape, rotation: np.ndarray | None):
    """The shape with its points rotated (labels unchanged)."""
    if rotation is None:
        return shape
    return replace(shape, points=(shape.points @ rotation.T).astype(np.float32))


def run(cfg: FramesConfig, *, predictors_for=None, progress: bool = True) -> dict:
    """Mean IoU per frame and model; ``predictors_for(up_axis)`` -> {name: predictor}."""
    if predictors_for is None:
        from affsim.benchmarks import segmentation

        def predictors_for(up_axis: str) -> dict:
            found = segmentation.models(cfg.checkpoints, up_axis=up_axis)
            return {k: v for k, v in found.items() if k in MODELS}

    shapes = load_shapes(cfg.folder)
    todo = [(s, a) for s in shapes for a in s.annotated]
    frames = []
    bar = tqdm(total=len(FRAMES) * len(todo), desc="real frames", disable=not progress)
    for name, up_axis, rotation in FRAMES:
        predictors = predictors_for(up_axis)
        pairs = []
        for shape, aff in todo:
            qs = pair_questions(shape.category, aff, cfg.questions_per_pair)
            moved = frame_shape(shape, rotation)
            ious = {m: float(pair_ious(p, moved, aff, qs).mean()) for m, p in predictors.items()}
            pairs.append(
                {"file": shape.name, "category": shape.category, "affordance": aff, "iou": ious}
            )
            bar.update()
        frames.append(
            {
                "frame": name,
                "up_axis": up_axis,
                "pairs": pairs,
                "summary": summarise(pairs, list(predictors)),
            }
        )
    bar.close()
    result = {"folder": cfg.folder, "questions_per_pair": cfg.questions_per_pair, "frames": frames}
    out = Path(cfg.out)
    write_json(out / "real_frames.json", result)
    md = to_markdown(result)
    write_text(out / "real_frames.md", md)
    if cfg.results:
        update_section(
            "real-frames",
            "Real shapes in other frames (evaluation only)",
            f"python -m affsim.benchmarks.real_frames --questions {cfg.questions_per_pair}",
            md,
        )
    return result


def to_markdown(result: dict) -> str:
    methods = list(result["frames"][0]["summary"]) if result["frames"] else []
    lines = [
        f"The real-shape suite's pairs, {result['questions_per_pair'] or 'all'} questions each "
        "(open-set and paraphrase), IoU in percent at threshold 0.5, in three frames of the "
        "same clouds; evaluation only, no frame is chosen from it.",
        "",
        "| frame | model | mean IoU (all pairs) | Knife grasp IoU | other pairs IoU |",
        "|---|---|---|---|---|",
    ]
    for fr in result["frames"]:
        for m in methods:
            s = fr["summary"][m]
            lines.append(
                f"| {fr['frame']} | {m} | {100 * s['mean_iou']:.1f} | "
                f"{100 * s['knife_grasp_iou']:.1f} | {100 * s['other_iou']:.1f} |"
            )
    lines += [
        "",
        f"{KNIFE_GRASP[0]} {KNIFE_GRASP[1]}: the 7 real knives.  Upside down: 180 degrees "
        "about the file's x axis, still read as y up.  Read as z up: the predictor is told "
        "z is up, so the stored y axis lies horizontal.",
    ]
    return "\n".join(lines)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dir", default=FramesConfig.folder, help="folder of real-shape npz files")
    p.add_argument(
        "--questions",
        type=int,
        default=FramesConfig.questions_per_pair,
        help="questions per (shape, affordance) pair, evenly spaced; 0 = all",
    )
    p.add_argument("--checkpoints", default=FramesConfig.checkpoints)
    p.add_argument("--out", default=FramesConfig.out)
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    cfg = FramesConfig(
        folder=a.dir,
        checkpoints=a.checkpoints,
        questions_per_pair=a.questions,
        out=a.out,
        results=not a.no_results,
    )
    print(to_markdown(run(cfg)))


if __name__ == "__main__":
    main()
