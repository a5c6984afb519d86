"""Convert between affsim datasets and 3D AffordanceNet / OpenAD pickles.

* :func:`export_split` writes one split of an affsim dataset as a pickle in
  either layout, so tools written for 3D AffordanceNet can read it.
* :func:`import_pickles` turns real 3D AffordanceNet (or OpenAD) pickles into
  an affsim dataset folder, so the same readers, training and evaluation run
  on them.  Those files carry no part annotation: every point gets part 0
  ("object"), so only IRAS (not ROPS) is meaningful on imported data.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from affsim import vocab
from affsim.dataset.affordancenet import AffordanceNetShape, Cloud, read_pickle, write_pickle
from affsim.dataset.build import make_manifest, write_shard
from affsim.dataset.reader import load_manifest
from affsim.dataset.shapes import SOFT_LEVELS
from affsim.dataset.shard import read_shard
from affsim.io import write_json
from affsim.vocab import SPLITS

SHARD_SIZE = 64


def export_split(
    root: str | Path, split: str, path: str | Path, layout: str = "affordancenet"
) -> Path:
    """Write ``split`` of the dataset at ``root`` as a 3D AffordanceNet pickle."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; valid: {', '.join(SPLITS)}")
    manifest = load_manifest(root)
    shapes = []
    for sh in manifest["shards"]:
        if sh["split"] != split:
            continue
        arrays = read_shard(
            Path(root) / sh["path"],
            sha256=sh.get("sha256"),
            category=sh["category"],
            shape_ids=sh["shape_ids"],
        )
        affs = vocab.category_affordances(sh["category"])
        for row, sid in enumerate(arrays["shape_ids"]):
            full = None
            if "full_points" in arrays:
                full = Cloud(
                    arrays["full_points"][row],
                    arrays["full_soft"][row].astype(np.float32) / SOFT_LEVELS,
                )
            partial = {}
            if "partial_points" in arrays:
                for k in range(arrays["partial_points"].shape[1]):
                    partial[f"view_{k}"] = Cloud(
                        arrays["partial_points"][row, k],
                        arrays["partial_soft"][row, k].astype(np.float32) / SOFT_LEVELS,
                    )
            shapes.append(AffordanceNetShape(str(sid), sh["category"], affs, full, partial))
    if not shapes:
        raise ValueError(f"split {split!r} of {root} has no shapes")
    return write_pickle(shapes, path, layout)


def _stack_partial(
    shapes: list[AffordanceNetShape], where: str
) -> tuple[np.ndarray, np.ndarray] | None:
    if not all(s.partial for s in shapes):
        return None
    n_views = min(len(s.partial) for s in shapes)
    pts = np.stack(
        [np.stack([c.coordinate for c in list(s.partial.values())[:n_views]]) for s in shapes]
    )
    lab = np.stack(
        [np.stack([c.labels for c in list(s.partial.values())[:n_views]]) for s in shapes]
    )
    if pts.ndim != 4:
        raise ValueError(f"{where}: partial views must all have the same number of points")
    return pts, lab


def import_pickles(pickles: Mapping[str, str | Path], out: str | Path) -> dict:
    """Convert 3D AffordanceNet/OpenAD pickles (one per split) into a dataset folder.

    Args:
        pickles: split name -> pickle path (e.g. {"train": ..., "test": ...}).
        out: the dataset folder to write.

    Returns:
        The manifest.
    """
    out = Path(out)
    summaries, views = [], set()
    for split, path in pickles.items():
        if split not in SPLITS:
            raise ValueError(f"unknown split {split!r}; valid: {', '.join(SPLITS)}")
        by_cat: dict[str, list[AffordanceNetShape]] = {}
        for s in read_pickle(path):
            by_cat.setdefault(s.category, []).append(s)
        for cat, shapes in sorted(by_cat.items()):
            for c, start in enumerate(range(0, len(shapes), SHARD_SIZE)):
                chunk = shapes[start : start + SHARD_SIZE]
                arrays: dict[str, np.ndarray] = {
                    "category": np.array(cat),
                    "shape_ids": np.array([s.shape_id for s in chunk]),
                    "object_seeds": np.full(len(chunk), -1, dtype=np.int64),
                    "part_names": np.array(["object"] * len(chunk)),
                    "part_affordances": np.array([",".join(sorted(s.affordances)) for s in chunk]),
                }
                if all(s.full is not None for s in chunk):
                    soft = np.stack([s.full.labels for s in chunk])
                    arrays["full_points"] = np.stack([s.full.coordinate for s in chunk]).astype(
                        np.float32
                    )
                    arrays["full_labels"] = soft >= 0.5
                    arrays["full_soft"] = np.round(np.clip(soft, 0, 1) * SOFT_LEVELS).astype(
                        np.uint8
                    )
                    arrays["full_part_ids"] = np.zeros(soft.shape[:2], dtype=np.int8)
                    views.add("full")
                partial = _stack_partial(chunk, str(path))
                if partial is not None:
                    pts, soft = partial
                    arrays["partial_points"] = pts.astype(np.float32)
                    arrays["partial_labels"] = soft >= 0.5
                    arrays["partial_soft"] = np.round(np.clip(soft, 0, 1) * SOFT_LEVELS).astype(
                        np.uint8
                    )
                    arrays["partial_part_ids"] = np.zeros(soft.shape[:3], dtype=np.int8)
                    arrays["view_dirs"] = np.zeros((len(chunk), pts.shape[1], 3), dtype=np.float32)
                    views.add("partial")
                rel = f"shards/{split}/{cat}_{c:03d}.npz"
                digest = write_shard(out / rel, arrays)
                summaries.append(
                    {
                        "path": rel,
                        "split": split,
                        "category": cat,
                        "shape_ids": [s.shape_id for s in chunk],
                        "sha256": digest,
                    }
                )
    identity = {"imported_from": {k: str(v) for k, v in pickles.items()}}
    manifest = make_manifest(identity, None, sorted(views), summaries, "3d-affordancenet")
    write_json(out / "manifest.json", manifest)
    return manifest
