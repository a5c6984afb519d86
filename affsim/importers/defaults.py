"""What an import assumes about a category when the caller says nothing.

The 23 AffordanceNet categories have a typical size and a material
(:data:`affsim.importers.placement.TYPICAL_SIZE`, ``DEFAULT_MATERIAL``) and
import solid, as they always have.  A new category ("Kettle") has neither, so:

* **size**: :data:`NEW_CATEGORY_SIZE` (0.3 m) for ``units="auto"``/``"fit"``;
  pass the unit when you know it.
* **material**: the nearest material by name (:data:`NAME_MATERIALS`: a
  kettle is steel, a teapot ceramic, a jar glass), else plastic.
* **hollow**: a thin-walled shell of that material
  (:data:`WALL_THICKNESS`: 1 mm of steel, 3 mm of ceramic), not a solid
  block: a closed 20 cm kettle mesh filled with steel would weigh 30 kg.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from types import MappingProxyType

from affsim import vocab
from affsim.importers.placement import DEFAULT_MATERIAL, NEW_CATEGORY_SIZE, typical_size

__all__ = [
    "NEW_CATEGORY_SIZE",
    "default_hollow",
    "default_material",
    "typical_size",
    "wall_thickness",
]

FALLBACK_MATERIAL = "plastic"  # a new category whose name suggests no material

# Words in a new category's name -> the material such objects are mostly made of.
NAME_MATERIALS: Mapping[str, str] = MappingProxyType(
    {
        "kettle": "steel",
        "pot": "steel",
        "pan": "steel",
        "wok": "steel",
        "ladle": "steel",
        "spoon": "steel",
        "fork": "steel",
        "wrench": "steel",
        "hammer": "steel",
        "can": "aluminium",
        "tin": "aluminium",
        "teapot": "ceramic",
        "cup": "ceramic",
        "plate": "ceramic",
        "jug": "ceramic",
        "pitcher": "ceramic",
        "jar": "glass",
        "glass": "glass",
        "carafe": "glass",
        "decanter": "glass",
        "basket": "wood",
        "crate": "wood",
        "stool": "wood",
        "shelf": "wood",
        "box": "plastic",
        "bucket": "plastic",
        "toy": "plastic",
        "remote": "plastic",
        "phone": "electronics",
        "tablet": "electronics",
        "shoe": "leather",
        "wallet": "leather",
        "pillow": "fabric",
        "cushion": "foam",
    }
)
# m: the wall of a hollow part of each material (sheet metal, a ceramic
# vessel, a moulded housing).
WALL_THICKNESS: Mapping[str, float] = MappingProxyType(
    {
        "ceramic": 0.004,
        "glass": 0.003,
        "steel": 0.001,
        "aluminium": 0.001,
        "brass": 0.0015,
        "plastic": 0.002,
        "rubber": 0.003,
        "wood": 0.008,
        "mdf": 0.012,
        "foam": 0.02,
        "fabric": 0.003,
        "leather": 0.002,
        "electronics": 0.003,
    }
)


def _words(category: str) -> list[str]:
    spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", category)
    return re.split(r"[\s_-]+", spaced.lower())


def default_material(category: str) -> str:
    """The material parts of ``category`` are assumed to be made of (see the module docs)."""
    if vocab.is_known_category(category):
        return DEFAULT_MATERIAL[vocab.canonical_category(category)]
    for word in reversed(_words(vocab.object_category(category))):  # "CoffeeCup": cup
        if word in NAME_MATERIALS:
            return NAME_MATERIALS[word]
    return FALLBACK_MATERIAL


def default_hollow(category: str) -> bool:
    """Whether parts of ``category`` import as thin shells when nothing is said."""
    return not vocab.is_known_category(category)


def wall_thickness(material: str) -> float:
    """The default wall (m) of a hollow part of ``material``."""
    return WALL_THICKNESS.get(material, WALL_THICKNESS[FALLBACK_MATERIAL])
