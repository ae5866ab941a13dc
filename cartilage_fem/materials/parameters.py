"""Table 1 of Párraga Quiroga et al. (2017): the FRPVES cartilage parameters, as defaults.

Units: MPa (= N/mm^2), s, mm, mEq/ml. Every field can be overridden, e.g.
`dataclasses.replace(TABLE_1, viscous_fibrils=False)` or `FRPVESParameters(E1=5.0)`.
"""

from dataclasses import dataclass, fields, replace

import numpy as np

from cartilage_fem.errors import InputError

GAS_CONSTANT = 8.3145  # J/(mol K)


@dataclass(frozen=True)
class FRPVESParameters:
    """The FRPVES parameters of Table 1 (the defaults), checked when made.

    Attributes:
        matrix_shear_modulus: Gm_nf of Eq. 2, the non-fibrillar matrix (MPa).
        fibril_shear_modulus: Gm_f of Eq. 2, the isotropic part of the fibrils (MPa).
        E1: Eq. 5, the elastic branch of the fibril's nonlinear standard linear solid (MPa).
        S1: Eq. 5, its exponent (-).
        E2: Eq. 6, the spring of the viscous branch (MPa).
        S2: Eq. 6, its exponent (-).
        eta: Eq. 6, the dashpot viscosity (MPa s).
        viscous_fibrils: False drops the E2-eta branch (an elastic fibril, P = P1).
        dashpot_scheme: "exponential" or "backward_euler" (materials.fibril explains both).
        primary_to_secondary: C, the density ratio of a primary (arcade) to a secondary fibre (-).
        external_concentration: c_ext of Eq. 7 (mEq/ml; 0.15 M NaCl).
        temperature: T of Eq. 7 (K).
        osmotic_model: "ideal" | "constant" | "activity", the Eq. 7 coefficients (see
            materials.donnan).
        internal_osmotic_coefficient: phi_int (-), for "constant".
        external_osmotic_coefficient: phi_ext (-), for "constant" ("activity" has its own fit).
        activity_coefficient_ratio: gamma_ext / gamma_int (-), for "constant".
        permeability_alpha: alpha of Eq. 8 (mm^4/(N s)).
        permeability_M: M of Eq. 8 (-).

    Raises:
        InputError: a float field that is not positive and finite, or an unknown dashpot_scheme
            or osmotic_model.
    """

    # Eq. 2, non-fibrillar matrix and the isotropic part of the fibrils
    matrix_shear_modulus: float = 0.7722  # Gm_nf, MPa
    fibril_shear_modulus: float = 0.01144  # Gm_f, MPa
    # Eqs. 5-6, nonlinear standard linear solid of one fibril
    E1: float = 4.362  # MPa
    S1: float = 14.39  # -
    E2: float = 20.25  # MPa
    S2: float = 43.96  # -
    eta: float = 153200.0  # dashpot viscosity, MPa s
    viscous_fibrils: bool = True  # False: drop the E2-eta branch (an elastic fibril, P = P1)
    dashpot_scheme: str = "exponential"  # or "backward_euler" (materials.fibril explains both)
    # fibre network: density ratio of a primary (arcade) to a secondary fibre
    primary_to_secondary: float = 3.0  # C
    # Eq. 7, Donnan osmotic pressure
    external_concentration: float = 0.15  # c_ext, mEq/ml (0.15 M NaCl)
    temperature: float = 293.0  # K
    osmotic_model: str = "constant"  # "ideal" | "constant" | "activity" (see materials.donnan)
    internal_osmotic_coefficient: float = 0.93  # phi_int, for "constant"
    external_osmotic_coefficient: float = 0.93  # phi_ext, for "constant" ("activity" has its own fit)
    activity_coefficient_ratio: float = 1.0  # gamma_ext / gamma_int, for "constant"
    # Eq. 8, permeability
    permeability_alpha: float = 1.767e-4  # mm^4/(N s)
    permeability_M: float = 1.339

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type is float and not (np.isfinite(value) and value > 0):
                raise InputError(f"parameter {f.name} must be positive and finite, got {value}")
        if self.dashpot_scheme not in ("exponential", "backward_euler"):
            raise InputError(f"dashpot_scheme must be 'exponential' or 'backward_euler', got {self.dashpot_scheme!r}")
        if self.osmotic_model not in ("ideal", "constant", "activity"):
            raise InputError(f"osmotic_model must be 'ideal', 'constant' or 'activity', got {self.osmotic_model!r}")

    def with_overrides(self, overrides: dict) -> "FRPVESParameters":
        """A copy with some fields replaced (e.g. from a study config); unknown names are an error.

        Args:
            overrides: field name to new value; a string is converted to the field's type ("1",
                "true", "yes" or "on" is True for a bool), e.g. the values of parse_overrides.

        Returns:
            A new FRPVESParameters, checked like any other.

        Raises:
            InputError: an unknown field name, a value that does not convert to the field's type,
                or a converted value that fails the checks.
        """
        known = {f.name: f.type for f in fields(self)}
        unknown = sorted(set(overrides) - set(known))
        if unknown:
            raise InputError(f"unknown FRPVES parameter(s) {unknown}; known: {sorted(known)}")
        converted = {}
        for name, value in overrides.items():
            kind = known[name]
            if kind is bool and isinstance(value, str):
                words = {"1": True, "true": True, "yes": True, "on": True,
                         "0": False, "false": False, "no": False, "off": False}
                if value.lower() not in words:
                    raise InputError(f"parameter {name} must be true or false, got {value!r}")
                value = words[value.lower()]
            try:
                converted[name] = kind(value)
            except (TypeError, ValueError):
                raise InputError(f"parameter {name} must be a {kind.__name__}, got {value!r}") from None
        return replace(self, **converted)

    @property
    def RT(self) -> float:
        """R T in MPa per mEq/ml (1 mEq/ml of monovalent ions is 1e3 mol/m^3, and J/m^3 = Pa)."""
        return GAS_CONSTANT * self.temperature * 1.0e-3


#: The values of Table 1, the defaults of `FRPVESParameters`.
TABLE_1 = FRPVESParameters()


def parse_overrides(items) -> dict:
    """``{"E1": "5.0", ...}`` from command-line items "E1=5.0"; with_overrides converts the values.

    Args:
        items: strings NAME=VALUE (split at the first "=").

    Returns:
        A dict of each NAME to its VALUE, both strings.

    Raises:
        InputError: an item without "=".
    """
    bad = [item for item in items if "=" not in item]
    if bad:
        raise InputError(f"parameter overrides must read NAME=VALUE, got {bad}")
    return dict(item.split("=", 1) for item in items)
