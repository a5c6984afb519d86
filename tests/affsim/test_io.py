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
