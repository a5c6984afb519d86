"""Makes ``gym.make("affsim/Grasp-v0")`` work with no ``import envs``.

Gymnasium 1.x removed plugin entry points, so affsim registers its ids the
moment Gymnasium itself is imported: ``scripts/setup.sh`` (or
``python -m affsim.envs.plugin_hook --install``) writes ``affsim-envs.pth`` into
site-packages, and that line runs this file at interpreter start.  It only
adds an import hook, so a process that never imports gymnasium pays nothing
(the hook neither imports gymnasium nor the envs package); when gymnasium is
imported, the hook lets it finish and then calls
``affsim.envs.registration.register_envs()``, which registers string entry points
(the env modules themselves load on ``gym.make``).

This file is executed by path from the ``.pth`` line, not imported as part of
the package, so it must stay free of package-relative imports.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys

PTH_NAME = "affsim-envs.pth"


class _RegisterAfterGymnasium(importlib.abc.MetaPathFinder):
    """Finds nothing itself; wraps gymnasium's loader to register affsim's ids."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname != "gymnasium":
            return None
        sys.meta_path.remove(self)  # once, and never recursively
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        original = spec.loader.exec_module

        def exec_module(module):
            original(module)
            partial = sys.modules.get("affsim.envs.registration")
            if partial is not None and not hasattr(partial, "register_envs"):
                return  # envs itself is importing gymnasium, and registers right after
            try:
                importlib.import_module("affsim.envs.registration").register_envs()
            except Exception as exc:  # an affsim problem must never break gymnasium
                print(f"affsim: could not register the affsim envs: {exc!r}", file=sys.stderr)

        spec.loader.exec_module = exec_module
        return spec


def install_hook() -> None:
    """Add the hook (idempotent; a no-op if gymnasium is already imported)."""
    if "gymnasium" in sys.modules:
        importlib.import_module("affsim.envs.registration").register_envs()
        return
    if not any(isinstance(f, _RegisterAfterGymnasium) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterAfterGymnasium())


def pth_line(path: str) -> str:
    """The ``.pth`` line that runs this file at start-up (no package import)."""
    # read_text closes the file (a bare open().read() leaves it to the GC: a
    # ResourceWarning at start-up under -W error or -X dev)
    source = f"__import__('pathlib').Path({path!r}).read_text()"
    run = f"exec(compile({source}, {path!r}, 'exec'), {{'__name__': 'affsim_envs_plugin'}})"
    return f"import sys; {run} if __import__('os').path.exists({path!r}) else None\n"


def write_pth(site_packages: str) -> str:
    """Write ``affsim-envs.pth`` into ``site_packages`` (atomically); returns its path."""
    import os
    import secrets

    target = os.path.join(site_packages, PTH_NAME)
    # os.open with 0o666, not tempfile.mkstemp: mkstemp's file is 0600, which in
    # a shared site-packages no other user could read (site skips it silently)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    for _ in range(100):
        tmp = os.path.join(site_packages, f".affsim-envs.{secrets.token_hex(8)}.tmp")
        try:
            fd = os.open(tmp, flags, 0o666)
            break
        except FileExistsError:
            continue
    else:
        raise FileExistsError(f"no free temporary name for {PTH_NAME} in {site_packages}")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(pth_line(os.path.abspath(__file__)))
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


if __name__ == "affsim_envs_plugin":  # run from the .pth line
    install_hook()
elif __name__ == "__main__":
    import site

    if "--install" in sys.argv:
        print(write_pth(site.getsitepackages()[0]))
    else:
        print("usage: python -m affsim.envs.plugin_hook --install")
