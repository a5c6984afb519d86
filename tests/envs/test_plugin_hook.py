"""gym.make("affsim/...") with no ``import envs``: the start-up hook of envs/plugin_hook.py."""

from __future__ import annotations

import os
import site
import subprocess
import sys
from pathlib import Path

import pytest

from affsim.envs import plugin_hook

VENV_SITE = site.getsitepackages()[0]
# -S: none of the venv's .pth files run; the venv's packages are reachable by a
# plain sys.path entry, and only the folder given to addsitedir has its .pth run.
# The editable install's own finder (what maps affsim.envs to envs/) is run by
# hand: it is a .pth of its own, and -S skips it.
PRELUDE = (
    f"import sys, site, glob; sys.path.append({VENV_SITE!r}); "
    "from pathlib import Path; "
    f"[exec(Path(p).read_text()) for p in glob.glob({VENV_SITE!r} + '/__editable__*.pth')]; "
)
CHECK = (
    "assert 'gymnasium' not in sys.modules and 'affsim.envs' not in sys.modules; "
    "import gymnasium as gym; "
    "print('affsim/Grasp-v0' in gym.registry and 'affsim/Touch-v0' in gym.registry, "
    "'affsim.envs.grasp' in sys.modules)"
)


def _run(code: str, cwd: Path) -> str:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(Path(plugin_hook.__file__).resolve().parents[1])
    out = subprocess.run(
        [sys.executable, "-S", "-c", code],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


@pytest.mark.subprocess
def test_the_pth_registers_the_ids_when_gymnasium_is_imported(tmp_path: Path) -> None:
    site_dir = tmp_path / "site"
    site_dir.mkdir()
    pth = Path(plugin_hook.write_pth(str(site_dir)))
    assert pth.name == plugin_hook.PTH_NAME
    # registered, and lazily: the env modules are not imported until gym.make
    assert _run(PRELUDE + f"site.addsitedir({str(site_dir)!r}); " + CHECK, tmp_path) == "True False"


@pytest.mark.subprocess
def test_without_the_hook_the_ids_are_unknown(tmp_path: Path) -> None:
    assert _run(PRELUDE + CHECK, tmp_path) == "False False"


def test_setup_installed_the_hook_in_this_venv() -> None:
    if sys.prefix == sys.base_prefix:
        pytest.skip("not running in a virtual environment")
    pth = Path(VENV_SITE) / plugin_hook.PTH_NAME
    assert pth.exists(), "run scripts/setup.sh (or python -m affsim.envs.plugin_hook --install)"
    assert str(Path(plugin_hook.__file__).resolve()) in pth.read_text()


@pytest.mark.subprocess
def test_the_pth_line_leaves_no_file_open(tmp_path: Path) -> None:
    site_dir = tmp_path / "site"
    site_dir.mkdir()
    plugin_hook.write_pth(str(site_dir))
    code = PRELUDE + f"site.addsitedir({str(site_dir)!r}); import gc; gc.collect(); print('ok')"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(Path(plugin_hook.__file__).resolve().parents[1])
    out = subprocess.run(
        [sys.executable, "-S", "-W", "error::ResourceWarning", "-c", code],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
    assert "ResourceWarning" not in out.stderr, out.stderr
