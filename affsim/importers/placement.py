"""Units, up axis and resting pose of imported meshes.

Imported objects end up in the same frame as procedural ones: metres, z up,
centred over the origin in x and y, lowest point on z = 0.

Units.  ``"m"``, ``"cm"`` and ``"mm"`` scale by 1, 0.01 and 0.001.  ``"auto"``
picks, of those three, the unit that brings the largest bounding-box extent
``L`` (in file units) closest, by ratio, to the category's typical size ``s``
(:data:`TYPICAL_SIZE`).  That is metres while ``L < 10 s``, centimetres while
``L < 100 sqrt(10) s`` (about ``316 s``), millimetres beyond.  For a mug
(``s`` = 0.1 m): ``L`` = 0.1 reads as metres, 10 as centimetres, 100 as
millimetres; for a bed (2 m): 2, 200, 2000.  No typical size exceeds 2 m, so
an extent above 20 is never read as metres (above 10 for the categories under
1 m).  A real object more than ~3x off its category's
typical size can be misread: pass the unit explicitly when you know it.

``"fit"`` ignores the file's scale and makes ``L`` equal the category's typical
size: for datasets normalised to a unit box or sphere (PartNet, ShapeNet,
3D AffordanceNet), whose meshes carry no unit at all.

Up axis.  ``"z"`` keeps the mesh; ``"y"`` rotates +90 degrees about x, taking
+y to +z (and +z to -y): the convention of glTF, ShapeNet and PartNet.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from affsim import vocab

UNIT_SCALE: Mapping[str, float] = MappingProxyType({"m": 1.0, "cm": 0.01, "mm": 0.001})
UNITS = (*UNIT_SCALE, "auto", "fit")
UP_AXES = ("z", "y")

# Typical largest extent of a real object of each category, metres, and the
# material an import is assumed to be made of unless the caller says otherwise.
TYPICAL_SIZE: Mapping[str, float] = MappingProxyType(
    {
        "Bag": 0.4,
        "Bed": 2.0,
        "Bowl": 0.16,
        "Clock": 0.3,
        "Dishwasher": 0.85,
        "Display": 0.55,
        "Door": 2.0,
        "Earphone": 0.18,
        "Faucet": 0.25,
        "Hat": 0.3,
        "StorageFurniture": 1.0,
        "Keyboard": 0.45,
        "Knife": 0.25,
        "Laptop": 0.35,
        "Microwave": 0.5,
        "Mug": 0.1,
        "Refrigerator": 1.75,
        "Chair": 0.9,
        "Scissors": 0.18,
        "Table": 1.2,
        "TrashCan": 0.5,
        "Vase": 0.3,
        "Bottle": 0.25,
    }
)
DEFAULT_MATERIAL: Mapping[str, str] = MappingProxyType(
    {
        "Bag": "fabric",
        "Bed": "wood",
        "Bowl": "ceramic",
        "Clock": "plastic",
        "Dishwasher": "steel",
        "Display": "electronics",
        "Door": "wood",
        "Earphone": "plastic",
        "Faucet": "brass",
        "Hat": "fabric",
        "StorageFurniture": "mdf",
        "Keyboard": "plastic",
        "Knife": "steel",
        "Laptop": "electronics",
        "Microwave": "steel",
        "Mug": "ceramic",
        "Refrigerator": "steel",
        "Chair": "wood",
        "Scissors": "steel",
        "Table": "wood",
        "TrashCan": "plastic",
        "Vase": "ceramic",
        "Bottle": "glass",
    }
)


@dataclass(frozen=True)
class Placement:
    """How a mesh was brought into the object frame.

    Attributes:
        units: the unit used ("m", "cm", "mm", or "fit"); "auto" is resolved.
        scale: total factor from file units to metres (unit times ``scale``).
        offset: (3,) translation applied after rotation and scaling, metres.
    """

    units: str
    scale: float
    offset: tuple[float, float, float]


def check_units(units: str, up: str, scale: float) -> None:
    """Validate the units, up axis and extra scale of an import call."""
    if units not in UNITS:
        raise ValueError(f"units must be one of {', '.join(map(repr, UNITS))}, got {units!r}")
    if up not in UP_AXES:
        raise ValueError(f"up must be 'z' or 'y' (the mesh's up axis), got {up!r}")
    if (
        isinstance(scale, bool)
        or not isinstance(scale, int | float)
        or not (math.isfinite(scale) and scale > 0)
    ):
        raise ValueError(f"scale must be a positive finite number, got {scale!r}")


# m: the typical size assumed for a category outside the 23 (an imported "Kettle").
NEW_CATEGORY_SIZE = 0.3


def typical_size(category: str) -> float:
    """Largest extent (m) of a typical object of ``category``; 0.3 m for a new category."""
    if vocab.is_known_category(category):
        return TYPICAL_SIZE[vocab.canonical_category(category)]
    vocab.object_category(category)  # validates the name
    return NEW_CATEGORY_SIZE


def resolve_units(largest_extent: float, units: str, category: str) -> tuple[str, float]:
    """The unit name and metres-per-file-unit for a mesh (see the module rule)."""
    size = typical_size(category)
    if units == "fit":
        return "fit", size / largest_extent
    if units != "auto":
        return units, UNIT_SCALE[units]
    best = min(UNIT_SCALE, key=lambda u: abs(math.log(largest_extent * UNIT_SCALE[u] / size)))
    return best, UNIT_SCALE[best]


def y_up_to_z_up(vertices: np.ndarray) -> np.ndarray:
    """Rotate (v, 3) points +90 degrees about x: (x, y, z) -> (x, -z, y)."""
    v = np.asarray(vertices, dtype=np.float64)
    return np.stack([v[:, 0], -v[:, 2], v[:, 1]], axis=1)


def place(
    vertices: np.ndarray, *, category: str, units: str = "auto", scale: float = 1.0, up: str = "z"
) -> tuple[np.ndarray, Placement]:
    """Bring (v, 3) vertices into the object frame: metres, z up, resting on z = 0.

    Rotation first, then units and ``scale``, then centring in x, y and
    lifting the lowest point to z = 0.

    Returns:
        The moved vertices (v, 3) float64 and how they were moved.

    Raises:
        ValueError: a bad unit, up axis or scale, or a mesh with no extent.
    """
    check_units(units, up, scale)
    v = y_up_to_z_up(vertices) if up == "y" else np.asarray(vertices, dtype=np.float64)
    largest = float(np.ptp(v, axis=0).max())
    if not largest > 0:
        raise ValueError("the mesh has zero size (all vertices coincide)")
    unit, factor = resolve_units(largest, units, category)
    total = factor * float(scale)
    v = v * total
    lo, hi = v.min(axis=0), v.max(axis=0)
    offset = np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
    return v + offset, Placement(
        unit, total, (float(offset[0]), float(offset[1]), float(offset[2]))
    )
