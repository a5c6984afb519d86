"""Fork-safe MuJoCo renderers: a GL context never crosses ``os.fork``.

Why this exists: with ``MUJOCO_GL=egl`` on Mesa (llvmpipe, the software GL of
these machines) the first EGL context initialises a process-wide driver
screen whose rasteriser threads (``llvmpipe-0``, ...) run in that process
only.  A child forked after any render inherits the driver state without the
threads, and its first ``glReadPixels`` waits for them forever.  The child
cannot repair this: an inherited context, a fresh context, a fresh display
handle and ``eglTerminate`` + ``eglInitialize`` in the child all hang the
same way (tried with Mesa 22.3 llvmpipe; the driver apparently keeps the
screen for the life of the process).  What works is the parent not
holding a live EGL display when it forks: ``eglTerminate`` joins the threads,
and each process initialises EGL afresh on its next render.

So every affsim renderer lives in a :class:`RendererSlot` (or is an
:class:`affsim.sim.label_render.LabelRenderer`, which registers the same way).  Just before any
``os.fork`` (``multiprocessing``'s "fork" context, Gymnasium's default
``AsyncVectorEnv``, stable-baselines3's ``SubprocVecEnv(start_method="fork")``)
a handler closes the process's slots and terminates MuJoCo's EGL display;
slots rebuild their renderer lazily, in whichever process uses them next
(the parent's next render after a fork re-initialises EGL: about 0.4 s on
llvmpipe, once per fork that found a live display; forking n workers in a
row pays it once).  A renderer found in a slot after a fork
that bypassed the handler is dropped without being touched (freeing it would
call into the parent's driver state) and kept referenced so that it is
never freed.

One case is left that affsim cannot fix: a live EGL context it does not own
(a ``mujoco.Renderer`` made outside affsim) when the process forks.  The
display is then left alone, so as not to break that renderer, with a
warning; and a child that tries to render through a slot gets a clear
``RuntimeError`` instead of a hang.
"""

from __future__ import annotations

import gc
import os
import sys
import warnings
import weakref

import mujoco

# Objects with close(): RendererSlot and affsim.sim.label_render.LabelRenderer.
_SLOTS: weakref.WeakSet = weakref.WeakSet()
# GL state whose context belongs to another process: referenced forever, never freed.
_ORPHANS: list[object] = []
# Set in a forked child when the parent could not terminate its EGL display.
_INHERITED_LIVE_DISPLAY = False

_UNSAFE_FORK = (
    "this process was forked while its parent held a live EGL display, which Mesa's "
    "EGL cannot use in a child (it hangs); affsim releases the display before a fork "
    "unless an EGL context it does not own is open (a mujoco.Renderer made outside "
    "affsim).  Close that renderer before the fork, or start the workers with 'spawn' "
    "or 'forkserver' (AsyncVectorEnv(..., context='spawn'), "
    "SubprocVecEnv(..., start_method='forkserver'))."
)


def register_slot(slot: object) -> None:
    """Have ``slot.close()`` called before every fork (a renderer of affsim's own)."""
    _SLOTS.add(slot)


def keep_forever(gl_state: object) -> None:
    """Keep GL state inherited through a fork referenced, so that it is never freed."""
    _ORPHANS.append(gl_state)


def check_fork_safe() -> None:
    """Raise the clear error instead of hanging when a child inherited a live display."""
    if _INHERITED_LIVE_DISPLAY and _egl_display() is not None:
        raise RuntimeError(_UNSAFE_FORK)


class RendererSlot:
    """Holds at most one ``mujoco.Renderer``, made on demand in the calling process.

    ``get`` returns a renderer for the model and size, (re)building it when
    any of them changed, after a fork, or after :meth:`close`.  Callers must
    not keep the returned renderer: the slot may close it at the next fork.
    A slot pickles empty.
    """

    def __init__(self) -> None:
        self._renderer: mujoco.Renderer | None = None
        self._model: mujoco.MjModel | None = None
        self._pid = 0
        _SLOTS.add(self)

    def get(self, model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
        """A renderer of ``model`` at ``height`` x ``width`` pixels, owned by this process."""
        r = self._renderer
        if r is not None and self._pid != os.getpid():
            self._drop()
            r = None
        if r is None or self._model is not model or (r.height, r.width) != (height, width):
            self.close()
            if _INHERITED_LIVE_DISPLAY and _egl_display() is not None:
                raise RuntimeError(_UNSAFE_FORK)
            self._renderer = mujoco.Renderer(model, height, width)
            self._model = model
            self._pid = os.getpid()
        return self._renderer

    def close(self) -> None:
        """Free the renderer (if this process made it; otherwise drop it untouched)."""
        if self._renderer is not None and self._pid == os.getpid():
            self._renderer.close()
        self._drop()

    def _drop(self) -> None:
        if self._renderer is not None and self._pid != os.getpid():
            _ORPHANS.append(self._renderer)
        self._renderer = None
        self._model = None

    def __del__(self, _getpid=os.getpid, _orphans=_ORPHANS) -> None:
        # A renderer inherited through a fork must not be freed by its own __del__.
        # The defaults bind os.getpid and the list now: at interpreter exit the
        # module's globals may already be None when the last slot is collected.
        if getattr(self, "_renderer", None) is not None and self._pid != _getpid():
            _orphans.append(self._renderer)

    def __getstate__(self) -> dict:
        return {}

    def __setstate__(self, state: dict) -> None:
        self.__init__()


def _egl_module():
    """mujoco's EGL module if this process uses it (never imports it)."""
    return sys.modules.get("mujoco.egl")


def _egl_display():
    egl = _egl_module()
    return None if egl is None else getattr(egl, "EGL_DISPLAY", None)


def _foreign_contexts(egl) -> bool:
    """Whether any EGL context is alive after affsim's slots closed theirs."""
    cls = egl.GLContext
    return any(issubclass(type(o), cls) and o._context for o in gc.get_objects())


def release_display() -> bool:
    """Close this process's slots and terminate MuJoCo's EGL display.

    Called before every fork; callable by hand.  Returns False (and leaves
    the display alone) when an EGL context not owned by a slot is alive.
    """
    for slot in list(_SLOTS):
        slot.close()
    egl = _egl_module()
    display = _egl_display()
    if display is None:
        return True
    if _foreign_contexts(egl):
        return False
    gl = egl.EGL
    try:
        gl.eglMakeCurrent(display, gl.EGL_NO_SURFACE, gl.EGL_NO_SURFACE, gl.EGL_NO_CONTEXT)
        gl.eglReleaseThread()
        gl.eglTerminate(display)
    except Exception:  # a driver error here must not break the fork; the child checks again
        return False
    egl.EGL_DISPLAY = None  # the next GLContext initialises a fresh display
    return True


def _before_fork() -> None:
    if not release_display():
        warnings.warn(
            "affsim could not release the EGL display before os.fork() (a live EGL "
            "context it does not own, e.g. a mujoco.Renderer made outside affsim): a "
            "child that renders will fail (affsim raises; other code may hang).  Close "
            "that renderer first, or use the 'spawn' or 'forkserver' start method.",
            RuntimeWarning,
            stacklevel=2,
        )


def _after_fork_in_child() -> None:
    global _INHERITED_LIVE_DISPLAY
    _INHERITED_LIVE_DISPLAY = _egl_display() is not None


os.register_at_fork(before=_before_fork, after_in_child=_after_fork_in_child)
