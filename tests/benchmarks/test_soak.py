"""benchmarks.soak: the /proc sampler, the growth fit and the CSV round trip."""

from __future__ import annotations

import mmap
import os
import threading
from pathlib import Path

import pytest

from affsim.benchmarks.soak import (
    Sample,
    SoakConfig,
    _append,
    growth,
    read_samples,
    run,
    sample_process,
)


def _vmrss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise AssertionError("no VmRSS")


def test_the_sampler_reads_this_process() -> None:
    s = sample_process("t", 3, 1.5)
    assert (s.task, s.episode, s.seconds) == ("t", 3, 1.5)
    assert abs(s.rss_mb - _vmrss_mb()) < 50 and s.rss_mb > 10
    assert s.threads_py == threading.active_count() and s.threads_os >= 1
    assert s.fds == len(os.listdir("/proc/self/fd"))


def test_the_sampler_sees_fds_memory_and_threads_come_and_go(tmp_path) -> None:
    before = sample_process()
    files = [open(tmp_path / f"{i}", "w") for i in range(5)]
    # A fresh anonymous mapping, touched page by page: resident, whatever the
    # allocator holds.  (A bytearray can come from heap memory that an earlier
    # test freed and is still resident; in a long-lived xdist worker RSS then
    # did not move.)
    block = mmap.mmap(-1, 200 * 1024 * 1024)
    block[::4096] = b"x" * len(block[::4096])
    during = sample_process()
    for f in files:
        f.close()
    assert during.fds == before.fds + 5
    assert during.rss_mb - before.rss_mb > 150
    block.close()
    # One more thread, seen by the OS and by Python.  Other threads of a
    # long-lived xdist worker (left by earlier tests' GL contexts or Ray) may
    # end between two samples, so the OS count is tried a few times.
    deltas = []
    for _ in range(5):
        before = sample_process()
        stop = threading.Event()
        t = threading.Thread(target=stop.wait)
        t.start()
        during = sample_process()
        stop.set()
        t.join()
        assert during.threads_py == before.threads_py + 1
        deltas.append(during.threads_os - before.threads_os)
        if deltas[-1] == 1:
            break
    assert 1 in deltas, deltas


def _series(slope_mb_per_1000: float, fds=lambda ep: 6, warm_noise: float = 300.0) -> list[Sample]:
    out = []
    for ep in range(0, 5001, 100):
        rss = 500.0 + slope_mb_per_1000 * ep / 1000
        if ep < 1000:
            rss += warm_noise * (1 - ep / 1000)  # the warm-up fills caches: excluded
        out.append(Sample("touch", ep, ep * 0.3, rss, fds(ep), 2, 7))
    return out


def test_growth_is_the_slope_after_the_warm_up() -> None:
    g = growth(_series(2.0), warmup_episodes=1000)
    assert g.rss_per_1000 == pytest.approx(2.0, abs=1e-6)
    assert g.passed and g.fds == (6, 6) and g.threads == (7, 7) and g.episodes == 5000
    # Without the warm-up excluded the falling start hides the growth.
    assert growth(_series(2.0), warmup_episodes=0).rss_per_1000 < 2.0


def test_growth_over_the_bar_or_a_leaking_fd_fails() -> None:
    assert not growth(_series(6.0), 1000).passed
    leaky = growth(_series(0.0, fds=lambda ep: 6 + ep // 1000), 1000)
    assert leaky.fds == (7, 11) and not leaky.passed
    # An fd opened during the warm-up only is not a leak after it.
    warm = growth(_series(0.0, fds=lambda ep: 8 if ep < 1000 else 6), 1000)
    assert warm.passed and warm.fds_all == (6, 8)


def test_growth_needs_two_samples_after_the_warm_up() -> None:
    with pytest.raises(ValueError, match="2 samples"):
        growth(_series(1.0), warmup_episodes=5000)


def test_samples_round_trip_through_the_csv(tmp_path) -> None:
    path = tmp_path / "s.csv"
    series = _series(1.0)[:5]
    for s in series:
        _append(path, s)
    assert read_samples(path) == {"touch": series}


def test_config_is_checked() -> None:
    with pytest.raises(ValueError, match="sample_every"):
        SoakConfig(sample_every=0)
    with pytest.raises(ValueError, match="warmup"):
        SoakConfig(warmup=1.0)


@pytest.mark.slow
def test_a_tiny_soak_runs_and_reports(tmp_path) -> None:
    cfg = SoakConfig(
        touch_episodes=4,
        grasp_episodes=2,
        sample_every=2,
        warmup=0.0,
        touch_kwargs={"n_points": 256, "n_cameras": 1, "categories": ["Mug"]},
        grasp_kwargs={"n_points": 256, "n_cameras": 1, "categories": ["Mug"]},
        csv_path=str(tmp_path / "soak.csv"),
        write_results=False,
    )
    growths = run(cfg)
    assert set(growths) == {"touch", "grasp"}
    assert [s.episode for s in read_samples(tmp_path / "soak.csv")["touch"]] == [0, 2, 4]
    assert (tmp_path / "soak.png").stat().st_size > 1000
