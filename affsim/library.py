"""An object library on disk: imported, repaired, decomposed objects ready for the envs.

Layout (format version :data:`VERSION`)::

    LIB/library.json            {"format": "affsim-object-library", "version": 1}
    LIB/<id>/object.json        category, parts (affordances, material, physics),
                                params, mass, joints, the arrays' sha256
    LIB/<id>/arrays.npz         each part's visual mesh and convex pieces

An object folder is written whole into a hidden temporary folder beside it
and renamed into place, so a failed or interrupted write leaves nothing
half-written: the library holds the object or it does not.  Reading checks
the version and the arrays' checksum; a library written by another version
is refused with the fix, never half understood.  Objects read back exactly
(vertices, faces and pieces bit for bit), and an articulated object with
its joints, so they compile to the same model.  A manifest written before
joints were stored reads as a static object.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from affsim import vocab
from affsim.io import atomic_dir, read_json_object, write_json
from affsim.objects.joints import Joint
from affsim.objects.labeled import LabeledObject, Part
from affsim.objects.mass import PartPhysics

FORMAT = "affsim-object-library"
OBJECT_FORMAT = "affsim-object"
VERSION = 1
LIBRARY_FILE = "library.json"
OBJECT_FILE = "object.json"
ARRAYS_FILE = "arrays.npz"
_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


@dataclass(frozen=True)
class LibraryEntry:
    """One object of a library as its manifest describes it (no meshes loaded).

    Attributes:
        object_id: the folder name.
        category: the object's category.
        parts: part names.
        affordances: affordances on any part, vocab order.
        mass_kg: total mass.
        path: the object's folder.
    """

    object_id: str
    category: str
    parts: tuple[str, ...]
    affordances: tuple[str, ...]
    mass_kg: float
    path: Path


def check_object_id(object_id: str) -> str:
    """Validate an object id (the folder name): letters, digits, '.', '_', '-'."""
    if not isinstance(object_id, str) or not _ID.fullmatch(object_id):
        raise ValueError(
            f"object id must be 1-64 letters, digits, '.', '_' or '-' starting with a letter "
            f"or digit (it names the object's folder), got {object_id!r}"
        )
    return object_id


def default_object_id(obj: LabeledObject, source: str | Path | None = None) -> str:
    """The id an object gets when none is given: its source file's stem, else its category."""
    stem = Path(source).stem if source else obj.category
    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", stem.split(".")[0]).strip("-._") or "object"
    return check_object_id(slug[:64].lower())


def _version_error(where: Path, doc: Any) -> ValueError:
    got = doc.get("version") if isinstance(doc, dict) else None
    return ValueError(
        f"{where} is an affsim object library of format version {got!r}; this affsim reads "
        f"version {VERSION}: re-import the objects into a new folder (affsim import MESH "
        "--labels SIDECAR --category NAME --out NEWLIB), or use the affsim that wrote it"
    )


def _read_json(path: Path, what: str) -> dict:
    try:
        return read_json_object(path, f"the {what} is damaged; re-import the object")
    except OSError as err:
        raise ValueError(f"{path}: unreadable {what} ({err}); re-import the object") from None


def check_library(lib: str | Path) -> Path:
    """The library folder, its version checked.

    Raises:
        FileNotFoundError: no such folder, or no ``library.json`` in it.
        ValueError: another format or version.
    """
    lib = Path(lib)
    marker = lib / LIBRARY_FILE
    if not lib.is_dir():
        raise FileNotFoundError(
            f"object library {lib} does not exist; make one with "
            f"affsim import MESH --labels SIDECAR --category NAME --out {lib}"
        )
    if not marker.is_file():
        raise FileNotFoundError(
            f"{lib} is not an affsim object library (no {LIBRARY_FILE}); give a folder that "
            "affsim import wrote, or a new or empty folder to --out"
        )
    doc = _read_json(marker, "library manifest")
    if doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise _version_error(lib, doc)
    return lib


def open_library(lib: str | Path) -> Path:
    """The library folder for writing: made (with its manifest) if new or empty.

    Raises:
        ValueError: a folder of another library version.
        FileExistsError: a non-empty folder that is not a library.
    """
    lib = Path(lib)
    if lib.exists() and not lib.is_dir():
        raise FileExistsError(f"{lib} is a file; give a folder for the object library")
    if lib.is_dir() and (lib / LIBRARY_FILE).exists():
        return check_library(lib)
    if lib.is_dir() and any(not p.name.startswith(".") for p in lib.iterdir()):
        raise FileExistsError(
            f"{lib} holds files but is not an affsim object library (no {LIBRARY_FILE}); "
            "give a new or empty folder, or an existing library"
        )
    lib.mkdir(parents=True, exist_ok=True)
    write_json(lib / LIBRARY_FILE, {"format": FORMAT, "version": VERSION})
    return lib


# ------------------------------------------------------------------ writing


def _arrays(obj: LabeledObject) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for i, part in enumerate(obj.parts):
        out[f"part{i}_vertices"] = np.asarray(part.mesh.vertices, dtype=np.float64)
        out[f"part{i}_faces"] = np.asarray(part.mesh.faces, dtype=np.int64)
        pv = [np.asarray(q.vertices, dtype=np.float64) for q in part.pieces]
        pf = [np.asarray(q.faces, dtype=np.int64) for q in part.pieces]
        out[f"part{i}_piece_vertices"] = np.concatenate(pv)
        out[f"part{i}_piece_faces"] = np.concatenate(pf)
        out[f"part{i}_piece_vertex_counts"] = np.array([len(v) for v in pv], dtype=np.int64)
        out[f"part{i}_piece_face_counts"] = np.array([len(f) for f in pf], dtype=np.int64)
    return out


def _joint_json(j: Joint) -> dict[str, Any]:
    return {
        "name": j.name,
        "kind": j.kind,
        "parts": list(j.parts),
        "axis": [float(x) for x in j.axis],
        "anchor": [float(x) for x in j.anchor],
        "range": [float(x) for x in j.range],
        "value": float(j.value),
        "rest": float(j.rest),
        "damping": float(j.damping),
        "friction": float(j.friction),
        "counterbalanced": bool(j.counterbalanced),
    }


def _joint(folder: Path, spec: Any) -> Joint:
    """A manifest's joint entry as a Joint; a bad one is a ValueError naming the object."""
    try:
        return Joint(**{**spec, "parts": tuple(spec["parts"]), "range": tuple(spec["range"])})
    except (TypeError, KeyError, ValueError) as e:
        raise ValueError(f"{folder / OBJECT_FILE} has a bad joint {spec!r}: {e}; re-import the object") from None


def _manifest(obj: LabeledObject, object_id: str, sha: str) -> dict[str, Any]:
    return {
        "format": OBJECT_FORMAT,
        "version": VERSION,
        "id": object_id,
        "category": obj.category,
        "seed": int(obj.seed),
        "mass_kg": float(obj.mass_properties.mass),
        "affordances": list(obj.affordances),
        "parts": [
            {
                "name": p.name,
                "affordances": sorted(p.affordances),
                "material": p.material,
                "physics": p.physics.to_json(),
            }
            for p in obj.parts
        ],
        "params": {k: v for k, v in obj.params.items() if k not in ("object_id", "library")},
        # An articulated object's joints (affsim.objects.joints); absent in older manifests.
        "joints": [_joint_json(j) for j in obj.joints],
        "arrays": ARRAYS_FILE,
        "sha256": sha,
    }


def write_object(
    lib: str | Path, obj: LabeledObject, object_id: str, *, replace: bool = False
) -> Path:
    """Write ``obj`` into the library as ``LIB/<object_id>``, atomically.

    Args:
        lib: the library folder (made if new or empty).
        obj: the object (imported, repaired and decomposed).
        object_id: its folder name (:func:`check_object_id`).
        replace: overwrite an object of that id (else it is an error).

    Returns:
        The object's folder.

    Raises:
        FileExistsError: the id is taken and ``replace`` is false, or ``lib``
            is a folder that is not a library.
        ValueError: a bad id, a library of another version.
    """
    check_object_id(object_id)
    lib = open_library(lib)
    target = lib / object_id
    if target.exists() and not replace:
        raise FileExistsError(
            f"{lib} already holds an object {object_id!r}; pass --replace (replace=True) to "
            "overwrite it, or give another --id"
        )
    with atomic_dir(target) as tmp:
        np.savez(tmp / ARRAYS_FILE, **_arrays(obj))
        sha = hashlib.sha256((tmp / ARRAYS_FILE).read_bytes()).hexdigest()
        write_json(tmp / OBJECT_FILE, _manifest(obj, object_id, sha))
    return target


# ------------------------------------------------------------------ reading


def _object_manifest(folder: Path) -> dict:
    path = folder / OBJECT_FILE
    if not path.is_file():
        raise FileNotFoundError(
            f"{folder} has no {OBJECT_FILE}: not an object of this library; remove the folder "
            "or re-import the object"
        )
    doc = _read_json(path, "object manifest")
    if doc.get("format") != OBJECT_FORMAT or doc.get("version") != VERSION:
        raise _version_error(folder, doc)
    return doc


def _object_folders(lib: Path) -> list[Path]:
    return sorted(p for p in lib.iterdir() if p.is_dir() and not p.name.startswith("."))


def library_entries(lib: str | Path) -> list[LibraryEntry]:
    """The objects of a library, by id, from their manifests (no meshes read)."""
    lib = check_library(lib)
    out = []
    for folder in _object_folders(lib):
        doc = _object_manifest(folder)
        out.append(
            LibraryEntry(
                object_id=folder.name,
                category=str(doc["category"]),
                parts=tuple(p["name"] for p in doc["parts"]),
                affordances=tuple(doc["affordances"]),
                mass_kg=float(doc["mass_kg"]),
                path=folder,
            )
        )
    return out


def read_object(folder: str | Path) -> LabeledObject:
    """One object folder of a library as a LabeledObject.

    Its ``params`` gain ``object_id`` (the folder name) and ``library`` (the
    library's path).

    Raises:
        ValueError: another version, or arrays whose checksum differs from
            the manifest's (a damaged file: re-import the object).
    """
    folder = Path(folder)
    doc = _object_manifest(folder)
    data_path = folder / str(doc.get("arrays", ARRAYS_FILE))
    raw = data_path.read_bytes() if data_path.is_file() else b""
    if hashlib.sha256(raw).hexdigest() != doc.get("sha256"):
        raise ValueError(
            f"{data_path} is missing or damaged (its sha256 differs from {folder / OBJECT_FILE}'s); "
            "re-import the object with --replace"
        )
    parts = []
    with np.load(data_path, allow_pickle=False) as z:
        for i, spec in enumerate(doc["parts"]):
            mesh = trimesh.Trimesh(
                z[f"part{i}_vertices"], z[f"part{i}_faces"], process=False, validate=False
            )
            pv = np.split(
                z[f"part{i}_piece_vertices"], np.cumsum(z[f"part{i}_piece_vertex_counts"])[:-1]
            )
            pf = np.split(
                z[f"part{i}_piece_faces"], np.cumsum(z[f"part{i}_piece_face_counts"])[:-1]
            )
            pieces = tuple(
                trimesh.Trimesh(v, f, process=False, validate=False)
                for v, f in zip(pv, pf, strict=True)
            )
            parts.append(
                Part(
                    spec["name"],
                    mesh,
                    frozenset(spec["affordances"]),
                    pieces,
                    spec["material"],
                    PartPhysics(**spec.get("physics", {})),
                )
            )
    params = {**doc.get("params", {}), "object_id": folder.name, "library": str(folder.parent)}
    joints = tuple(_joint(folder, j) for j in doc.get("joints", ()))
    return LabeledObject(
        vocab.object_category(doc["category"]), int(doc["seed"]), tuple(parts), params, joints
    )


def read_library(lib: str | Path) -> list[LabeledObject]:
    """Every object of a library, sorted by id.

    Raises:
        FileNotFoundError: not a library.
        ValueError: another version, a damaged object (named), an empty library.
    """
    lib = check_library(lib)
    folders = _object_folders(lib)
    if not folders:
        raise ValueError(
            f"object library {lib} is empty; add an object with "
            f"affsim import MESH --labels SIDECAR --category NAME --out {lib}"
        )
    return [read_object(f) for f in folders]
