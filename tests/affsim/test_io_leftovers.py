"""Temporaries of atomic writes cut off by a kill are recognised and removed on resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import pytest

from affsim.dataset.build import BuildConfig, build
from affsim.io import remove_stale_temporaries


def test_only_atomic_write_temporaries_are_removed(tmp_path) -> None:
    (tmp_path / "sub").mkdir()
    stale = [
        tmp_path / ".manifest.json.0123456789abcdef.tmp",
        tmp_path / "sub" / ".a.npz.fedcba9876543210.tmp",
    ]
    keep = [
        tmp_path / ".hidden",
        tmp_path / "x.tmp",
        tmp_path / ".a.npz.xyz.tmp",
        tmp_path / "sub" / "a.npz",
        tmp_path / ".a.npz.0123456789ABCDEF.tmp",  # not token_hex's lower case
    ]
    for p in stale + keep:
        p.write_text("x")
    assert sorted(remove_stale_temporaries(tmp_path)) == sorted(stale)
    assert all(p.exists() for p in keep) and not any(p.exists() for p in stale)
    assert remove_stale_temporaries(tmp_path / "missing") == []


@pytest.mark.subprocess
def test_a_write_killed_midway_leaves_what_remove_stale_temporaries_removes(tmp_path) -> None:
    # A real atomic write SIGKILLed between creating its temporary and the rename.
    code = textwrap.dedent(
        f"""
        import os, signal
        from affsim.io import atomic_path
        with atomic_path({str(tmp_path / "shard.npz")!r}) as tmp:
            open(tmp, "wb").write(b"half")
            os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    p = subprocess.run([sys.executable, "-c", code])
    assert p.returncode == -signal.SIGKILL
    (left,) = [f for f in os.listdir(tmp_path)]
    assert left.startswith(".shard.npz.") and left.endswith(".tmp")
    assert [x.name for x in remove_stale_temporaries(tmp_path)] == [left]


def test_a_dataset_resume_removes_a_killed_shard_write(tmp_path) -> None:
    cfg = BuildConfig(
        out=str(tmp_path / "ds"),
        shapes_per_category=2,
        categories=("Mug",),
        n_points=128,
        n_views=1,
    )
    build(cfg, progress=False)
    before = sorted(p.relative_to(tmp_path) for p in (tmp_path / "ds").rglob("*"))
    shard = next((tmp_path / "ds" / "shards").rglob("*.npz"))
    (shard.parent / f".{shard.name}.0123456789abcdef.tmp").write_bytes(b"half a shard")
    build(cfg, progress=False)
    assert sorted(p.relative_to(tmp_path) for p in (tmp_path / "ds").rglob("*")) == before
