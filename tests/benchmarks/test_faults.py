"""benchmarks.faults: digests, comparison, and one killed-and-resumed dataset build."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from affsim.benchmarks.faults import (
    FaultsConfig,
    _cli,
    compare,
    file_digest,
    folder_state,
    kill_and_resume,
    tree_digest,
)


def test_only_wall_s_of_metrics_jsonl_is_ignored(tmp_path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    for d, wall in ((a, 1.0), (b, 2.5)):
        d.mkdir()
        rows = [{"step": 1, "loss": 0.5, "wall_s": wall}, {"step": 1, "val_miou": 0.1}]
        (d / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
        (d / "weights.bin").write_bytes(b"\x00\x01")
    assert compare(tree_digest(a), tree_digest(b)) == []
    (b / "metrics.jsonl").write_text(json.dumps({"step": 1, "loss": 0.6, "wall_s": 2.5}) + "\n")
    assert compare(tree_digest(a), tree_digest(b)) == ["differs metrics.jsonl"]
    # Another file with a wall_s field is compared byte for byte.
    (a / "other.jsonl").write_text('{"wall_s": 1}\n')
    (b / "other.jsonl").write_text('{"wall_s": 2}\n')
    assert file_digest(a / "other.jsonl") != file_digest(b / "other.jsonl")


def test_missing_extra_and_hidden_files_are_differences(tmp_path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    (a / "x").write_text("1")
    (b / ".x.tmp").write_text("1")  # a leftover temporary file
    assert compare(tree_digest(a), tree_digest(b)) == ["missing x", "extra .x.tmp"]


def test_folder_state_counts_shards(tmp_path) -> None:
    (tmp_path / "shards" / "train").mkdir(parents=True)
    (tmp_path / "shards" / "train" / "Mug_000.npz").write_bytes(b"")
    (tmp_path / "build_config.json").write_text("{}")
    assert folder_state(tmp_path) == "2 files, 1 shards, no manifest"
    assert folder_state(tmp_path / "none") == "nothing"


@pytest.mark.subprocess
@pytest.mark.slow
def test_a_killed_tiny_dataset_build_resumes_byte_identical(tmp_path) -> None:
    def cmd(out):
        return _cli(
            "dataset", "build", "--out", str(out), "--categories", "Mug",
            "--shapes-per-category", "3", "--points", "256", "--n-views", "1",
        )  # fmt: skip

    keep = tmp_path / "keep"
    keep.mkdir()
    cfg = FaultsConfig(trials=1, timeout_s=300)
    r = kill_and_resume("dataset", cmd, tmp_path / "run", keep, cfg, np.random.default_rng(0))
    (t,) = r.trials
    assert t.killed, t
    assert t.identical and t.differences == (), t
    assert r.files >= 3 and (keep / "dataset-trial1" / "manifest.json").exists()
    assert r.command.startswith("affsim dataset build") and sys.executable not in r.command


def test_a_bare_pipe_error_is_not_a_clear_worker_death() -> None:
    from affsim.benchmarks.vector_fault import _judge

    bare = {"error": "ConnectionResetError", "message": "[Errno 104] Connection reset by peer"}
    assert _judge(bare) == "unclear error"
    named = {"error": "RuntimeError", "message": "worker 1 died (exit code -9)"}
    assert _judge(named) == "clear error"
    assert _judge({"error": "EOFError", "message": "worker 1 exited"}) == "clear error"


def test_results_round_trip_through_their_json(tmp_path) -> None:
    from dataclasses import asdict

    from affsim.benchmarks.faults import TargetResult, Trial, load_results

    t = Trial("train", 1, 3.5, True, "6 files, checkpoint step 4", 2.0, False, ("differs x",))
    r = TargetResult("train", "affsim train ...", 10.0, 2.0, 6, (t,))
    (tmp_path / "r.json").write_text(json.dumps([asdict(r)]))
    assert load_results(tmp_path / "r.json") == [r]
    assert r.identical == 0
