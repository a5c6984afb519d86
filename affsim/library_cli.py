"""``affsim import`` and ``affsim objects --library``: the object library's commands.

``affsim import MESH --labels SIDECAR --category NAME --out LIB`` imports a
mesh (repaired, placed, decomposed with the CoACD cache) into the library
folder ``LIB`` (:mod:`affsim.library`) and prints its mass.  ``MESH`` may also
be a PartNet shape folder (``result.json`` and ``objs/``) or a folder of
meshes, each with its sidecar beside it (``NAME.labels.json``,
``NAME.labels.npz``, ``NAME.json`` or ``NAME.npz``).  Every object is built
before any is written, so a bad one leaves the library as it was.
``--check`` then runs the oracle in Grasp-v1 on each object written
(:mod:`affsim.envs.library_check`, found by name: affsim never imports envs).

``affsim objects --library LIB`` lists a library's objects.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from affsim import vocab

if TYPE_CHECKING:  # the heavy modules load when a command runs, not for `affsim --help`
    from affsim.importers.build import ImportPhysics
    from affsim.objects.labeled import LabeledObject

# The choices of affsim.importers.placement.UNITS, UP_AXES and affsim.importers.build.COLLISIONS
# (copied so that the parser imports no mesh code; a test keeps them equal).
UNITS = ("m", "cm", "mm", "auto", "fit")
UP_AXES = ("z", "y")
COLLISIONS = ("coacd", "hull")
MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
SIDECAR_SUFFIXES = (".labels.json", ".labels.npz", ".json", ".npz")
PARTNET_TREES = ("result.json", "result_after_merging.json")
CHECK_MODULE = "affsim.envs.library_check"  # the oracle check lives on the envs side


@dataclass(frozen=True)
class ImportConfig:
    """``affsim import``."""

    mesh: Path  # a mesh file, a PartNet shape folder, or a folder of meshes with sidecars
    category: str  # one of the 23 or a new name ("Kettle")
    out: Path  # the library folder (made if new or empty)
    labels: Path | None = None  # the sidecar of a mesh file (None: MESH is a folder)
    object_id: str | None = None  # the object's id in the library (None: the mesh's stem)
    units: str = "auto"  # "m", "cm", "mm", "auto" or "fit"
    scale: float = 1.0  # extra factor after the unit
    up: str = "z"  # the mesh's up axis (a PartNet folder: "y" is usual)
    collision: str = "coacd"  # "coacd" (cached) or "hull"
    physics: ImportPhysics | None = None  # mass, density, ... (None: none given)
    replace: bool = False  # overwrite an object of the same id
    check: bool = False  # run the oracle in Grasp-v1 on each object written
    check_episodes: int = 10  # episodes per grasp-type affordance of the check

    def __post_init__(self) -> None:
        from affsim.importers.build import ImportPhysics

        vocab.object_category(self.category)
        if self.physics is None:
            object.__setattr__(self, "physics", ImportPhysics())
        if self.check_episodes < 1:
            raise ValueError(f"--check-episodes must be positive, got {self.check_episodes}")
        if self.labels is None and self.mesh.is_file():
            raise ValueError(
                f"{self.mesh} is a mesh file: give its label sidecar with --labels SIDECAR "
                "(formats in affsim.importers.mesh)"
            )
        if self.labels is not None and self.mesh.is_dir():
            raise ValueError(
                f"{self.mesh} is a folder: its meshes' sidecars are read from beside them, "
                "so drop --labels (or give one mesh file)"
            )
        if self.object_id is not None and self.mesh.is_dir() and not _is_partnet(self.mesh):
            raise ValueError(
                "--id names one object; a folder of meshes takes each mesh's file name as its id"
            )


@dataclass(frozen=True)
class Imported:
    """One object written to the library.

    Attributes:
        object_id: its id.
        path: its folder.
        mass: the mass line (total and per part).
        checks: the oracle check's lines ([] without ``--check``).
    """

    object_id: str
    path: Path
    mass: str
    checks: tuple[str, ...] = ()


def _is_partnet(folder: Path) -> bool:
    return any((folder / t).is_file() for t in PARTNET_TREES)


def _sidecar(mesh: Path) -> Path:
    stem = mesh.name[: -len(mesh.suffix)]
    for suffix in SIDECAR_SUFFIXES:
        candidate = mesh.with_name(stem + suffix)
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(
        f"{mesh} has no label sidecar beside it; name it {stem}.labels.json (or "
        f"{', '.join(stem + s for s in SIDECAR_SUFFIXES[1:])})"
    )


def _kwargs(cfg: ImportConfig) -> dict:
    return {
        "units": cfg.units,
        "scale": cfg.scale,
        "up": cfg.up,
        "collision": cfg.collision,
    }


def build_objects(cfg: ImportConfig) -> list[tuple[str, LabeledObject]]:
    """(id, object) of everything ``cfg.mesh`` holds, built (nothing written)."""
    from affsim.importers.mesh import load_labeled_mesh
    from affsim.importers.partnet import load_partnet_folder
    from affsim.library import default_object_id

    phys = cfg.physics

    def one(mesh: Path, labels: Path) -> LabeledObject:
        return load_labeled_mesh(
            mesh,
            labels,
            category=cfg.category,
            material=phys.material,
            mass=phys.mass,
            part_masses=phys.part_masses,
            density=phys.density,
            friction=phys.friction,
            hollow=phys.hollow,
            wall_thickness=phys.wall_thickness,
            **_kwargs(cfg),
        )

    if not cfg.mesh.exists():
        raise FileNotFoundError(f"{cfg.mesh} does not exist: give a mesh file or a folder")
    if cfg.mesh.is_file():
        assert cfg.labels is not None
        obj = one(cfg.mesh, cfg.labels)
        return [(cfg.object_id or default_object_id(obj, cfg.mesh), obj)]
    if _is_partnet(cfg.mesh):
        tree = next(t for t in PARTNET_TREES if (cfg.mesh / t).is_file())
        obj = load_partnet_folder(
            cfg.mesh, cfg.category, tree_file=tree, physics=cfg.physics, **_kwargs(cfg)
        )
        return [(cfg.object_id or default_object_id(obj, cfg.mesh.name), obj)]
    meshes = sorted(p for p in cfg.mesh.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
    if not meshes:
        raise FileNotFoundError(
            f"{cfg.mesh} holds no mesh files ({', '.join(MESH_SUFFIXES)}) and is not a PartNet "
            f"folder ({' or '.join(PARTNET_TREES)})"
        )
    built = [(m, one(m, _sidecar(m))) for m in meshes]
    return [(default_object_id(obj, m), obj) for m, obj in built]


def _check(obj: LabeledObject, object_id: str, episodes: int) -> tuple[str, ...]:
    try:
        module = importlib.import_module(CHECK_MODULE)
    except ImportError as err:
        raise RuntimeError(
            f"--check needs affsim's environments ({CHECK_MODULE}: {err}); install affsim "
            "with its envs, or import without --check"
        ) from None
    checks = module.oracle_grasp_check(obj, object_id, episodes=episodes)
    if not checks:
        return (f"  check {object_id}: no grasp, wrap_grasp or lift region to grasp",)
    return tuple(c.line() for c in checks)


def run_import(cfg: ImportConfig) -> list[Imported]:
    """Import ``cfg.mesh`` into the library ``cfg.out``; returns what was written."""
    from affsim.importers.physical import describe
    from affsim.library import read_object, write_object

    built = build_objects(cfg)
    ids = [oid for oid, _ in built]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ValueError(f"{cfg.mesh}: two meshes would get the ids {dup}; rename one")
    out = []
    for oid, obj in built:
        path = write_object(cfg.out, obj, oid, replace=cfg.replace)
        stored = read_object(path)  # what the envs will load
        checks = _check(stored, oid, cfg.check_episodes) if cfg.check else ()
        out.append(Imported(oid, path, describe(stored.parts), checks))
    return out


def format_import(done: Sequence[Imported]) -> str:
    """What ``affsim import`` prints."""
    lines = []
    for d in done:
        lines.append(f"wrote {d.path}  mass {d.mass}")
        lines += d.checks
    return "\n".join(lines)


def load_shown(name: str, seed: int, library: Path | None) -> LabeledObject:
    """What ``affsim show`` draws: object ``name`` of ``library``, else procedural ``(name, seed)``."""
    from affsim.library import library_entries, read_object

    if library is None:
        from affsim.objects import make_object

        return make_object(name, seed)
    folder = Path(library) / name
    if not folder.is_dir():
        ids = ", ".join(e.object_id for e in library_entries(library)) or "none"
        raise FileNotFoundError(f"{library} has no object {name!r}; its objects: {ids}")
    return read_object(folder)


def describe_object(obj: LabeledObject) -> str:
    """A few lines on an object: category, parts, affordances and mass (``affsim show``)."""
    from affsim.importers.physical import describe

    return (
        f"{obj.category}: parts {', '.join(obj.part_names)}; affordances "
        f"{', '.join(obj.affordances) or 'none'}; mass {describe(obj.parts)}"
    )


def format_library(lib: str | Path) -> str:
    """``affsim objects --library LIB``: one line per object."""
    from affsim.library import library_entries

    entries = library_entries(lib)
    if not entries:
        return f"{lib}: no objects"
    width = max(len(e.object_id) for e in entries)
    lines = [f"{lib}: {len(entries)} object(s)"]
    for e in entries:
        lines.append(
            f"  {e.object_id:<{width}}  {e.category:<12} {e.mass_kg:7.3f} kg  parts: "
            f"{', '.join(e.parts)}  affordances: {', '.join(e.affordances) or '-'}"
        )
    return "\n".join(lines)


# ------------------------------------------------------------------ argparse


def _part_mass(text: str) -> tuple[str, float]:
    name, sep, kg = text.partition("=")
    try:
        if not sep or not name:
            raise ValueError
        return name, float(kg)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--part-mass must be PART=KG (e.g. handle=0.1), got {text!r}"
        ) from None


def add_import_parser(sub) -> argparse.ArgumentParser:
    """Add ``import`` to the ``affsim`` subparsers; its ``handler`` returns what to print."""
    p = sub.add_parser(
        "import",
        help="import a labelled mesh (or a PartNet folder, or a folder of meshes) into an object library",
        description=__doc__.split("\n\n")[1],
    )
    p.add_argument("mesh", type=Path, help="mesh file, PartNet shape folder, or folder of meshes")
    p.add_argument("--labels", type=Path, default=None, help="label sidecar of a mesh file")
    p.add_argument("--category", required=True, help="one of the 23 or a new name (Kettle)")
    p.add_argument("--out", type=Path, required=True, help="library folder (made if new)")
    p.add_argument("--id", dest="object_id", default=None, help="object id (default: mesh stem)")
    p.add_argument("--units", default="auto", choices=UNITS, help="the mesh's unit")
    p.add_argument("--scale", type=float, default=1.0, help="extra scale after the unit")
    p.add_argument("--up", default="z", choices=UP_AXES, help="the mesh's up axis")
    p.add_argument("--collision", default="coacd", choices=COLLISIONS, help="collision pieces")
    p.add_argument("--material", default=None, help="material of parts the sidecar gives none")
    p.add_argument("--mass", type=float, default=None, help="total mass, kg")
    p.add_argument(
        "--part-mass", type=_part_mass, action="append", default=[], help="PART=KG (repeatable)"
    )
    p.add_argument("--density", type=float, default=None, help="kg/m^3 for every part")
    p.add_argument("--friction", type=float, default=None, help="sliding friction (default 0.8)")
    hollow = p.add_mutually_exclusive_group()
    hollow.add_argument(
        "--hollow",
        dest="hollow",
        action="store_const",
        const=True,
        default=None,
        help="thin-walled shells (default for a new category)",
    )
    hollow.add_argument(
        "--solid",
        dest="hollow",
        action="store_const",
        const=False,
        help="solid parts (default for the 23 categories)",
    )
    p.add_argument("--wall-thickness", type=float, default=None, help="shell wall, m")
    p.add_argument("--replace", action="store_true", help="overwrite an object of the same id")
    p.add_argument("--check", action="store_true", help="run the oracle in Grasp-v1 on it")
    p.add_argument("--check-episodes", type=int, default=10, help="episodes per affordance")
    p.set_defaults(handler=main_import)
    return p


def config_from_args(args: argparse.Namespace) -> ImportConfig:
    """The ImportConfig of parsed ``import`` arguments."""
    from affsim.importers.build import ImportPhysics

    physics = ImportPhysics(
        mass=args.mass,
        part_masses=dict(args.part_mass),
        density=args.density,
        friction=args.friction,
        hollow=args.hollow,
        wall_thickness=args.wall_thickness,
        material=args.material,
    )
    return ImportConfig(
        mesh=args.mesh,
        category=args.category,
        out=args.out,
        labels=args.labels,
        object_id=args.object_id,
        units=args.units,
        scale=args.scale,
        up=args.up,
        collision=args.collision,
        physics=physics,
        replace=args.replace,
        check=args.check,
        check_episodes=args.check_episodes,
    )


def main_import(args: argparse.Namespace) -> str:
    """Run ``affsim import``; returns what to print."""
    return format_import(run_import(config_from_args(args)))


def add_objects_library_args(parser: argparse.ArgumentParser) -> None:
    """Add ``--library LIB`` to ``affsim objects``."""
    parser.add_argument(
        "--library", type=Path, default=None, help="list the objects of this library folder"
    )
