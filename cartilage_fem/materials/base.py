"""The interfaces that the biphasic weak form asks of a material.

A material is two pieces: a `SolidModel` giving the effective (drained) Cauchy stress of the solid
skeleton, and a `PermeabilityModel` giving Darcy's k in the current configuration. The total stress
of the mixture is sigma_eff - p I; the fluid pressure p is an unknown of the weak form, not of the law.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass


@dataclass(frozen=True)
class ModelContext:
    """What the weak form shares with a law that has internal variables: the mesh, the time-step
    Constant (the implicit update depends on it) and the quadrature degree of every integral."""

    mesh: object
    dt: object
    quadrature_degree: int


class SolidModel(ABC):
    """Effective Cauchy stress of the solid skeleton as a UFL expression of F.

    Laws with internal variables (fibre dashpots, damage) keep them in quadrature Functions:
    they list them in `internal_state()` so the time stepper can restore them after a failed
    step, and update them in `commit_step()` once a step has converged.
    """

    def bind(self, context: ModelContext) -> None:
        """Called by the problem before cauchy_stress: create internal variables on the mesh."""

    @abstractmethod
    def cauchy_stress(self, F):
        """sigma_eff(F) in MPa (N/mm^2)."""

    def compaction_margin(self, F):
        """A UFL scalar that must stay > 0 for the law to be valid (e.g. J - n_s0), or None."""
        return None

    def step_error(self, F):
        """After a converged step: an error (e.g. DamageIncrementError) if the step must be repeated
        with a smaller time step, else None."""
        return None

    def internal_state(self) -> tuple:
        """Functions holding internal variables (none for an elastic law)."""
        return ()

    def commit_step(self, F) -> None:
        """Advance internal variables to the converged state (nothing for an elastic law)."""

    def output_fields(self, F) -> dict:
        """Named UFL scalars or vectors worth writing each output step (e.g. osmotic pressure)."""
        return {}


class OsmoticSolid(SolidModel):
    """A solid with fixed charges, whose Donnan osmotic pressure makes it swell in saline.

    Free swelling (swelling.swell_to_equilibrium) needs three things of it: a `composition` with
    the fluid fraction n_f0 and fixed charge density c_F0 as quadrature Functions (it may
    back-compute them), and a way to ramp the fixed charges up from zero.
    """

    composition: object  # materials.composition.Composition

    @abstractmethod
    def set_osmotic_loading(self, fraction: float) -> None:
        """Scale the fixed charges by fraction in [0, 1] (0: no osmotic pressure)."""

    def at_swollen_state(self, F):
        """Called by free swelling at equilibrium (F: the swollen state, UFL), e.g. for internal
        variables that are measured from the swollen state; returns what is worth reporting."""
        return None


class PermeabilityModel(ABC):
    """Isotropic permeability k in mm^4/(N s), relating the relative fluid flux to grad p in the
    current configuration: w = -k grad_x p."""

    @abstractmethod
    def __call__(self, F):
        """k(F) as a UFL scalar."""
