"""The contract between a procedural family and the object library.

A family is one module in :mod:`affsim.objects.families` that defines
``FAMILY = Family(...)``: its category, its part-to-affordance table, its size
range and a ``build(rng)`` function that returns shapes keyed by part name plus
the parameters it drew.  :func:`assemble` turns that into a
:class:`~affsim.objects.labeled.LabeledObject` resting on z = 0.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from affsim import vocab
from affsim.objects.geometry import Shape
from affsim.objects.joints import Joint
from affsim.objects.labeled import LabeledObject, ParamValue, Part
from affsim.objects.materials import density

# (shapes by part name, params) or, for an articulated family, (shapes, params, joints)
BuildResult = (
    tuple[dict[str, Shape], dict[str, ParamValue]]
    | tuple[dict[str, Shape], dict[str, ParamValue], tuple[Joint, ...]]
)


@dataclass(frozen=True)
class PartSpec:
    """One row of a family's part table.

    Attributes:
        affordances: canonical affordances the part carries (may be empty).
        material: material key, sets the density.
        description: a few words for the README table.
    """

    affordances: tuple[str, ...]
    material: str
    description: str = ""

    def __post_init__(self) -> None:
        for a in self.affordances:
            vocab.canonical_affordance(a, allow_synonyms=False)
        density(self.material)


@dataclass(frozen=True)
class Family:
    """A procedural object family.

    Attributes:
        category: canonical category name.
        parts: part name -> PartSpec, in the order parts appear in objects.
        size_range: (min, max) of the largest bounding-box extent, metres.
        variants: names of the structural variants ``build`` chooses among.
        build: ``build(rng) -> (shapes by part name, params)``; params hold
            every drawn shape parameter and a ``"variant"`` string.  An
            articulated family returns its joints third (object frame of the
            shapes, before :func:`assemble` centres them).
        description: one line for the README.
    """

    category: str
    parts: Mapping[str, PartSpec]
    size_range: tuple[float, float]
    variants: tuple[str, ...]
    build: Callable[[np.random.Generator], BuildResult] = field(repr=False)
    description: str = ""

    def __post_init__(self) -> None:
        vocab.canonical_category(self.category)
        carried = {a for spec in self.parts.values() for a in spec.affordances}
        expected = set(vocab.category_affordances(self.category))
        if carried != expected:
            raise ValueError(
                f"{self.category} family's part table carries {sorted(carried)}, "
                f"but 3D AffordanceNet lists {sorted(expected)}"
            )
        lo, hi = self.size_range
        if not 0 < lo < hi:
            raise ValueError(f"size_range must be 0 < min < max, got {self.size_range}")

    def table(self) -> dict[str, tuple[str, ...]]:
        """Part name -> affordances (the table shown in the README)."""
        return {name: spec.affordances for name, spec in self.parts.items()}


def assemble(
    family: Family,
    seed: int,
    shapes: Mapping[str, Shape],
    params: Mapping[str, ParamValue],
    joints: tuple[Joint, ...] = (),
) -> LabeledObject:
    """Build a LabeledObject from a family's shapes.

    Centres the object over the origin in x and y and rests it on z = 0, then
    checks that every affordance of the category is present.

    Raises:
        ValueError: for a part the family's table does not list, or a missing
            affordance; both are bugs in the family module.
    """
    unknown = set(shapes) - set(family.parts)
    if unknown:
        raise ValueError(
            f"{family.category} build returned parts {sorted(unknown)} not in its table"
        )
    lo = np.min([s.mesh.bounds[0] for s in shapes.values()], axis=0)
    hi = np.max([s.mesh.bounds[1] for s in shapes.values()], axis=0)
    offset = np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
    parts = []
    for name, spec in family.parts.items():
        if name not in shapes:
            continue
        s = shapes[name].translated(offset)
        parts.append(Part(name, s.mesh, frozenset(spec.affordances), s.pieces, spec.material))
    moved = tuple(j.translated(offset) for j in joints)
    obj = LabeledObject(family.category, int(seed), tuple(parts), dict(params), moved)
    missing = set(vocab.category_affordances(family.category)) - set(obj.affordances)
    if missing:
        raise ValueError(f"{family.category} seed {seed} lacks affordances {sorted(missing)}")
    return obj
