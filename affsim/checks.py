"""Checks of configuration values and of arrays, shared by affsim, envs and model.

Values (the configs of affsim and envs): each check returns the value in its plain Python type, or raises an error
that names the field, quotes the value and says what is accepted: a
``TypeError`` for the wrong kind of value (a string or a bool for a number, a
float for a count), a ``ValueError`` for a value out of range or not finite.
A bool is refused as a number (``True`` is an ``int`` in Python, never a
meaningful count or distance here), and a number as a bool.

Arrays: :func:`check_cloud` (an (N, 3) point cloud) and :func:`check_scores`
(per-point scores in [0, 1], whoever made them: a predictor's output, a
planner's input, a metric's prediction) return a checked copy or raise a
``ValueError`` naming the array.  Pure numpy: envs and model import this
without scipy or mujoco.
"""

from __future__ import annotations

import math
import numbers

import numpy as np


def check_int(name: str, value: object, low: int, high: int | None = None) -> int:
    """``value`` as an int in ``low..high`` (``high=None``: no upper bound)."""
    accepted = f"a whole number in {low}..{'' if high is None else high}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be {accepted}, got {value!r} ({type(value).__name__})")
    v = int(value)
    if v < low or (high is not None and v > high):
        raise ValueError(f"{name} must be {accepted}, got {value!r}")
    return v


def check_float(
    name: str,
    value: object,
    low: float,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
    why: str = "",
) -> float:
    """``value`` as a finite float with ``low <= value <= high`` (``<`` where open).

    ``high=None``: no upper bound (the value must still be finite).  ``unit``
    is quoted after the range ("m", "s", "degrees"); ``why``, if given, ends
    the message (where the bound comes from).
    """
    rng = f"{low} {'<' if low_open else '<='} {name}"
    if high is not None:
        rng += f" {'<' if high_open else '<='} {high}"
    accepted = f"a finite number with {rng}{' ' + unit if unit else ''}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be {accepted}, got {value!r} ({type(value).__name__})")
    v = float(value)
    ok = math.isfinite(v) and (v > low if low_open else v >= low)
    if high is not None:
        ok = ok and (v < high if high_open else v <= high)
    if not ok:
        raise ValueError(f"{name} must be {accepted}, got {value!r}{': ' + why if why else ''}")
    return v


def check_bool(name: str, value: object) -> bool:
    """``value`` as a bool; anything but ``True``/``False`` is a ``TypeError``.

    Truthiness would read the string ``"no"`` (or ``"false"``) as True.
    """
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be true or false, got {value!r} ({type(value).__name__})")
    return bool(value)


def check_cloud(points: object, name: str = "points") -> np.ndarray:
    """(N, 3) float64 copy of ``points``; ``ValueError`` if empty, misshaped or not finite."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {p.shape}")
    if len(p) == 0:
        raise ValueError(f"{name} is an empty point cloud (0 points)")
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        rows = np.flatnonzero(bad)
        raise ValueError(
            f"{name} contain NaN or inf in {len(rows)} rows (first: {rows[:5].tolist()})"
        )
    return p


def check_scores(
    scores: object,
    shape: tuple[int, ...] | None = None,
    *,
    name: str = "scores",
    source: str | None = None,
    dtype: type = np.float64,
    bools: bool = True,
    integers: bool = False,
    tolerance: float = 0.0,
) -> np.ndarray:
    """Per-point scores in [0, 1] as a new ``dtype`` array; a clear ``ValueError`` otherwise.

    The one check of region scores, whoever made them: a predictor's output,
    a planner's input, a metric's prediction or soft ground truth.

    Args:
        scores: the values (an array or anything ``np.asarray`` reads).
        shape: the shape they must have (``(N,)`` for one cloud of N points,
            ``(B, N)`` for a batch); ``None``: any.
        name: what the values are, for the messages ("scores", "soft gt").
        source: who returned them ("predictor", "MyModel.predict_batch"): the
            messages then say "{source} returned shape ..." and "{source} scores ...".
        dtype: the returned dtype; values are checked after the cast.
        bools: accept a boolean mask.
        integers: accept integers (a 0/1 mask); else only floats (and bools).
        tolerance: values up to this far outside [0, 1] are clipped into it
            rather than refused (rounding in a caller's arithmetic).

    Raises:
        ValueError: a wrong shape, a dtype that is not a number, NaN or inf,
            or a value outside [0, 1] (the message quotes the range).
    """
    subject = f"{source} scores" if source else name
    s = np.asarray(scores)
    if shape is not None and s.shape != tuple(shape):
        if source:
            raise ValueError(f"{source} returned shape {s.shape}, expected {tuple(shape)}")
        raise ValueError(f"{name} must have shape {tuple(shape)}, got {s.shape}")
    ok = np.issubdtype(s.dtype, np.floating) or (bools and s.dtype == np.bool_)
    if not ok and not (integers and np.issubdtype(s.dtype, np.integer)):
        raise ValueError(f"{subject} must be floats in [0, 1], got dtype {s.dtype}")
    s = s.astype(dtype)
    if s.size:
        finite = np.isfinite(s)
        all_finite = bool(finite.all())
        lo, hi = (s.min(), s.max()) if all_finite else (None, None)
        if not all_finite or lo < -tolerance or hi > 1.0 + tolerance:
            good = s[finite]
            got = f"range [{good.min()}, {good.max()}]" if good.size else "no finite value"
            bad = s.size - good.size
            raise ValueError(
                f"{subject} must be finite and in [0, 1], got {got}"
                + (f" and {bad} NaN or inf values" if bad else "")
            )
        if tolerance:
            np.clip(s, 0.0, 1.0, out=s)
    return s
