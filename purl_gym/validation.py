"""Numeric sanity of the values a user gives: real, finite, of the right shape, within limits.

Every entry point of :mod:`purl_gym` that takes a number (environment arguments, the action of
``step``, parameter sets, the kinematics' and the measures' inputs) checks it with one of these
helpers, so a bad value is refused the same way everywhere: one line naming the argument, the
limit and why the limit is there. A value of the wrong kind (text, a flag, a complex number,
an object) raises :class:`InputTypeError`; a real value outside its limits, NaN or infinite
raises ``ValueError``. The limits themselves are stated where their reason lives (the robot's
in :mod:`purl_gym.parameters`).
"""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import Any

import numpy as np

__all__ = ["InputTypeError", "interval", "one_of", "real_array", "real_number", "real_pair",
           "whole_number", "within_box"]

_REAL_KINDS = "fiu"
"""numpy dtype kinds of real numbers: floating, signed and unsigned integers (not bool 'b',
complex 'c', object 'O', text 'U'/'S', dates 'M'/'m')."""


class InputTypeError(TypeError, ValueError):
    """A value of the wrong kind: text, a flag, a complex number or an object where a real
    number is meant. A ``ValueError`` too, so callers that report bad input catch it."""


def interval(low: float, high: float, open_low: bool = False, open_high: bool = False) -> str:
    """The interval ``[low, high]`` as text, ``(`` / ``)`` for an open end: ``"(0, 0.5)"``."""
    return f"{'(' if open_low else '['}{low:g}, {high:g}{')' if open_high else ']'}"


def _kind(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def real_number(value: Any, name: str, low: float = -math.inf, high: float = math.inf,
                why: str = "", *, open_low: bool = False, open_high: bool = False) -> float:
    """``value`` as a float, refused unless it is a finite real number within the limits.

    Parameters
    ----------
    value
        A Python or numpy int or float, or a 0-d array of one (not a bool, a complex number
        or text).
    name
        The argument's name, as the user wrote it.
    low, high
        The limits; ``open_low`` / ``open_high`` exclude them.
    why
        Why the limits are there (a few words, shown in the message).

    Raises
    ------
    InputTypeError
        If ``value`` is not a real number.
    ValueError
        If it is NaN, infinite or outside the limits.
    """
    limits = interval(low, high, open_low, open_high)
    reason = f" ({why})" if why else ""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in _REAL_KINDS:
        value = value.item()
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer
                                                            | np.floating):
        raise InputTypeError(f"{name} must be a real number in {limits}{reason}, got "
                             f"{_kind(value)}")
    v = float(value)
    inside = (low < v if open_low else low <= v) and (v < high if open_high else v <= high)
    if not (math.isfinite(v) and inside):
        raise ValueError(f"{name} must be a finite number in {limits}{reason}, got {v!r}")
    return v


def whole_number(value: Any, name: str, low: int, high: int | None = None, why: str = "") -> int:
    """``value`` as an int, refused unless it is an integer (not a bool) in ``[low, high]``.

    Raises
    ------
    InputTypeError
        If ``value`` is not an integer.
    ValueError
        If it is outside the limits.
    """
    limits = f">= {low}" if high is None else f"in [{low}, {high}]"
    reason = f" ({why})" if why else ""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise InputTypeError(f"{name} must be an integer {limits}{reason}, got {_kind(value)}")
    if value < low or (high is not None and value > high):
        raise ValueError(f"{name} must be an integer {limits}{reason}, got {int(value)}")
    return int(value)


def real_pair(value: Any, name: str, low: float, high: float, why: str = "") -> tuple[float, float]:
    """A ``(low, high)`` pair of finite real numbers, each within ``[low, high]``, in order.

    Raises
    ------
    InputTypeError
        If ``value`` is not a pair of real numbers.
    ValueError
        If an end is outside the limits, or the ends are in the wrong order.
    """
    if isinstance(value, str | bytes) or not (isinstance(value, tuple | list | np.ndarray)
                                              and len(value) == 2):
        raise InputTypeError(f"{name} must be a (low, high) pair in {interval(low, high)}, got "
                             f"{_kind(value)}")
    lo = real_number(value[0], f"{name}[0]", low, high, why)
    hi = real_number(value[1], f"{name}[1]", low, high, why)
    if lo > hi:
        raise ValueError(f"{name} must be a (low, high) pair with low <= high, got {value!r}")
    return lo, hi


def real_array(value: Any, name: str, size: int | None = None, bound: float = math.inf,
               why: str = "", *, finite: bool = True) -> np.ndarray:
    """``value`` as a float array: real, finite, its last axis of ``size`` entries
    (``None``: any shape), every entry within ``[-bound, bound]``.

    A float64 array passes through without a copy. ``finite=False`` lets infinities through
    (a limit that means "none"), not NaN.

    Raises
    ------
    InputTypeError
        If the entries are not real numbers (bools, complex numbers, text, objects).
    ValueError
        If the shape is wrong, or an entry is NaN, infinite or beyond ``bound``.
    """
    try:
        arr = np.asarray(value)
    except ValueError:  # ragged nesting
        raise ValueError(f"{name} must be an array of real numbers, got {value!r}") from None
    if arr.dtype.kind not in _REAL_KINDS:
        raise InputTypeError(f"{name} must be real numbers, got dtype {arr.dtype} "
                             f"({type(value).__name__})")
    arr = np.asarray(arr, dtype=float)
    if size is not None and (arr.ndim == 0 or arr.shape[-1] != size):
        raise ValueError(f"{name} must have shape (..., {size}), got shape {arr.shape}")
    if not finite:
        if np.any(np.isnan(arr)):
            raise ValueError(f"{name} must not be NaN, got {arr}")
        return arr
    within = np.all(np.isfinite(arr)) if bound == math.inf else np.all(np.abs(arr) <= bound)
    if not within:  # NaN fails either test
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite, got {arr}")
        reason = f" ({why})" if why else ""
        raise ValueError(f"{name} must lie within +-{bound:g}{reason}, got an entry of "
                         f"{float(np.max(np.abs(arr))):g}")
    return arr


def _same_kind(value: Any, choice: Any) -> bool:
    """Whether ``value`` may equal ``choice``: a flag only a flag, an integer only an integer."""
    if isinstance(choice, bool) or isinstance(value, bool | np.bool_):
        return isinstance(value, bool | np.bool_) and isinstance(choice, bool)
    if isinstance(choice, int):
        return isinstance(value, int | np.integer)
    return isinstance(value, type(choice))


def within_box(arr: np.ndarray, name: str, low: Any, high: Any, why: str = "") -> np.ndarray:
    """``arr`` (real, of the box's trailing shape) if every entry lies in ``[low, high]``
    (broadcast over the last axis), else ``ValueError`` naming the first entry outside."""
    inside = (arr >= low) & (arr <= high)
    if not np.all(inside):
        index = np.argwhere(~inside)[0]
        reason = f" ({why})" if why else ""
        lo, hi = np.broadcast_to(low, arr.shape[-1:]), np.broadcast_to(high, arr.shape[-1:])
        k = int(index[-1])
        raise ValueError(f"{name} entry {k} must be in {interval(lo[k], hi[k])}{reason}, got "
                         f"{float(arr[tuple(index)])!r}")
    return arr


def one_of(value: Any, name: str, choices: Collection[Any]) -> Any:
    """``value`` if it is one of ``choices`` (of the same kind and equal), else
    ``ValueError`` listing them."""
    for choice in choices:
        if _same_kind(value, choice) and value == choice:
            return choice
    raise ValueError(f"{name} must be one of {tuple(choices)}, got {value!r}")
