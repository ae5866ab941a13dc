"""Checks on user input that run before any assembly, so a bad value costs no solver time."""

import numbers

import numpy as np

from cartilage_fem.errors import InputError
from cartilage_fem.parallel import function_range


def value_range(value):
    """(min, max) of a number or of a dolfinx Function's values on all ranks; None for other UFL."""
    if isinstance(value, numbers.Real):
        return float(value), float(value)
    if getattr(value, "x", None) is not None:  # dolfinx.fem.Function
        return function_range(value)
    c = getattr(value, "value", None)  # dolfinx.fem.Constant
    if c is not None:
        arr = np.asarray(c)
        return float(arr.min()), float(arr.max())
    return None


def require_positive(name: str, value) -> None:
    """Raise InputError unless value (number, Constant or Function) is finite and > 0 everywhere."""
    r = value_range(value)
    if r is None:
        return  # a general UFL expression: cannot be checked before assembly
    lo, hi = r
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo <= 0.0:
        raise InputError(f"{name} must be positive and finite, got minimum {lo:g}")


def require_open_interval(name: str, value, lo_bound: float, hi_bound: float) -> None:
    """Raise InputError unless lo_bound < value < hi_bound everywhere."""
    r = value_range(value)
    if r is None:
        return
    lo, hi = r
    if not (lo > lo_bound and hi < hi_bound):
        raise InputError(
            f"{name} must lie strictly between {lo_bound:g} and {hi_bound:g}, got range [{lo:g}, {hi:g}]"
        )
