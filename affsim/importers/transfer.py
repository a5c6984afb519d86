"""Transfer per-point affordance labels from a point cloud onto a mesh.

3D AffordanceNet labels 2048 points sampled from a PartNet shape; to simulate
that shape we need the labels on its mesh.  Both are first normalised the way
AffordanceNet normalises clouds (centre on the mean, scale to the unit
sphere; the mesh's mean and radius come from an area-weighted surface
sample).  If asked, the 24 axis-aligned rotations are tried (a y-up cloud
onto a z-up mesh), the few best are refined by ICP (rigid plus a bounded
scale), and the given orientation is kept unless another is clearly better.

The match is then checked: the symmetric chamfer distance, in normalised
units, ``0.5 * (mean cloud->surface + mean surface sample->cloud)``, must not
exceed ``TransferConfig.max_chamfer``, or the cloud is refused as not this
mesh.  Measured on the procedural library with 2048-point clouds: a Mug's
own cloud onto its mesh 0.020; other Mug seeds onto it 0.037-0.041 (close
enough in shape to pass); Bag 0.069, Hat, Chair, Bed, Table 0.13-0.17, Knife
and Scissors 0.29-0.34.  So 0.05 refuses a wrong object, not a near-identical
instance.

Labels: every point votes for its closest face, and a face's score is the mean
of its votes.  Faces no point voted for take the mean score of their voted
neighbours across shared edges, ring by ring (:func:`affsim.importers.propagate.fill_across_edges`);
only a connected piece of surface with no vote at all falls back to the mean
of its centre's nearest points.  A score >= ``threshold`` is inside.  Last,
affordance sets covering under ``min_part_area`` of the surface where they
touch other sets (one face labelled "grasp+contain" at a seam) join their
neighbours, so that parts are regions rather than slivers.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from affsim import vocab
from affsim.importers.align import align, apply, normaliser, surface_sample
from affsim.importers.build import build_object, check_args
from affsim.importers.coacd_cache import DEFAULT_COACD, CoacdConfig
from affsim.importers.propagate import dissolve_small_parts, fill_across_edges
from affsim.importers.repair import load_mesh_arrays, repair_mesh
from affsim.importers.sidecar import parts_from_label_matrix
from affsim.objects.labeled import LabeledObject


@dataclass(frozen=True)
class TransferConfig:
    """How a labelled cloud is aligned to a mesh and checked.

    Attributes:
        max_chamfer: refuse the transfer above this chamfer distance
            (normalised units: the unit sphere).
        search_rotations: try the 24 axis-aligned rotations, not only the
            given orientation.
        keep_orientation_margin: keep the given orientation unless another
            one's chamfer is lower by more than this fraction (symmetric
            objects fit upside down nearly as well).
        icp_iterations: ICP refinement steps (0 disables ICP).
        max_scale_change: ICP may rescale the cloud by at most this factor.
        threshold: a face score >= this is inside the region.
        mesh_samples: surface samples for normalisation and matching.
        seed: seed of the surface sample (same seed, same result).
        neighbours: nearest points averaged for faces on a surface piece no
            point voted for.
        min_part_area: an affordance set covering less than this fraction of
            the surface, on faces that touch other labels, is a seam artefact
            ("grasp+contain" on one face where handle meets body) and its faces
            join their neighbours' set (see :func:`affsim.importers.propagate.dissolve_small_parts`).
    """

    max_chamfer: float = 0.05
    search_rotations: bool = True
    keep_orientation_margin: float = 0.1
    icp_iterations: int = 30
    max_scale_change: float = 1.25
    threshold: float = 0.5
    mesh_samples: int = 10_000
    seed: int = 0
    neighbours: int = 3
    min_part_area: float = 0.01

    def __post_init__(self) -> None:
        if not self.max_chamfer > 0:
            raise ValueError(
                f"TransferConfig.max_chamfer must be positive, got {self.max_chamfer!r}"
            )
        if not 0 <= self.keep_orientation_margin < 1:
            raise ValueError(
                f"TransferConfig.keep_orientation_margin must be in [0, 1), got {self.keep_orientation_margin!r}"
            )
        if not isinstance(self.icp_iterations, int) or self.icp_iterations < 0:
            raise ValueError(
                f"TransferConfig.icp_iterations must be a non-negative integer, got {self.icp_iterations!r}"
            )
        if not self.max_scale_change >= 1:
            raise ValueError(
                f"TransferConfig.max_scale_change must be >= 1, got {self.max_scale_change!r}"
            )
        if not 0 < self.threshold <= 1:
            raise ValueError(f"TransferConfig.threshold must be in (0, 1], got {self.threshold!r}")
        if not isinstance(self.mesh_samples, int) or self.mesh_samples < 100:
            raise ValueError(
                f"TransferConfig.mesh_samples must be an integer >= 100, got {self.mesh_samples!r}"
            )
        if not isinstance(self.neighbours, int) or self.neighbours < 1:
            raise ValueError(f"TransferConfig.neighbours must be >= 1, got {self.neighbours!r}")
        if not 0 <= self.min_part_area < 0.5:
            raise ValueError(
                f"TransferConfig.min_part_area must be in [0, 0.5), got {self.min_part_area!r}"
            )


@dataclass(frozen=True, eq=False)
class LabelTransfer:
    """Labels moved onto a mesh's faces.

    Attributes:
        face_labels: (f, 18) bool, vocab column order.
        face_scores: (f, 18) float32 mean vote in [0, 1].
        chamfer: chamfer distance after alignment, normalised units.
        transform: (4, 4) similarity taking the cloud's points onto the mesh.
    """

    face_labels: np.ndarray
    face_scores: np.ndarray
    chamfer: float
    transform: np.ndarray


def label_matrix(labels: np.ndarray | Mapping[str, np.ndarray], n: int) -> np.ndarray:
    """(n, 18) float labels from an (n, 18) array or a {file key: (n,)} mapping."""
    if isinstance(labels, Mapping):
        out = np.zeros((n, vocab.NUM_AFFORDANCES))
        for key, values in labels.items():
            column = np.asarray(values, dtype=float).reshape(-1)
            if len(column) != n:
                raise ValueError(f"labels[{key!r}] has {len(column)} values for {n} points")
            out[:, vocab.affordance_index(key)] = column
    else:
        out = np.asarray(labels, dtype=float)
    if out.shape != (n, vocab.NUM_AFFORDANCES):
        raise ValueError(
            f"labels must have shape ({n}, {vocab.NUM_AFFORDANCES}) (points x affordances in vocab order), got {out.shape}"
        )
    if not np.all((out >= 0) & (out <= 1)):
        raise ValueError("labels must be bool, 0/1 or soft values in [0, 1]")
    return out


def transfer_labels(
    points: np.ndarray,
    labels: np.ndarray | Mapping[str, np.ndarray],
    mesh: trimesh.Trimesh,
    config: TransferConfig = TransferConfig(),
) -> LabelTransfer:
    """Move per-point labels onto ``mesh``'s faces after aligning cloud and mesh.

    Args:
        points: (n, 3) cloud, any frame and scale.
        labels: (n, 18) bool or soft labels in vocab order, or a mapping of
            affordance names / AffordanceNet file keys to (n,) arrays.
        mesh: the target surface.
        config: alignment and acceptance settings.

    Returns:
        Per-face labels and scores, the chamfer distance and the alignment.

    Raises:
        ValueError: when the aligned chamfer distance exceeds
            ``config.max_chamfer`` (the cloud is not this mesh), or bad shapes.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 3:
        raise ValueError(f"points must have shape (n, 3) with n >= 3, got {pts.shape}")
    lab = label_matrix(labels, len(pts))
    sample = surface_sample(mesh, config.mesh_samples, config.seed)
    norm_c, norm_m = normaliser(pts), normaliser(sample)
    fit, _ = align(
        apply(norm_c, pts),
        apply(norm_m, sample),
        search_rotations=config.search_rotations,
        icp_iterations=config.icp_iterations,
        max_scale_change=config.max_scale_change,
        keep_orientation_margin=config.keep_orientation_margin,
    )
    to_mesh_n = fit @ norm_c
    moved = apply(to_mesh_n, pts)
    unit_mesh = mesh.copy()
    unit_mesh.apply_transform(norm_m)
    _, dist, tri = trimesh.proximity.closest_point(unit_mesh, moved)
    d2, _ = cKDTree(moved).query(apply(norm_m, sample))
    chamfer = 0.5 * float(dist.mean() + d2.mean())
    if chamfer > config.max_chamfer:
        raise ValueError(
            f"the point cloud and the mesh do not match: chamfer distance {chamfer:.4f} after alignment "
            f"exceeds the threshold {config.max_chamfer} (normalised units); check that the cloud was "
            f"sampled from this mesh, or raise TransferConfig.max_chamfer if the shapes differ only in detail"
        )
    nf = len(mesh.faces)
    sums = np.zeros((nf, vocab.NUM_AFFORDANCES))
    np.add.at(sums, tri, lab)
    votes = np.bincount(tri, minlength=nf)
    scores = np.zeros_like(sums)
    scores[votes > 0] = sums[votes > 0] / votes[votes > 0, None]
    known = fill_across_edges(unit_mesh, scores, votes > 0)
    lonely = np.flatnonzero(~known)
    if len(lonely):
        k = min(config.neighbours, len(pts))
        _, idx = cKDTree(moved).query(unit_mesh.triangles_center[lonely], k=k)
        scores[lonely] = lab[idx.reshape(len(lonely), k)].mean(axis=1)
    transform = np.linalg.inv(norm_m) @ to_mesh_n
    inside = dissolve_small_parts(mesh, scores >= config.threshold, config.min_part_area)
    return LabelTransfer(inside, scores.astype(np.float32), chamfer, transform)


def load_transferred(
    mesh: str | Path | trimesh.Trimesh,
    points: np.ndarray,
    labels: np.ndarray | Mapping[str, np.ndarray],
    *,
    category: str,
    config: TransferConfig = TransferConfig(),
    units: str = "auto",
    scale: float = 1.0,
    up: str = "z",
    coacd: CoacdConfig = DEFAULT_COACD,
    cache_dir: str | Path | None = None,
    collision: str = "coacd",
    material: str | None = None,
) -> LabeledObject:
    """A LabeledObject from a mesh and a labelled cloud of the same shape.

    The mesh is repaired first, labels are transferred onto its faces
    (:func:`transfer_labels`), and each distinct affordance set becomes a part
    (named as in :func:`affsim.importers.sidecar.parts_from_label_matrix`).

    Args:
        mesh: a mesh file or a ``trimesh.Trimesh``.
        points, labels, config: as for :func:`transfer_labels`.
        category, units, scale, up, coacd, cache_dir, collision, material: as
            for :func:`affsim.importers.mesh.load_labeled_mesh`.

    Returns:
        The object; ``params["transfer_chamfer"]`` records the match quality.
    """
    check_args(category, units, up, scale, collision)
    if isinstance(mesh, trimesh.Trimesh):
        vertices, faces, source = np.asarray(mesh.vertices), np.asarray(mesh.faces), "<mesh>"
    else:
        (vertices, faces), source = load_mesh_arrays(mesh), str(mesh)
    fixed = repair_mesh(vertices, faces)
    surface = trimesh.Trimesh(fixed.vertices, fixed.faces, process=False)
    moved = transfer_labels(points, labels, surface, config)
    return build_object(
        fixed.vertices,
        fixed.faces,
        parts_from_label_matrix(moved.face_labels),
        category=category,
        units=units,
        scale=scale,
        up=up,
        coacd=coacd,
        cache_dir=cache_dir,
        collision=collision,
        material=material,
        params={"source": source, "transfer_chamfer": moved.chamfer},
    )
