"""Physical properties of an import: what the sidecar and the caller say, resolved per part.

Keys (in a JSON sidecar at the top level, for every part, or in one part's
entry; as arguments of the importers and ``affsim import``):

* ``material``: a key of :data:`affsim.objects.materials.DENSITY`;
* ``mass``: kg; at the top level (or ``mass=``) the whole object's, in a
  part (or ``part_masses={"handle": 0.1}``) that part's;
* ``density``: kg/m^3, in place of the material's;
* ``friction``: sliding friction coefficient (default: the scene's, 0.8);
* ``hollow``: true for a thin-walled shell over the part's surface, false
  for solid; ``wall_thickness``: the shell's wall, m (implies hollow).

Precedence, most specific first: a part's own sidecar entry (or
``part_masses``), then the arguments, then the sidecar's top level, then the
category's defaults (:mod:`affsim.importers.defaults`: the 23 categories
import solid in their usual material; a new category as a thin shell of the
material its name suggests).

A total mass is shared among the parts with no mass of their own in
proportion to what their geometry and density give them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace

from affsim.importers import defaults
from affsim.objects.labeled import Part, part_moments
from affsim.objects.mass import PartPhysics
from affsim.objects.materials import density

KEYS = ("material", "mass", "density", "friction", "hollow", "wall_thickness")


@dataclass(frozen=True)
class PhysicalSpec:
    """What one source says about the physics of an object or a part (None: nothing).

    Attributes:
        material: material name.
        mass: kg (an object's total, or a part's).
        density: kg/m^3.
        friction: sliding coefficient.
        hollow: thin shell (True) or solid (False).
        wall_thickness: m, the shell's wall.
    """

    material: str | None = None
    mass: float | None = None
    density: float | None = None
    friction: float | None = None
    hollow: bool | None = None
    wall_thickness: float | None = None

    def __post_init__(self) -> None:
        if self.material is not None:
            if not isinstance(self.material, str):
                raise ValueError(f"material must be a material name, got {self.material!r}")
            density(self.material)  # names the known ones
        if self.hollow is not None and not isinstance(self.hollow, bool):
            raise ValueError(f"hollow must be true or false, got {self.hollow!r}")
        if self.hollow is False and self.wall_thickness is not None:
            raise ValueError(
                f"wall_thickness {self.wall_thickness!r} m given with hollow false: a solid part "
                "has no wall; drop one of the two"
            )
        # The numbers' ranges are PartPhysics' (it quotes the bad value and the fix).
        PartPhysics(self.density, self.mass, self.wall_thickness, self.friction)

    def over(self, other: PhysicalSpec) -> PhysicalSpec:
        """This spec with ``other``'s values where this one says nothing."""
        return PhysicalSpec(
            **{
                f.name: getattr(other, f.name)
                if getattr(self, f.name) is None
                else getattr(self, f.name)
                for f in fields(self)
            }
        )


def parse(doc: Mapping, where: str, *, skip: Sequence[str] = ()) -> PhysicalSpec:
    """The physical keys of a sidecar entry (other keys are the caller's).

    Raises:
        ValueError: a bad value, prefixed with ``where`` (file and part).
    """
    try:
        return PhysicalSpec(**{k: doc[k] for k in KEYS if k in doc and k not in skip})
    except (TypeError, ValueError) as err:
        raise ValueError(f"{where}: {err}") from None


def resolve_part(category: str, spec: PhysicalSpec) -> tuple[str, PartPhysics]:
    """(material, PartPhysics) of a part from its merged spec, without its share of a total mass."""
    material = spec.material or defaults.default_material(category)
    hollow = spec.hollow
    if hollow is None:
        hollow = spec.wall_thickness is not None or defaults.default_hollow(category)
    wall = None
    if hollow:
        wall = spec.wall_thickness or defaults.wall_thickness(material)
    return material, PartPhysics(spec.density, spec.mass, wall, spec.friction)


def share_mass(parts: Sequence[Part], total: float | None) -> tuple[Part, ...]:
    """Give the parts without a mass of their own their share of ``total`` kg.

    Raises:
        ValueError: a total below the parts' own masses, or parts that all
            have masses summing to something else.
    """
    parts = tuple(parts)
    if total is None:
        return parts
    PartPhysics(mass=total)  # validates the number
    fixed = sum(p.physics.mass for p in parts if p.physics.mass is not None)
    free = [i for i, p in enumerate(parts) if p.physics.mass is None]
    if not free:
        if not math.isclose(fixed, total, rel_tol=1e-9):
            raise ValueError(
                f"the total mass {total} kg differs from the sum of the parts' masses "
                f"({fixed:.6g} kg): give one or the other, or masses that agree"
            )
        return parts
    rest = total - fixed
    if not rest > 0:
        raise ValueError(
            f"the total mass {total} kg leaves nothing for parts "
            f"{[parts[i].name for i in free]} after the parts' own masses ({fixed:.6g} kg): "
            "raise the total or give every part its mass"
        )
    raw = [part_moments(parts[i])[0] for i in free]
    out = list(parts)
    for i, m in zip(free, raw, strict=True):
        share = rest * m / sum(raw)
        out[i] = replace(parts[i], physics=replace(parts[i].physics, mass=share))
    return tuple(out)


def check_part_names(part_masses: Mapping[str, float], names: Sequence[str]) -> None:
    """Refuse ``part_masses`` naming a part the object does not have."""
    unknown = sorted(set(part_masses) - set(names))
    if unknown:
        raise ValueError(
            f"part_masses names parts {unknown} the labels do not have; the parts are: "
            f"{', '.join(names)}"
        )


def describe(parts: Sequence[Part]) -> str:
    """One line: total mass and how each part got its own ("0.800 kg: body 0.72 kg ...")."""
    bits = []
    total = 0.0
    for p in parts:
        m = part_moments(p)[0]
        total += m
        how = (
            f"{p.physics.wall_thickness * 1000:g} mm {p.material} shell"
            if p.physics.wall_thickness is not None
            else f"solid {p.material}"
        )
        bits.append(f"{p.name} {m:.3g} kg ({how})")
    return f"{total:.3f} kg: " + ", ".join(bits)
