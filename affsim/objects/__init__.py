"""Labelled 3D objects: the procedural library and the LabeledObject type.

``make_object("Mug", seed=3)`` builds one object of a category from a seed.
Each category is one module in :mod:`affsim.objects.families`, registered in
``FAMILY_MODULES`` and imported lazily: a new family is a new module plus one
line here.
"""

from __future__ import annotations

import importlib
import numbers
from functools import cache

import numpy as np

from affsim import vocab
from affsim.objects.family import Family, PartSpec, assemble
from affsim.objects.labeled import LabeledObject, MassProperties, Part, PointSample

__all__ = [
    "FAMILY_MODULES",
    "Family",
    "LabeledObject",
    "MassProperties",
    "Part",
    "PartSpec",
    "PointSample",
    "family",
    "make_object",
]

FAMILY_MODULES: dict[str, str] = {
    "Bag": "affsim.objects.families.bag",
    "Bed": "affsim.objects.families.bed",
    "Bowl": "affsim.objects.families.bowl",
    "Clock": "affsim.objects.families.clock",
    "Dishwasher": "affsim.objects.families.dishwasher",
    "Display": "affsim.objects.families.display",
    "Door": "affsim.objects.families.door",
    "Earphone": "affsim.objects.families.earphone",
    "Faucet": "affsim.objects.families.faucet",
    "Hat": "affsim.objects.families.hat",
    "StorageFurniture": "affsim.objects.families.storage_furniture",
    "Keyboard": "affsim.objects.families.keyboard",
    "Knife": "affsim.objects.families.knife",
    "Laptop": "affsim.objects.families.laptop",
    "Microwave": "affsim.objects.families.microwave",
    "Mug": "affsim.objects.families.mug",
    "Refrigerator": "affsim.objects.families.refrigerator",
    "Chair": "affsim.objects.families.chair",
    "Scissors": "affsim.objects.families.scissors",
    "Table": "affsim.objects.families.table",
    "TrashCan": "affsim.objects.families.trash_can",
    "Vase": "affsim.objects.families.vase",
    "Bottle": "affsim.objects.families.bottle",
}


@cache
def family(category: str) -> Family:
    """The procedural family of ``category`` (case-insensitive)."""
    cat = vocab.canonical_category(category)
    module = importlib.import_module(FAMILY_MODULES[cat])
    fam = module.FAMILY
    if fam.category != cat:
        raise RuntimeError(f"{FAMILY_MODULES[cat]} defines a family for {fam.category}, not {cat}")
    return fam


def _check_seed(seed: object) -> int:
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise TypeError(
            f"seed must be a non-negative integer, got {seed!r} ({type(seed).__name__})"
        )
    if seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed}")
    return int(seed)


def make_object(category: str, seed: int) -> LabeledObject:
    """Build the procedural object of ``category`` for ``seed``.

    The same (category, seed) always gives the same object, bit for bit; the
    category is mixed into the seed so that seed 0 of two families is unrelated.

    Raises:
        ValueError: unknown category (lists the 23) or a negative seed.
        TypeError: a seed that is not an integer.
    """
    fam = family(category)
    seed = _check_seed(seed)
    rng = np.random.default_rng(np.random.SeedSequence([seed, vocab.CATEGORY_INDEX[fam.category]]))
    shapes, params, *joints = fam.build(rng)
    return assemble(fam, seed, shapes, params, *joints)
