"""Point backbone speed: forward and forward+backward time and parameter counts.

Run: ``python -m affsim.benchmarks.backbones [--batch 8] [--points 2048] [--repeats 2]
[--threads 1 2]``.  Each network (the Point-BERT token encoder, the three dense
backbones with default configs, and the Point Transformer with attention at full
resolution as in the paper) runs on one fixed random cloud batch; forward is
timed in eval mode under ``torch.no_grad``, forward+backward in training mode
(loss: a fixed random projection of the output).  Times are the median of
``repeats`` runs after one warm-up.  The machine's load average is recorded,
since other processes on a 2-core machine inflate these numbers a lot.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import nn

from affsim.benchmarks.results import update_section
from affsim.model.backbones import BACKBONES, PointBertEncoder, build_backbone

# Benchmarked networks: registry names, plus Point-BERT and the Point
# Transformer with attention at full resolution (the paper's layout).
VARIANTS: dict[str, tuple[str, dict]] = {
    "point_bert": ("point_bert", {}),
    **{name: (name, {}) for name in BACKBONES},
    "point_transformer full_res_attention": ("point_transformer", {"full_res_attention": True}),
}


@dataclass(frozen=True)
class BackbonesBenchConfig:
    batch: int = 8  # clouds per batch
    points: int = 2048  # points per cloud
    repeats: int = 2  # timed runs per measure (median reported)
    # torch intra-op thread counts to measure.  One by default: on a shared
    # 2-core machine two threads measured 2-7x slower (threads spin waiting for
    # a descheduled peer), and one keeps the run under 2 minutes there.
    threads: tuple[int, ...] = (1,)

    def __post_init__(self) -> None:
        if self.batch < 1 or self.points < 64 or self.repeats < 1:
            raise ValueError(
                f"need batch >= 1, points >= 64, repeats >= 1, got {self.batch}, {self.points}, {self.repeats}"
            )
        if not self.threads or any(t < 1 for t in self.threads):
            raise ValueError(f"threads must be positive counts, got {self.threads!r}")


@dataclass(frozen=True)
class BackboneTiming:
    name: str
    threads: int
    params: int
    out_shape: tuple[int, ...]
    forward_ms: float  # eval mode, no_grad
    train_ms: float  # training mode, forward + backward
    train_cpu_ms: float  # process CPU time of the same (all threads)


def _build(variant: str) -> nn.Module:
    name, overrides = VARIANTS[variant]
    return PointBertEncoder() if name == "point_bert" else build_backbone(name, **overrides)


def _median_ms(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Median wall-clock and process CPU time of fn, in ms, after one warm-up."""
    fn()  # warm-up: allocator, lazy init
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return 1e3 * statistics.median(wall), 1e3 * statistics.median(cpu)


def run(cfg: BackbonesBenchConfig) -> list[BackboneTiming]:
    gen = torch.Generator().manual_seed(0)
    xyz = torch.rand(cfg.batch, cfg.points, 3, generator=gen) * 2 - 1
    xyz /= xyz.norm(dim=-1).amax(dim=1)[:, None, None]  # unit sphere, as callers normalise
    threads_before = torch.get_num_threads()
    rows = []
    try:
        for name in VARIANTS:
            torch.manual_seed(0)
            net = _build(name)
            params = sum(p.numel() for p in net.parameters())
            with torch.no_grad():
                out_shape = tuple(net.eval()(xyz).shape)
            proj = torch.randn(out_shape, generator=gen)

            def forward(net: nn.Module = net) -> None:
                with torch.no_grad():
                    net(xyz)

            def train_step(net: nn.Module = net, proj: torch.Tensor = proj) -> None:
                net.zero_grad(set_to_none=True)
                (net(xyz) * proj).sum().backward()

            for threads in cfg.threads:
                torch.set_num_threads(threads)
                net.eval()
                fwd, _ = _median_ms(forward, cfg.repeats)
                net.train()
                fb, fb_cpu = _median_ms(train_step, cfg.repeats)
                rows.append(BackboneTiming(name, threads, params, out_shape, fwd, fb, fb_cpu))
                print(
                    f"{name} threads={threads}: forward {fwd:.0f} ms, "
                    f"fwd+bwd {fb:.0f} ms ({fb_cpu:.0f} ms CPU)",
                    flush=True,
                )
    finally:
        torch.set_num_threads(threads_before)
    return rows


def to_markdown(
    rows: list[BackboneTiming],
    cfg: BackbonesBenchConfig,
    load_before: tuple[float, ...],
    load_after: tuple[float, ...],
) -> str:
    shared = max(load_before[0], load_after[0]) > 0.5
    note = (
        f"**The machine was shared while measuring** (load average {load_before[0]:.2f} "
        f"before, {load_after[0]:.2f} after, on {os.cpu_count()} cores): other processes "
        "compete for the cores, and torch's parallel regions wait for descheduled threads, "
        "so these times are upper bounds, the 2-thread ones most of all."
        if shared
        else f"Idle machine (load average {load_before[0]:.2f} before, {load_after[0]:.2f} after)."
    )
    lines = [
        f"Batch {cfg.batch} x {cfg.points} points (unit sphere), default configs, float32, CPU; "
        f"median of {cfg.repeats} runs after a warm-up.  Forward: eval mode, `no_grad`.  "
        "Forward+backward: training mode.  CPU ms is the process's CPU time over all threads "
        "(with 2 threads it includes threads waiting for each other); with 1 thread it is "
        "the least load-sensitive column.",
        "",
        note,
        "",
        "| network | output | parameters | torch threads | forward ms | forward+backward ms | forward+backward CPU ms |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        shape = " x ".join(map(str, r.out_shape))
        lines.append(
            f"| {r.name} | {shape} | {r.params:,} | {r.threads} | {r.forward_ms:.0f} | {r.train_ms:.0f} | {r.train_cpu_ms:.0f} |"
        )
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--points", type=int, default=2048)
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--threads", type=int, nargs="+", default=[1])
    args = p.parse_args()
    cfg = BackbonesBenchConfig(args.batch, args.points, args.repeats, tuple(args.threads))
    load_before = os.getloadavg()
    rows = run(cfg)
    md = to_markdown(rows, cfg, load_before, os.getloadavg())
    print(md)
    threads = " ".join(map(str, cfg.threads))
    update_section(
        "backbones",
        "Point backbones: speed and size",
        f"python -m affsim.benchmarks.backbones --batch {cfg.batch} --points {cfg.points} "
        f"--repeats {cfg.repeats} --threads {threads}",
        md,
    )


if __name__ == "__main__":
    main()
