"""Damaged dataset manifests found by the bad-input probe: each a clear error naming the file."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from affsim.dataset.reader import load_manifest


def _root(tmp_path: Path, manifest: object) -> Path:
    text = manifest if isinstance(manifest, str) else json.dumps(manifest)
    (tmp_path / "manifest.json").write_text(text)
    return tmp_path


GOOD = {
    "format": "affsim-dataset-v1",
    "views": ["full"],
    "shards": [
        {"path": "shards/train/Mug_000.npz", "split": "train", "category": "Mug", "shape_ids": []}
    ],
}


@pytest.mark.parametrize("text", ["{", "[]", "5", ""])
def test_a_manifest_that_is_not_a_json_object_names_the_file(tmp_path, text) -> None:
    with pytest.raises(ValueError, match=r"manifest\.json"):
        load_manifest(_root(tmp_path, text))


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda m: m.pop("shards"), "shards"),
        (lambda m: m.update(shards={"a": 1}), "shards"),
        (lambda m: m.update(shards=[5]), "shard"),
        (lambda m: m.pop("views"), "views"),
        (lambda m: m["shards"][0].pop("path"), "path"),
        (lambda m: m["shards"][0].update(path="../../etc/passwd"), "inside"),
        (lambda m: m["shards"][0].update(path="/etc/passwd"), "inside"),
    ],
)
def test_a_manifest_missing_or_mistyping_a_field_names_it(tmp_path, change, match) -> None:
    m = json.loads(json.dumps(GOOD))
    change(m)
    with pytest.raises(ValueError, match=rf"manifest\.json.*{match}"):
        load_manifest(_root(tmp_path, m))


def test_a_good_manifest_reads(tmp_path) -> None:
    assert load_manifest(_root(tmp_path, GOOD))["views"] == ["full"]
