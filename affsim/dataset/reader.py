"""Pure-numpy readers of an affsim dataset: IRAS and ROPS items.

``IrasDataset`` yields one item per (shape, view, affordance of its
category): the points, the mask of the asked affordance and a question.
``RopsDataset`` yields one item per (shape, view, part): the part's mask and a
referring expression.  During training a question is drawn at random per item
and epoch (call ``set_epoch``); for evaluation (``rng_seed=None``) each item
has one fixed question.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

import numpy as np

from affsim import instructions, vocab
from affsim.dataset.shard import read_shard
from affsim.io import read_json_object
from affsim.vocab import SPLITS

MIN_REGION_POINTS = 10  # a view that shows fewer points of a region has no item for it


@dataclass(frozen=True, eq=False)
class IrasItem:
    """One instruction-reasoning affordance segmentation sample.

    Attributes:
        points: (N, 3) float32, object frame.
        mask: (N,) bool region of ``affordance``.
        soft: (N,) float32 soft label of ``affordance`` in [0, 1].
        labels: (N, 18) bool every affordance of every point (vocab order), for
            closed-set baselines that learn all labels at once.
        question: the instruction.
        answer: "Sure, it is <AFF>."
        category, affordance, shape_id: what was asked of which shape.
        view: "full" or "partial-k".
    """

    points: np.ndarray
    mask: np.ndarray
    soft: np.ndarray
    labels: np.ndarray
    question: str
    answer: str
    category: str
    affordance: str
    shape_id: str
    view: str


@dataclass(frozen=True, eq=False)
class RopsItem:
    """One referring-object-part segmentation sample.

    Attributes:
        points: (N, 3) float32.
        mask: (N,) bool points of the part.
        expression: a referring expression ("the handle of the mug").
        category, part, shape_id, view: what was referred to.
        labels: (N, 18) bool every affordance of every point (vocab order), the
            dense target of a backbone's auxiliary head; None if not read.
    """

    points: np.ndarray
    mask: np.ndarray
    expression: str
    category: str
    part: str
    shape_id: str
    view: str
    labels: np.ndarray | None = None


SHARD_CACHE_BYTES = 2 << 30
"""Decoded shards kept in memory per dataset.  Training draws items in random
order, so a cache smaller than the split reloads a shard for almost every item
(64 ms each, about 0.5 s of a batch of 8): a whole 60-shapes-per-category split
(~0.5 GB decoded) fits."""


class _ShardCache:
    """Keeps the most recently used shards in memory, up to ``max_bytes``.

    A shard is checked when loaded (:func:`affsim.dataset.shard.read_shard`):
    its manifest checksum if recorded, its category and shapes, array lengths
    and finite points; a bad one raises a ShardError naming the file.
    """

    def __init__(
        self, root: Path, entries: list[dict] | None = None, max_bytes: int = SHARD_CACHE_BYTES
    ) -> None:
        self.root, self.max_bytes = root, max_bytes
        self._entries = {sh["path"]: sh for sh in entries or []}
        self._data: OrderedDict[str, dict[str, np.ndarray]] = OrderedDict()
        self._bytes = 0

    def get(self, relpath: str) -> dict[str, np.ndarray]:
        if relpath in self._data:
            self._data.move_to_end(relpath)
            return self._data[relpath]
        entry = self._entries.get(relpath, {})
        arrays = read_shard(
            self.root / relpath,
            sha256=entry.get("sha256"),
            category=entry.get("category"),
            shape_ids=entry.get("shape_ids"),
        )
        self._data[relpath] = arrays
        self._bytes += sum(a.nbytes for a in arrays.values())
        while self._bytes > self.max_bytes and len(self._data) > 1:
            _, old = self._data.popitem(last=False)
            self._bytes -= sum(a.nbytes for a in old.values())
        return arrays


def load_manifest(root: str | Path) -> dict:
    """The manifest of a built dataset, with a clear error if it is missing."""
    path = Path(root) / "manifest.json"
    if not path.exists():
        raise FileNotFoundError(
            f"{path} not found: build the dataset first (affsim dataset build --out {root}) "
            "or finish an interrupted build by running the same command again"
        )
    damaged = "it is damaged or was not written by affsim; rebuild the dataset"
    manifest = read_json_object(path, damaged)
    if manifest.get("format") != "affsim-dataset-v1":
        raise ValueError(
            f"{path} is not an affsim dataset manifest (format {manifest.get('format')!r})"
        )
    _check_manifest_fields(manifest, path, damaged)
    return manifest


def _check_manifest_fields(manifest: dict, path: Path, damaged: str) -> None:
    """The fields the readers use, with their types; shard paths stay inside the folder."""
    views = manifest.get("views")
    if not isinstance(views, list) or not all(isinstance(v, str) for v in views):
        raise ValueError(f"{path}: 'views' must be a list of view names, got {views!r}: {damaged}")
    shards = manifest.get("shards")
    if not isinstance(shards, list):
        raise ValueError(f"{path}: 'shards' must be a list, got {shards!r}: {damaged}")
    for i, sh in enumerate(shards):
        if not isinstance(sh, dict):
            raise ValueError(f"{path}: shard {i} must be an object, got {sh!r}: {damaged}")
        for key in ("path", "split", "category"):
            if not isinstance(sh.get(key), str):
                raise ValueError(
                    f"{path}: shard {i} lacks a string {key!r} (got {sh.get(key)!r}): {damaged}"
                )
        rel = PurePosixPath(sh["path"])
        if rel.is_absolute() or ".." in rel.parts:
            raise ValueError(
                f"{path}: shard {i} path {sh['path']!r} must stay inside the dataset folder: {damaged}"
            )


def _views_of(arrays: dict[str, np.ndarray], views: tuple[str, ...]) -> list[int]:
    out = []
    if "full" in views and "full_points" in arrays:
        out.append(-1)
    if "partial" in views and "partial_points" in arrays:
        out += list(range(arrays["partial_points"].shape[1]))
    return out


def _view_arrays(
    arrays: dict[str, np.ndarray], row: int, view: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    if view < 0:
        return (
            arrays["full_points"][row],
            arrays["full_labels"][row],
            arrays["full_soft"][row],
            arrays["full_part_ids"][row],
        )
    return (
        arrays["partial_points"][row, view],
        arrays["partial_labels"][row, view],
        arrays["partial_soft"][row, view],
        arrays["partial_part_ids"][row, view],
    )


def _view_name(view: int) -> str:
    return "full" if view < 0 else f"partial-{view}"


class _Base:
    def __init__(
        self,
        root: str | Path,
        split: str,
        views: tuple[str, ...],
        categories: tuple[str, ...] | None,
        rng_seed: int | None,
    ) -> None:
        if split not in SPLITS:
            raise ValueError(f"unknown split {split!r}; valid: {', '.join(SPLITS)}")
        self.root = Path(root)
        self.manifest = load_manifest(root)
        missing = [v for v in views if v not in self.manifest["views"]]
        if missing:
            raise ValueError(
                f"dataset {root} has views {self.manifest['views']}, not {missing}; rebuild with --views"
            )
        self.split, self.views = split, tuple(views)
        self.categories = (
            tuple(vocab.canonical_category(c) for c in categories) if categories else None
        )
        self.rng_seed = rng_seed
        self.epoch = 0
        self._cache = _ShardCache(self.root, self.manifest["shards"])
        self._index: list[tuple] = []

    def _shards(self):
        for sh in self.manifest["shards"]:
            if sh["split"] == self.split and (
                self.categories is None or sh["category"] in self.categories
            ):
                yield sh

    def set_epoch(self, epoch: int) -> None:
        """Change the random question drawn for each item (training only)."""
        self.epoch = int(epoch)

    def _rng(self, i: int) -> np.random.Generator | None:
        if self.rng_seed is None:
            return None
        return np.random.default_rng([self.rng_seed, self.epoch, i])

    def __len__(self) -> int:
        return len(self._index)

    def cloud_groups(self) -> list[tuple[int, ...]]:
        """Item indices grouped by the cloud they share (one shape's view), in order."""
        groups: dict[tuple, list[int]] = {}
        for i, entry in enumerate(self._index):
            groups.setdefault(entry[:3], []).append(i)
        return [tuple(g) for g in groups.values()]


class IrasDataset(_Base):
    """IRAS items of one split.

    Args:
        root: dataset folder.
        split: "train", "val" or "test" (shapes).
        views: which views to include ("full", "partial").
        instruction_split: "train", "closed", "paraphrase" or "open"; by
            default "train" for the train split and "closed" otherwise.
        style: "reasoning", "template" or "both".
        categories: restrict to these categories.
        rng_seed: draw a random question per item and epoch; ``None`` fixes one.
    """

    def __init__(
        self,
        root: str | Path,
        split: str = "train",
        *,
        views: tuple[str, ...] = ("full",),
        instruction_split: str | None = None,
        style: str = "both",
        categories: tuple[str, ...] | None = None,
        rng_seed: int | None = None,
    ) -> None:
        super().__init__(root, split, views, categories, rng_seed)
        self.instruction_split = instruction_split or ("train" if split == "train" else "closed")
        self.style = style
        for sh in self._shards():
            arrays = self._cache.get(sh["path"])
            cat = sh["category"]
            affs = vocab.category_affordances(cat)
            for row in range(len(arrays["shape_ids"])):
                for view in _views_of(arrays, self.views):
                    labels = _view_arrays(arrays, row, view)[1]
                    for a in affs:
                        if labels[:, vocab.AFFORDANCE_INDEX[a]].sum() >= MIN_REGION_POINTS:
                            self._index.append((sh["path"], row, view, cat, a))
        # validate the instruction settings once, up front
        if self._index:
            instructions.instructions(
                self._index[0][3], self._index[0][4], self.instruction_split, self.style
            )

    def __getitem__(self, i: int) -> IrasItem:
        path, row, view, cat, aff = self._index[i]
        arrays = self._cache.get(path)
        points, labels, soft, _ = _view_arrays(arrays, row, view)
        col = vocab.AFFORDANCE_INDEX[aff]
        pool = instructions.instructions(cat, aff, self.instruction_split, self.style)
        return IrasItem(
            points=points,
            mask=labels[:, col].copy(),
            soft=soft[:, col].astype(np.float32) / 255.0,
            labels=labels,
            question=instructions.choose(pool, self._rng(i), index=i),
            answer=instructions.ANSWER,
            category=cat,
            affordance=aff,
            shape_id=str(arrays["shape_ids"][row]),
            view=_view_name(view),
        )


class RopsDataset(_Base):
    """ROPS items of one split: one per (shape, view, visible part)."""

    def __init__(
        self,
        root: str | Path,
        split: str = "train",
        *,
        views: tuple[str, ...] = ("full",),
        categories: tuple[str, ...] | None = None,
        rng_seed: int | None = None,
    ) -> None:
        super().__init__(root, split, views, categories, rng_seed)
        for sh in self._shards():
            arrays = self._cache.get(sh["path"])
            for row in range(len(arrays["shape_ids"])):
                names = str(arrays["part_names"][row]).split("|")
                for view in _views_of(arrays, self.views):
                    pids = _view_arrays(arrays, row, view)[3]
                    counts = np.bincount(pids.astype(np.int64), minlength=len(names))
                    # The numbered parts of one kind (a cabinet's door_0, door_1) are
                    # one referring target: "the door of the cabinet", all its doors.
                    kinds: dict[str, list[int]] = {}
                    for pid, name in enumerate(names):
                        kinds.setdefault(instructions.part_kind(name), []).append(pid)
                    for kind, members in kinds.items():
                        if counts[members].sum() >= MIN_REGION_POINTS:
                            self._index.append((sh["path"], row, view, sh["category"], tuple(members), kind))

    def __getitem__(self, i: int) -> RopsItem:
        path, row, view, cat, members, name = self._index[i]
        arrays = self._cache.get(path)
        points, labels, _, pids = _view_arrays(arrays, row, view)
        pool = instructions.part_expressions(cat, name)
        return RopsItem(
            points=points,
            mask=np.isin(pids, members),
            expression=instructions.choose(pool, self._rng(i), index=i),
            category=cat,
            part=name,
            shape_id=str(arrays["shape_ids"][row]),
            view=_view_name(view),
            labels=labels,
        )
