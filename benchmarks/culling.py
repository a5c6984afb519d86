"""Hidden-face culling: the fast path against the plain definition, in one run.

Run: ``python -m affsim.benchmarks.culling [--seeds 100 101]``.

A face of a part is hidden when the probe just outside it lies deeper than
``DEPTH`` behind every plane of some convex piece (:mod:`affsim.objects.surface`).
The plain definition below tests every probe against every piece;
:func:`affsim.objects.surface.visible_surface` finds each piece's probes by
binary search and tests planes in blocks.  For every category and seed the
benchmark times ``make_object`` + the first 2048-point sample with each (old
and new interleaved, best of two rounds) and checks the samples are identical.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from affsim import vocab
from affsim.benchmarks.results import update_section
from affsim.objects import labeled, make_object
from affsim.objects.surface import DEPTH, PROBE, bisect_to_size


def plain_hidden_mask(centers, normals, pieces, probe=PROBE, depth=DEPTH) -> np.ndarray:
    """(f,) bool, straight from the definition: every probe against every piece."""
    q = centers + probe * normals
    hidden = np.zeros(len(q), dtype=bool)
    for piece in pieces:
        lo, hi = piece.bounds
        box = np.all((q > lo + depth) & (q < hi - depth), axis=1)
        n = piece.face_normals
        d = np.einsum("ij,ij->i", n, piece.triangles[:, 0])
        hidden |= box & ((q @ n.T - d[None, :]).max(axis=1) < -depth)
    return hidden


def plain_visible_surface(meshes, pieces, max_edge):
    """:func:`affsim.objects.surface.visible_surface` by the plain definition, part by part."""
    tris, norms, owner = [], [], []
    for i, mesh in enumerate(meshes):
        t, n = mesh.triangles, mesh.face_normals
        fine = bisect_to_size(t, max_edge)
        if len(fine) != len(t):
            fn = np.cross(fine[:, 1] - fine[:, 0], fine[:, 2] - fine[:, 0])
            length = np.linalg.norm(fn, axis=1, keepdims=True)
            keep = length[:, 0] > 0
            t, n = fine[keep], fn[keep] / length[keep]
        hid = plain_hidden_mask(t.mean(axis=1), n, pieces)
        if hid.all():
            hid[:] = False
        tris.append(t[~hid])
        norms.append(n[~hid])
        owner.append(np.full(int((~hid).sum()), i, dtype=np.int32))
    return np.concatenate(tris), np.concatenate(norms), np.concatenate(owner)


@dataclass(frozen=True)
class CullingBenchConfig:
    seeds: tuple[int, ...] = (100, 101)  # object seeds per category
    points: int = 2048  # the first sample's size (the envs' region sample)
    rounds: int = 2  # interleaved timing rounds (best kept)


def _first_samples(fn: Callable, cfg: CullingBenchConfig) -> tuple[float, list[np.ndarray]]:
    labeled.visible_surface = fn  # what LabeledObject.visible_surface calls
    t, out = time.perf_counter(), []
    for category in vocab.CATEGORIES:
        for seed in cfg.seeds:
            obj = make_object(category, seed)
            out.append(obj.sample_points(cfg.points, np.random.default_rng(0)).xyz)
    return time.perf_counter() - t, out


def run(cfg: CullingBenchConfig) -> dict:
    fast_fn = labeled.visible_surface
    times: dict[str, list[float]] = {"plain": [], "fast": []}
    samples = {}
    try:
        for _ in range(cfg.rounds):
            for name, fn in (("plain", plain_visible_surface), ("fast", fast_fn)):
                dt, samples[name] = _first_samples(fn, cfg)
                times[name].append(dt)
    finally:
        labeled.visible_surface = fast_fn
    same = all(np.array_equal(a, b) for a, b in zip(samples["plain"], samples["fast"], strict=True))
    plain, fast = min(times["plain"]), min(times["fast"])
    return {"objects": len(samples["fast"]), "plain": plain, "fast": fast, "identical": same}


def main(argv: list[str] | None = None) -> None:
    d = CullingBenchConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=list(d.seeds), help="object seeds")
    a = p.parse_args(argv)
    cfg = CullingBenchConfig(seeds=tuple(a.seeds))
    load = os.getloadavg()[0]
    r = run(cfg)
    body = (
        f"`make_object` + the first {cfg.points}-point sample of {r['objects']} objects "
        f"(23 categories x seeds {list(cfg.seeds)}), best of {cfg.rounds} interleaved rounds; "
        f"load average {load:.2f} at the start.\n\n"
        "| culling | seconds | per object (ms) |\n|---|---|---|\n"
        f"| plain definition (every probe x every piece) | {r['plain']:.2f} | {1e3 * r['plain'] / r['objects']:.0f} |\n"
        f"| `visible_surface` (sorted probes, blocked planes) | {r['fast']:.2f} | {1e3 * r['fast'] / r['objects']:.0f} |\n\n"
        f"Ratio {r['plain'] / r['fast']:.2f}x; samples identical: {'yes' if r['identical'] else 'NO'}.  "
        "The rest of a fresh object's first sample is `make_object`'s own mesh building "
        "(convex pieces, trimesh construction) and the faces' bisection."
    )
    print(body)
    seeds = " ".join(map(str, cfg.seeds))
    update_section(
        "culling",
        "Fresh objects: hidden-face culling, fast vs plain",
        f"python -m affsim.benchmarks.culling --seeds {seeds}",
        body,
    )


if __name__ == "__main__":
    main()
