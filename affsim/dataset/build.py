"""``affsim dataset build``: a deterministic, resumable IRAS/ROPS dataset on disk.

Layout of ``DIR``::

    build_config.json                 the settings (a resumed build must match)
    shards/{split}/{Category}_{k:03d}.npz
    manifest.json                     written last: version, seed, counts, shards

Shapes are split by shape (never by view or question): within each category
the shape indices are shuffled with the dataset seed and cut by
``split_fractions``.  Every shard is a pure function of (settings, category,
chunk), written atomically, so an interrupted build resumes by skipping the
shards that exist.  Each shard's sha256 is recorded in the manifest.  On
resume every existing shard is read back and checked (its manifest checksum
when a manifest is there, then its content: the expected shapes, array
lengths, finite points; see :mod:`affsim.dataset.shard`); a bad one is rebuilt
with a log line naming it.  Shards without a ``build_config.json`` beside
them are never reused: their settings are unknown.
"""

from __future__ import annotations

import hashlib
import json
import logging
import multiprocessing
import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

import affsim
from affsim import vocab
from affsim.dataset.shapes import make_record
from affsim.dataset.shard import (
    ShardError,
    file_sha256,
    read_shard,
    write_shard,
    write_shard_bytes,
)
from affsim.io import remove_stale_temporaries, write_json
from affsim.objects import make_object
from affsim.ray_backend import check_backend
from affsim.vocab import SPLITS

log = logging.getLogger(__name__)

VIEWS = ("full", "partial")


@dataclass(frozen=True)
class BuildConfig:
    """Settings of one dataset build."""

    out: str  # output folder
    shapes_per_category: int = 20  # procedural shapes per category (all splits)
    seed: int = 0  # dataset seed: object seeds, splits and sampling derive from it
    views: tuple[str, ...] = VIEWS  # "full" and/or "partial"
    categories: tuple[str, ...] = vocab.CATEGORIES  # categories to include
    n_points: int = 2048  # points per cloud
    n_views: int = 4  # partial views per shape
    shard_size: int = 16  # shapes per shard file
    split_fractions: tuple[float, float, float] = (0.7, 0.1, 0.2)  # train, val, test
    workers: int = 1  # processes (local) or Ray CPUs (a Ray this starts) building shards
    backend: str = "local"  # "local" (processes on this machine) or "ray"
    address: str | None = None  # ray: a running cluster ("auto", "ray://..."); None: start one

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "categories", tuple(vocab.canonical_category(c) for c in self.categories)
        )
        object.__setattr__(self, "views", tuple(self.views))
        bad = [v for v in self.views if v not in VIEWS]
        if bad or not self.views:
            raise ValueError(f"views must be a non-empty subset of {VIEWS}, got {self.views}")
        check_backend(self.backend, self.address, self.workers)
        for name in ("shapes_per_category", "n_points", "n_views", "shard_size", "workers"):
            value = getattr(self, name)
            if not isinstance(value, int) or value <= 0:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        fr = tuple(float(f) for f in self.split_fractions)
        if len(fr) != 3 or min(fr) < 0 or abs(sum(fr) - 1.0) > 1e-6:
            raise ValueError(
                f"split_fractions must be three non-negative numbers summing to 1, got {self.split_fractions}"
            )
        object.__setattr__(self, "split_fractions", fr)

    def identity(self) -> dict:
        """The settings that determine the content (not where or how fast)."""
        d = asdict(self)
        d.pop("out")
        for how in ("workers", "backend", "address"):
            d.pop(how)
        d["categories"] = list(self.categories)
        d["views"] = list(self.views)
        d["split_fractions"] = list(self.split_fractions)
        return d


@dataclass(frozen=True)
class ShardSpec:
    """One shard: a chunk of one category's shapes in one split."""

    split: str
    category: str
    chunk: int
    indices: tuple[int, ...] = field(repr=False)

    @property
    def relpath(self) -> str:
        return f"shards/{self.split}/{self.category}_{self.chunk:03d}.npz"


@dataclass(frozen=True)
class BuildResult:
    """What a build did."""

    out: Path
    manifest: dict
    built_shards: int
    skipped_shards: int
    seconds: float


def object_seed(dataset_seed: int, category: str, index: int) -> int:
    """The procedural seed of shape ``index`` of ``category`` in a dataset."""
    ss = np.random.SeedSequence([dataset_seed, vocab.CATEGORY_INDEX[category], index, 0])
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def shape_id(category: str, seed: int) -> str:
    return f"{category}-{seed:010d}"


def assign_splits(cfg: BuildConfig, category: str) -> dict[str, list[int]]:
    """Shape indices of ``category`` per split (disjoint, deterministic)."""
    n = cfg.shapes_per_category
    rng = np.random.default_rng(
        np.random.SeedSequence([cfg.seed, vocab.CATEGORY_INDEX[category], 7])
    )
    order = rng.permutation(n)
    n_train = round(cfg.split_fractions[0] * n)
    n_val = round(cfg.split_fractions[1] * n)
    if n >= 3 and cfg.split_fractions[2] > 0 and n_train + n_val >= n:
        n_train = max(n_train - 1, 1)  # every split with a share gets a shape
    cuts = {
        "train": order[:n_train],
        "val": order[n_train : n_train + n_val],
        "test": order[n_train + n_val :],
    }
    return {k: sorted(int(i) for i in v) for k, v in cuts.items()}


def plan(cfg: BuildConfig) -> list[ShardSpec]:
    specs = []
    for cat in cfg.categories:
        for split, idx in assign_splits(cfg, cat).items():
            for c, start in enumerate(range(0, len(idx), cfg.shard_size)):
                specs.append(ShardSpec(split, cat, c, tuple(idx[start : start + cfg.shard_size])))
    return specs


def shard_arrays(cfg: BuildConfig, spec: ShardSpec) -> dict[str, np.ndarray]:
    """One shard's arrays: a pure function of the settings and the spec."""
    records, ids, seeds, part_names, part_affs = [], [], [], [], []
    for i in spec.indices:
        seed = object_seed(cfg.seed, spec.category, i)
        obj = make_object(spec.category, seed)
        rng = np.random.default_rng(
            np.random.SeedSequence([cfg.seed, vocab.CATEGORY_INDEX[spec.category], i, 1])
        )
        records.append(
            make_record(
                obj, rng, n_points=cfg.n_points, n_views=cfg.n_views, partial="partial" in cfg.views
            )
        )
        ids.append(shape_id(spec.category, seed))
        seeds.append(seed)
        part_names.append("|".join(obj.part_names))
        part_affs.append("|".join(",".join(sorted(p.affordances)) for p in obj.parts))
    arrays = {
        "category": np.array(spec.category),
        "shape_ids": np.array(ids),
        "object_seeds": np.array(seeds, dtype=np.int64),
        "part_names": np.array(part_names),
        "part_affordances": np.array(part_affs),
    }
    fields = []
    if "full" in cfg.views:
        fields += ["full_points", "full_labels", "full_soft", "full_part_ids"]
    if "partial" in cfg.views:
        fields += [
            "partial_points",
            "partial_labels",
            "partial_soft",
            "partial_part_ids",
            "view_dirs",
        ]
    for name in fields:
        arrays[name] = np.stack([getattr(r, name) for r in records])
    return arrays


def build_shard(cfg: BuildConfig, spec: ShardSpec) -> dict:
    """Build one shard's arrays and write them atomically; return its summary."""
    digest = write_shard(Path(cfg.out) / spec.relpath, shard_arrays(cfg, spec))
    return _manifest_entry(spec, _expected_ids(cfg, spec), digest)


def save_encoded_shard(cfg: BuildConfig, spec: ShardSpec, data: bytes) -> dict:
    """Write a shard encoded elsewhere (a Ray worker) atomically; return its summary."""
    digest = write_shard_bytes(Path(cfg.out) / spec.relpath, data)
    return _manifest_entry(spec, _expected_ids(cfg, spec), digest)


def _build_shard_star(args: tuple[BuildConfig, ShardSpec]) -> dict:
    return build_shard(*args)


def _expected_ids(cfg: BuildConfig, spec: ShardSpec) -> list[str]:
    return [shape_id(spec.category, object_seed(cfg.seed, spec.category, i)) for i in spec.indices]


def _recorded_checksums(out: Path, identity: dict) -> dict[str, str]:
    """Shard checksums of an earlier manifest of the same settings, by path."""
    path = out / "manifest.json"
    try:
        manifest = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(manifest, dict) or manifest.get("config") != identity:
        return {}
    return {
        sh["path"]: sh["sha256"]
        for sh in manifest.get("shards", [])
        if isinstance(sh, dict) and isinstance(sh.get("sha256"), str) and "path" in sh
    }


def _summary_of_existing(cfg: BuildConfig, spec: ShardSpec, sha256: str | None) -> dict | None:
    """The summary of a shard already on disk, or None (logged) if it must be rebuilt."""
    path = Path(cfg.out) / spec.relpath
    ids = _expected_ids(cfg, spec)
    try:
        arrays = read_shard(path, sha256=sha256, category=spec.category, shape_ids=ids)
        fields = [f"{v}_points" for v in cfg.views]
        shapes = {f: arrays[f].shape for f in fields if f in arrays}
        want = {"full_points": (len(ids), cfg.n_points, 3)}
        want["partial_points"] = (len(ids), cfg.n_views, cfg.n_points, 3)
        if sorted(shapes) != sorted(fields) or any(shapes[f] != want[f] for f in fields):
            raise ShardError(
                f"dataset shard {path} has clouds {shapes}, the settings ask for "
                f"{ {f: want[f] for f in fields} }"
            )
        if "category" not in arrays:
            raise ShardError(f"dataset shard {path} has no category entry (an older format)")
    except ShardError as err:
        log.warning("rebuilding shard %s: %s", path, err)
        return None
    digest = sha256 if sha256 is not None else file_sha256(path)
    return _manifest_entry(spec, ids, digest)


def _check_resume(cfg: BuildConfig) -> None:
    out = Path(cfg.out)
    path = out / "build_config.json"
    identity = cfg.identity()
    if not path.exists():
        leftovers = sorted(p.name for p in (out / "shards").rglob("*.npz"))
        if leftovers or (out / "manifest.json").exists():
            raise ValueError(
                f"{out} holds dataset files ({len(leftovers)} shards"
                f"{', a manifest.json' if (out / 'manifest.json').exists() else ''}) but no "
                "build_config.json, so the settings they were built with are unknown and they "
                "cannot be reused: delete the folder to rebuild, restore its build_config.json, "
                "or use a new --out folder"
            )
    if path.exists():
        old = json.loads(path.read_text())
        if old != identity:
            diff = {k: (old.get(k), v) for k, v in identity.items() if old.get(k) != v}
            raise ValueError(
                f"{cfg.out} holds a build with other settings {diff} (old, new); "
                "use a new --out folder or delete this one to rebuild"
            )
    else:
        write_json(path, identity)


def make_manifest(
    identity: dict, seed: int | None, views: list[str], shards: list[dict], source: str
) -> dict:
    """The manifest of a dataset folder from its shard summaries."""
    counts: dict[str, Counter] = {s: Counter() for s in SPLITS}
    aff_counts: dict[str, Counter] = {s: Counter() for s in SPLITS}
    for sh in shards:
        n = len(sh["shape_ids"])
        counts[sh["split"]][sh["category"]] += n
        for a in vocab.category_affordances(sh["category"]):
            aff_counts[sh["split"]][a] += n
    digest = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:16]
    return {
        "format": "affsim-dataset-v1",
        "affsim_version": affsim.__version__,
        "source": source,
        "seed": seed,
        "config": identity,
        "config_digest": digest,
        "views": list(views),
        "shapes_per_split": {s: sum(counts[s].values()) for s in SPLITS},
        "shapes_per_category": {s: dict(sorted(counts[s].items())) for s in SPLITS},
        "shapes_per_affordance": {
            s: {a: aff_counts[s][a] for a in vocab.AFFORDANCES if aff_counts[s][a]} for s in SPLITS
        },
        "shards": sorted(shards, key=lambda d: d["path"]),
    }


def build(cfg: BuildConfig, *, progress: bool = True) -> BuildResult:
    """Build (or resume) the dataset described by ``cfg``.

    Raises:
        ValueError: if ``cfg.out`` holds a build with different settings, or
            shards without the ``build_config.json`` that says which.
    """
    start = time.perf_counter()
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    # A write SIGKILLed before its rename leaves its temporary; the file itself is redone.
    for tmp in remove_stale_temporaries(out):
        log.info("removed %s, a write that did not finish", tmp)
    _check_resume(cfg)
    specs = plan(cfg)
    recorded = _recorded_checksums(out, cfg.identity())
    done, todo, summaries = [], [], []
    for spec in specs:
        summary = None
        if (out / spec.relpath).exists():
            summary = _summary_of_existing(cfg, spec, recorded.get(spec.relpath))
        if summary is None:
            todo.append(spec)
        else:
            done.append(spec)
            summaries.append(summary)
    total = sum(len(s.indices) for s in specs)
    bar = tqdm(
        total=total,
        initial=sum(len(s.indices) for s in done),
        unit="shape",
        desc="dataset",
        disable=not progress,
    )
    if cfg.backend == "ray" and todo:
        from affsim.dataset.build_ray import build_on_ray

        # shards come back as bytes and are written here, as each one finishes
        for spec, data in build_on_ray(cfg, todo):
            summaries.append(save_encoded_shard(cfg, spec, data))
            bar.update(len(spec.indices))
    elif cfg.workers > 1 and len(todo) > 1:
        ctx = multiprocessing.get_context("spawn")
        with ctx.Pool(cfg.workers) as pool:
            for summary in pool.imap_unordered(_build_shard_star, [(cfg, s) for s in todo]):
                summaries.append(summary)
                bar.update(len(summary["shape_ids"]))
    else:
        for spec in todo:
            summaries.append(build_shard(cfg, spec))
            bar.update(len(spec.indices))
    bar.close()
    manifest = make_manifest(cfg.identity(), cfg.seed, list(cfg.views), summaries, "procedural")
    write_json(out / "manifest.json", manifest)
    return BuildResult(out, manifest, len(todo), len(done), time.perf_counter() - start)


def _manifest_entry(spec: ShardSpec, ids: list[str], digest: str) -> dict:
    """A shard's row in the manifest (written after a build or a checked resume)."""
    return {
        "path": spec.relpath,
        "split": spec.split,
        "category": spec.category,
        "shape_ids": ids,
        "sha256": digest,
    }
