"""Registration of the affsim environment ids with Gymnasium.

Each id is one row of :data:`ENVS` (entry point, time limit, the id's
defaults); ``import affsim.envs`` registers them all.  Gymnasium 1.x has no
plugin entry points (``load_plugin_envs`` was removed in 1.0); instead the
start-up hook of :mod:`affsim.envs.plugin_hook` (installed by
``scripts/setup.sh``) calls :func:`register_envs` as soon as gymnasium is
imported, so
``gym.make("affsim/Grasp-v0")`` needs no import.  Without the hook, the
``module:id`` form imports the package first: ``gym.make("envs:affsim/Grasp-v0")``.

Vector envs.  Gymnasium takes a vector env's autoreset mode from the
``vector_kwargs`` of ``make_vec`` only: it never reads the sub-env's
``metadata["autoreset_mode"]``, the spec has no field for it, and a
``vector_kwargs`` entry in the spec's ``kwargs`` would replace (not extend)
the caller's ``vector_kwargs`` and be passed to ``gym.make`` as an env kwarg.
What a registration can declare is a ``vector_entry_point``, which plain
``gym.make_vec(id, n)`` (no ``vectorization_mode``, ``vector_kwargs`` or
``wrappers``) uses: each id's builds a ``SyncVectorEnv`` in the env class's
declared mode (same-step for the one-step envs, so every ``step`` is one
episode).  An explicit ``vectorization_mode="sync"``/``"async"`` gets
Gymnasium's own class with its next-step default, unless ``vector_kwargs``
says otherwise; the one-step envs warn once when they find themselves in
one (:func:`warn_if_next_step`).  The instruction's Text space is
:class:`InstructionText`, which survives ``AsyncVectorEnv``'s shared memory.
"""

from __future__ import annotations

import functools
import os
import re
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import gymnasium as gym
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import read_from_shared_memory

# What the -v1 ids draw: the oracle benchmark's visibility bar (MIN_VISIBLE_POINTS
# in benchmarks/oracle.py).  A constant here: this module stays light to import.
V1_MIN_REGION_POINTS = 20


@dataclass(frozen=True)
class EnvEntry:
    """One registered id: what ``gym.register`` is given for it."""

    entry_point: str  # "module:Class" of the env
    # The TimeLimit of a multi-step id; None: a one-step env, whose episodes end by themselves.
    max_episode_steps: int | None = None
    # Defaults of this id over the class's (a -vN id's changes); users' kwargs override them.
    kwargs: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))


_V1 = MappingProxyType({"min_region_points": V1_MIN_REGION_POINTS})
_CONTROL = "affsim.envs.grasp_control:GraspControlEnv"
# Every affsim id, registered once from here.  A -v0 id is frozen; -v1 is the same
# class with the defaults given (the envs' Version History says why).
ENVS: Mapping[str, EnvEntry] = MappingProxyType(
    {
        "affsim/Touch-v0": EnvEntry("affsim.envs.touch:TouchEnv"),
        "affsim/Grasp-v0": EnvEntry("affsim.envs.grasp:GraspEnv"),
        "affsim/GraspControl-v0": EnvEntry(_CONTROL, max_episode_steps=50),
        "affsim/Touch-v1": EnvEntry("affsim.envs.touch:TouchEnv", kwargs=_V1),
        "affsim/Grasp-v1": EnvEntry("affsim.envs.grasp:GraspEnv", kwargs=_V1),
        "affsim/Open-v0": EnvEntry("affsim.envs.articulated:OpenEnv", kwargs=_V1),
        "affsim/Push-v0": EnvEntry("affsim.envs.articulated:PushEnv", kwargs=_V1),
        "affsim/GraspControl-v1": EnvEntry(
            _CONTROL, max_episode_steps=50, kwargs=MappingProxyType({**_V1, "squeeze": True})
        ),
    }
)
ENV_IDS: tuple[str, ...] = tuple(ENVS)
# The one-step ids (no TimeLimit), which eval-policy's policies act on.
ONE_STEP_ENV_IDS: tuple[str, ...] = tuple(i for i, e in ENVS.items() if e.max_episode_steps is None)


# The AsyncVectorEnv settings of affsim's vector envs (make_vec's async default,
# eval-policy's workers).  affsim's renderers are fork-safe (affsim.sim.gl), but a
# forked worker still inherits the rest of the parent (torch's or OpenMP's threads, a
# GL context made outside affsim, large caches); spawned workers start clean, at the
# price of importing affsim once each.  Observations go by pipe, as the figures in
# benchmarks/RESULTS.md were measured (shared memory is correct too: see InstructionText).
ASYNC_VECTOR_KWARGS: Mapping[str, Any] = MappingProxyType(
    {"context": "spawn", "shared_memory": False}
)


def vector_entry_point(env_id: str) -> str:
    """What plain ``gym.make_vec(env_id, n)`` calls: ``"affsim.envs.registration:touch_v0_vector"``.

    The function (one per id, made below) is :func:`make_vector_env` for that id.
    """
    name, version = env_id.split("/", 1)[1].rsplit("-", 1)
    return f"{__name__}:{re.sub(r'(?<!^)(?=[A-Z])', '_', name).lower()}_{version}_vector"


def register_envs() -> None:
    """Register every affsim id (idempotent); the env modules are imported lazily by make."""
    for env_id, entry in ENVS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=entry.entry_point,
                nondeterministic=False,
                max_episode_steps=entry.max_episode_steps,
                vector_entry_point=vector_entry_point(env_id),
                kwargs=dict(entry.kwargs),
            )


def declared_autoreset_mode(env_id: str) -> AutoresetMode:
    """The autoreset mode an id's env class declares in ``metadata["autoreset_mode"]``."""
    register_envs()
    entry = gym.spec(env_id).entry_point
    env_cls = gym.envs.registration.load_env_creator(entry) if isinstance(entry, str) else entry
    return AutoresetMode(env_cls.metadata["autoreset_mode"])


def make_vector_env(env_id: str, num_envs: int = 1, **kwargs: Any) -> gym.vector.SyncVectorEnv:
    """The registered ``vector_entry_point``: a ``SyncVectorEnv`` in the declared autoreset mode.

    Args:
        env_id: a registered affsim id.
        num_envs: sub-environments.
        **kwargs: ``gym.make`` kwargs of each sub-environment (env kwargs,
            ``max_episode_steps``, ``render_mode``).
    """
    mode = declared_autoreset_mode(env_id)
    return gym.vector.SyncVectorEnv(
        [lambda: gym.make(env_id, **kwargs) for _ in range(num_envs)], autoreset_mode=mode
    )


# The vector entry points named by vector_entry_point(): touch_v0_vector, ... (gym
# loads a "module:function" string, which keeps the specs JSON-serialisable).
for _env_id in ENVS:
    globals()[vector_entry_point(_env_id).split(":")[1]] = functools.partial(
        make_vector_env, _env_id
    )
del _env_id


def make_vec(
    env_id: str,
    num_envs: int = 2,
    vectorization_mode: str = "async",
    vector_kwargs: dict[str, Any] | None = None,
    wrappers: Sequence[Callable[[gym.Env], gym.Wrapper]] | None = None,
    **kwargs: Any,
) -> gym.vector.VectorEnv:
    """``gym.make_vec`` with the env's declared autoreset mode (same-step for one-step episodes).

    Args:
        env_id: a registered affsim id.
        num_envs: sub-environments.
        vectorization_mode: "sync" or "async" (one process per sub-environment).
        vector_kwargs: extra arguments of the vector env (async defaults:
            ``context="spawn"``, ``shared_memory=False``).
        wrappers: applied to each sub-environment in order, as
            ``gym.make_vec``'s (picklable for async: e.g.
            :func:`affsim.envs.worker_planner.planner_wrapper`, so the workers plan).
        **kwargs: env kwargs.
    """
    vk: dict[str, Any] = {"autoreset_mode": declared_autoreset_mode(env_id)}
    if vectorization_mode == "async":
        vk.update(ASYNC_VECTOR_KWARGS)
    vk.update(vector_kwargs or {})
    if vectorization_mode == "async":
        # gym.make_vec's own AsyncVectorEnv gives a bare pipe error when a worker dies
        # and then hangs in close(): this subclass names the worker and closes
        from affsim.envs.worker_guard import GuardedAsyncVectorEnv

        register_envs()
        wrap = tuple(wrappers or ())
        fns = [functools.partial(_make_registered, env_id, kwargs, wrap) for _ in range(num_envs)]
        return GuardedAsyncVectorEnv(fns, **vk)
    return gym.make_vec(
        env_id,
        num_envs=num_envs,
        vectorization_mode=vectorization_mode,
        vector_kwargs=vk,
        wrappers=wrappers,
        **kwargs,
    )


def _make_registered(env_id: str, kwargs: dict[str, Any], wrappers: tuple = ()) -> gym.Env:
    """``gym.make`` in a (spawned) worker, registering the ids first (no .pth needed),
    then ``wrappers`` in order."""
    register_envs()
    env = gym.make(env_id, **kwargs)
    for wrapper in wrappers:
        env = wrapper(env)
    return env


class InstructionText(spaces.Text):
    """The instruction's Text space, equal to a plain ``Text`` and readable through shared memory.

    Gymnasium 1.4's ``AsyncVectorEnv(shared_memory=True)`` (its default)
    calls ``read_from_shared_memory`` once, at construction, and returns that
    object after every ``reset``/``step``.  For a ``Box`` the object is a
    numpy view of the buffer, so it follows the workers' writes; for a
    ``Text`` it is a tuple of strings decoded from the still-empty buffer, so
    every instruction reads as ``max_length`` copies of the charset's first
    character ("000...").  The workers write correctly; only that read is
    stale.  This subclass reads as a :class:`SharedTexts` view that decodes
    on access (and deep-copies, as ``copy=True`` does, to a plain tuple).
    """


class SharedTexts(Sequence):
    """A live, read-only view of the strings of a batched Text in shared memory."""

    def __init__(self, space: spaces.Text, shared_memory: Any, n: int) -> None:
        self._space, self._memory, self._n = space, shared_memory, n

    def decode(self) -> tuple[str, ...]:
        """The strings now in the buffer."""
        return _read_text(self._space, self._memory, n=self._n)

    def __getitem__(self, index):
        return self.decode()[index]

    def __len__(self) -> int:
        return self._n

    def __eq__(self, other: object) -> bool:
        if isinstance(other, SharedTexts):
            other = other.decode()
        return isinstance(other, tuple | list) and self.decode() == tuple(other)

    __hash__ = None  # type: ignore[assignment]  # the contents change

    def __repr__(self) -> str:
        return f"SharedTexts({self.decode()!r})"

    def __copy__(self) -> tuple[str, ...]:
        return self.decode()

    def __deepcopy__(self, memo: dict) -> tuple[str, ...]:
        return self.decode()

    def __reduce__(self):
        return (tuple, (self.decode(),))


_read_text = read_from_shared_memory.dispatch(spaces.Text)


@read_from_shared_memory.register(InstructionText)
def _read_instruction_text(space: InstructionText, shared_memory: Any, n: int = 1) -> SharedTexts:
    return SharedTexts(space, shared_memory, n)


_warned_next_step = False


def warn_if_next_step(env: gym.Env) -> None:
    """Warn once per process when a one-step env is built by a next-step vector env.

    Gymnasium's ``SyncVectorEnv``/``AsyncVectorEnv`` default to next-step
    autoreset: after a one-step episode the next ``step`` is a reset that
    ignores the action (reward 0, no ``success``).  The vector env is found
    on the constructor's call stack (its ``__init__`` sets ``autoreset_mode``
    before it makes the envs); async workers are not checked, the parent's
    probe env is.
    """
    global _warned_next_step
    if _warned_next_step or env.metadata.get("autoreset_mode") != AutoresetMode.SAME_STEP:
        return
    inits = {c.__init__.__code__ for c in (gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv)}
    frame, level = sys._getframe(1), 2  # level: warnings' stacklevel of ``frame``
    for _ in range(30):
        if frame is None:
            return
        if frame.f_code in inits:
            owner = frame.f_locals.get("self")
            if getattr(owner, "autoreset_mode", None) != AutoresetMode.NEXT_STEP:
                return
            # Point the warning at the first caller outside gymnasium (the user's line).
            gym_dir = os.path.dirname(gym.__file__)
            while frame is not None and frame.f_code.co_filename.startswith(gym_dir):
                frame, level = frame.f_back, level + 1
            _warned_next_step = True
            warnings.warn(
                f"{type(env).__name__} episodes are one step long, but this "
                f"{type(owner).__name__} uses autoreset_mode=NEXT_STEP, so every other "
                "step() is a reset that ignores its action (reward 0, no 'success' in "
                "info).  Use gym.make_vec(id, n) with no vectorization_mode, "
                "affsim.envs.make_vec(id, n, mode), or pass vector_kwargs={'autoreset_mode': "
                "gym.vector.AutoresetMode.SAME_STEP}.",
                UserWarning,
                stacklevel=level,
            )
            return
        frame, level = frame.f_back, level + 1
