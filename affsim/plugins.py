"""User code named on the command line: ``MODULE:FACTORY`` or ``PATH.py:FACTORY``.

``affsim eval-policy --predictor`` and ``affsim eval-seg --predictor`` take a
factory spec and call it.  The module part is either

* a file path (it ends in ``.py`` or holds a path separator):
  ``./mypred.py:Factory`` or ``/abs/path/mypred.py:Factory``, relative to the
  current directory; the file is loaded under its own name, and its folder is
  put at the *end* of ``sys.path`` so that it can import its neighbours; or
* a dotted module name (``mypred:Factory``, ``affsim.benchmarks.references:whole_object``),
  found on ``sys.path`` and then in the current directory.  A console script's
  ``sys.path`` does not hold the current directory, which is why ``affsim``
  run beside ``mypred.py`` used to fail; it is appended, never prepended, so a
  user's ``model.py`` there cannot shadow an installed package.

This module imports nothing of envs or model: both sides use it.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from pathlib import Path
from typing import Any


def _is_path(module: str) -> bool:
    return module.endswith(".py") or "/" in module or os.sep in module


def _append_path(folder: Path) -> None:
    entry = str(folder)
    if entry not in sys.path:
        sys.path.append(entry)


def _load_file(path_text: str, flag: str) -> Any:
    path = Path(path_text).expanduser().resolve()
    if not path.is_file():
        raise FileNotFoundError(f"{flag}: no file {path_text} (resolved to {path})")
    for name in (path.stem, f"affsim_user_{path.stem}"):
        loaded = sys.modules.get(name)
        if loaded is not None and getattr(loaded, "__file__", None) == str(path):
            return loaded
    name = path.stem
    if name in sys.modules or not name.isidentifier() or importlib.util.find_spec(name):
        # a user's model.py must not replace an installed package of that name
        name = f"affsim_user_{name}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ValueError(f"{flag}: cannot load {path} as a Python module")
    module = importlib.util.module_from_spec(spec)
    _append_path(path.parent)
    # registered before it runs, as an import would: dataclasses and pickling look it up
    previous = sys.modules.get(name)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as err:  # a broken file (syntax, a missing dependency, its own error)
        _restore(name, previous)
        raise ValueError(f"{flag}: loading {path_text} failed: {_why(err)}") from err
    except BaseException:
        _restore(name, previous)
        raise
    return module


def _why(err: BaseException) -> str:
    """``Type: message`` of a user module's error, with the file and line where it has them."""
    text = " ".join(str(err).split())
    if isinstance(err, ModuleNotFoundError):
        return text  # "No module named 'x'" says it all
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def _restore(name: str, previous: Any) -> None:
    if previous is None:
        sys.modules.pop(name, None)
    else:
        sys.modules[name] = previous


def _is_miss(err: ModuleNotFoundError, module: str) -> bool:
    """Whether ``err`` is the named module itself missing (not a dependency inside it)."""
    return err.name is not None and (module == err.name or module.startswith(err.name + "."))


def _import(module: str, flag: str) -> Any:
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as err:
        # only a miss of the named module itself falls back to the current directory;
        # a missing dependency inside it is the user's to fix
        if not _is_miss(err, module):
            raise ValueError(f"{flag}: importing {module} failed: {err}") from err
    except Exception as err:  # a broken module: its syntax, its own error at import
        raise ValueError(f"{flag}: importing {module} failed: {_why(err)}") from err
    cwd = Path.cwd()
    _append_path(cwd)
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as err:
        if not _is_miss(err, module):
            raise ValueError(f"{flag}: importing {module} failed: {err}") from err
        raise ValueError(
            f"{flag}: no module named {module!r} on sys.path or in the current directory "
            f"{cwd} (give a file as PATH.py:FACTORY, e.g. ./mypred.py:Factory)"
        ) from err
    except Exception as err:
        raise ValueError(f"{flag}: importing {module} failed: {_why(err)}") from err


def resolve(spec: str, flag: str = "--predictor") -> Any:
    """The object ``spec`` names (not called).

    Args:
        spec: ``MODULE:NAME`` or ``PATH.py:NAME``.
        flag: the option to name in error messages.

    Raises:
        ValueError: a malformed spec, a module that cannot be imported, or no
            such name in it.
        FileNotFoundError: a file path that does not exist.
    """
    if not isinstance(spec, str):
        raise ValueError(f"{flag} must be a MODULE:FACTORY string, got {spec!r}")
    module, _, attr = spec.rpartition(":")
    if not module or not attr or not attr.isidentifier():
        raise ValueError(
            f"{flag} must be MODULE:FACTORY or PATH.py:FACTORY (e.g. ./mypred.py:Factory), "
            f"got {spec!r}"
        )
    mod = _load_file(module, flag) if _is_path(module) else _import(module, flag)
    try:
        return getattr(mod, attr)
    except AttributeError:
        public = sorted(n for n in vars(mod) if not n.startswith("_"))
        raise ValueError(
            f"{flag}: {module} has no {attr!r}; it defines: {', '.join(public) or 'nothing'}"
        ) from None


def call_factory(spec: str, kwargs: dict[str, Any] | None = None, flag: str = "--predictor"):
    """``resolve(spec)(**kwargs)``: what the factory (a class or a function) makes."""
    factory = resolve(spec, flag)
    if not callable(factory):
        raise ValueError(f"{flag}: {spec} is a {type(factory).__name__}, not a factory to call")
    try:
        return factory(**(kwargs or {}))
    except Exception as err:  # the user's factory failed: one line (--debug shows its traceback)
        given = f" with --predictor-kwargs {kwargs}" if kwargs else ""
        raise ValueError(f"{flag}: calling {spec}{given} failed: {_why(err)}") from err


def spec_name(spec: str) -> str:
    """A short name of a spec for reports and file names: ``mypred.Factory``."""
    module, _, attr = spec.rpartition(":")
    if _is_path(module):
        module = Path(module).stem
    return f"{module}.{attr}" if module else attr


def predictor_label(predictor: object) -> str:
    """A predictor object's ``name``, else a one-line repr, else its class name.

    Never a torch module's repr, which is pages long.
    """
    name = getattr(predictor, "name", None)
    if isinstance(name, str) and name:
        return name
    text = repr(predictor)
    if type(predictor).__repr__ is object.__repr__ or "\n" in text or len(text) > 80:
        return type(predictor).__name__
    return text
