"""The start-up .pth is readable by every user of a shared site-packages (not mkstemp's 0600)."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from affsim.envs import plugin_hook


@pytest.mark.skipif(os.name != "posix", reason="POSIX file modes")
def test_the_pth_gets_the_umask_mode(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        pth = Path(plugin_hook.write_pth(str(tmp_path)))
    finally:
        os.umask(old)
    assert stat.S_IMODE(pth.stat().st_mode) == 0o644
    assert pth.read_text() == plugin_hook.pth_line(os.path.abspath(plugin_hook.__file__))
    assert [p.name for p in tmp_path.iterdir()] == [plugin_hook.PTH_NAME]
