"""Informed reference predictors: "whole object" and a nearest-shape category prior.

A :class:`~affsim.envs.predictor.Predictor` sees only a cloud and a question.  These
references are *told* the ground-truth category and the asked affordance of
each query, which is what makes them strong: a model that reads the question
must beat a lookup of "what this affordance looks like on training shapes of
this category".  They answer through their own interface::

    predict_item(points (N, 3), category, affordance) -> (N,) float32 in [0, 1]
    predict_items(points (B, N, 3), categories, affordances) -> (B, N) float32

and :func:`affsim.model.evaluation.predict_items` hands them ``item.category`` and
``item.affordance`` (every other predictor gets ``item.question``).

* :class:`WholeObject`: every point scores 1 (the recall-1 reference; it needs
  neither category nor affordance).
* :class:`CategoryPrior`: the query cloud is rotated to z up (``up_axis``) and
  normalised as the models normalise their input (centred on the bounding-box
  centre, scaled into the unit sphere: :func:`normalize_points`).  Among the
  training clouds of the same category (every view -- full and partial -- of
  every shape of the ``train`` split of an affsim dataset, normalised the same
  way) it picks the ``k`` nearest by the symmetric Chamfer distance (the mean
  nearest-neighbour distance from the query to the training cloud plus the
  mean from the training cloud to the query, both on ``match_points`` evenly
  spaced points of each cloud), carries each one's labels of the asked
  affordance to every query point from its nearest neighbour (scipy cKDTree)
  and averages the ``k`` carried masks (``k = 1``, the default, carries the
  nearest shape's labels as 0/1 scores).

Pure numpy and scipy; no torch.  Deterministic: the same query gives the same
scores (ties between equally near training clouds go to dataset order).
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from affsim import vocab
from affsim.dataset.build import VIEWS
from affsim.dataset.frames import check_up_axis, to_z_up
from affsim.dataset.reader import load_manifest
from affsim.dataset.shard import read_shard
from affsim.vocab import SPLITS

MATCH_POINTS = 256  # points per cloud in the Chamfer match (the carry uses every point)


def normalize_points(points: np.ndarray) -> np.ndarray:
    """Centre each cloud on its bounding-box centre and scale it into the unit sphere.

    The numpy twin of :func:`affsim.model.data.normalize_points` (the models' input
    normalisation).

    Args:
        points: (..., N, 3) float.

    Returns:
        (..., N, 3) float32.
    """
    p = np.asarray(points, dtype=np.float32)
    if p.ndim < 2 or p.shape[-1] != 3:
        raise ValueError(f"points must be (..., N, 3), got shape {p.shape}")
    centre = (p.max(axis=-2, keepdims=True) + p.min(axis=-2, keepdims=True)) / 2
    centred = p - centre
    radius = np.maximum(np.linalg.norm(centred, axis=-1).max(axis=-1), 1e-9)
    return (centred / radius[..., None, None]).astype(np.float32)


def match_subset(n: int, m: int = MATCH_POINTS) -> np.ndarray:
    """Indices of ``min(n, m)`` evenly spaced points of an ``n``-point cloud."""
    if n <= m:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, m).round().astype(np.int64))


def chamfer(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric Chamfer distance of two clouds: mean NN distance a->b plus b->a.

    Args:
        a: (N, 3); b: (M, 3).
    """
    da = cKDTree(b).query(a)[0]
    db = cKDTree(a).query(b)[0]
    return float(da.mean() + db.mean())


def _check_points(points: object, ndim: int) -> np.ndarray:
    p = np.asarray(points, dtype=np.float32)
    want = "(N, 3)" if ndim == 2 else "(B, N, 3)"
    if p.ndim != ndim or p.shape[-1] != 3 or p.shape[-2] == 0:
        raise ValueError(f"points must be {want} with N > 0, got shape {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError("points contain NaN or inf: drop those points first")
    return p


def _check_batch(points: object, categories: Sequence[str], affordances: Sequence[str]):
    p = _check_points(points, 3)
    if len(categories) != len(p) or len(affordances) != len(p):
        raise ValueError(
            f"{len(p)} clouds but {len(categories)} categories and {len(affordances)} affordances"
        )
    return p


class WholeObject:
    """Every point scores 1: the reference a mask must beat to be a region at all.

    It answers both interfaces (``predict``/``predict_batch`` and the informed
    ``predict_item``/``predict_items``); it uses neither question nor labels.
    """

    name = "whole-object"

    def __repr__(self) -> str:
        return "WholeObject()"

    def predict(self, points: np.ndarray, instruction: str = "") -> np.ndarray:
        """(N, 3) -> (N,) ones."""
        return np.ones(_check_points(points, 2).shape[0], dtype=np.float32)

    def predict_batch(self, points: np.ndarray, instructions: Sequence[str]) -> np.ndarray:
        """(B, N, 3) -> (B, N) ones."""
        p = _check_points(points, 3)
        if len(instructions) != len(p):
            raise ValueError(f"{len(p)} clouds but {len(instructions)} instructions")
        return np.ones(p.shape[:2], dtype=np.float32)

    def predict_item(self, points: np.ndarray, category: str, affordance: str) -> np.ndarray:
        """(N, 3) -> (N,) ones (category and affordance are checked, then ignored).

        Any plain category name is accepted: every point is the answer for an
        imported object of a new category too.
        """
        vocab.object_category(category)
        vocab.canonical_affordance(affordance, allow_synonyms=False)
        return self.predict(points)

    def predict_items(
        self, points: np.ndarray, categories: Sequence[str], affordances: Sequence[str]
    ) -> np.ndarray:
        """(B, N, 3) -> (B, N) ones."""
        p = _check_batch(points, categories, affordances)
        return np.stack(
            [self.predict_item(x, c, a) for x, c, a in zip(p, categories, affordances, strict=True)]
        )


@dataclass(eq=False)
class _Library:
    """The normalised training clouds of one category."""

    points: list[np.ndarray]  # (N_j, 3) float32, normalised
    labels: list[np.ndarray]  # (N_j, 18) bool
    names: list[str]  # "shape_id/view"
    match_trees: list[cKDTree] = field(default_factory=list)
    match_points: np.ndarray | None = None  # (sum m_j, 3) stacked subsets
    match_owner: np.ndarray | None = None  # (sum m_j,) cloud index of each subset point
    trees: dict[int, cKDTree] = field(default_factory=dict)  # full-resolution, lazily


class CategoryPrior:
    """Labels of the nearest training clouds of the same category (see the module docstring).

    Args:
        data: an affsim dataset folder (``affsim dataset build``); its
            ``split`` shapes are the training shapes.
        split: which shape split to carry labels from ("train").
        views: which views of each training shape to match against.
        k: how many nearest training clouds to average (1: the nearest one's labels).
        match_points: points per cloud in the Chamfer match.
        up_axis: the query clouds' up axis ("z", "y" for 3D AffordanceNet, "x").
        cache_size: query clouds whose match is remembered (every affordance of
            one cloud reuses its match).

    Raises:
        FileNotFoundError: ``data`` is not a built dataset.
        ValueError: bad arguments.
    """

    def __init__(
        self,
        data: str | Path,
        *,
        split: str = "train",
        views: tuple[str, ...] = VIEWS,
        k: int = 1,
        match_points: int = MATCH_POINTS,
        up_axis: str = "z",
        cache_size: int = 64,
    ) -> None:
        if split not in SPLITS:
            raise ValueError(f"unknown split {split!r}; valid: {', '.join(SPLITS)}")
        views = (views,) if isinstance(views, str) else tuple(views)
        if not views or any(v not in VIEWS for v in views):
            raise ValueError(f"views must be a non-empty subset of {VIEWS}, got {views!r}")
        for name, value in (("k", k), ("match_points", match_points), ("cache_size", cache_size)):
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        self.data = Path(data)
        self.manifest = load_manifest(self.data)
        self.split, self.views, self.k = split, views, k
        self.match_points, self.up_axis = match_points, check_up_axis(up_axis)
        self.cache_size = cache_size
        self._libraries: dict[str, _Library] = {}
        self._matches: OrderedDict[tuple[str, bytes], list[tuple[int, np.ndarray]]] = OrderedDict()

    def __repr__(self) -> str:
        return f"CategoryPrior({str(self.data)!r}, split={self.split!r}, k={self.k})"

    @property
    def name(self) -> str:
        return f"category-prior:{self.data.name}:k{self.k}"

    def with_up_axis(self, up_axis: str) -> CategoryPrior:
        """The same prior (its loaded training clouds shared) for queries with another up axis."""
        other = CategoryPrior(
            self.data,
            split=self.split,
            views=self.views,
            k=self.k,
            match_points=self.match_points,
            up_axis=up_axis,
            cache_size=self.cache_size,
        )
        other._libraries = self._libraries  # z-up training clouds: the same for any query frame
        return other

    @property
    def categories(self) -> tuple[str, ...]:
        """The categories with shapes in the prior's split."""
        return tuple(
            sorted({sh["category"] for sh in self.manifest["shards"] if sh["split"] == self.split})
        )

    def _library(self, category: str) -> _Library:
        if category in self._libraries:
            return self._libraries[category]
        shards = [
            sh
            for sh in self.manifest["shards"]
            if sh["split"] == self.split and sh["category"] == category
        ]
        if not shards:
            raise ValueError(
                f"the prior's dataset {self.data} has no {self.split!r} shapes of {category}; it "
                f"has: {', '.join(self.categories) or 'none'}.  Build one that does "
                f"(affsim dataset build --categories {category} ...) and pass it"
            )
        points, labels, names = [], [], []
        for sh in shards:
            # checked: the manifest's checksum (when recorded), category, lengths, finite points
            arrays = read_shard(self.data / sh["path"], sha256=sh.get("sha256"), category=category)
            for row, sid in enumerate(arrays["shape_ids"]):
                if "full" in self.views and "full_points" in arrays:
                    points.append(arrays["full_points"][row])
                    labels.append(arrays["full_labels"][row].astype(bool))
                    names.append(f"{sid}/full")
                if "partial" in self.views and "partial_points" in arrays:
                    for v in range(arrays["partial_points"].shape[1]):
                        points.append(arrays["partial_points"][row, v])
                        labels.append(arrays["partial_labels"][row, v].astype(bool))
                        names.append(f"{sid}/partial-{v}")
        if not points:
            raise ValueError(f"{self.data}: no {self.views} views of {category} shapes")
        points = [normalize_points(p) for p in points]
        subsets = [p[match_subset(len(p), self.match_points)] for p in points]
        lib = _Library(points, labels, names)
        lib.match_trees = [cKDTree(s) for s in subsets]
        lib.match_points = np.concatenate(subsets)
        lib.match_owner = np.concatenate([np.full(len(s), j) for j, s in enumerate(subsets)])
        self._libraries[category] = lib
        return lib

    def nearest(self, points: np.ndarray, category: str) -> list[tuple[str, float]]:
        """The ``k`` nearest training clouds of a query: (``shape_id/view``, Chamfer distance)."""
        cat = vocab.canonical_category(category)
        q = normalize_points(to_z_up(_check_points(points, 2), self.up_axis))
        lib = self._library(cat)
        dist = self._distances(q, lib)
        order = np.argsort(dist, kind="stable")[: self.k]
        return [(lib.names[j], float(dist[j])) for j in order]

    def _distances(self, q: np.ndarray, lib: _Library) -> np.ndarray:
        sub = q[match_subset(len(q), self.match_points)]
        to_lib = np.array([t.query(sub)[0].mean() for t in lib.match_trees])
        back = cKDTree(sub).query(lib.match_points)[0]
        from_lib = np.bincount(lib.match_owner, weights=back) / np.bincount(lib.match_owner)
        return to_lib + from_lib

    def _match(self, points: np.ndarray, category: str) -> list[tuple[int, np.ndarray]]:
        """For each of the k nearest clouds: its index and each query point's nearest point."""
        q = normalize_points(to_z_up(points, self.up_axis))
        key = (category, hashlib.blake2b(q.tobytes(), digest_size=16).digest())
        if key in self._matches:
            self._matches.move_to_end(key)
            return self._matches[key]
        lib = self._library(category)
        order = np.argsort(self._distances(q, lib), kind="stable")[: self.k]
        out = []
        for j in order.tolist():
            if j not in lib.trees:
                lib.trees[j] = cKDTree(lib.points[j])
            out.append((j, lib.trees[j].query(q)[1]))
        self._matches[key] = out
        if len(self._matches) > self.cache_size:
            self._matches.popitem(last=False)
        return out

    def predict_item(self, points: np.ndarray, category: str, affordance: str) -> np.ndarray:
        """Scores of one cloud for the asked affordance of its (known) category.

        Args:
            points: (N, 3) float, any frame with the prior's up axis.
            category: the cloud's category (canonical name).
            affordance: the asked affordance (canonical name or file key).

        Returns:
            (N,) float32 in [0, 1]: the share of the k nearest training clouds
            whose nearest point to each query point has the affordance.
        """
        p = _check_points(points, 2)
        cat = vocab.canonical_category(category)
        col = vocab.affordance_index(affordance)
        lib = self._library(cat)
        carried = [lib.labels[j][nn, col] for j, nn in self._match(p, cat)]
        return np.mean(carried, axis=0).astype(np.float32)

    def predict_items(
        self, points: np.ndarray, categories: Sequence[str], affordances: Sequence[str]
    ) -> np.ndarray:
        """(B, N, 3) clouds with their categories and asked affordances -> (B, N) scores."""
        p = _check_batch(points, categories, affordances)
        return np.stack(
            [self.predict_item(x, c, a) for x, c, a in zip(p, categories, affordances, strict=True)]
        )
