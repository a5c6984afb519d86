"""The "dataset folders" group: missing, corrupted and edited dataset folders
(manifest, shards) given to ``IrasDataset``, and a build resumed over a
corrupted shard."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np

from affsim.benchmarks.bad_inputs.base import Case, add_case, case, must_raise
from affsim.benchmarks.bad_inputs.fixtures import copy_fixture, fixture_build


def add_cases() -> None:
    """Add the dataset folders cases to ``CASES``."""

    def read_all(root: Path) -> int:
        from affsim.dataset.reader import IrasDataset

        n = 0
        for split in ("train", "val", "test"):
            ds = IrasDataset(root, split)
            for i in range(len(ds)):
                ds[i]
                n += 1
        return n

    def shard(root: Path) -> Path:
        return sorted((root / "shards").rglob("*.npz"))[0]

    def edit_manifest(root: Path, change: Callable[[dict], None]) -> None:
        m = json.loads((root / "manifest.json").read_text())
        change(m)
        (root / "manifest.json").write_text(json.dumps(m))

    def nan_shard(root: Path) -> None:
        p = shard(root)
        with np.load(p) as z:
            arrays = {k: z[k] for k in z.files}
        k = next(k for k, v in arrays.items() if v.dtype.kind == "f" and v.ndim >= 2)
        arrays[k] = arrays[k].copy()
        arrays[k].flat[0] = np.nan
        np.savez(p, **arrays)

    edits: list[tuple[str, Callable[[Path], None], str]] = [
        ("folder missing", lambda r: shutil.rmtree(r), "dataset"),
        ("folder empty", lambda r: [shutil.rmtree(r), r.mkdir()], "manifest"),
        ("manifest not JSON", lambda r: (r / "manifest.json").write_text("{"), "manifest"),
        ("manifest a list", lambda r: (r / "manifest.json").write_text("[]"), "manifest"),
        (
            "manifest without shards",
            lambda r: edit_manifest(r, lambda m: m.pop("shards")),
            "manifest|shards",
        ),
        ("shard missing", lambda r: shard(r).unlink(), "npz|shard"),
        (
            "shard truncated",
            lambda r: shard(r).write_bytes(shard(r).read_bytes()[:300]),
            "npz|shard",
        ),
        ("shard one byte flipped", lambda r: _flip_byte(shard(r)), "npz|shard|sha256|checksum"),
        (
            "shard with NaN points (checksum updated)",
            lambda r: [nan_shard(r), _rehash(r)],
            "finite|NaN",
        ),
        (
            "shard path escapes the folder",
            lambda r: edit_manifest(r, lambda m: m["shards"][0].update(path="../../etc/passwd")),
            "path|shard|outside",
        ),
    ]
    for label, edit, match in edits:

        def fn(work: Path, edit=edit):
            root = copy_fixture(work, "dataset")
            edit(root)
            return must_raise(lambda: read_all(root))

        add_case(Case(f"dataset: {label}", "dataset folders", fn, match))

    @case("dataset folders", "dataset: partial views asked, only full built", "partial|views")
    def _(work):
        from affsim.dataset.reader import IrasDataset

        root = copy_fixture(work, "dataset")
        edit_manifest(root, lambda m: m.update(views=["full"]))
        return must_raise(lambda: IrasDataset(root, "train", views=("full", "partial"))[0])

    @case("dataset folders", "dataset: resume a build over a corrupted shard")
    def _(work):
        root = copy_fixture(work, "dataset")
        p = shard(root)
        before = p.read_bytes()
        p.write_bytes(before[:300])
        from affsim.dataset.build import BuildConfig, build

        build(BuildConfig(**fixture_build(root)), progress=False)
        return p.read_bytes() == before, "the truncated shard was rebuilt to the same bytes"

    @case("dataset folders", "dataset: valid (control)")
    def _(work):
        n = read_all(copy_fixture(work, "dataset"))
        return n > 0, f"{n} items"


def _flip_byte(p: Path) -> None:
    b = bytearray(p.read_bytes())
    b[len(b) // 2] ^= 0xFF
    p.write_bytes(bytes(b))


def _rehash(root: Path) -> None:
    from affsim.dataset.shard import file_sha256

    m = json.loads((root / "manifest.json").read_text())
    for sh in m["shards"]:
        p = root / sh["path"]
        for key in ("sha256", "checksum"):
            if key in sh:
                sh[key] = file_sha256(p)
    (root / "manifest.json").write_text(json.dumps(m))
