"""A training run killed inside an atomic write (a plot, the log) resumes without its temporary."""

from __future__ import annotations

from affsim.model.train import _guard_run_folder


def test_the_run_folder_guard_removes_killed_writes(tmp_path) -> None:
    # benchmarks.faults found plots/.loss.png.<hex>.tmp left in a resumed run.
    (tmp_path / "plots").mkdir()
    stale = [
        tmp_path / "plots" / ".loss.png.2b4b118aa9db7131.tmp",
        tmp_path / ".metrics.jsonl.0123456789abcdef.tmp",
    ]
    for p in stale:
        p.write_bytes(b"half")
    (tmp_path / "plots" / "loss.png").write_bytes(b"png")
    _guard_run_folder(tmp_path, tmp_path / "checkpoint")
    assert not any(p.exists() for p in stale)
    assert (tmp_path / "plots" / "loss.png").exists()
