"""The informed references every suite reports beside the models, and their training data.

Whole object and Category prior (:mod:`affsim.model.priors`) are *told* each query's
true category and asked affordance (never its question), so a model must beat
them by reading the question.  This module is what the segmentation suite
(:mod:`affsim.benchmarks.segmentation`), the real-shape suite and the task suite
(:mod:`affsim.benchmarks.tasks`) share: which categories the default models were
trained on, which dataset the category prior carries labels from by default
(:func:`default_prior_data`), the two references themselves
(:func:`references`), and ``module:factory`` entries for
``affsim eval-policy --policy predictor --predictor ...``::

    affsim eval-policy --env affsim/Touch-v0 --policy predictor \\
        --predictor affsim.benchmarks.references:whole_object
    affsim eval-policy --env affsim/Grasp-v0 --policy predictor \\
        --predictor affsim.benchmarks.references:category_prior --predictor-kwargs '{"data": "DIR"}'

(``affsim.envs.policies.PredictorPolicy`` hands them the reset ``info``'s
``category`` and ``affordance``: :class:`affsim.envs.predictor.InformedPredictor`.)
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Sequence
from pathlib import Path

from affsim import vocab
from affsim.dataset.build import BuildConfig, build
from affsim.dataset.reader import load_manifest

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINTS = ROOT / "model" / "checkpoints"
TRAIN_SEED = 0  # the training datasets' seed (the prior's fallback data uses it too)
PRIOR_SHAPES_PER_CATEGORY = 8  # shapes per category when the prior's fallback dataset is built


def trained_categories(checkpoints: str | Path = CHECKPOINTS) -> tuple[str, ...]:
    """The categories the default 3D-ADLLM was trained on (all 23 if it says none)."""
    cfg = Path(checkpoints) / "adllm" / "config.json"
    cats = json.loads(cfg.read_text())["train_config"].get("categories") if cfg.exists() else None
    return tuple(cats) if cats else vocab.CATEGORIES


def _has_categories(data: Path, categories: tuple[str, ...]) -> bool:
    try:
        shards = load_manifest(data)["shards"]
    except (FileNotFoundError, ValueError):
        return False
    have = {sh["category"] for sh in shards if sh["split"] == "train"}
    return set(categories) <= have


def recorded_training_data(checkpoints: str | Path = CHECKPOINTS) -> Path | None:
    """The dataset the default 3D-ADLLM's checkpoint says it was trained on, if it is here."""
    cfg = Path(checkpoints) / "adllm" / "config.json"
    if not cfg.exists():
        return None
    data = json.loads(cfg.read_text())["train_config"].get("data")
    if not data:
        return None
    for path in (Path(data), ROOT / data):
        if (path / "manifest.json").exists():
            return path
    return None


def default_prior_data(
    categories: tuple[str, ...],
    *,
    checkpoints: str | Path = CHECKPOINTS,
    shapes_per_category: int = PRIOR_SHAPES_PER_CATEGORY,
    root: str | Path = "reports/data",
) -> Path:
    """The category prior's training dataset when none is given.

    The default 3D-ADLLM's own training dataset if it is here and has training
    shapes of every category in ``categories``; otherwise a small dataset of
    those categories built with the training seed (every shape in its train
    split) under ``root`` (once; the build resumes if interrupted).
    """
    cats = tuple(sorted({vocab.canonical_category(c) for c in categories}))
    recorded = recorded_training_data(checkpoints)
    if recorded is not None and _has_categories(recorded, cats):
        return recorded
    tag = hashlib.blake2b(",".join(cats).encode(), digest_size=3).hexdigest()
    out = Path(root) / f"prior-seed{TRAIN_SEED}-{shapes_per_category}x{len(cats)}-{tag}"
    if not (out / "manifest.json").exists():
        build(
            BuildConfig(
                out=str(out),
                shapes_per_category=shapes_per_category,
                seed=TRAIN_SEED,
                categories=cats,
                split_fractions=(1.0, 0.0, 0.0),
                workers=min(2, os.cpu_count() or 1),  # make demo's budget; shards are independent
            ),
            progress=True,  # a minute or more on 2 cores: show it
        )
    return out


def default_real_dir() -> Path | None:
    """The real 3D AffordanceNet shapes' folder if it is here (the suites' default), else None."""
    from affsim.benchmarks.real_shapes import REAL_DIR

    return REAL_DIR if REAL_DIR.is_dir() else None


def prior_categories(
    categories: Sequence[str] = (),
    *,
    checkpoints: str | Path = CHECKPOINTS,
    real_dir: str | Path | None = None,
) -> tuple[str, ...]:
    """Every category the prior may be asked about.

    ``categories`` (default: the default 3D-ADLLM's training categories) and,
    when ``real_dir`` is a folder, its real shapes' categories: every suite
    that asks with the defaults gets the same prior dataset (one build).
    """
    cats = set(categories or trained_categories(checkpoints))
    if real_dir is not None and Path(real_dir).is_dir():
        from affsim.benchmarks.real_shapes import load_shapes

        cats |= {s.category for s in load_shapes(real_dir)}
    return tuple(sorted(cats))


def resolve_prior_data(
    prior_data: str | Path = "",
    categories: Sequence[str] = (),
    *,
    checkpoints: str | Path = CHECKPOINTS,
    real_dir: str | Path | None = None,
    shapes_per_category: int = PRIOR_SHAPES_PER_CATEGORY,
) -> Path:
    """``prior_data`` if given, else :func:`default_prior_data` of :func:`prior_categories`."""
    if prior_data:
        load_manifest(prior_data)  # a clear error if it is not a built dataset
        return Path(prior_data)
    return default_prior_data(
        prior_categories(categories, checkpoints=checkpoints, real_dir=real_dir),
        checkpoints=checkpoints,
        shapes_per_category=shapes_per_category,
    )


def references(prior_data: str | Path, *, up_axis: str = "z") -> dict[str, object]:
    """The informed references: Whole object and the Category prior on ``prior_data``."""
    from affsim.model.priors import CategoryPrior, WholeObject

    return {
        "Whole object": WholeObject(),
        "Category prior": CategoryPrior(prior_data, up_axis=up_axis),
    }


def whole_object():
    """The Whole object reference (a ``module:factory`` for ``affsim eval-policy``)."""
    from affsim.model.priors import WholeObject

    return WholeObject()


def category_prior(data: str = "", up_axis: str = "z"):
    """The Category prior (a ``module:factory`` for ``affsim eval-policy``).

    Args:
        data: the dataset whose train split it carries labels from; "" = the
            suites' default (:func:`resolve_prior_data` with the default
            3D-ADLLM's categories and the real shapes').
        up_axis: the queried clouds' up axis (the envs' clouds are z up).
    """
    from affsim.model.priors import CategoryPrior

    return CategoryPrior(resolve_prior_data(data, real_dir=default_real_dir()), up_axis=up_axis)
