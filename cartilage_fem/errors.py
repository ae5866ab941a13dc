"""Exceptions that name what went wrong, so a user can fix the input rather than read a traceback."""


class InputError(ValueError):
    """A parameter, mesh, tag or load that cannot describe a valid problem (raised before any solve)."""


class ConvergenceError(RuntimeError):
    """Newton failed even at the smallest allowed time step."""


class DamageIncrementError(ConvergenceError):
    """A step would increase damage by more than allowed: repeat it with a smaller time step."""


class CompactionLimitError(ConvergenceError):
    """The solid was driven to (or beyond) its own solid volume, J <= n_s0.

    The compressible neo-Hookean law of Eq. 2 has a barrier at J = n_s0: no finite load compresses
    the mixture below the volume of its solid constituent, so a load asking for it is impossible.
    """


class NonFiniteStateError(ConvergenceError):
    """A converged step left NaN or Inf in a field or an internal variable (e.g. a user law
    evaluated past its range): the run stops at that step, its last checkpoint intact."""


class OutputError(RuntimeError):
    """A result or restart file could not be written (a full disk, a lost mount): the files
    written before it, the last complete checkpoint included, are intact."""
