"""Dataset shards are checked: checksums in the manifest, on resume and on read."""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

import numpy as np
import pytest

from affsim.dataset.build import BuildConfig, build
from affsim.dataset.convert import export_split
from affsim.dataset.reader import IrasDataset, RopsDataset
from affsim.dataset.shard import ShardError, file_sha256, read_shard, write_shard


def _cfg(out: Path, **kw) -> BuildConfig:
    base = {
        "shapes_per_category": 3,
        "categories": ("Mug", "Knife"),
        "shard_size": 2,
        "n_points": 256,
        "n_views": 1,
    }
    return BuildConfig(out=str(out), **{**base, **kw})


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ds")
    build(_cfg(out), progress=False)
    return out


@pytest.fixture
def ds(built: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "ds"
    shutil.copytree(built, copy)
    return copy


def _manifest(root: Path) -> dict:
    return json.loads((root / "manifest.json").read_text())


def _first_train(root: Path, category: str = "Mug") -> dict:
    return next(
        sh
        for sh in _manifest(root)["shards"]
        if sh["split"] == "train" and sh["category"] == category
    )


@pytest.mark.slow
def test_manifest_records_each_shards_checksum_and_builds_are_byte_identical(
    built: Path, tmp_path: Path
) -> None:
    manifest = _manifest(built)
    for sh in manifest["shards"]:
        assert sh["sha256"] == file_sha256(built / sh["path"])
    again = tmp_path / "again"
    build(_cfg(again), progress=False)
    assert _manifest(again)["shards"] == manifest["shards"]


@pytest.mark.parametrize("keep_manifest", [False, True])
def test_resume_rebuilds_a_truncated_or_corrupted_shard_naming_it(
    ds: Path, keep_manifest: bool, caplog
) -> None:
    sh = _first_train(ds)
    path = ds / sh["path"]
    good = path.read_bytes()
    if keep_manifest:  # a finished build: flip bytes inside the compressed data
        bad = bytearray(good)
        bad[len(bad) // 2 : len(bad) // 2 + 8] = b"\xff" * 8
        path.write_bytes(bytes(bad))
    else:  # an interrupted one: no manifest yet, a truncated file
        (ds / "manifest.json").unlink()
        path.write_bytes(good[: len(good) // 2])
    with caplog.at_level(logging.WARNING, logger="affsim.dataset.build"):
        res = build(_cfg(ds), progress=False)
    assert res.built_shards == 1
    assert any(
        sh["path"] in r.getMessage() and "rebuilding" in r.getMessage() for r in caplog.records
    )
    assert path.read_bytes() == good
    assert _first_train(ds)["sha256"] == file_sha256(path)


def test_shards_without_build_config_are_never_reused(ds: Path) -> None:
    (ds / "build_config.json").unlink()
    with pytest.raises(ValueError, match=r"no build_config\.json.*delete the folder"):
        build(_cfg(ds, n_points=128), progress=False)
    (ds / "manifest.json").unlink()
    with pytest.raises(ValueError, match=r"no build_config\.json"):
        build(_cfg(ds), progress=False)


def _rewrite(root: Path, sh: dict, arrays: dict) -> None:
    """Replace a shard and record its new checksum, so only the content is wrong."""
    digest = write_shard(root / sh["path"], arrays)
    manifest = _manifest(root)
    for entry in manifest["shards"]:
        if entry["path"] == sh["path"]:
            entry["sha256"] = digest
    (root / "manifest.json").write_text(json.dumps(manifest))


def test_reader_refuses_an_altered_shard_naming_it(ds: Path) -> None:
    sh = _first_train(ds)
    path = ds / sh["path"]
    data = bytearray(path.read_bytes())
    data[-30] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(ShardError, match=rf"{path}.*checksum"):
        IrasDataset(ds, "train")
    path.write_bytes(bytes(data[:100]))
    with pytest.raises(ShardError, match=str(path)):
        export_split(ds, "train", ds / "out.pkl")


@pytest.mark.parametrize("defect", ["short_mask", "nan_points", "other_category"])
def test_reader_validates_shard_content(ds: Path, defect: str) -> None:
    sh = _first_train(ds)
    arrays = read_shard(ds / sh["path"])
    if defect == "short_mask":
        arrays["full_labels"] = arrays["full_labels"][:, :-5]
        match = "full_labels has shape"
    elif defect == "nan_points":
        arrays["partial_points"][0, 0, 3, 1] = np.nan
        match = "non-finite"
    else:
        knife = read_shard(ds / _first_train(ds, "Knife")["path"])
        knife["shape_ids"] = arrays["shape_ids"][: len(knife["shape_ids"])]
        arrays = knife
        match = "'Knife' shapes, the manifest says 'Mug'"
    _rewrite(ds, sh, arrays)
    with pytest.raises(ShardError, match=match) as err:
        RopsDataset(ds, "train", views=("full", "partial"))
    assert sh["path"] in str(err.value)


def test_legacy_manifest_without_checksums_still_reads(ds: Path) -> None:
    manifest = _manifest(ds)
    for sh in manifest["shards"]:
        sh.pop("sha256")
    (ds / "manifest.json").write_text(json.dumps(manifest))
    assert len(IrasDataset(ds, "train")) > 0
