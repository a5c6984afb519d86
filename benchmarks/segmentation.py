"""Segmentation suite: 3D-ADLLM vs the baselines vs chance, in the paper's layout.

Run: ``python -m affsim.benchmarks.segmentation [--data DIR] [--items 240] [--prior-data DIR]``;
``--real [DIR]`` runs only the real-shape suite (:mod:`affsim.benchmarks.real_shapes`).

For each setting (closed-set / open-set instructions x full / partial views)
every method segments the same held-out items, and the class-level (mIoU^c,
Acc^c, mAcc^c) and instance-level (mIoU^i, mAcc^i, mPrec^i, mRec^i, mAP50^i)
metrics of :mod:`affsim.model.metrics` are reported.  Items are an evenly spaced
subset of the test split (so every category is represented), the same for
every method.  The evaluation shapes come from a dataset whose seed differs
from the training dataset's, so no evaluated shape was seen in training.

Methods: every trained default checkpoint found, Random (chance), and two
*informed* references (:mod:`affsim.model.priors`) that are told each item's
ground-truth category and affordance instead of its question: Whole object
(every point) and Category prior (the labels of the nearest training cloud of
the same category, by Chamfer distance after normalisation, carried per point
by nearest neighbour).  The prior's training shapes are the ``train`` split of
``--prior-data``; by default the dataset the default 3D-ADLLM was trained on
(``train_config["data"]`` of its checkpoint) if it is here and has every
needed category, else a small one built with the training seed (0) under
``reports/data/``.

Question sensitivity (:mod:`affsim.model.sensitivity`), per setting, on the items
whose view shows another affordance of the shape: each question is swapped for
a question about that other affordance (chosen by the item's index; the
swapped question is drawn from the same instruction split), and the suite
reports the IoU between the masks predicted for the two questions (beside
the IoU of the two true regions) and the mIoU of the swapped answers scored
against the original region (beside the unswapped mIoU on the same items).

When the real 3D AffordanceNet shapes are present
(``../shared/data/real/affordancenet``), the real-shape suite runs after the
procedural settings and writes its own section of ``benchmarks/RESULTS.md``.

All figures are on procedural objects; they are not comparable number for
number with the paper's, which trains Phi-3.5 on 3D AffordanceNet's PartNet
shapes.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from affsim import instructions, vocab
from affsim.benchmarks import references as shared
from affsim.benchmarks.references import references, trained_categories
from affsim.benchmarks.results import update_section
from affsim.dataset.build import BuildConfig, build
from affsim.dataset.reader import MIN_REGION_POINTS, IrasDataset
from affsim.io import write_json, write_text

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINTS = ROOT / "model" / "checkpoints"
REAL_DIR = ROOT.parent / "shared" / "data" / "real" / "affordancenet"
SETTINGS = (
    ("closed", "full"),
    ("closed", "partial"),
    ("open", "full"),
    ("open", "partial"),
)
COLUMNS = ("mIoU^c", "Acc^c", "mAcc^c", "mIoU^i", "mAcc^i", "mPrec^i", "mRec^i", "mAP50^i")
EVAL_SEED = 1  # the evaluation dataset's seed (training datasets use 0)


@dataclass(frozen=True)
class SuiteConfig:
    data: str = ""  # evaluation dataset; "" = reports/data/eval-seed1-{shapes}x{categories} (built if missing)
    categories: tuple[str, ...] = ()  # () = the categories the default 3D-ADLLM was trained on
    shapes_per_category: int = 5  # when building it: all go to the test split
    items: int = 240  # items per setting (evenly spaced over the split)
    batch_size: int = 8
    out: str = "reports/segmentation"
    checkpoints: str = str(CHECKPOINTS)
    results: bool = True  # write the RESULTS.md sections
    prior_data: str = ""  # the category prior's training dataset; "" = see default_prior_data
    prior_shapes_per_category: int = 8  # when the prior's fallback dataset is built
    procedural: bool = True  # run the procedural settings (False: only the real shapes)
    real: str | None = ""  # real-shape folder; "" = REAL_DIR if present; None = skip
    real_questions: int = 0  # questions per real (shape, affordance) pair; 0 = all

    def __post_init__(self) -> None:
        for name in ("items", "batch_size", "shapes_per_category", "prior_shapes_per_category"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if not isinstance(self.real_questions, int) or self.real_questions < 0:
            raise ValueError(f"real_questions must be >= 0 (0 = all), got {self.real_questions!r}")

    @property
    def real_dir(self) -> Path | None:
        """The real-shape folder to evaluate, or None."""
        if self.real is None:
            return None
        if self.real == "":
            return REAL_DIR if REAL_DIR.is_dir() else None
        return Path(self.real)


def ensure_eval_data(cfg: SuiteConfig) -> Path:
    """The held-out evaluation dataset, built once (resumable) if missing."""
    cats = cfg.categories or trained_categories(cfg.checkpoints)
    out = Path(
        cfg.data or f"reports/data/eval-seed{EVAL_SEED}-{cfg.shapes_per_category}x{len(cats)}"
    )
    if not (out / "manifest.json").exists():
        build(
            BuildConfig(
                out=str(out),
                shapes_per_category=cfg.shapes_per_category,
                seed=EVAL_SEED,
                categories=cats,
                split_fractions=(0.0, 0.0, 1.0),
            )
        )
    return out


def prior_categories(cfg: SuiteConfig) -> tuple[str, ...]:
    """Every category the prior may be asked about: the evaluated ones and the real shapes'."""
    return shared.prior_categories(
        cfg.categories, checkpoints=cfg.checkpoints, real_dir=cfg.real_dir
    )


def resolve_prior_data(cfg: SuiteConfig) -> Path:
    """``cfg.prior_data`` if given, else :func:`default_prior_data` for every needed category."""
    return shared.resolve_prior_data(
        cfg.prior_data,
        cfg.categories,
        checkpoints=cfg.checkpoints,
        real_dir=cfg.real_dir,
        shapes_per_category=cfg.prior_shapes_per_category,
    )


def models(checkpoints: str | Path, *, up_axis: str = "z") -> dict[str, object]:
    """The question-driven predictors: every trained default found, plus chance.

    Args:
        checkpoints: the folder holding ``adllm``, ``openad``, ``closed_set``.
        up_axis: the evaluated clouds' up axis ("y" for 3D AffordanceNet files).
    """
    from affsim.model.predictor import AffordancePredictor
    from affsim.model.reference import RandomPredictor

    found: dict[str, object] = {}
    for name, folder in (
        ("3D-ADLLM", "adllm"),
        ("OpenAD (DGCNN)", "openad"),
        ("Closed-set", "closed_set"),
    ):
        path = Path(checkpoints) / folder
        if (path / "config.json").exists():
            found[name] = AffordancePredictor.from_checkpoint(path, up_axis=up_axis)
    if not found:
        raise FileNotFoundError(
            f"no trained checkpoints under {checkpoints}: train them (README, 'Trained defaults')"
        )
    found["Random"] = RandomPredictor(seed=0)
    return found


def subset(dataset: IrasDataset, k: int) -> list:
    from affsim.model.data import evenly_spaced

    return [dataset[i] for i in evenly_spaced(len(dataset), k)]


def reframe(predictors: dict[str, object], up_axis: str) -> dict[str, object]:
    """The same predictors reading clouds with ``up_axis`` up (models are shared, not reloaded)."""
    return {
        name: p.with_up_axis(up_axis) if hasattr(p, "with_up_axis") else p
        for name, p in predictors.items()
    }


def swap_plan(items: list, instruction_split: str, style: str) -> list[tuple[int, str, str]]:
    """The swapped questions of a setting: (item position, other affordance, question).

    Only items whose view shows another affordance of the shape (at least
    ``MIN_REGION_POINTS`` points, as an item would need) take part; the other
    affordance is chosen by :func:`affsim.model.sensitivity.swap_affordance` from the
    item's position, and its question from the same instruction split and style.
    """
    from affsim.model.sensitivity import swap_affordance

    plan = []
    for i, it in enumerate(items):
        present = [
            a
            for a in vocab.category_affordances(it.category)
            if it.labels[:, vocab.AFFORDANCE_INDEX[a]].sum() >= MIN_REGION_POINTS
        ]
        other = swap_affordance(it.affordance, present, i)
        if other is None:
            continue
        pool = instructions.instructions(it.category, other, instruction_split, style)
        plan.append((i, other, instructions.choose(pool, None, index=i)))
    return plan


def sensitivity(
    predictor, items: list, scores: np.ndarray, plan: list, batch_size: int = 8
) -> dict:
    """Question sensitivity of one predictor on a setting (see the module docstring)."""
    from affsim.model.evaluation import predict_items
    from affsim.model.sensitivity import question_sensitivity

    if not plan:
        return question_sensitivity(*(np.zeros((0, 1)),) * 4, [], []).as_dict()
    idx = [i for i, _, _ in plan]
    swapped = []
    for s in range(0, len(plan), batch_size):
        chunk = plan[s : s + batch_size]
        swapped.append(
            np.asarray(
                predict_items(
                    predictor,
                    np.stack([items[i].points for i, _, _ in chunk]).astype(np.float32),
                    [q for _, _, q in chunk],
                    [items[i].category for i, _, _ in chunk],
                    [b for _, b, _ in chunk],
                ),
                dtype=np.float32,
            )
        )
    return question_sensitivity(
        scores[idx],
        np.concatenate(swapped),
        np.stack([items[i].mask for i in idx]),
        np.stack([items[i].labels[:, vocab.AFFORDANCE_INDEX[b]] for i, b, _ in plan]),
        [items[i].affordance for i in idx],
        [items[i].category for i in idx],
    ).as_dict()


def truth_sensitivity(items: list, plan: list) -> dict:
    """The same figures for the ground truth itself (a perfect reader of the question)."""
    from affsim.model.sensitivity import question_sensitivity

    if not plan:
        return question_sensitivity(*(np.zeros((0, 1)),) * 4, [], []).as_dict()
    idx = [i for i, _, _ in plan]
    own = np.stack([items[i].mask for i in idx])
    other = np.stack([items[i].labels[:, vocab.AFFORDANCE_INDEX[b]] for i, b, _ in plan])
    return question_sensitivity(
        own.astype(np.float32),
        other.astype(np.float32),
        own,
        other,
        [items[i].affordance for i in idx],
        [items[i].category for i in idx],
    ).as_dict()


def run(cfg: SuiteConfig, *, progress: bool = True) -> dict:
    from affsim.model.evaluation import evaluate_predictor

    real = cfg.real_dir
    if not cfg.procedural and real is None:
        raise ValueError("nothing to run: the procedural settings are off and no real folder")
    prior_data = resolve_prior_data(cfg)
    result: dict = {"prior_data": str(prior_data), "items_per_setting": cfg.items}
    predictors = models(cfg.checkpoints) | references(prior_data)
    if cfg.procedural:
        data = ensure_eval_data(cfg)
        categories = cfg.categories or trained_categories(cfg.checkpoints)
        tables: dict[str, dict[str, dict]] = {}
        sens: dict[str, dict[str, dict]] = {}
        for instr, view in SETTINGS:
            ds = IrasDataset(
                data,
                "test",
                views=(view,),
                instruction_split=instr,
                style="both",
                categories=categories,
            )
            items = subset(ds, cfg.items)
            plan = swap_plan(items, instr, "both")
            key = f"{instr}-set, {view} view"
            tables[key], sens[key] = {}, {"Ground truth": truth_sensitivity(items, plan)}
            for name, pred in predictors.items():
                res = evaluate_predictor(
                    pred, items, batch_size=cfg.batch_size, progress=progress, keep_scores=True
                )
                m = res.metrics
                tables[key][name] = {
                    "mIoU^c": m.class_level.miou,
                    "Acc^c": m.class_level.acc,
                    "mAcc^c": m.class_level.macc,
                    "mIoU^i": m.instance_level.miou,
                    "mAcc^i": m.instance_level.macc,
                    "mPrec^i": m.instance_level.mprec,
                    "mRec^i": m.instance_level.mrec,
                    "mAP50^i": m.instance_level.map50,
                    "items": m.n_samples,
                    "items_per_second": m.n_samples / res.seconds if res.seconds else None,
                }
                sens[key][name] = sensitivity(pred, items, res.scores, plan, cfg.batch_size)
        result |= {
            "data": str(data),
            "categories": list(categories),
            "tables": tables,
            "sensitivity": sens,
        }
    if real is not None:
        from affsim.benchmarks import real_shapes

        result["real"] = real_shapes.run(
            real_shapes.RealConfig(
                folder=str(real),
                checkpoints=cfg.checkpoints,
                prior_data=str(prior_data),
                questions_per_pair=cfg.real_questions,
                batch_size=cfg.batch_size,
                out=str(Path(cfg.out) / "real"),
                results=cfg.results,
            ),
            predictors=reframe(predictors, real_shapes.UP_AXIS),
            progress=progress,
        )
    out = Path(cfg.out)
    write_json(out / "segmentation.json", result)
    md = to_markdown(result)
    write_text(out / "segmentation.md", md)
    if cfg.results and cfg.procedural:
        update_section(
            "segmentation",
            "Segmentation suite (held-out procedural shapes)",
            f"python -m affsim.benchmarks.segmentation --items {cfg.items}",
            to_markdown({k: v for k, v in result.items() if k != "real"}),
        )
    return result


def _pct(x) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.2f}"


def lost_above_chance(row: dict, chance: dict | None, key: str = "c") -> float:
    """Share of the unswapped mIoU above chance that swapping the question loses.

    (mIoU - swapped mIoU) / (mIoU - chance's mIoU) on the same items; NaN when
    the method is not above chance.  The issue's bar: >= 0.5.
    """
    if chance is None:
        return math.nan
    own, swapped, base = row[f"miou_{key}"], row[f"swapped_miou_{key}"], chance[f"miou_{key}"]
    if not all(math.isfinite(v) for v in (own, swapped, base)) or own - base <= 1e-9:
        return math.nan
    return (own - swapped) / (own - base)


def sensitivity_markdown(rows: dict[str, dict]) -> list[str]:
    """The question-sensitivity table of one setting."""
    truth = rows.get("Ground truth", {})
    n = truth.get("n") or next(iter(rows.values()), {}).get("n", 0)
    if not n:
        return ["No item of this setting shows a second affordance of its shape.", ""]
    lines = [
        f"Question sensitivity ({n} items whose view shows another affordance; each question "
        "swapped for one about that affordance, scored against the original region; percent)",
        "",
        "| Method | mask overlap | mIoU^c | swapped mIoU^c | lost above chance | mIoU^i "
        "| swapped mIoU^i |",
        "|---|---|---|---|---|---|---|",
    ]
    chance = rows.get("Random")
    for name, r in rows.items():
        lost = "-" if name in ("Ground truth", "Random") else _pct(lost_above_chance(r, chance))
        lines.append(
            f"| {name} | {_pct(r['overlap'])} | {_pct(r['miou_c'])} | {_pct(r['swapped_miou_c'])} "
            f"| {lost} | {_pct(r['miou_i'])} | {_pct(r['swapped_miou_i'])} |"
        )
    lines.append("")
    return lines


def to_markdown(result: dict) -> str:
    cats = result.get("categories")
    lines = [f"Held-out shapes of {len(cats)} categories: {', '.join(cats)}.", ""] if cats else []
    if result.get("tables"):
        lines += [
            "Whole object and Category prior are informed references: they are told each "
            "item's true category and affordance, not its question.  Category prior: labels "
            "of the nearest training cloud of the category (symmetric Chamfer distance after "
            "normalisation, k = 1), carried per point by nearest neighbour"
            + (
                f"; training shapes from `{result['prior_data']}`."
                if "prior_data" in result
                else "."
            ),
            "",
        ]
    for key, rows in result.get("tables", {}).items():
        n = next(iter(rows.values()))["items"]
        lines += [f"**{key}** ({n} items, percent)", "", "| Method | " + " | ".join(COLUMNS) + " |"]
        lines.append("|---" * (len(COLUMNS) + 1) + "|")
        for name, r in rows.items():
            lines.append(f"| {name} | " + " | ".join(_pct(r[c]) for c in COLUMNS) + " |")
        lines.append("")
        if key in result.get("sensitivity", {}):
            lines += sensitivity_markdown(result["sensitivity"][key])
    if result.get("tables"):
        lines.append(
            "Mask overlap: mean IoU between the masks predicted for an item's own and its "
            "swapped question (Ground truth: between the two true regions); a model that "
            "ignores the question scores 100 and keeps its mIoU when swapped.  Lost above "
            "chance: (mIoU^c - swapped mIoU^c) / (mIoU^c - Random's mIoU^c).  Figures are on "
            "procedural objects with models trained on this CPU for minutes; the paper trains "
            "Phi-3.5-mini on 3D AffordanceNet for days on GPUs, so compare rankings and gaps, "
            "not absolute values."
        )
    if result.get("real"):
        from affsim.benchmarks.real_shapes import to_markdown as real_markdown

        lines += ["", real_markdown(result["real"])]
    return "\n".join(lines)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--data", default=SuiteConfig.data)
    p.add_argument("--items", type=int, default=SuiteConfig.items)
    p.add_argument("--shapes-per-category", type=int, default=SuiteConfig.shapes_per_category)
    p.add_argument("--out", default=SuiteConfig.out)
    p.add_argument("--checkpoints", default=SuiteConfig.checkpoints)
    p.add_argument(
        "--prior-data",
        default=SuiteConfig.prior_data,
        help="the category prior's training dataset (its train split); default: the default "
        "3D-ADLLM's training data if here, else a small seed-0 build under reports/data",
    )
    p.add_argument(
        "--real",
        nargs="?",
        const=str(REAL_DIR),
        default=None,
        metavar="DIR",
        help="run only the real-shape suite on DIR (npz files as ../shared/data/real/README.md; "
        f"default {REAL_DIR})",
    )
    p.add_argument("--no-real", action="store_true", help="skip the real shapes")
    p.add_argument(
        "--real-questions",
        type=int,
        default=SuiteConfig.real_questions,
        help="questions per real (shape, affordance) pair, evenly spaced; 0 = all",
    )
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    if a.real is not None and a.no_real:
        p.error("--real and --no-real contradict each other")
    res = run(
        SuiteConfig(
            data=a.data,
            shapes_per_category=a.shapes_per_category,
            items=a.items,
            out=a.out,
            checkpoints=a.checkpoints,
            results=not a.no_results,
            prior_data=a.prior_data,
            procedural=a.real is None,
            real=None if a.no_real else (a.real if a.real is not None else ""),
            real_questions=a.real_questions,
        )
    )
    print(to_markdown(res))
    print(json.dumps({"out": a.out}))


if __name__ == "__main__":
    main()
