"""CoACD cost of importing a mesh: first load versus a load from the cache.

Run: ``python -m affsim.benchmarks.coacd [--meshes annulus torus mug-body] [--repeats 3]``.
Each mesh is written to a temporary PLY with a one-part JSON sidecar and
imported twice with ``load_labeled_mesh`` into an empty cache folder: the
first load runs CoACD (default :class:`~affsim.importers.CoacdConfig`), the
later ones must read the pieces back.  ``annulus`` (a mug wall) and ``torus``
(a handle) are closed; ``mug-body`` is the procedural Mug's (seed 0) body part,
two open wall surfaces, the typical case of a part cut out of a larger mesh
(CoACD runs it with ``open_preprocess``, "off" by default).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from affsim.benchmarks.results import update_section
from affsim.importers import CoacdConfig, load_labeled_mesh
from affsim.importers.coacd_cache import DEFAULT_COACD

MESHES = ("annulus", "torus", "mug-body")


def make_mesh(name: str) -> trimesh.Trimesh:
    """A mug-sized test mesh, metres."""
    if name == "annulus":  # a mug wall: 80 mm across, 5 mm thick, 100 mm tall
        return trimesh.creation.annulus(r_min=0.035, r_max=0.04, height=0.1, sections=32)
    if name == "torus":  # a handle-like ring
        return trimesh.creation.torus(0.04, 0.01, major_sections=32, minor_sections=16)
    if name == "mug-body":
        from affsim.objects import make_object

        return make_object("Mug", 0).part("body").mesh
    raise ValueError(f"unknown mesh {name!r}; choose from {', '.join(MESHES)}")


@dataclass(frozen=True)
class CoacdBenchConfig:
    meshes: tuple[str, ...] = MESHES  # which of MESHES to time
    repeats: int = 3  # cached loads timed per mesh (the median is reported)


@dataclass(frozen=True)
class CoacdTiming:
    mesh: str
    faces: int
    watertight: bool
    pieces: int
    first_s: float  # first load, CoACD runs
    cached_s: float  # median cached load


def time_mesh(name: str, repeats: int, coacd: CoacdConfig = DEFAULT_COACD) -> CoacdTiming:
    mesh = make_mesh(name)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        path = root / f"{name}.ply"
        mesh.export(path)
        labels = root / f"{name}.json"
        labels.write_text(json.dumps({"labels": {"contain": [1] * len(mesh.faces)}}))
        kwargs = dict(category="Mug", units="m", coacd=coacd, cache_dir=root / "cache")
        t0 = time.perf_counter()
        obj = load_labeled_mesh(path, labels, **kwargs)
        first = time.perf_counter() - t0
        cached = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            load_labeled_mesh(path, labels, **kwargs)
            cached.append(time.perf_counter() - t0)
    return CoacdTiming(
        name,
        len(mesh.faces),
        bool(mesh.is_watertight),
        len(obj.pieces),
        first,
        float(np.median(cached)),
    )


def run(cfg: CoacdBenchConfig) -> list[CoacdTiming]:
    return [time_mesh(name, cfg.repeats) for name in cfg.meshes]


def to_markdown(rows: list[CoacdTiming], cfg: CoacdBenchConfig) -> str:
    c = CoacdConfig()
    lines = [
        f"`load_labeled_mesh` of one part, default CoacdConfig (threshold {c.threshold}, "
        f"max_convex_hull {c.max_convex_hull}, preprocess {c.preprocess_mode!r} closed / "
        f"{c.open_preprocess!r} open); "
        f"cached time is the median of {cfg.repeats} loads; one process.",
        "",
        "| mesh | faces | watertight | pieces | first load s | cached load s | speed-up |",
        "|---|---:|:---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r.mesh} | {r.faces} | {'yes' if r.watertight else 'no'} | {r.pieces} | "
            f"{r.first_s:.2f} | {r.cached_s:.3f} | {r.first_s / r.cached_s:.0f}x |"
        )
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--meshes", nargs="+", choices=MESHES, default=list(CoacdBenchConfig.meshes))
    p.add_argument("--repeats", type=int, default=CoacdBenchConfig.repeats)
    args = p.parse_args()
    cfg = CoacdBenchConfig(meshes=tuple(args.meshes), repeats=args.repeats)
    md = to_markdown(run(cfg), cfg)
    print(md)
    update_section(
        "coacd",
        "Mesh import: CoACD first load vs cached load",
        f"python -m affsim.benchmarks.coacd --meshes {' '.join(cfg.meshes)} --repeats {cfg.repeats}",
        md,
    )


if __name__ == "__main__":
    main()
