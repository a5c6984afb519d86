"""LabeledObject: a 3D object made of named parts with affordance labels.

This is the one object type that flows through affsim: procedural families and
mesh importers produce it; scenes, sensors and dataset export consume it.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from affsim import vocab
from affsim.objects.joints import Joint, check_joints
from affsim.objects.mass import Moments, PartPhysics, shell_moments, solid_moments
from affsim.objects.materials import density
from affsim.objects.surface import visible_surface

ParamValue = float | int | str

# Faces are split to at most this fraction of the bounding-box diagonal before
# hidden-face culling, so a partly covered face keeps its uncovered area.
SURFACE_EDGE_FRACTION = 0.03
# Soft labels outside a region never reach the 0.5 binarisation threshold.
SOFT_OUTSIDE_MAX = 0.498


@dataclass(frozen=True, eq=False)
class Part:
    """One named part of an object.

    Attributes:
        name: part name, unique within the object ("handle", "blade").
        mesh: visual surface in the object frame (metres, z up).
        affordances: canonical affordance names this part carries (may be empty).
        pieces: convex collision pieces whose union approximates the part.
        material: key of :data:`affsim.objects.materials.DENSITY`.
        physics: density, mass, hollow wall and friction the part sets itself
            (imported objects); the default sets none.
    """

    name: str
    mesh: trimesh.Trimesh
    affordances: frozenset[str]
    pieces: tuple[trimesh.Trimesh, ...]
    material: str
    physics: PartPhysics = field(default_factory=PartPhysics)

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise ValueError(f"part name must be a non-empty string, got {self.name!r}")
        canon = frozenset(
            vocab.canonical_affordance(a, allow_synonyms=False) for a in self.affordances
        )
        object.__setattr__(self, "affordances", canon)
        density(self.material)  # validates the material name
        if not isinstance(self.physics, PartPhysics):
            raise TypeError(
                f"part {self.name!r}: physics must be a PartPhysics, got {type(self.physics).__name__}"
            )
        if len(self.pieces) == 0:
            raise ValueError(f"part {self.name!r} has no convex collision pieces")
        if len(self.mesh.faces) == 0:
            raise ValueError(f"part {self.name!r} has an empty visual mesh")


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body mass properties in the object frame.

    Attributes:
        mass: kg.
        com: (3,) centre of mass, metres.
        inertia: (3, 3) inertia tensor about the centre of mass, kg m^2.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True, eq=False)
class PointSample:
    """Points sampled on an object's surface.

    Attributes:
        xyz: (n, 3) float32 positions in the object frame.
        normals: (n, 3) float32 outward unit normals.
        labels: (n, 18) bool, column order :data:`affsim.vocab.AFFORDANCES`.
        part_ids: (n,) int32 index into ``LabeledObject.parts``.
        soft_labels: (n, 18) float32 in [0, 1]: 1 inside each region, a smooth
            falloff below 0.5 outside it, or ``None`` if not requested.
    """

    xyz: np.ndarray
    normals: np.ndarray
    labels: np.ndarray
    part_ids: np.ndarray
    soft_labels: np.ndarray | None = None

    def mask(self, affordance: str) -> np.ndarray:
        """(n,) bool ground-truth region of ``affordance``."""
        return self.labels[:, vocab.affordance_index(affordance)]


@dataclass(frozen=True, eq=False)
class LabeledObject:
    """An object of one category made of labelled parts.

    Attributes:
        category: one of :data:`affsim.vocab.CATEGORIES` (canonical spelling) or,
            for an imported object, a new name (:func:`affsim.vocab.object_category`).
        seed: the seed it was generated from (0 for imported meshes).
        parts: the parts, in a fixed order; part ids index this tuple.
        params: the shape parameters and structural variant it was built with.
        joints: the joints of an articulated object, each naming the parts of
            its moving link (:mod:`affsim.objects.joints`); () for a static one.
    """

    category: str
    seed: int
    parts: tuple[Part, ...]
    params: Mapping[str, ParamValue] = field(default_factory=dict)
    joints: tuple[Joint, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "category", vocab.object_category(self.category))
        if not self.parts:
            raise ValueError("a LabeledObject needs at least one part")
        names = [p.name for p in self.parts]
        if len(set(names)) != len(names):
            raise ValueError(f"part names must be unique, got {names}")
        object.__setattr__(self, "joints", check_joints(self.joints, tuple(names)))

    # ------------------------------------------------------------------ structure

    @property
    def part_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parts)

    def part(self, name: str) -> Part:
        """The part called ``name``; ``KeyError`` lists the part names."""
        for p in self.parts:
            if p.name == name:
                return p
        raise KeyError(f"{self.category} has no part {name!r}; parts: {', '.join(self.part_names)}")

    @property
    def affordances(self) -> tuple[str, ...]:
        """Affordances present on any part, in vocab order."""
        present = set().union(*(p.affordances for p in self.parts))
        return tuple(a for a in vocab.AFFORDANCES if a in present)

    @cached_property
    def part_label_matrix(self) -> np.ndarray:
        """(num_parts, 18) bool: which part carries which affordance."""
        m = np.zeros((len(self.parts), vocab.NUM_AFFORDANCES), dtype=bool)
        for i, p in enumerate(self.parts):
            for a in p.affordances:
                m[i, vocab.AFFORDANCE_INDEX[a]] = True
        return m

    @cached_property
    def mesh(self) -> trimesh.Trimesh:
        """All visual part meshes concatenated (a copy; parts are unchanged)."""
        return trimesh.util.concatenate([p.mesh for p in self.parts])

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds of the visual surface."""
        return self.mesh.bounds

    @property
    def extents(self) -> np.ndarray:
        """(3,) size of the bounding box, metres."""
        return self.mesh.extents

    @property
    def pieces(self) -> tuple[tuple[int, trimesh.Trimesh], ...]:
        """All convex collision pieces as (part id, convex mesh)."""
        return tuple((i, q) for i, p in enumerate(self.parts) for q in p.pieces)

    # ------------------------------------------------------------------ physics

    @cached_property
    def mass_properties(self) -> MassProperties:
        """Mass, centre of mass and inertia from the convex pieces and densities.

        Pieces of one part may overlap slightly at joints; the overlap is
        counted twice, which overestimates mass by well under 5% for the
        procedural families.  A part that sets its own physics (density, a
        hollow wall, a mass: :class:`affsim.objects.mass.PartPhysics`)
        weighs as it says.
        """
        total = 0.0
        first = np.zeros(3)
        second = np.zeros((3, 3))
        for part in self.parts:
            if not part.physics.is_default:
                m, f, s = part_moments(part)
                total += m
                first += f
                second += np.trace(s) * np.eye(3) - s
                continue
            rho = density(part.material)
            for q in part.pieces:
                mp = q.mass_properties
                m = float(mp.volume) * rho
                c = np.asarray(mp.center_mass)
                total += m
                first += m * c
                # Inertia about the origin: I_com + m (|c|^2 I - c c^T).
                second += np.asarray(mp.inertia) * rho + m * (c @ c * np.eye(3) - np.outer(c, c))
        com = first / total
        inertia = second - total * (com @ com * np.eye(3) - np.outer(com, com))
        return MassProperties(mass=total, com=com, inertia=0.5 * (inertia + inertia.T))

    # ------------------------------------------------------------------ sampling

    @cached_property
    def visible_surface(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The outer surface that sampling draws from, hidden joint faces removed.

        Returns:
            triangles (f, 3, 3), unit normals (f, 3), areas (f,), part ids (f,).
        """
        max_edge = SURFACE_EDGE_FRACTION * float(np.linalg.norm(self.extents))
        tris, normals, pids = visible_surface(
            [p.mesh for p in self.parts], [q for p in self.parts for q in p.pieces], max_edge
        )
        areas = 0.5 * np.linalg.norm(
            np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1
        )
        return tris, normals, areas, pids

    def sample_points(
        self,
        n: int,
        rng: np.random.Generator,
        *,
        soft: bool = False,
        soft_sigma: float | None = None,
    ) -> PointSample:
        """Area-weighted sample of the visible surface with normals and labels.

        Args:
            n: number of points (> 0).
            rng: the random generator to draw from (same state, same sample).
            soft: also return soft labels, 1 inside a region and
                ``0.5 * exp(-d^2 / (2 sigma^2))`` (below 0.5) at distance ``d``
                outside it, so thresholding at 0.5 gives back the hard region.
            soft_sigma: falloff width in metres; default 2% of the bounding
                box diagonal.

        Returns:
            PointSample with xyz (n, 3), normals (n, 3), labels (n, 18),
            part_ids (n,) and optionally soft_labels (n, 18).
        """
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n <= 0:
            raise ValueError(f"n must be a positive integer number of points, got {n!r}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(
                f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), got {type(rng).__name__}"
            )
        tris, fnormals, areas, pids = self.visible_surface
        face = rng.choice(len(areas), size=int(n), p=areas / areas.sum())
        uv = rng.random((int(n), 2))
        flip = uv.sum(axis=1) > 1.0
        uv[flip] = 1.0 - uv[flip]
        t = tris[face]
        xyz = t[:, 0] + uv[:, :1] * (t[:, 1] - t[:, 0]) + uv[:, 1:] * (t[:, 2] - t[:, 0])
        part_ids = pids[face]
        labels = self.part_label_matrix[part_ids]
        soft_labels = None
        if soft:
            sigma = (
                soft_sigma if soft_sigma is not None else 0.02 * float(np.linalg.norm(self.extents))
            )
            soft_labels = soft_label_falloff(xyz, labels, sigma)
        return PointSample(
            xyz=xyz.astype(np.float32),
            normals=fnormals[face].astype(np.float32),
            labels=labels,
            part_ids=part_ids.astype(np.int32),
            soft_labels=soft_labels,
        )


def part_moments(part: Part) -> Moments:
    """Mass, first and second moment of a part, as its :class:`PartPhysics` says."""
    phys = part.physics
    rho = phys.density if phys.density is not None else density(part.material)
    if phys.wall_thickness is not None:
        m, first, second = shell_moments(part.mesh, rho, phys.wall_thickness)
    else:
        m, first, second = solid_moments(part.pieces, rho)
    if phys.mass is not None:
        if not m > 0:
            raise ValueError(
                f"part {part.name!r} has no volume or area to give a mass of {phys.mass} kg"
            )
        k = phys.mass / m
        m, first, second = phys.mass, first * k, second * k
    return m, first, second


def soft_label_falloff(xyz: np.ndarray, labels: np.ndarray, sigma: float) -> np.ndarray:
    """Soft labels from hard ones: 1 inside, a Gaussian below 0.5 outside.

    The outside values stay under 0.5 so that the usual binarisation of soft
    labels (3D AffordanceNet's, at 0.5) recovers the exact hard region.

    Args:
        xyz: (n, 3) points.
        labels: (n, k) bool hard labels.
        sigma: falloff width (m), > 0.

    Returns:
        (n, k) float32 in [0, 1].
    """
    if sigma <= 0:
        raise ValueError(f"soft label sigma must be positive, got {sigma}")
    out = labels.astype(np.float32)
    for a in np.flatnonzero(labels.any(axis=0)):
        inside = labels[:, a]
        outside = ~inside
        if outside.any():
            d, _ = cKDTree(xyz[inside]).query(xyz[outside])
            out[outside, a] = np.minimum(0.5 * np.exp(-0.5 * (d / sigma) ** 2), SOFT_OUTSIDE_MAX)
    return out
