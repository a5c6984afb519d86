"""Files and folders: atomic writes, JSON in and out, and affsim's cache folder.

A crash never leaves a half-written file or folder behind: :func:`atomic_path`
writes a file, :func:`atomic_dir` a folder, beside the target, then renames.
:func:`jsonable` makes results JSON can hold (no numpy, no NaN);
:func:`cache_dir` is the one reader of ``$AFFSIM_CACHE_DIR``.

Temporary files and folders are made with ``os.open(..., 0o666)`` and
``os.mkdir(..., 0o777)`` under fresh random names, so the kernel applies the
process umask (and a folder's default ACL) as it does for any ``open()``:
``tempfile.mkstemp``/``mkdtemp`` would make every result private (0600/0700),
and renaming keeps that mode.  Reading the umask instead (``os.umask(0)`` and
back) would briefly change it for every thread of the process.
"""

from __future__ import annotations

import json
import math
import os
import re
import secrets
import shutil
import warnings
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

_TRIES = 100  # fresh names to try before giving up (a collision is ~2**-64 each)
_TOKEN_HEX = 16  # characters of secrets.token_hex(8) in a temporary's name
# The name atomic_path gives a temporary file: ".{name}.{token}.tmp".
_STALE = re.compile(rf"^\..+\.[0-9a-f]{{{_TOKEN_HEX}}}\.tmp$")
_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
# affsim's cache folder (CoACD pieces in coacd/, converted LLMs in llm/); the old
# name is still read, with a DeprecationWarning.
CACHE_ENV = "AFFSIM_CACHE_DIR"
OLD_CACHE_ENV = "AFFSIM_CACHE"
DEFAULT_CACHE_DIR = Path("~/.cache/affsim")


def _fresh(parent: Path, prefix: str, suffix: str, make) -> Path:
    for _ in range(_TRIES):
        candidate = parent / f"{prefix}{secrets.token_hex(_TOKEN_HEX // 2)}{suffix}"
        try:
            make(candidate)
        except FileExistsError:
            continue
        return candidate
    raise FileExistsError(f"no free temporary name {prefix}*{suffix} in {parent}")


def make_temp_file(parent: str | Path, prefix: str = ".", suffix: str = ".tmp") -> Path:
    """Create a new empty file in ``parent`` with the umask's mode (0o666 & ~umask)."""
    return _fresh(Path(parent), prefix, suffix, lambda p: os.close(os.open(p, _FLAGS, 0o666)))


def make_temp_dir(parent: str | Path, prefix: str = ".", suffix: str = "") -> Path:
    """Create a new empty folder in ``parent`` with the umask's mode (0o777 & ~umask).

    A drop-in for ``Path(tempfile.mkdtemp(prefix=..., dir=parent))`` whose
    result, renamed into place, is an ordinary folder rather than a private one.
    """
    return _fresh(Path(parent), prefix, suffix, lambda p: os.mkdir(p, 0o777))


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` on success.

    The temporary file lives in the same directory, so the final rename is
    atomic on POSIX, and has the mode a plain ``open()`` would give.  On an
    exception the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp_path = make_temp_file(path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def old_dir(path: str | Path) -> Path:
    """Where :func:`atomic_dir` keeps the previous folder between its two renames."""
    path = Path(path)
    return path.with_name(f".{path.name}.old")


@contextmanager
def atomic_dir(path: str | Path) -> Iterator[Path]:
    """Yield a new empty folder beside ``path``; on success it replaces ``path``.

    A reader sees the previous folder or the complete new one, never a
    half-written one.  Replacing takes two renames: the previous folder moves
    to :func:`old_dir` (a reader that finds ``path`` missing may read it
    there), the new one into place, then the previous one is deleted; if the
    second rename fails the previous folder is put back.  On an exception
    the temporary folder is removed and ``path`` is left as it was.  The
    temporary folder is ``.{name}.{16 hex digits}.tmp`` with the umask's mode
    (:func:`make_temp_dir`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = make_temp_dir(path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        yield tmp
        old = old_dir(path)
        if old.exists():
            shutil.rmtree(old)
        if path.exists():
            os.replace(path, old)
        try:
            os.replace(tmp, path)
        except BaseException:
            if old.exists() and not path.exists():
                os.replace(old, path)  # put the previous folder back
            raise
        shutil.rmtree(old, ignore_errors=True)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(path: str | Path, data: object) -> Path:
    """Write ``data`` as indented JSON to ``path`` atomically."""
    return write_text(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


def jsonable(v: Any) -> Any:
    """``v`` with numpy values as Python ones and NaN/inf as None (JSON has no NaN).

    Mappings become dicts with string keys, tuples and arrays lists.
    """
    if isinstance(v, Mapping):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return jsonable(v.tolist())
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def read_json_object(path: str | Path, fix: str, error: type[Exception] = ValueError) -> dict:
    """A JSON file that must hold an object, or ``error`` naming the file and ``fix``.

    Args:
        path: the file (it must exist: a missing file is the caller's clearer error).
        fix: what the user should do, e.g. "it is damaged ...; rebuild the dataset".
        error: the exception type raised for a file that is not a JSON object.
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise error(f"{path} is not valid JSON ({e}): {fix}") from None
    if not isinstance(doc, dict):
        raise error(f"{path} must hold a JSON object, got {type(doc).__name__}: {fix}")
    return doc


def remove_stale_temporaries(folder: str | Path) -> list[Path]:
    """Delete the temporary files of atomic writes cut off by a kill, under ``folder``.

    :func:`atomic_path` removes its temporary on an exception, but a SIGKILL
    (or a power cut) between creating it and the rename leaves it behind.  A
    resumed build or training run calls this first, so its folder ends up
    holding exactly what an uninterrupted run writes.  Only names of the form
    ``.{name}.{16 hex digits}.tmp`` are removed; run it only where no other
    process is writing.

    Returns:
        The removed paths.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return []
    removed = []
    for p in sorted(folder.rglob(".*.tmp")):
        if p.is_file() and _STALE.match(p.name):
            p.unlink()
            removed.append(p)
    return removed


def cache_dir(sub: str | None = None) -> Path:
    """affsim's cache folder, or its subfolder ``sub``: ``$AFFSIM_CACHE_DIR``, else ~/.cache/affsim.

    The only place that reads the variable.  The old name ``$AFFSIM_CACHE``
    is still read when ``$AFFSIM_CACHE_DIR`` is not set, with a
    ``DeprecationWarning``.  Deleting the folder is always safe.
    """
    env = os.environ.get(CACHE_ENV)
    if not env and os.environ.get(OLD_CACHE_ENV):
        env = os.environ[OLD_CACHE_ENV]
        warnings.warn(
            f"${OLD_CACHE_ENV} is deprecated: set ${CACHE_ENV} instead (the same folder)",
            DeprecationWarning,
            stacklevel=2,
        )
    root = Path(env).expanduser() if env else DEFAULT_CACHE_DIR.expanduser()
    return root / sub if sub else root
