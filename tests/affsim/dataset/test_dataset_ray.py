"""affsim dataset build --backend ray: byte-identical to a local build, after a
worker killed mid-shard, across an interruption, and through the CLI."""

from __future__ import annotations

import builtins
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from affsim.cli import main as cli_main
from affsim.dataset import build as build_module
from affsim.dataset.build import BuildConfig, build, plan, save_encoded_shard

ray = pytest.importorskip("ray")  # the [ray] extra; scripts/setup.sh installs it
psutil = pytest.importorskip("psutil")

pytestmark = [pytest.mark.subprocess, pytest.mark.slow]

# what the CLI below asks for (shard_size stays the default: 16 shapes, so 6 shards)
SETTINGS = {"shapes_per_category": 4, "categories": ("Mug", "Knife")}
SETTINGS |= {"n_points": 256, "n_views": 2}


def _cfg(out: Path, **kw) -> BuildConfig:
    return BuildConfig(out=str(out), **{**SETTINGS, **kw})


def _files(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name != "build_config.json"
    }


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> dict[str, bytes]:
    out = tmp_path_factory.mktemp("local")
    build(_cfg(out), progress=False)
    return _files(out)


@pytest.fixture  # per test: test_no_cluster_... needs no Ray open in this process
def session():
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _kill_first_shard_task(killed: list[int], stop: threading.Event) -> None:
    """SIGKILL the first Ray worker seen running a shard (Ray must rerun that task)."""
    while not stop.is_set() and not killed:
        for proc in psutil.process_iter(["pid", "cmdline"]):
            if "ray::encoded_shard" in " ".join(proc.info["cmdline"] or ()):
                os.kill(proc.info["pid"], signal.SIGKILL)
                killed.append(proc.info["pid"])
                return
        time.sleep(0.02)


def test_ray_build_is_byte_identical_even_when_a_worker_dies(
    local: dict[str, bytes], session, tmp_path: Path
) -> None:
    killed: list[int] = []
    stop = threading.Event()
    killer = threading.Thread(target=_kill_first_shard_task, args=(killed, stop))
    killer.start()
    try:
        res = build(_cfg(tmp_path / "ray", backend="ray", workers=2), progress=False)
    finally:
        stop.set()
        killer.join()
    assert killed, "no shard task was seen running, so none was killed"
    assert res.built_shards == len(plan(_cfg(tmp_path))) and res.skipped_shards == 0
    got = _files(tmp_path / "ray")
    assert sorted(got) == sorted(local)
    assert got == local  # shards and manifest, byte for byte
    # Ray leaves this process's print alone (it swaps in its own unless told not to)
    assert builtins.print.__module__ == "builtins"


def test_an_interrupted_ray_build_resumes_through_the_cli(
    local: dict[str, bytes], session, tmp_path: Path, monkeypatch
) -> None:
    out = tmp_path / "cut"
    saved = []

    def save_then_stop(cfg, spec, data):  # the user presses Ctrl-C after two shards
        if len(saved) == 2:
            raise KeyboardInterrupt
        saved.append(spec)
        return save_encoded_shard(cfg, spec, data)

    monkeypatch.setattr(build_module, "save_encoded_shard", save_then_stop)
    with pytest.raises(KeyboardInterrupt):
        build(_cfg(out, backend="ray", workers=2), progress=False)
    monkeypatch.undo()
    assert len(list(out.rglob("*.npz"))) == 2 and not (out / "manifest.json").exists()
    argv = ["dataset", "build", "--out", str(out), "--backend", "ray", "--workers", "2"]
    argv += ["--categories", "Mug,Knife", "--shapes-per-category", "4"]
    argv += ["--points", "256", "--n-views", "2"]
    assert cli_main(argv) == 0
    assert _files(out) == local


def test_no_cluster_is_a_one_line_error_of_the_cli(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    argv = ["dataset", "build", "--out", str(tmp_path / "d"), "--backend", "ray"]
    assert cli_main([*argv, "--address", "auto", "--categories", "Mug"]) == 2
    err = capsys.readouterr().err
    assert "error: --backend ray could not start or reach the Ray cluster at 'auto'" in err
    assert "ray start --head" in err and not list((tmp_path / "d").rglob("*.npz"))


def test_backend_settings_are_checked() -> None:
    with pytest.raises(ValueError, match="backend must be one of"):
        _cfg(Path("x"), backend="dask")
    with pytest.raises(ValueError, match="is for --backend ray"):
        _cfg(Path("x"), address="auto")
    # how the build runs is not part of what it builds: a local build resumes on Ray
    assert _cfg(Path("x"), backend="ray", address="auto").identity() == _cfg(Path("x")).identity()
