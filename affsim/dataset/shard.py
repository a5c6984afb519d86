"""Dataset shard files: written atomically with a checksum, verified when read.

A shard is a compressed npz (``np.savez_compressed``, byte-identical for the
same arrays).  Its sha256 goes into the manifest's shard entry; reading checks
it, then the content: every array present for the shard's views, the same
number of shapes in each, points and labels of the same length, finite points
and the shard's ``category`` entry.  Every error is a :class:`ShardError`
that names the file.
"""

from __future__ import annotations

import hashlib
import io
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from affsim import vocab
from affsim.io import atomic_path

_CHUNK = 1 << 20
_VIEW_FIELDS = {
    "full": ("full_points", "full_labels", "full_soft", "full_part_ids"),
    "partial": ("partial_points", "partial_labels", "partial_soft", "partial_part_ids"),
}


class ShardError(ValueError):
    """A shard file that is missing, unreadable, altered or inconsistent."""


def file_sha256(path: str | Path) -> str:
    """sha256 hex digest of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(_CHUNK):
            h.update(chunk)
    return h.hexdigest()


def encode_shard(arrays: dict[str, np.ndarray]) -> bytes:
    """One shard's arrays as the bytes of a compressed npz (what a remote worker returns)."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def write_shard_bytes(path: str | Path, data: bytes) -> str:
    """Write an encoded shard atomically; return its sha256."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return hashlib.sha256(data).hexdigest()


def write_shard(path: str | Path, arrays: dict[str, np.ndarray]) -> str:
    """Write one shard's arrays as a compressed npz, atomically; return its sha256.

    The bytes are those of :func:`encode_shard` (an npz written to a file or to
    memory is the same), so a shard built remotely equals one built here."""
    return write_shard_bytes(path, encode_shard(arrays))


def read_shard(
    path: str | Path,
    *,
    sha256: str | None = None,
    category: str | None = None,
    shape_ids: Sequence[str] | None = None,
) -> dict[str, np.ndarray]:
    """Every array of the shard at ``path``, checked.

    Args:
        path: the shard file.
        sha256: its expected checksum (from the manifest); ``None`` skips it.
        category: the category the shard must hold.
        shape_ids: the shapes it must hold, in order.

    Raises:
        ShardError: naming ``path`` and what is wrong with it.
    """
    path = Path(path)
    if not path.is_file():
        raise ShardError(f"dataset shard {path} is missing")
    if sha256 is not None and (got := file_sha256(path)) != sha256:
        raise ShardError(
            f"dataset shard {path} does not match its manifest checksum (sha256 {got[:16]}..., "
            f"expected {sha256[:16]}...): the file was altered or truncated; rebuild the dataset "
            "(rerun the same affsim dataset build, which rebuilds bad shards)"
        )
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as err:
        raise ShardError(
            f"dataset shard {path} is unreadable ({type(err).__name__}: {err}); "
            "rebuild it (rerun the same affsim dataset build)"
        ) from None
    check_shard(arrays, path, category=category, shape_ids=shape_ids)
    return arrays


def check_shard(
    arrays: dict[str, np.ndarray],
    path: str | Path,
    *,
    category: str | None = None,
    shape_ids: Sequence[str] | None = None,
) -> None:
    """Check a shard's content (see the module docstring); raise :class:`ShardError`."""

    def bad(what: str) -> ShardError:
        return ShardError(f"dataset shard {path} is inconsistent: {what}")

    for key in ("shape_ids", "part_names"):
        if key not in arrays:
            raise bad(f"no {key!r} array")
    if category is not None and "category" in arrays and str(arrays["category"]) != category:
        raise bad(f"it holds {str(arrays['category'])!r} shapes, the manifest says {category!r}")
    ids = arrays["shape_ids"]
    if ids.ndim != 1 or len(ids) == 0:
        raise bad(f"shape_ids has shape {ids.shape}, expected (n,) with n >= 1")
    n = len(ids)
    if shape_ids is not None and [str(s) for s in ids] != [str(s) for s in shape_ids]:
        raise bad(
            f"it holds shapes {[str(s) for s in ids][:4]}..., expected {list(shape_ids)[:4]}..."
        )
    if len(arrays["part_names"]) != n:
        raise bad(f"{len(arrays['part_names'])} part_names for {n} shapes")
    views = [v for v, fields in _VIEW_FIELDS.items() if fields[0] in arrays]
    if not views:
        raise bad("no full_points or partial_points")
    n_aff = len(vocab.AFFORDANCES)
    for view in views:
        points, labels, soft, pids = (arrays.get(k) for k in _VIEW_FIELDS[view])
        for key, arr in zip(_VIEW_FIELDS[view], (points, labels, soft, pids), strict=True):
            if arr is None:
                raise bad(f"{key} is missing")
        lead = 2 if view == "full" else 3  # (n, N) or (n, views, N)
        if points.ndim != lead + 1 or points.shape[0] != n or points.shape[-1] != 3:
            raise bad(f"{view}_points has shape {points.shape} for {n} shapes")
        cloud = points.shape[:lead]
        for key, arr, tail in (
            (f"{view}_labels", labels, (n_aff,)),
            (f"{view}_soft", soft, (n_aff,)),
            (f"{view}_part_ids", pids, ()),
        ):
            if arr.shape != cloud + tail:
                raise bad(
                    f"{key} has shape {arr.shape} but {view}_points has {points.shape} "
                    f"(expected {cloud + tail})"
                )
        if not np.issubdtype(points.dtype, np.floating) or not np.isfinite(points).all():
            raise bad(f"{view}_points holds non-finite (NaN or inf) or non-float values")
    if "partial" in views:
        dirs = arrays.get("view_dirs")
        want = (*arrays["partial_points"].shape[:2], 3)
        if dirs is None or dirs.shape != want:
            raise bad(
                f"view_dirs has shape {None if dirs is None else dirs.shape}, expected {want}"
            )
