"""Boundary conditions by facet tag, as plain descriptions; the problem turns them into forms.

A value may be a number or a function of time t (s) returning a number (or a 3-vector for
traction). Faces without a condition are traction-free and sealed (no fluid flux).
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cartilage_fem.errors import InputError

TimeFunction = float | Callable[[float], float]


def evaluate(value, t: float):
    """A time-dependent value at time t, as a float array.

    Args:
        value: a number or vector, or a function of t returning one.
        t: time (s).

    Returns:
        value(t), or value itself when it is not callable, as a float array.
    """
    return np.asarray(value(t) if callable(value) else value, dtype=float)


@dataclass(frozen=True)
class Displacement:
    """u_i = value(t) on the face (component 0, 1 or 2), or all components when component is None.

    Attributes:
        boundary: the face's name or facet tag.
        value: the displacement (mm), a number or a function of t (s); with component None a
            number applied to each component, e.g. 0 for a fixed face.
        component: 0, 1 or 2 (x, y, z), or None for all three.

    Raises:
        InputError: a component other than 0, 1, 2 or None.
    """

    boundary: str | int
    value: TimeFunction = 0.0
    component: int | None = None

    def __post_init__(self):
        if self.component not in (None, 0, 1, 2):
            raise InputError(f"displacement component must be 0, 1, 2 or None, got {self.component!r}")


@dataclass(frozen=True)
class Traction:
    """Dead-load nominal traction vector (MPa, per unit reference area) on the face.

    Attributes:
        boundary: the face's name or facet tag.
        value: the traction t0 (MPa), a 3-vector or a function of t (s) returning one.

    Raises:
        InputError: a value that is not a 3-vector at t = 0.
    """

    boundary: str | int
    value: Callable[[float], tuple] | tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if evaluate(self.value, 0.0).shape != (3,):
            raise InputError(f"traction on {self.boundary!r} must be a 3-vector (or a function returning one)")


@dataclass(frozen=True)
class NormalPressure:
    """Follower pressure (MPa) acting against the current outward normal of the face.

    Attributes:
        boundary: the face's name or facet tag.
        value: the pressure (MPa, per unit current area), a number or a function of t (s).
    """

    boundary: str | int
    value: TimeFunction = 0.0


@dataclass(frozen=True)
class Drained:
    """Free-draining face: fluid pressure p = value(t) (0 for a bath at ambient pressure).

    Attributes:
        boundary: the face's name or facet tag.
        value: p (MPa), a number or a function of t (s).
    """

    boundary: str | int
    value: TimeFunction = 0.0


@dataclass(frozen=True)
class Sealed:
    """Impermeable face (zero fluid flux).

    This is the natural condition; naming it documents the model and checks that the tag exists.

    Attributes:
        boundary: the face's name or facet tag.
    """

    boundary: str | int


def ramp(amplitude: float, ramp_time: float) -> Callable[[float], float]:
    """amplitude * min(t / ramp_time, 1): a linear ramp then hold.

    Args:
        amplitude: the held value (units of the condition it drives, e.g. mm or MPa).
        ramp_time: the time to reach it (s).

    Returns:
        A function of t (s).

    Raises:
        InputError: ramp_time <= 0.
    """
    if ramp_time <= 0:
        raise InputError(f"ramp time must be > 0, got {ramp_time}")
    return lambda t: amplitude * min(t / ramp_time, 1.0)
