"""Convex collision pieces for imported parts: CoACD, cached on disk.

MuJoCo collides convex geoms only, so every imported part needs convex pieces
whose union approximates it.  A part is first split into connected components
(a chair base's four closed legs are four components, not one hull over all
of them).  A closed component with fewer than ``CoacdConfig.hull_below_faces``
faces, or one that is already convex, is its own convex hull; other closed
components go through CoACD (Wei et al., SIGGRAPH 2022).  The open components
of a part (every part cut out of one larger surface is open) are cut together
as one mesh, since only together do they bound a solid; they become a hull
only if they are tiny or flat.  CoACD takes seconds for a closed mug-sized
mesh and minutes for an open one (see benchmarks/RESULTS.md), so each result
is stored on disk and a second import of the same mesh with the same settings
reads it back without running CoACD.

Cache: one ``<sha256>.npz`` per component in the folder given by the
``cache_dir`` argument, else ``coacd/`` in affsim's cache folder
(``$AFFSIM_CACHE_DIR``, default ``~/.cache/affsim``: :func:`affsim.io.cache_dir`).  The key hashes the component's vertices (float64)
and faces (int64), every CoACD setting of :class:`CoacdConfig` and the coacd
package version, so changing any of them recomputes.  The file holds
``vertices`` (v, 3) float64, ``faces`` (f, 3) int64 (indices local to each
piece), ``vertex_counts`` (k,) and ``face_counts`` (k,) int64; it is written
atomically and read with ``allow_pickle=False``.  An unreadable file is
recomputed and overwritten.  Deleting the folder is always safe.

Budget.  CoACD's time grows quickly with the faces it cuts (1344 faces: 54 s;
an 82k-face sphere did not finish in minutes), and it has no timeout of its
own.  A component above ``CoacdConfig.max_faces`` (20,000 by default) is first
simplified to that many faces with trimesh's quadric decimation when the
``fast_simplification`` package is installed (a dependency: setup installs it), and refused with a ValueError
naming the budget otherwise.  CoACD's own effort settings are bounded too:
``mcts_iterations`` <= 1000, ``resolution`` <= 50,000 and
``preprocess_resolution`` <= 200.  And every run is bounded in wall time:
it runs in a child interpreter that is killed after ``CoacdConfig.timeout_s``
(600 s by default) with a TimeoutError naming the fixes.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import subprocess
import sys
import tempfile
import warnings
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import trimesh

from affsim.importers.hulls import is_convex, is_flat, safe_hull
from affsim.io import atomic_path
from affsim.io import cache_dir as affsim_cache_dir

MAX_FACES = 20_000  # default CoACD face budget per component (see the module docstring)
# Upper bounds of CoACD's effort settings: past them one cut takes minutes.
EFFORT_LIMITS = {"mcts_iterations": 1000, "resolution": 50_000, "preprocess_resolution": 200}
CACHE_FORMAT = "affsim-coacd-v1"  # bump when the stored layout changes
# One CoACD run may take minutes on a hard mesh (an open triangle soup); past
# this it is stopped with an error rather than left to run for hours.
DEFAULT_TIMEOUT_S = 600.0

# The CoacdConfig fields that change CoACD's output; only these enter the key.
_COACD_FIELDS = (
    "threshold",
    "max_convex_hull",
    "preprocess_mode",
    "preprocess_resolution",
    "resolution",
    "mcts_iterations",
    "seed",
)


@dataclass(frozen=True)
class CoacdConfig:
    """How imported parts are cut into convex pieces.

    Attributes:
        threshold: CoACD concavity tolerance, a fraction of the component's
            bounding-box diagonal; lower gives more, tighter pieces.
        max_convex_hull: most pieces CoACD may return per component (-1: no limit).
        preprocess_mode: CoACD's manifold remeshing before cutting closed
            components: "auto" (only if not manifold), "on" or "off".
        open_preprocess: the same for components that are not watertight,
            which every part cut out of a larger surface is.  "off" by
            default: remeshing an open surface turns it into a thin closed
            shell that takes 8-10x longer to cut (the procedural Mug's rim:
            381 s with "auto", 46 s with "off", the pieces covering all of its
            surface either way).
        preprocess_resolution: voxel resolution of that remeshing.
        resolution: surface samples CoACD uses to measure concavity.
        mcts_iterations: CoACD's tree-search iterations per cut; fewer is faster
            and coarser.
        seed: CoACD's random seed (same seed, same pieces).
        hull_below_faces: components with fewer faces skip CoACD and become
            their convex hull.
        convex_tolerance: a component whose vertices and face centres all lie
            within this fraction of its diagonal from its hull's surface counts
            as convex and skips CoACD.
        min_thickness: flat components (a single-sided panel) are thickened to
            this many metres so that their hull has volume.
        max_faces: CoACD's face budget: a component with more faces is
            simplified to this many first (needs ``fast_simplification``),
            else refused with a ValueError.
        timeout_s: wall-clock bound of one CoACD run (it runs in a child
            process, killed past this); None runs it in this process, unbounded.
    """

    threshold: float = 0.05
    max_convex_hull: int = 16
    preprocess_mode: str = "auto"
    open_preprocess: str = "off"
    preprocess_resolution: int = 50
    resolution: int = 2000
    mcts_iterations: int = 150
    seed: int = 0
    hull_below_faces: int = 50
    convex_tolerance: float = 0.01
    min_thickness: float = 1.0e-3
    max_faces: int = MAX_FACES
    timeout_s: float | None = DEFAULT_TIMEOUT_S

    def __post_init__(self) -> None:
        if self.timeout_s is not None and not (
            isinstance(self.timeout_s, int | float) and 0 < self.timeout_s < float("inf")
        ):
            raise ValueError(
                f"CoacdConfig.timeout_s must be a positive number of seconds or None, got {self.timeout_s!r}"
            )
        if not 0.0 < self.threshold <= 1.0:
            raise ValueError(f"CoacdConfig.threshold must be in (0, 1], got {self.threshold!r}")
        if self.max_convex_hull != -1 and self.max_convex_hull < 1:
            raise ValueError(
                f"CoacdConfig.max_convex_hull must be >= 1 or -1 (no limit), got {self.max_convex_hull!r}"
            )
        for name in ("preprocess_mode", "open_preprocess"):
            if getattr(self, name) not in ("auto", "on", "off"):
                raise ValueError(
                    f"CoacdConfig.{name} must be 'auto', 'on' or 'off', got {getattr(self, name)!r}"
                )
        for name, low in (("preprocess_resolution", 10), ("resolution", 100)):
            value = getattr(self, name)
            high = EFFORT_LIMITS[name]
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ValueError(
                    f"CoacdConfig.{name} must be an integer in [{low}, {high}], got {value!r}"
                )
        high = EFFORT_LIMITS["mcts_iterations"]
        if (
            isinstance(self.mcts_iterations, bool)
            or not isinstance(self.mcts_iterations, int)
            or not 1 <= self.mcts_iterations <= high
        ):
            raise ValueError(
                f"CoacdConfig.mcts_iterations must be an integer in [1, {high}], "
                f"got {self.mcts_iterations!r}"
            )
        if (
            isinstance(self.max_faces, bool)
            or not isinstance(self.max_faces, int)
            or self.max_faces < 4
        ):
            raise ValueError(
                f"CoacdConfig.max_faces must be an integer >= 4, got {self.max_faces!r}"
            )
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"CoacdConfig.seed must be a non-negative integer, got {self.seed!r}")
        if not isinstance(self.hull_below_faces, int) or self.hull_below_faces < 0:
            raise ValueError(
                f"CoacdConfig.hull_below_faces must be a non-negative integer, got {self.hull_below_faces!r}"
            )
        if not 0.0 <= self.convex_tolerance < 0.5:
            raise ValueError(
                f"CoacdConfig.convex_tolerance must be in [0, 0.5), got {self.convex_tolerance!r}"
            )
        if not self.min_thickness > 0.0:
            raise ValueError(
                f"CoacdConfig.min_thickness must be positive (metres), got {self.min_thickness!r}"
            )


DEFAULT_COACD = CoacdConfig()  # frozen, so one shared default instance is safe


def cache_root(cache_dir: str | Path | None = None) -> Path:
    """The cache folder: ``cache_dir``, else ``coacd/`` in affsim's cache folder.

    affsim's cache folder is ``$AFFSIM_CACHE_DIR``, default ``~/.cache/affsim``
    (:func:`affsim.io.cache_dir`).
    """
    if cache_dir is not None:
        return Path(cache_dir).expanduser()
    return affsim_cache_dir("coacd")


def coacd_version() -> str:
    """The installed coacd package version (part of every cache key)."""
    try:
        return importlib.metadata.version("coacd")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def cache_key(vertices: np.ndarray, faces: np.ndarray, config: CoacdConfig) -> str:
    """sha256 hex digest of the mesh, the CoACD settings and the coacd version."""
    v = np.ascontiguousarray(vertices, dtype="<f8")
    f = np.ascontiguousarray(faces, dtype="<i8")
    settings = {k: asdict(config)[k] for k in _COACD_FIELDS}
    h = hashlib.sha256()
    h.update(CACHE_FORMAT.encode())
    h.update(np.asarray(v.shape + f.shape, dtype="<i8").tobytes())
    h.update(v.tobytes())
    h.update(f.tobytes())
    h.update(json.dumps(settings, sort_keys=True).encode())
    h.update(coacd_version().encode())
    return h.hexdigest()


def _run_coacd(vertices: np.ndarray, faces: np.ndarray, config: CoacdConfig) -> list:
    """CoACD's pieces [(vertices, faces)], bounded by ``config.timeout_s``."""
    if config.timeout_s is None:
        return _run_coacd_here(vertices, faces, config)
    return _run_coacd_child(vertices, faces, config)


def _run_coacd_child(vertices: np.ndarray, faces: np.ndarray, config: CoacdConfig) -> list:
    # A child interpreter (not a fork: no inherited GL state, and no re-import
    # of the user's main script as spawn would do) that can be killed on time.
    # Arrays cross as npz files, never pickles.
    with tempfile.TemporaryDirectory(prefix="affsim-coacd-") as tmp:
        src, dst = Path(tmp) / "mesh.npz", Path(tmp) / "pieces.npz"
        np.savez(src, vertices=np.asarray(vertices, float), faces=np.asarray(faces, np.int64))
        settings = json.dumps(asdict(replace(config, timeout_s=None)))
        code = (
            "import sys; from affsim.importers.coacd_cache import _coacd_child_main; "
            "_coacd_child_main(*sys.argv[1:])"
        )
        try:
            proc = subprocess.run(
                [sys.executable, "-c", code, str(src), str(dst), settings],
                capture_output=True,
                text=True,
                timeout=config.timeout_s,
            )
        except subprocess.TimeoutExpired:
            raise TimeoutError(
                f"CoACD did not finish within {config.timeout_s:g} s on a mesh of {len(faces)} "
                "faces (a hard or open surface): import it with collision='hull', simplify or "
                "close the mesh, or raise CoacdConfig.timeout_s"
            ) from None
        if proc.returncode != 0:
            raise RuntimeError(
                f"CoACD failed on a mesh of {len(faces)} faces (exit {proc.returncode}): "
                f"{proc.stderr.strip()[-2000:]}"
            )
        with np.load(dst, allow_pickle=False) as z:
            n = int(z["count"])
            return [(z[f"v{i}"], z[f"f{i}"]) for i in range(n)]


def _coacd_child_main(src: str, dst: str, settings: str) -> None:
    """Entry point of the CoACD child: mesh npz in, pieces npz out."""
    with np.load(src, allow_pickle=False) as z:
        vertices, faces = z["vertices"], z["faces"]
    pieces = _run_coacd_here(vertices, faces, CoacdConfig(**json.loads(settings)))
    arrays = {"count": np.asarray(len(pieces))}
    for i, (v, f) in enumerate(pieces):
        arrays[f"v{i}"] = np.asarray(v, float)
        arrays[f"f{i}"] = np.asarray(f, np.int64)
    np.savez(dst, **arrays)


def _run_coacd_here(vertices: np.ndarray, faces: np.ndarray, config: CoacdConfig) -> list:
    import coacd  # imported here so that importing affsim never loads its native library

    coacd.set_log_level("error")
    return coacd.run_coacd(
        coacd.Mesh(np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int32)),
        threshold=config.threshold,
        max_convex_hull=config.max_convex_hull,
        preprocess_mode=config.preprocess_mode,
        preprocess_resolution=config.preprocess_resolution,
        resolution=config.resolution,
        mcts_iterations=config.mcts_iterations,
        seed=config.seed,
    )


def within_budget(
    vertices: np.ndarray, faces: np.ndarray, config: CoacdConfig
) -> tuple[np.ndarray, np.ndarray]:
    """The mesh CoACD may cut: itself, or simplified to ``config.max_faces`` faces.

    Raises:
        ValueError: the mesh is over the budget and no simplifier is installed.
    """
    if len(faces) <= config.max_faces:
        return vertices, faces
    mesh = trimesh.Trimesh(vertices, faces, process=False, validate=False)
    try:
        small = mesh.simplify_quadric_decimation(face_count=config.max_faces)
    except ImportError as err:
        raise ValueError(
            f"a component of {len(faces)} faces is over CoACD's face budget "
            f"(CoacdConfig.max_faces={config.max_faces}; CoACD takes minutes to hours above it) "
            f"and no mesh simplifier is installed ({err}). Simplify the mesh first "
            f"(pip install fast_simplification, then trimesh's "
            f"mesh.simplify_quadric_decimation(face_count={config.max_faces}), or Blender's "
            f"Decimate), pass collision='hull' for one hull per component, or raise "
            f"CoacdConfig(max_faces=...) knowing that CoACD may run for a long time"
        ) from None
    return np.asarray(small.vertices, dtype=float), np.asarray(small.faces, dtype=np.int64)


def _read_cache(path: Path) -> list[np.ndarray] | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            verts, vcount = data["vertices"], data["vertex_counts"]
            if verts.ndim != 2 or verts.shape[1] != 3 or int(vcount.sum()) != len(verts):
                raise ValueError("inconsistent arrays")
            return np.split(verts, np.cumsum(vcount)[:-1])
    except (OSError, ValueError, KeyError) as err:
        warnings.warn(
            f"ignoring unreadable CoACD cache file {path} ({err}); recomputing", stacklevel=3
        )
        return None


def _write_cache(path: Path, pieces: list[tuple[np.ndarray, np.ndarray]]) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        # A file handle, not a name: np.savez would append ".npz" to the temp name.
        np.savez(
            fh,
            vertices=np.concatenate([v for v, _ in pieces]).astype(np.float64),
            faces=np.concatenate([f for _, f in pieces]).astype(np.int64),
            vertex_counts=np.array([len(v) for v, _ in pieces], dtype=np.int64),
            face_counts=np.array([len(f) for _, f in pieces], dtype=np.int64),
        )


def decompose(
    vertices: np.ndarray,
    faces: np.ndarray,
    config: CoacdConfig = DEFAULT_COACD,
    cache_dir: str | Path | None = None,
) -> tuple[trimesh.Trimesh, ...]:
    """CoACD convex pieces of one mesh, read from the cache when present.

    Args:
        vertices: (v, 3) float positions, metres.
        faces: (f, 3) int triangle indices.
        config: CoACD settings (they are part of the cache key).
        cache_dir: cache folder; see :func:`cache_root`.

    Returns:
        Convex meshes with outward winding whose union approximates the solid.
    """
    vertices, faces = within_budget(vertices, faces, config)
    path = cache_root(cache_dir) / f"{cache_key(vertices, faces, config)}.npz"
    hull_points = _read_cache(path) if path.exists() else None
    if hull_points is None:
        raw = _run_coacd(vertices, faces, config)
        if not raw:
            raise RuntimeError(
                f"CoACD returned no pieces for a mesh of {len(faces)} faces; check that the part is not empty"
            )
        raw = [(np.asarray(v, float), np.asarray(f, np.int64)) for v, f in raw]
        _write_cache(path, raw)
        hull_points = [v for v, _ in raw]
    # Re-hull: CoACD's pieces are hulls already, this only fixes their winding.
    return tuple(safe_hull(p, config.min_thickness) for p in hull_points)


def convex_pieces(
    mesh: trimesh.Trimesh,
    config: CoacdConfig = DEFAULT_COACD,
    cache_dir: str | Path | None = None,
    *,
    use_coacd: bool = True,
) -> tuple[trimesh.Trimesh, ...]:
    """Convex collision pieces of one part.

    Args:
        mesh: the part's surface, metres.
        config: CoACD settings and the small/convex shortcuts.
        cache_dir: cache folder; see :func:`cache_root`.
        use_coacd: ``False`` gives one hull per connected component and never
            calls CoACD (fast, but a concave component is filled in).

    Closed components are handled one by one (hull if small or convex, else
    CoACD with ``preprocess_mode``); all open components together form one
    mesh for CoACD with ``open_preprocess`` (hull if small or flat).

    Returns:
        At least one convex mesh.
    """
    if len(mesh.faces) == 0:
        raise ValueError("cannot make collision pieces for a part with no faces")
    comps = mesh.split(only_watertight=False)
    if not use_coacd:
        return tuple(safe_hull(c.vertices, config.min_thickness) for c in comps)
    pieces: list[trimesh.Trimesh] = []
    for comp in (c for c in comps if c.is_watertight):
        if len(comp.faces) < config.hull_below_faces or is_convex(comp, config.convex_tolerance):
            pieces.append(safe_hull(comp.vertices, config.min_thickness))
        else:
            pieces.extend(decompose(comp.vertices, comp.faces, config, cache_dir))
    surfaces = [c for c in comps if not c.is_watertight]
    if surfaces:
        # Open surfaces bound a solid only together (a wall's outside and its
        # inside), so they are cut as one mesh and never replaced by their
        # hull just because they lie on it: a mug wall's hull is a full cylinder.
        rest = surfaces[0] if len(surfaces) == 1 else trimesh.util.concatenate(surfaces)
        if len(rest.faces) < config.hull_below_faces or is_flat(
            rest.vertices, config.min_thickness
        ):
            pieces.append(safe_hull(rest.vertices, config.min_thickness))
        else:
            # The mode CoACD actually runs with is what enters the cache key.
            run = replace(config, preprocess_mode=config.open_preprocess)
            pieces.extend(decompose(rest.vertices, rest.faces, run, cache_dir))
    return tuple(pieces)
