"""Darcy permeability laws, k in mm^4/(N s) in the current configuration."""

from dataclasses import dataclass

from cartilage_fem.kinematics import current_fluid_fraction, volume_ratio
from cartilage_fem.materials.base import PermeabilityModel
from cartilage_fem.validation import require_open_interval, require_positive


def strain_dependent_permeability(n_f, alpha, M):
    """Eq. 8: k = alpha (1 - n_f)^(-M), n_f the current (extrafibrillar) fluid fraction.

    Args:
        n_f: the current fluid fraction (-).
        alpha: mm^4/(N s).
        M: the exponent (-).

    Returns:
        k (mm^4/(N s)).
    """
    return alpha * (1.0 - n_f) ** (-M)


@dataclass(frozen=True)
class ConstantPermeability(PermeabilityModel):
    """k independent of deformation (for verification against linear theory).

    Attributes:
        k: mm^4/(N s), a number, Constant or Function.

    Raises:
        InputError: k not positive.
    """

    k: object = 1.0e-3

    def __post_init__(self):
        require_positive("permeability k", self.k)

    def __call__(self, F):
        return self.k


@dataclass(frozen=True)
class StrainDependentPermeability(PermeabilityModel):
    """Eq. 8 with the fluid fraction of the deformed mixture.

    Attributes:
        alpha: mm^4/(N s) (Table 1: 1.767e-4).
        M: the exponent (-; Table 1: 1.339).
        n_f0: the reference fluid fraction (-), a number or depth Function.

    Raises:
        InputError: alpha or M not positive, or n_f0 outside (0, 1).
    """

    alpha: object = 1.767e-4
    M: float = 1.339
    n_f0: object = 0.8

    def __post_init__(self):
        require_positive("permeability alpha", self.alpha)
        require_positive("permeability exponent M", self.M)
        require_open_interval("n_f0 (fluid volume fraction)", self.n_f0, 0.0, 1.0)

    def __call__(self, F):
        n_f = current_fluid_fraction(volume_ratio(F), self.n_f0)
        return strain_dependent_permeability(n_f, self.alpha, self.M)
