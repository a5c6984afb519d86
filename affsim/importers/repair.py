"""Load a mesh file as arrays and repair it while tracking where each face came from.

Face labels index the faces of the file as loaded, so every repair step that
drops or reorders faces must say which original face each surviving face is.
:func:`repair_mesh` returns that index (``face_index``) with the result.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

# Vertices closer than this fraction of the bounding-box diagonal are one vertex:
# exporters that split vertices per face or per uv seam leave exact or float32-
# rounded copies, never genuinely distinct points this close.
MERGE_TOLERANCE = 1.0e-7
# A face whose area is below (this fraction of the diagonal)^2 is degenerate.
AREA_TOLERANCE = 1.0e-12


@dataclass(frozen=True, eq=False)
class RepairedMesh:
    """A repaired triangle mesh and the provenance of its faces.

    Attributes:
        vertices: (v, 3) float64, only vertices some face uses.
        faces: (f, 3) int64, consistently wound, outward where it can be told.
        face_index: (f,) int64, the original face each face was.
        merged_vertices: how many vertices were merged into others.
        dropped_degenerate: faces dropped for repeated corners or zero area.
        dropped_duplicate: faces dropped as repeats of an earlier face.
        flipped: faces whose winding was reversed.
    """

    vertices: np.ndarray
    faces: np.ndarray
    face_index: np.ndarray
    merged_vertices: int
    dropped_degenerate: int
    dropped_duplicate: int
    flipped: int


def load_mesh_arrays(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (v, 3) and triangles (f, 3) of any mesh file trimesh reads.

    Loaded with ``process=False`` so faces keep the file's order (polygons are
    split into consecutive triangles).  A Scene (glb, multi-object obj) is
    concatenated in the order ``Scene.dump()`` lists its geometry, with each
    node's transform applied.

    Raises:
        FileNotFoundError: no such file.
        ValueError: the file holds no triangles (a point cloud, empty scene).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"mesh file {path} does not exist")
    try:
        loaded = trimesh.load(path, process=False)
    except Exception as err:  # trimesh's readers raise anything, often without the path
        raise ValueError(
            f"{path} could not be read as a {path.suffix or 'mesh'} file "
            f"({type(err).__name__}: {err}); export it again, or as .obj/.ply/.stl/.glb"
        ) from err
    if isinstance(loaded, trimesh.Scene):
        geoms = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]
        if not geoms:
            raise ValueError(
                f"{path} holds a scene without triangle meshes; export the object as a mesh"
            )
        loaded = trimesh.util.concatenate(geoms)
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ValueError(
            f"{path} holds no triangles (loaded as {type(loaded).__name__}); give a surface mesh"
        )
    return np.asarray(loaded.vertices, dtype=np.float64), np.asarray(loaded.faces, dtype=np.int64)


def _merge_vertices(vertices: np.ndarray, tol: float) -> tuple[np.ndarray, int]:
    """(v,) representative of each vertex, every cluster within ``tol`` joined."""
    pairs = cKDTree(vertices).query_pairs(tol, output_type="ndarray")
    n = len(vertices)
    if len(pairs) == 0:
        return np.arange(n), 0
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, comp = connected_components(graph, directed=False)
    # The lowest index of each cluster represents it, so the result is order-stable.
    first = np.full(count, n)
    np.minimum.at(first, comp, np.arange(n))
    return first[comp], n - count


def repair_mesh(vertices: np.ndarray, faces: np.ndarray) -> RepairedMesh:
    """Merge duplicate vertices, drop bad faces, fix winding; track faces.

    In order: faces that use a non-finite vertex are dropped; vertices within
    ``MERGE_TOLERANCE`` of the diagonal are merged; faces with a repeated
    corner or zero area are dropped; a face with the same three corners as an
    earlier one is dropped (the first keeps its label); unused vertices are
    removed; winding is made consistent across shared edges and outward for
    closed bodies (``trimesh.repair.fix_normals``).

    Args:
        vertices: (v, 3) float positions.
        faces: (f, 3) int triangle indices into ``vertices``.

    Returns:
        The repaired mesh with ``face_index`` into the input faces.

    Raises:
        ValueError: indices out of range, or nothing left after repair.
    """
    verts = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    tris = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(tris) and (tris.min() < 0 or tris.max() >= len(verts)):
        raise ValueError(
            f"face indices run from {tris.min()} to {tris.max()} but there are {len(verts)} vertices; the file is corrupt"
        )
    index = np.arange(len(tris))
    finite = np.isfinite(verts).all(axis=1)
    keep = finite[tris].all(axis=1)
    tris, index = tris[keep], index[keep]
    degenerate = int((~keep).sum())
    if len(tris) == 0:
        raise ValueError("the mesh has no faces with finite vertices")

    used = np.unique(tris)
    diag = float(np.linalg.norm(np.ptp(verts[used], axis=0)))
    # Merge among finite vertices only, so no face is mapped onto a NaN vertex.
    ok = np.flatnonzero(finite)
    local, merged = _merge_vertices(verts[ok], MERGE_TOLERANCE * diag)
    rep = np.arange(len(verts))
    rep[ok] = ok[local]
    tris = rep[tris]

    tri_xyz = verts[tris]
    area2 = np.linalg.norm(
        np.cross(tri_xyz[:, 1] - tri_xyz[:, 0], tri_xyz[:, 2] - tri_xyz[:, 0]), axis=1
    )
    repeated = (tris[:, 0] == tris[:, 1]) | (tris[:, 1] == tris[:, 2]) | (tris[:, 0] == tris[:, 2])
    good = ~repeated & (0.5 * area2 > AREA_TOLERANCE * diag**2)
    degenerate += int((~good).sum())
    tris, index = tris[good], index[good]

    _, first = np.unique(np.sort(tris, axis=1), axis=0, return_index=True)
    first = np.sort(first)
    duplicate = len(tris) - len(first)
    tris, index = tris[first], index[first]
    if len(tris) == 0:
        raise ValueError("every face of the mesh is degenerate (zero area or repeated corners)")

    used, tris = np.unique(tris, return_inverse=True)
    tris = tris.reshape(-1, 3)
    mesh = trimesh.Trimesh(verts[used], tris, process=False, validate=False)
    before = tris.copy()
    trimesh.repair.fix_normals(mesh, multibody=True)
    after = np.asarray(mesh.faces, dtype=np.int64)
    if len(after) != len(before) or not np.array_equal(
        np.sort(after, axis=1), np.sort(before, axis=1)
    ):
        # trimesh only flips faces in place today; if a version ever reorders
        # them, re-associate by corner set (unique after deduplication).
        lookup = {tuple(r): i for i, r in enumerate(np.sort(before, axis=1))}
        order = np.array([lookup[tuple(r)] for r in np.sort(after, axis=1)], dtype=np.int64)
        index = index[order]
        before = before[order]
    flipped = int((after != before).any(axis=1).sum())
    return RepairedMesh(
        vertices=np.asarray(mesh.vertices, dtype=np.float64),
        faces=after,
        face_index=index,
        merged_vertices=merged,
        dropped_degenerate=degenerate,
        dropped_duplicate=duplicate,
        flipped=flipped,
    )
