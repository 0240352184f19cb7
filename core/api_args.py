"""Type checks of the public API's arguments (core.design, core.verify): a wrong type is an InputError
naming the argument, never a bare TypeError or ValueError from deep inside a stage."""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from core.errors import InputError


class ArgumentTypeError(InputError):
    """An API argument has the wrong type or shape."""


def number(name: str, value: Any) -> float:
    """A real number (not a bool, not a string) as float; finiteness is the caller's rule."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentTypeError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    return float(value)


def whole(name: str, value: Any) -> int:
    """A whole number (an int, or a float with no fraction), not a bool."""
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or float(value) != math.trunc(value)
    ):  # NaN and inf are no whole numbers (int() would raise)
        raise ArgumentTypeError(f"{name} must be a whole number, got {type(value).__name__} {value!r}")
    return int(math.trunc(value))


def directions(value: Any) -> np.ndarray:
    """A (K, 3) float array from a sequence of [x, y, z] triples (not a dict, string or ragged list)."""
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise ArgumentTypeError(f"directions must be a list of [x, y, z] triples, got {type(value).__name__}")
    try:
        d = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentTypeError("directions must be a list of [x, y, z] triples of numbers") from None
    if d.ndim != 2 or d.shape[1] != 3:
        raise ArgumentTypeError(f"directions must be a list of [x, y, z] triples, got an array of shape {d.shape}")
    return d


def text(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ArgumentTypeError(f"{name} must be a string, got {type(value).__name__} {value!r}")
    return value
