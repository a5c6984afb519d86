"""affsim.io: atomic writes leave ordinary files (the umask's mode, not mkstemp's 0600)."""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from affsim import io as aio


@contextmanager
def _umask(mask: int) -> Iterator[None]:
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.skipif(os.name != "posix", reason="POSIX file modes")
@pytest.mark.parametrize(
    ("mask", "file_mode", "dir_mode"),
    [(0o022, 0o644, 0o755), (0o077, 0o600, 0o700), (0o002, 0o664, 0o775)],
)
def test_atomic_writes_get_the_umask_mode(
    tmp_path: Path, mask: int, file_mode: int, dir_mode: int
) -> None:
    with _umask(mask):
        text = aio.write_text(tmp_path / "a.txt", "hi")
        js = aio.write_json(tmp_path / "sub" / "b.json", {"x": 1})
        with aio.atomic_path(tmp_path / "c.bin") as tmp:
            assert _mode(tmp) == file_mode  # already while it is being written
            tmp.write_bytes(b"\0")
        folder = aio.make_temp_dir(tmp_path, prefix=".ckpt.", suffix=".d")
    assert text.read_text() == "hi" and js.exists() and (tmp_path / "c.bin").read_bytes() == b"\0"
    for p in (text, js, tmp_path / "c.bin"):
        assert _mode(p) == file_mode, (oct(_mode(p)), p)
    assert _mode(tmp_path / "sub") == dir_mode
    assert (
        folder.is_dir()
        and folder.parent == tmp_path
        and folder.name.startswith(".ckpt.")
        and folder.name.endswith(".d")
    )
    assert _mode(folder) == dir_mode
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]  # none left over


def test_a_failed_write_leaves_nothing_behind(tmp_path: Path) -> None:
    target = tmp_path / "t.txt"
    aio.write_text(target, "old")
    with pytest.raises(RuntimeError), aio.atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("crash")
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["t.txt"]


def test_temporary_names_do_not_collide(tmp_path: Path) -> None:
    names = {aio.make_temp_dir(tmp_path, prefix="d.") for _ in range(50)}
    assert len(names) == 50


def test_atomic_dir_writes_replaces_and_rolls_back(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "sub" / "obj"
    with aio.atomic_dir(target) as tmp:
        assert tmp.parent == target.parent and tmp.name.startswith(".obj.") and not target.exists()
        (tmp / "a.txt").write_text("1")
    assert (target / "a.txt").read_text() == "1"
    with pytest.raises(RuntimeError), aio.atomic_dir(target) as tmp:
        (tmp / "a.txt").write_text("half")
        raise RuntimeError("crash")
    with aio.atomic_dir(target) as tmp:
        (tmp / "b.txt").write_text("2")
    assert sorted(p.name for p in target.iterdir()) == ["b.txt"]  # replaced whole
    assert sorted(p.name for p in target.parent.iterdir()) == ["obj"]  # no temporary, no .old

    real = os.replace

    def second_rename_fails(src, dst):
        if Path(src).name.endswith(".tmp"):
            raise OSError("disk full")
        real(src, dst)

    monkeypatch.setattr(aio.os, "replace", second_rename_fails)
    with pytest.raises(OSError, match="disk full"), aio.atomic_dir(target) as tmp:
        (tmp / "c.txt").write_text("3")
    assert sorted(p.name for p in target.iterdir()) == ["b.txt"]  # the previous one put back
    assert sorted(p.name for p in target.parent.iterdir()) == ["obj"]


def test_jsonable_makes_numpy_and_nan_plain() -> None:
    import json
    from types import MappingProxyType

    import numpy as np

    value = {
        1: np.float32(0.5),
        "a": (np.int64(3), np.array([1.0, np.nan])),
        "m": MappingProxyType({"x": np.float64("inf"), "y": np.bool_(True)}),
        "n": float("nan"),
    }
    out = aio.jsonable(value)
    assert out == {"1": 0.5, "a": [3, [1.0, None]], "m": {"x": None, "y": True}, "n": None}
    assert json.loads(json.dumps(out, allow_nan=False)) == out


def test_cache_dir_reads_one_variable_and_the_old_name_with_a_warning(
    tmp_path: Path, monkeypatch
) -> None:
    import warnings

    monkeypatch.delenv(aio.CACHE_ENV, raising=False)
    monkeypatch.delenv(aio.OLD_CACHE_ENV, raising=False)
    assert aio.cache_dir() == Path.home() / ".cache" / "affsim"
    monkeypatch.setenv(aio.CACHE_ENV, str(tmp_path / "new"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert aio.cache_dir() == tmp_path / "new"
        assert aio.cache_dir("coacd") == tmp_path / "new" / "coacd"
    monkeypatch.setenv(aio.OLD_CACHE_ENV, str(tmp_path / "old"))
    assert aio.cache_dir() == tmp_path / "new"  # the new name wins, silently
    monkeypatch.delenv(aio.CACHE_ENV)
    with pytest.warns(DeprecationWarning, match=r"\$AFFSIM_CACHE is deprecated.*AFFSIM_CACHE_DIR"):
        assert aio.cache_dir("llm") == tmp_path / "old" / "llm"
