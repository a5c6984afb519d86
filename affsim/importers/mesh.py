"""Import a mesh file with an affordance label sidecar as a LabeledObject.

``load_labeled_mesh("mug.obj", "mug.labels.json", category="Mug")`` reads any
mesh trimesh reads (obj, stl, ply, glb, off; a Scene is concatenated) and a
sidecar that labels its faces or vertices.

Label sidecar formats
---------------------

Indices refer to the mesh exactly as trimesh loads it with ``process=False``:
the file's vertex order, and its faces in file order with each polygon split
into consecutive triangles (a quad is two faces).  For a Scene, geometry is
concatenated in the order ``Scene.dump()`` lists it.  STL files have no shared
vertices (three per face), so label them per face.

**JSON, parts** (one named part per entry)::

    {"format": "affsim-labels-v1",        # optional; if given, exactly this
     "level": "face",                     # "face" (default) or "vertex"
     "mass": 0.8,                         # optional physics, see below
     "count": 1024,                       # optional: faces (or vertices) of the
                                          #   labelled mesh, checked on load
     "parts": [
        {"name": "handle", "affordances": ["grasp"], "faces": [0, 1, 2, ...],
         "material": "plastic"},          # material optional
        {"name": "body", "affordances": ["contain", "wrap_grasp"], "faces": [...]}]}

At level ``"vertex"`` each part lists ``"vertices"`` instead of ``"faces"``.

Physics (optional, both formats of JSON): ``material``, ``mass`` (kg),
``density`` (kg/m^3), ``friction``, ``hollow`` (true/false) and
``wall_thickness`` (m), at the top level (``mass`` there is the object's
total) or in a part's entry (that part's); see :mod:`affsim.importers.physical`.
A face or vertex may be in at most one part.

**JSON, per-affordance labels** (one part per distinct set of affordances)::

    {"format": "affsim-labels-v1", "level": "face",
     "labels": {"grasp": [0, 1, 1, 0, ...], "openable": [0.0, 0.2, 0.9, ...]}}

Keys are canonical affordances or 3D AffordanceNet file keys (``openable``,
``displaY``, ...); values are 0/1 or soft values in [0, 1], one per face (or
vertex), and a value >= 0.5 is inside.  Parts are named after their affordance
set ("contain+wrap_grasp"); faces with none form the part ``"unlabeled"``.

**npz** (``np.savez``; read with ``allow_pickle=False``, so strings must be
unicode arrays, ``np.array(names, dtype=str)``, never object arrays):

* ``part_ids``: (f,) or (v,) integer, the part of each face (or vertex); -1
  is unlabelled.
* ``part_names``: (k,) str, unique part names.
* ``part_affordances``: (k,) str, each part's affordances joined by ``"|"``
  (``"grasp|cut"``; ``""`` for none).
* ``level`` (optional): 0-d str, ``"face"`` (default) or ``"vertex"``.
* ``part_materials`` (optional): (k,) str, ``""`` for the default material.

Vertex labels become face labels by majority vote of each face's corners (two
of three; with three different parts, the lowest part index, unlabelled
last; for soft labels, the corners' mean >= 0.5).  Faces that no part covers
form an extra part ``"unlabeled"`` with no affordances.

Pipeline
--------

1. Load the mesh and read the sidecar against it (counts are checked here).
2. Repair (:func:`affsim.importers.repair.repair_mesh`): merge duplicate
   vertices, drop degenerate and duplicate faces and unused vertices, fix the
   winding; labels follow their faces through every step.
3. Rotate y-up to z-up if asked, convert to metres
   (:mod:`affsim.importers.placement`), centre in x, y and rest on z = 0.
4. One part per label; convex pieces per part (:mod:`affsim.importers.coacd_cache`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from affsim.importers.build import ImportPhysics, build_object, check_args
from affsim.importers.coacd_cache import DEFAULT_COACD, CoacdConfig
from affsim.importers.repair import load_mesh_arrays
from affsim.importers.sidecar import read_sidecar
from affsim.objects.labeled import LabeledObject


def load_labeled_mesh(
    mesh_path: str | Path,
    labels_path: str | Path,
    *,
    category: str,
    units: str = "auto",
    scale: float = 1.0,
    up: str = "z",
    coacd: CoacdConfig = DEFAULT_COACD,
    cache_dir: str | Path | None = None,
    collision: str = "coacd",
    material: str | None = None,
    mass: float | None = None,
    part_masses: Mapping[str, float] | None = None,
    density: float | None = None,
    friction: float | None = None,
    hollow: bool | None = None,
    wall_thickness: float | None = None,
) -> LabeledObject:
    """Load a mesh and its label sidecar as a LabeledObject.

    Args:
        mesh_path: any mesh file trimesh reads.
        labels_path: the sidecar, ``.json`` or ``.npz`` (formats above).
        category: one of the 23 categories (any case), or any other plain
            name ("Kettle"): its affordances are what its labels name, its
            instructions the templates, and its defaults those of
            :mod:`affsim.importers.defaults` (a thin shell, 0.3 m typical size).
        units: "m", "cm", "mm", "auto" (guess; see
            :mod:`affsim.importers.placement`) or "fit" (scale to the
            category's typical size).
        scale: extra factor applied after the unit conversion.
        up: the mesh's up axis, "z" or "y".
        coacd: convex decomposition settings.
        cache_dir: CoACD cache folder; default ``coacd/`` in ``$AFFSIM_CACHE_DIR``
            (``~/.cache/affsim/coacd``).
        collision: "coacd", or "hull" for one hull per connected component
            (quick, for previews and tests; concave parts are filled in).
        material: material of parts the sidecar gives none; default per
            category (:func:`affsim.importers.defaults.default_material`).
        mass: kg, the whole object (shared among parts without a mass).
        part_masses: part name -> kg.
        density: kg/m^3 for every part, in place of the material's.
        friction: sliding friction of every part (default: the scene's 0.8).
        hollow: thin-walled shells (True) or solid (False); default: solid
            for the 23 categories, hollow for a new one.
        wall_thickness: m, the shells' wall (default per material).
        The sidecar may give all of these too, per part or for the object;
        the precedence is in :mod:`affsim.importers.physical`.

    Returns:
        The object in metres, z up, centred in x, y, resting on z = 0; its
        ``params`` record the source files, the unit used and repair counts.

    Raises:
        ValueError: a sidecar that does not fit the mesh (both counts are
            named), an unknown affordance (the valid ones are listed), a bad
            unit, up axis, category name or physical value (quoted), a mesh
            with no faces or NaN vertices.
        FileNotFoundError: a missing file.
    """
    check_args(category, units, up, scale, collision)
    physics = ImportPhysics(
        mass=mass,
        part_masses=dict(part_masses or {}),
        density=density,
        friction=friction,
        hollow=hollow,
        wall_thickness=wall_thickness,
    )
    vertices, faces = load_mesh_arrays(mesh_path)
    labels = read_sidecar(labels_path, faces, len(vertices))
    return build_object(
        vertices,
        faces,
        labels,
        category=category,
        units=units,
        scale=scale,
        up=up,
        coacd=coacd,
        cache_dir=cache_dir,
        collision=collision,
        material=material,
        params={"source": str(mesh_path), "labels": str(labels_path)},
        physics=physics,
    )
