"""The shared back end of every importer: labelled faces -> LabeledObject.

Each importer reads its own format into a mesh plus a :class:`FaceLabels`
(the part of every face as loaded); :func:`build_object` then repairs the mesh
keeping the labels aligned, moves it into the object frame and cuts each part
into convex collision pieces.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import trimesh

from affsim import vocab
from affsim.importers.coacd_cache import DEFAULT_COACD, CoacdConfig, convex_pieces
from affsim.importers.hulls import principal_axes
from affsim.importers.physical import PhysicalSpec, check_part_names, resolve_part, share_mass
from affsim.importers.placement import Placement, check_units, place
from affsim.importers.repair import RepairedMesh, repair_mesh
from affsim.importers.sidecar import FaceLabels
from affsim.objects.labeled import LabeledObject, ParamValue, Part

COLLISIONS = ("coacd", "hull")
# A plausible imported object, metres: its largest extent after the unit
# conversion and ``scale``.  Outside it MuJoCo's contacts and the gripper make
# no sense (1e26 m objects run "unstable" for hundreds of steps, nothing raises).
MIN_EXTENT_M = 0.005
MAX_EXTENT_M = 5.0
MIN_FACES = 4  # the fewest faces that close a solid (a tetrahedron)
FLAT_RATIO = 1e-6  # thinnest / largest extent at or below which a mesh has no volume


def check_collision(collision: str) -> None:
    """Validate the ``collision`` argument of an importer."""
    if collision not in COLLISIONS:
        raise ValueError(
            f"collision must be 'coacd' (CoACD pieces, cached) or 'hull' (one hull per connected "
            f"component, no CoACD), got {collision!r}"
        )


def check_args(category: str, units: str, up: str, scale: float, collision: str) -> str:
    """Validate an importer's common arguments before any file is read.

    Returns:
        The category: one of the 23 canonically spelt, or a new name as given.
    """
    cat = vocab.object_category(category)
    check_units(units, up, scale)
    check_collision(collision)
    return cat


def build_object(
    vertices: np.ndarray,
    faces: np.ndarray,
    labels: FaceLabels,
    *,
    category: str,
    units: str = "auto",
    scale: float = 1.0,
    up: str = "z",
    coacd: CoacdConfig = DEFAULT_COACD,
    cache_dir: str | Path | None = None,
    collision: str = "coacd",
    material: str | None = None,
    params: Mapping[str, ParamValue] | None = None,
    physics: ImportPhysics | None = None,
) -> LabeledObject:
    """Repair, place and split a labelled mesh into a LabeledObject.

    Args:
        vertices: (v, 3) float, file units.
        faces: (f, 3) int triangles, in the order ``labels`` refers to.
        labels: the part of each of the ``f`` faces.
        category: one of the 23 categories (any case) or a new name ("Kettle").
        units: "m", "cm", "mm", "auto" or "fit"; see :mod:`affsim.importers.placement`.
        scale: extra factor after the unit conversion.
        up: "z" or "y", the mesh's up axis.
        coacd: convex decomposition settings.
        cache_dir: CoACD cache folder (default ``$AFFSIM_CACHE_DIR/coacd``, ~/.cache/affsim/coacd).
        collision: "coacd" or "hull" (see :func:`check_collision`).
        material: material of parts the labels give none; default per category.
        params: extra entries for ``LabeledObject.params`` (source path, ...).
        physics: mass, density, friction and hollowness as arguments
            (:class:`ImportPhysics`; precedence in :mod:`affsim.importers.physical`).

    Returns:
        The object; parts left with no faces after repair are dropped with a warning.
        Its ``params`` record ``mass_kg``, the total mass.
    """
    cat = check_args(category, units, up, scale, collision)
    args = physics or ImportPhysics()
    if material is not None:
        args = replace(args, material=material)
    if len(labels.face_part) != len(faces):
        raise ValueError(
            f"the labels give {len(labels.face_part)} faces for a mesh of {len(faces)} faces: "
            "label the mesh file you pass (one entry per triangle, in file order)"
        )
    check_finite(vertices, faces)
    warn_extra_affordances(cat, labels)
    fixed: RepairedMesh = repair_mesh(vertices, faces)
    check_solid(fixed)
    verts, where = place(fixed.vertices, category=cat, units=units, scale=scale, up=up)
    check_extent(verts, where, units, scale)
    face_part = labels.face_part[fixed.face_index]
    check_part_names(args.part_masses, labels.names)
    top = replace(labels.object_physical, mass=None)  # the top level's mass is the total
    total = args.mass if args.mass is not None else labels.object_physical.mass
    parts, empty = [], []
    for i, name in enumerate(labels.names):
        sel = fixed.faces[face_part == i]
        if len(sel) == 0:
            if (labels.face_part == i).any():
                empty.append(name)
            continue
        mesh = trimesh.Trimesh(verts, sel, process=False, validate=False)
        mesh.remove_unreferenced_vertices()
        pieces = convex_pieces(mesh, coacd, cache_dir, use_coacd=collision == "coacd")
        spec = (
            PhysicalSpec(mass=args.part_masses.get(name))
            .over(labels.part_physical(i))
            .over(args.spec())
            .over(top)
        )
        mat, phys = resolve_part(cat, spec)
        parts.append(Part(name, mesh, labels.affordances[i], pieces, mat, phys))
    if empty:
        warnings.warn(
            f"parts {empty} lost every face in mesh repair (degenerate or duplicate faces) and are left out",
            stacklevel=3,
        )
    parts = share_mass(parts, total)
    info: dict[str, ParamValue] = dict(params or {})
    info.update(placement_params(where, fixed))
    mass = LabeledObject(cat, 0, tuple(parts), info).mass_properties.mass
    return LabeledObject(cat, 0, tuple(parts), {**info, "mass_kg": float(mass)})


@dataclass(frozen=True)
class ImportPhysics:
    """Physical properties given as importer arguments (None: not given).

    Attributes:
        mass: kg, the whole object's (shared among parts without their own).
        part_masses: part name -> kg.
        density: kg/m^3 for every part.
        friction: sliding coefficient for every part.
        hollow: thin shells (True) or solid (False); None: the category's default.
        wall_thickness: m, the shells' wall (implies hollow).
        material: material of parts the labels give none.
    """

    mass: float | None = None
    part_masses: Mapping[str, float] = field(default_factory=dict)
    density: float | None = None
    friction: float | None = None
    hollow: bool | None = None
    wall_thickness: float | None = None
    material: str | None = None

    def __post_init__(self) -> None:
        self.spec()  # validates the values, quoting a bad one
        if self.mass is not None:
            PhysicalSpec(mass=self.mass)
        for name, kg in self.part_masses.items():
            try:
                PhysicalSpec(mass=kg)
            except ValueError as err:
                raise ValueError(f"part_masses[{name!r}]: {err}") from None

    def spec(self) -> PhysicalSpec:
        """The per-part values (everything but the masses)."""
        return PhysicalSpec(
            material=self.material,
            density=self.density,
            friction=self.friction,
            hollow=self.hollow,
            wall_thickness=self.wall_thickness,
        )


def check_finite(vertices: np.ndarray, faces: np.ndarray) -> None:
    """Refuse an empty mesh and one whose faces use NaN or infinite vertices.

    Raises:
        ValueError: naming the count and how to fix the file.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) == 0:
        raise ValueError(
            f"the mesh has no faces ({len(v)} vertices): an object needs a surface mesh; "
            "export the triangles, not a point cloud"
        )
    if len(f) and (f.min() < 0 or f.max() >= len(v)):
        return  # repair_mesh names bad indices
    bad = ~np.isfinite(v)
    if bad.any():
        used = bad.any(axis=1)[f].any(axis=1)
        raise ValueError(
            f"the mesh has {int(bad.any(axis=1).sum())} vertices with NaN or infinite coordinates "
            f"(used by {int(used.sum())} of its {len(f)} faces): the file is corrupt or its "
            "exporter failed; re-export it, or delete those vertices and faces in a mesh editor"
        )


def warn_extra_affordances(category: str, labels: FaceLabels) -> None:
    """Warn when labels of one of the 23 categories name affordances it does not have."""
    if not vocab.is_known_category(category):
        return
    known = set(vocab.category_affordances(category))
    extra = sorted(set().union(*labels.affordances) - known)
    if extra:
        warnings.warn(
            f"the labels give {category} affordances {extra} that 3D AffordanceNet's {category} "
            f"does not have ({', '.join(vocab.category_affordances(category))}): they are kept "
            "on the object, but the environments and instructions of the 23 categories skip "
            "them; import it under a new category name to use them",
            stacklevel=3,
        )


def check_solid(fixed: RepairedMesh) -> None:
    """Refuse a mesh that cannot be a solid object: under 4 faces, or flat.

    Raises:
        ValueError: naming the face count (after repair) or the flatness.
    """
    n = len(fixed.faces)
    if n < MIN_FACES:
        raise ValueError(
            f"the mesh has {n} face(s) after repair (degenerate and duplicate faces dropped); "
            f"an object needs at least {MIN_FACES} faces enclosing a volume"
        )
    used = np.asarray(fixed.vertices)[np.unique(fixed.faces)]
    centred = used - used.mean(axis=0)
    spread = np.ptp(centred @ principal_axes(centred).T, axis=0)
    if not spread[-1] > FLAT_RATIO * spread[0]:
        raise ValueError(
            f"the mesh is flat: its {len(used)} vertices lie in one plane (or a line; thickness "
            f"{spread[-1]:.3g} for a largest extent of {spread[0]:.3g} file units), so its hull "
            "has zero volume; an imported object must be a solid (give a panel its thickness)"
        )


def check_extent(verts: np.ndarray, where: Placement, units: str, scale: float) -> None:
    """Refuse an object whose size in metres is implausible (5 mm to 5 m).

    Raises:
        ValueError: naming the extent, the unit and scale used and how to fix them.
    """
    largest = float(np.ptp(verts, axis=0).max())
    if MIN_EXTENT_M <= largest <= MAX_EXTENT_M:
        return
    raise ValueError(
        f"the imported object is {largest:.3g} m across (largest extent after units={units!r}"
        f" -> {where.units!r}, scale={scale!r}: {where.scale:.3g} m per file unit), outside the "
        f"plausible {MIN_EXTENT_M * 1000:g} mm to {MAX_EXTENT_M:g} m: pass the mesh's real "
        "unit (units='m', 'cm' or 'mm'), units='fit' to scale it to its category's typical "
        "size, or a scale factor (scale=...)"
    )


def placement_params(where: Placement, fixed: RepairedMesh) -> dict[str, ParamValue]:
    """The import's unit, scale and repair counts, for ``LabeledObject.params``."""
    return {
        "units": where.units,
        "scale_to_m": where.scale,
        "merged_vertices": fixed.merged_vertices,
        "dropped_degenerate_faces": fixed.dropped_degenerate,
        "dropped_duplicate_faces": fixed.dropped_duplicate,
        "flipped_faces": fixed.flipped,
    }
