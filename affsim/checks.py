"""Checks of configuration values, shared by the configs of affsim and envs.

Each check returns the value in its plain Python type, or raises an error
that names the field, quotes the value and says what is accepted: a
``TypeError`` for the wrong kind of value (a string or a bool for a number, a
float for a count), a ``ValueError`` for a value out of range or not finite.
A bool is refused as a number (``True`` is an ``int`` in Python, never a
meaningful count or distance here), and a number as a bool.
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
