"""Real-shape suite: every checkpoint and reference on real 3D AffordanceNet shapes.

Run: ``python -m affsim.benchmarks.real_shapes [--dir DIR]`` (or
``python -m affsim.benchmarks.segmentation --real [DIR]``).

The folder holds npz files in the layout of ``../shared/data/real/README.md``:
``xyz`` (N, 3) float32 in the dataset's own frame (centred, unit sphere, **y
up**), ``labels`` (N, 18) bool in affsim's affordance order, ``annotated`` (the
affordances the file annotates; the other columns mean "not annotated", so
they are not evaluated), ``category`` and ``shape_id``.

Every annotated (shape, affordance) pair is asked with every question of the
instruction bank's ``open`` and ``paraphrase`` splits for its category and
affordance (style "both", as the IRAS evaluation items draw them; duplicates
dropped).  Its IoU is the mean over those questions at the fixed threshold
0.5; the suite reports it per pair, its mean over all pairs and over the Knife
grasp pairs, and the mean over the other pairs.

These shapes are for evaluation only: nothing here tunes a threshold, picks a
checkpoint or trains on them.  The checkpoints are loaded with
``up_axis="y"`` (the predictor rotates y up to z up before normalising); the
Category prior rotates the same way and matches against the procedural
training shapes (z up) of the same category.  Whole object and Category prior
are informed references: they are told the true category and affordance.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from affsim import instructions, vocab
from affsim.benchmarks.results import update_section
from affsim.io import write_json, write_text

ROOT = Path(__file__).resolve().parents[1]
REAL_DIR = ROOT.parent / "shared" / "data" / "real" / "affordancenet"
THRESHOLD = 0.5  # fixed, never tuned (evaluation-only shapes)
QUESTION_SPLITS = ("open", "paraphrase")
UP_AXIS = "y"  # 3D AffordanceNet's frame
KNIFE_GRASP = ("Knife", "grasp")


@dataclass(frozen=True, eq=False)
class RealShape:
    """One real shape.

    Attributes:
        name: the file stem ("knife_1be1aa66").
        category: canonical category.
        shape_id: the dataset's id.
        points: (N, 3) float32, y up.
        labels: (N, 18) bool (columns not in ``annotated`` are all false).
        annotated: the affordances the file annotates (vocab order).
    """

    name: str
    category: str
    shape_id: str
    points: np.ndarray
    labels: np.ndarray
    annotated: tuple[str, ...]


def load_shape(path: str | Path) -> RealShape:
    """Read one npz file, checking its layout.

    Raises:
        ValueError: a missing key, a wrong shape, non-finite points or an unknown name.
    """
    path = Path(path)
    with np.load(path, allow_pickle=False) as z:
        missing = [k for k in ("xyz", "labels", "annotated", "category") if k not in z.files]
        if missing:
            raise ValueError(f"{path}: missing keys {missing} (see ../shared/data/real/README.md)")
        xyz = np.asarray(z["xyz"], dtype=np.float32)
        labels = np.asarray(z["labels"])
        annotated = [str(a) for a in np.atleast_1d(z["annotated"])]
        category = vocab.canonical_category(str(z["category"]))
        shape_id = str(z["shape_id"]) if "shape_id" in z.files else path.stem
    if xyz.ndim != 2 or xyz.shape[1] != 3 or not np.isfinite(xyz).all():
        raise ValueError(f"{path}: xyz must be finite (N, 3), got shape {xyz.shape}")
    if labels.shape != (len(xyz), vocab.NUM_AFFORDANCES):
        raise ValueError(
            f"{path}: labels must be ({len(xyz)}, {vocab.NUM_AFFORDANCES}), got {labels.shape}"
        )
    affs = {vocab.canonical_affordance(a, allow_synonyms=False) for a in annotated}
    return RealShape(
        name=path.stem,
        category=category,
        shape_id=shape_id,
        points=xyz,
        labels=labels.astype(bool),
        annotated=tuple(a for a in vocab.AFFORDANCES if a in affs),
    )


def load_shapes(folder: str | Path) -> list[RealShape]:
    """Every ``*.npz`` of a folder, sorted by name."""
    folder = Path(folder)
    files = sorted(folder.glob("*.npz"))
    if not files:
        raise FileNotFoundError(
            f"no *.npz shapes in {folder} (layout: ../shared/data/real/README.md)"
        )
    return [load_shape(f) for f in files]


def pair_questions(category: str, affordance: str, limit: int = 0) -> tuple[str, ...]:
    """The open-set and paraphrase questions of a pair (``limit`` > 0: that many, evenly spaced)."""
    from affsim.model.data import evenly_spaced

    pool: list[str] = []
    for split in QUESTION_SPLITS:
        pool += instructions.instructions(category, affordance, split, "both")
    pool = list(dict.fromkeys(pool))
    if limit:
        pool = [pool[i] for i in evenly_spaced(len(pool), limit)]
    return tuple(pool)


def pair_ious(
    predictor, shape: RealShape, affordance: str, questions: tuple[str, ...], batch_size: int = 8
) -> np.ndarray:
    """IoU of each question's mask with the pair's region, at :data:`THRESHOLD`."""
    from affsim.model.evaluation import predict_items
    from affsim.model.metrics import confusion_counts, iou

    gt = shape.labels[:, vocab.AFFORDANCE_INDEX[affordance]]
    out = []
    for s in range(0, len(questions), batch_size):
        qs = list(questions[s : s + batch_size])
        scores = np.asarray(
            predict_items(
                predictor,
                np.repeat(shape.points[None], len(qs), 0),
                qs,
                [shape.category] * len(qs),
                [affordance] * len(qs),
            ),
            dtype=np.float32,
        )
        out.append(iou(confusion_counts(scores >= THRESHOLD, np.repeat(gt[None], len(qs), 0))))
    return np.concatenate(out)


@dataclass(frozen=True)
class RealConfig:
    folder: str = str(REAL_DIR)  # npz files in the layout of ../shared/data/real/README.md
    checkpoints: str = str(ROOT / "model" / "checkpoints")  # folder of the default checkpoints
    prior_data: str = ""  # the category prior's training dataset; "" = as the segmentation suite
    questions_per_pair: int = 0  # 0 = every open and paraphrase question
    batch_size: int = 8
    out: str = "reports/real_shapes"
    results: bool = True  # write the RESULTS.md section

    def __post_init__(self) -> None:
        if not isinstance(self.questions_per_pair, int) or self.questions_per_pair < 0:
            raise ValueError(
                f"questions_per_pair must be >= 0 (0 = all), got {self.questions_per_pair!r}"
            )
        if not isinstance(self.batch_size, int) or self.batch_size < 1:
            raise ValueError(f"batch_size must be a positive integer, got {self.batch_size!r}")


def _mean(xs) -> float:
    xs = [x for x in xs if math.isfinite(x)]
    return float(np.mean(xs)) if xs else math.nan


def summarise(pairs: list[dict], methods: list[str]) -> dict[str, dict]:
    """Per method: mean IoU over all pairs, over the Knife grasp pairs and over the rest."""
    knife = [p for p in pairs if (p["category"], p["affordance"]) == KNIFE_GRASP]
    rest = [p for p in pairs if (p["category"], p["affordance"]) != KNIFE_GRASP]
    return {
        m: {
            "mean_iou": _mean(p["iou"][m] for p in pairs),
            "knife_grasp_iou": _mean(p["iou"][m] for p in knife),
            "other_iou": _mean(p["iou"][m] for p in rest),
            "pairs": len(pairs),
            "knife_grasp_pairs": len(knife),
        }
        for m in methods
    }


def run(cfg: RealConfig, *, predictors: dict | None = None, progress: bool = True) -> dict:
    """Evaluate every checkpoint and reference on the real shapes; write JSON, markdown, RESULTS."""
    from affsim.benchmarks import segmentation

    shapes = load_shapes(cfg.folder)
    if predictors is None:
        prior = cfg.prior_data or str(
            segmentation.resolve_prior_data(
                segmentation.SuiteConfig(checkpoints=cfg.checkpoints, real=cfg.folder)
            )
        )
        predictors = segmentation.models(cfg.checkpoints, up_axis=UP_AXIS) | (
            segmentation.references(prior, up_axis=UP_AXIS)
        )
    else:
        prior = cfg.prior_data  # the caller's predictors: it says which data their prior used
    todo = [(s, a) for s in shapes for a in s.annotated]
    pairs = []
    bar = tqdm(total=len(todo) * len(predictors), desc="real shapes", disable=not progress)
    for shape, aff in todo:
        qs = pair_questions(shape.category, aff, cfg.questions_per_pair)
        row = {
            "file": shape.name,
            "category": shape.category,
            "affordance": aff,
            "gt_points": int(shape.labels[:, vocab.AFFORDANCE_INDEX[aff]].sum()),
            "points": len(shape.points),
            "questions": len(qs),
            "iou": {},
            "iou_best": {},
        }
        for name, pred in predictors.items():
            ious = pair_ious(pred, shape, aff, qs, cfg.batch_size)
            row["iou"][name] = float(ious.mean())
            row["iou_best"][name] = float(ious.max())
            bar.update()
        pairs.append(row)
    bar.close()
    methods = list(predictors)
    result = {
        "folder": str(cfg.folder),
        "prior_data": prior or None,
        "threshold": THRESHOLD,
        "question_splits": list(QUESTION_SPLITS),
        "questions_per_pair": cfg.questions_per_pair,
        "pairs": pairs,
        "summary": summarise(pairs, methods),
    }
    out = Path(cfg.out)
    write_json(out / "real_shapes.json", result)
    md = to_markdown(result)
    write_text(out / "real_shapes.md", md)
    if cfg.results:
        cmd = "python -m affsim.benchmarks.segmentation --real"
        if cfg.questions_per_pair:
            cmd += f" --real-questions {cfg.questions_per_pair}"
        update_section("real_shapes", "Real 3D AffordanceNet shapes (evaluation only)", cmd, md)
    return result


def _pct(x: float) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.1f}"


def to_markdown(result: dict) -> str:
    """The summary table and the per-pair table."""
    summary = result["summary"]
    methods = list(summary)
    pairs = result["pairs"]
    n = len(pairs)
    nq = sorted({p["questions"] for p in pairs})
    q = f"{nq[0]}" if len(nq) == 1 else f"{nq[0]}-{nq[-1]}"
    lines = [
        f"**Real 3D AffordanceNet shapes** ({len({p['file'] for p in pairs})} shapes, {n} "
        f"(shape, affordance) pairs; IoU in percent at threshold {result['threshold']:g}, the "
        f"mean over {q} open-set and paraphrase questions per pair; evaluation only, "
        "nothing tuned on them)",
        "",
        f"| Method | mean IoU ({n} pairs) | Knife grasp IoU "
        f"({next(iter(summary.values()))['knife_grasp_pairs']} pairs) | other pairs IoU |",
        "|---|---|---|---|",
    ]
    for m in methods:
        r = summary[m]
        lines.append(
            f"| {m} | {_pct(r['mean_iou'])} | {_pct(r['knife_grasp_iou'])} | {_pct(r['other_iou'])} |"
        )
    lines += [
        "",
        "| shape | affordance | region points | " + " | ".join(methods) + " |",
        "|---|---|---|" + "---|" * len(methods),
    ]
    for p in pairs:
        lines.append(
            f"| {p['file']} | {p['affordance']} | {p['gt_points']}/{p['points']} | "
            + " | ".join(_pct(p["iou"][m]) for m in methods)
            + " |"
        )
    lines += [
        "",
        "Checkpoints read the clouds as y up (rotated to z up before normalising).  Whole "
        "object and Category prior are told the true category and affordance; the prior "
        "carries the labels of the nearest procedural training cloud of the category "
        + (f"(`{result['prior_data']}`)." if result.get("prior_data") else "."),
    ]
    return "\n".join(lines)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dir", default=RealConfig.folder, help="folder of real-shape npz files")
    p.add_argument("--checkpoints", default=RealConfig.checkpoints)
    p.add_argument("--prior-data", default=RealConfig.prior_data)
    p.add_argument("--questions", type=int, default=RealConfig.questions_per_pair)
    p.add_argument("--out", default=RealConfig.out)
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    res = run(
        RealConfig(
            folder=a.dir,
            checkpoints=a.checkpoints,
            prior_data=a.prior_data,
            questions_per_pair=a.questions,
            out=a.out,
            results=not a.no_results,
        )
    )
    print(to_markdown(res))
    print(json.dumps({"out": a.out}))


if __name__ == "__main__":
    main()
