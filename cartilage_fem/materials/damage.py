"""Strain-driven damage of the collagen fibres and the matrix (Eqs. 10-14), staggered.

History variables at the quadrature points: kappa_i (i = 1..9) is the largest non-locally
averaged strain fibre i has seen (log strain by default), kappa_m the largest averaged
deviatoric strain of the matrix (Eq. 12).

[choice] What is averaged (`averaged_quantity`): "current_strain" (the default) averages each
step's strains and keeps the largest average, kappa = max_t avg(eps(t)); "local_history", the
paper's wording ("the weighing function then multiplies the local strain history variable"),
keeps the local history kappa_loc = max_t eps(t) at every point and averages it,
kappa = avg(kappa_loc). The two agree while every point's strain only grows; where a strain peak
passes, the second remembers the peak's whole path at once and is the larger (the weights are
positive, so avg(max eps) >= max avg(eps)).

[choice] The fibre strain that drives damage (`fibre_strain`): "log", ln(lambda) (Wilson's
fibril strain, the default), "green_lagrange", (lambda^2 - 1)/2, or "nominal", lambda - 1 (the
strain of an Abaqus UMAT, usually); lambda from the strain reference. The thresholds are the
published ones whatever the measure. The matrix's Eq. 12 strain stays Hencky.

Damage follows from Eq. 11 and scales each constituent's stress by (1 - D)
(Eq. 13); the osmotic pressure is not damaged. After each converged step the strains are averaged
(Eq. 10, non-local, or not at all for "local" damage), the history variables updated (damage never
decreases) and the new damage used from the next step on. A step whose damage grows by more than
`max_increment` anywhere is repeated with a smaller time step.

[choice] Snap-back: where damage localises, it can keep growing at a fixed load (the rest of the
body unloads into the damaging zone), and no smaller step resolves it. When the time step is
already below `snapback_time_step`, the step is accepted with the damage increment capped at
`max_increment`: damage then advances by at most that much per (tiny) step, a pseudo-time
relaxation at nearly fixed load, until it is stable again.

Maximum degradation (an option, off by default): the stress can use min(D, max_degradation) in
Eq. 13, so that a fully damaged point keeps (1 - max_degradation) of its stiffness (the "maximum
degradation" of finite-element codes' damage models). The default 1 is Eq. 13 exactly, and
needs no floor: Newton steps are shortened to keep J - n_s0 > 0 (solver.FractionToBoundary),
which carries fully damaged matrix through compaction. A floor is not a small perturbation on
the fibres (a broken fibre at log strain 0.3 still carries (1 - max_degradation) E1
(exp(S1 0.3) - 1)); the measured effect of 0.999 and 0.9999 on the 10k plug is in
benchmarks/measured/README.md.
"""

from dataclasses import dataclass

import numpy as np
import ufl
from dolfinx import fem

from cartilage_fem.errors import DamageIncrementError, InputError
from cartilage_fem.kinematics import right_cauchy_green
from cartilage_fem.materials.fibril import fibre_stretch
from cartilage_fem.nonlocal_averaging import NonlocalAverage, point_volumes
from cartilage_fem.parallel import global_max, global_sum
from cartilage_fem.quadrature import interpolate_expression, quadrature_space


def damage_from_history(kappa, onset, failure):
    """Damage of a constituent from its history variable (Eq. 11).

    D = 0 for kappa <= k0; (kc/kappa)(kappa - k0)/(kc - k0) for k0 < kappa < kc; 1 for kappa >= kc.

    Args:
        kappa: the largest averaged strain seen (array).
        onset: k0, the strain where damage starts.
        failure: kc, the strain of complete damage.

    Returns:
        D in [0, 1], an array shaped like kappa.
    """
    kappa = np.asarray(kappa, dtype=float)
    safe = np.maximum(kappa, onset)  # D = 0 below onset; avoids 0/0 at kappa = 0
    growing = (failure / safe) * (safe - onset) / (failure - onset)
    return np.where(kappa <= onset, 0.0, np.where(kappa >= failure, 1.0, growing))


def deviatoric_strain(principal_strains):
    """The matrix's deviatoric strain (Eq. 12).

    eps_dev = (1/3) sqrt((e1 - e2)^2 + (e1 - e3)^2 + (e2 - e3)^2).

    Args:
        principal_strains: principal (Hencky) strains e1, e2, e3 on the last axis.

    Returns:
        eps_dev (-), an array shaped like principal_strains without its last axis.
    """
    e1, e2, e3 = np.moveaxis(np.asarray(principal_strains, dtype=float), -1, 0)
    return np.sqrt((e1 - e2) ** 2 + (e1 - e3) ** 2 + (e2 - e3) ** 2) / 3.0


def collagen_damage(fibre_damage, primary_to_secondary):
    """The reported collagen damage (Eq. 14): D_c = (C (D1 + D2) + D3 + ... + D9) / (2C + 7).

    Args:
        fibre_damage: the fibres' damage D1 ... Dn, primary fibres first: a sequence of numbers,
            arrays or UFL scalars.
        primary_to_secondary: C, the density ratio of a primary to a secondary fibre.

    Returns:
        D_c, of the kind of the entries of fibre_damage.
    """
    C, D = primary_to_secondary, list(fibre_damage)
    return (C * (D[0] + D[1]) + sum(D[2:])) / (2 * C + len(D) - 2)


STRAIN_REFERENCES = ("reference", "swollen")
NORMALISATIONS = ("per_point", "full_space")  # nonlocal_averaging.NORMALISATIONS
AVERAGED_QUANTITIES = ("current_strain", "local_history")
FIBRE_STRAINS = ("log", "green_lagrange", "nominal")


def fibre_strain(stretch, measure: str = "log"):
    """The fibre strain that drives damage, of a fibre stretch (UFL or numpy).

    Args:
        stretch: lambda (-).
        measure: "log" ln(lambda), "green_lagrange" (lambda^2 - 1)/2, or "nominal" lambda - 1.

    Returns:
        The strain (-), of the kind of stretch.

    Raises:
        InputError: an unknown measure.
    """
    if measure == "log":
        return ufl.ln(stretch) if isinstance(stretch, ufl.core.expr.Expr) else np.log(stretch)
    if measure == "green_lagrange":
        return (stretch * stretch - 1) / 2
    if measure == "nominal":
        return stretch - 1
    raise InputError(f"fibre_strain must be one of {FIBRE_STRAINS}, got {measure!r}")


@dataclass(frozen=True)
class DamageParameters:
    """The parameters of the damage model (Eqs. 10-14).

    Eq. 11 thresholds, the non-local length l (mm; None = local damage), the kernel cutoff in
    units of l, the largest damage increment allowed in one step, and the damage level that counts
    a point as damaged in the reported volume fractions.

    Attributes:
        fibre_onset: k0 of the fibres, the log strain where their damage starts (-).
        fibre_failure: kc of the fibres, the log strain of complete damage (-).
        matrix_onset: k0 of the matrix, in its deviatoric strain (Eq. 12, -).
        matrix_failure: kc of the matrix (-).
        length: the non-local length l of Eq. 10 (mm); None for local damage.
        cutoff: the truncation radius of the averaging kernel, in units of l.
        max_increment: the largest damage increment allowed anywhere in one step; a step that
            exceeds it is repeated with a smaller time step.
        target_increment: the share of max_increment the next step aims at: after a step that
            damaged by dD, the next one is at most dt target_increment max_increment / dD
            (next_step_limit), which avoids most rejected steps; the margin below 1 absorbs the
            damage rate's change from one step to the next. None: no prediction (steps are
            found by rejection only).
        snapback_time_step: s; at a time step below it the increment is capped at max_increment
            instead (snap-back, module docstring).
        damaged_threshold: the damage D above which a point counts as damaged in the reported
            volume fractions.
        max_degradation: the largest D the stress sees (module docstring).
        quadrature_degree: the quadrature degree of the damage variables (None: the forms' own).
            A lower rule keeps the averaging operator small (tetrahedra: 4 points at degree 2
            against 14 at degree 4, and the operator's nonzeros scale with the square of the point
            density); the stress then sees the damage averaged over each cell.
        strain_reference: [choice] what the damage strains are measured from: "swollen" (the
            default), the free-swollen equilibrium (fibres ln(``|F a0|`` / ``|F_sw a0|``), matrix
            Hencky strains of F F_sw^-1), or "reference", the stress-free mesh. docs/model.md
            §9.1; docs/validation.md measures the effect and gives the reasons for the default.
        normalisation: [choice] of Eq. 10's weights (nonlocal_averaging): "per_point" (the
            default), each row divided by its own sum, or "full_space", the printed constant:
            the kernel's mass outside the body is lost at free surfaces and mirrored at the
            symmetry planes given to Damage. docs/model.md §9.4.
        averaged_quantity: [choice] what Eq. 10 averages (module docstring): "current_strain"
            (the default; then the maximum over time) or "local_history" (the local maximum
            over time, then averaged). docs/model.md §9.1.
        fibre_strain: [choice] the fibre strain measure that drives damage (module docstring):
            "log" (the default), "green_lagrange" or "nominal". docs/model.md §9.1.

    Raises:
        InputError: an unknown strain_reference, normalisation, averaged_quantity or
            fibre_strain, thresholds not 0 < onset < failure, a length not
            > 0, or cutoff, max_increment, damaged_threshold, snapback_time_step or
            max_degradation out of range.
    """

    fibre_onset: float = 0.06  # k0
    fibre_failure: float = 0.22  # kc
    matrix_onset: float = 0.3
    matrix_failure: float = 0.6
    length: float | None = 0.025
    cutoff: float = 3.0
    max_increment: float = 0.05
    target_increment: float | None = 0.7  # the share of max_increment the next step aims at
    snapback_time_step: float = 1.0e-4  # s
    damaged_threshold: float = 0.01
    max_degradation: float = 1.0  # the largest D the stress sees (module docstring)
    # Quadrature degree of the damage variables (None: the forms' own). A lower rule keeps the
    # averaging operator small (tetrahedra: 4 points at degree 2 against 14 at degree 4, and the
    # operator's nonzeros scale with the square of the point density); the stress then sees the
    # damage averaged over each cell.
    quadrature_degree: int | None = None
    # [choice] What the damage strains are measured from: "swollen", the free-swollen
    # equilibrium (fibres ln(|F a0| / |F_sw a0|), matrix Hencky strains of F F_sw^-1), or
    # "reference", the stress-free mesh. The thresholds come from a study of loading (Hosseini
    # et al. 2014), and the swollen reference reproduces the paper's onset (docs/validation.md).
    strain_reference: str = "swollen"
    # [choice] Eq. 10's normalisation: "per_point" (each row by its own sum) or "full_space" (the
    # printed constant; mass outside the body lost at free surfaces, mirrored at symmetry planes)
    normalisation: str = "per_point"
    # [choice] what is averaged: "current_strain" (then the maximum over time) or "local_history"
    averaged_quantity: str = "current_strain"
    # [choice] the fibre strain that drives damage: "log", "green_lagrange" or "nominal"
    fibre_strain: str = "log"

    def __post_init__(self):
        if self.strain_reference not in STRAIN_REFERENCES:
            raise InputError(f"strain_reference must be one of {STRAIN_REFERENCES}, got {self.strain_reference!r}")
        if self.normalisation not in NORMALISATIONS:
            raise InputError(f"normalisation must be one of {NORMALISATIONS}, got {self.normalisation!r}")
        if self.averaged_quantity not in AVERAGED_QUANTITIES:
            raise InputError(f"averaged_quantity must be one of {AVERAGED_QUANTITIES}, got {self.averaged_quantity!r}")
        if self.fibre_strain not in FIBRE_STRAINS:
            raise InputError(f"fibre_strain must be one of {FIBRE_STRAINS}, got {self.fibre_strain!r}")
        if not 0 < self.fibre_onset < self.fibre_failure or not 0 < self.matrix_onset < self.matrix_failure:
            raise InputError(f"damage needs 0 < onset < failure strain for fibres and matrix, got {self}")
        if self.length is not None and not self.length > 0:
            raise InputError(f"non-local length must be > 0 (or None for local damage), got {self.length}")
        if not (self.cutoff > 0 and 0 < self.max_increment <= 1 and 0 <= self.damaged_threshold < 1
                and self.snapback_time_step >= 0 and 0 < self.max_degradation <= 1):
            raise InputError("need cutoff > 0, 0 < max_increment <= 1, 0 <= damaged_threshold < 1, "
                             f"snapback_time_step >= 0, 0 < max_degradation <= 1: {self}")
        if self.target_increment is not None and not 0 < self.target_increment <= 1:
            raise InputError(f"target_increment must lie in (0, 1] (or be None), got {self.target_increment}")


class Damage:
    """Damage state of n fibres and the matrix at the quadrature points of one mesh.

    Component k < n of the state vectors is fibre k + 1, component n the matrix.

    Args:
        parameters: the thresholds, non-local length and step control.
        symmetry_facets: the symmetry planes of a reduced model, for the "full_space"
            normalisation: one array of local facet indices per plane, of the mesh bind will
            get (ignored by "per_point", whose rows need no mirror).

    Attributes:
        parameters: the DamageParameters.
        D: damage of each constituent (n + 1 components per damage point, set by bind).
        kappa: the history variables kappa_i and kappa_m (Eq. 12), likewise.
        kappa_local: with averaged_quantity "local_history", the local histories max_t eps
            (likewise), else None.
        matrix_strain: the local Eq. 12 strain of the last accepted state (an output: what drives
            D_m).
        F_sw: the free-swollen deformation gradient, with strain_reference "swollen" (else None).
        last_increment: the largest damage increment of the last accepted step (-).
        points: the reference coordinates of the owned damage points (mm), (n, 3).
        averaging: the Eq. 10 operator (NonlocalAverage), None for local damage.
    """

    def __init__(self, parameters: DamageParameters = DamageParameters(), symmetry_facets=()):
        self.parameters = parameters
        self.symmetry_facets = list(symmetry_facets)
        self.last_increment = 0.0  # the largest damage increment of the last accepted step

    def bind(self, msh, form_degree: int, num_fibres: int, primary_to_secondary: float, dt=None):
        """Create the damage state on the mesh (called by the material's bind).

        Args:
            msh: the mesh.
            form_degree: the quadrature degree of the weak form; the damage variables use
                parameters.quadrature_degree if given (at most this), else this one.
            num_fibres: n, the number of fibres (0 for a fibre-free solid).
            primary_to_secondary: C, the density ratio of a primary to a secondary fibre (-),
                for D_c (Eq. 14).
            dt: the problem's time-step Constant (s), read by step_error for the snap-back rule;
                None: every step above max_increment is rejected.

        Raises:
            InputError: a damage quadrature degree above form_degree.
        """
        self.num_fibres, self.C, self._dt = num_fibres, primary_to_secondary, dt
        n = num_fibres + 1
        quadrature_degree = self.parameters.quadrature_degree or form_degree
        if quadrature_degree > form_degree:
            raise InputError(f"damage quadrature degree {quadrature_degree} exceeds the forms' {form_degree}")
        self.Q = quadrature_space(msh, quadrature_degree, (n,))
        self.D = fem.Function(self.Q, name="damage")
        # what the stress uses: the same Function, or its cell means on the forms' rule
        self._in_form = self.D if quadrature_degree == form_degree else \
            fem.Function(quadrature_space(msh, form_degree, (n,)), name="damage_in_form")
        self.kappa = fem.Function(self.Q, name="kappa")
        self.kappa_local = None
        if self.parameters.averaged_quantity == "local_history":
            self.kappa_local = fem.Function(self.Q, name="kappa_local")
        self._trial_kappa_local = None
        self._work = fem.Function(self.Q)
        self._trial_D = self._trial_kappa = None  # set by trial_update, used by accept
        self._trial_increment = 0.0
        self._scalar = quadrature_space(msh, quadrature_degree)
        # the local Eq. 12 strain of the last accepted state (an output: what drives D_m)
        self.matrix_strain = fem.Function(self._scalar, name="matrix_deviatoric_strain")
        self._trial_matrix_strain = None
        self.point_volumes = point_volumes(self._scalar)  # owned points
        # reference coordinates of the owned points (n, 3): the regions of summary()
        self.points = self._scalar.tabulate_dof_coordinates()[: self._scalar.dofmap.index_map.size_local]
        self.F_sw = None  # the free-swollen deformation gradient, with strain_reference "swollen"
        if self.parameters.strain_reference == "swollen":
            self.F_sw = fem.Function(quadrature_space(msh, quadrature_degree, (3, 3)), name="swollen_F")
            self.F_sw.x.array.reshape(-1, 9)[:] = np.eye(3).ravel()
        self.averaging = None
        if self.parameters.length is not None:
            full_space = self.parameters.normalisation == "full_space"
            self.averaging = NonlocalAverage(self._scalar, self.parameters.length, self.parameters.cutoff,
                                             self.parameters.normalisation,
                                             self.symmetry_facets if full_space else ())
        self._onsets = np.array([self.parameters.fibre_onset] * num_fibres + [self.parameters.matrix_onset])
        self._failures = np.array([self.parameters.fibre_failure] * num_fibres + [self.parameters.matrix_failure])

    # -- in the weak form ----------------------------------------------------------------------
    def fibre_integrity(self, i):
        """1 - D_i of fibre i (Eq. 13), as used by the stress.

        Args:
            i: the fibre's index from 0 (fibre i + 1; 0 and 1 are the primary fibres).

        Returns:
            1 - min(D_i, max_degradation) (-), UFL.
        """
        return self._integrity(i)

    def matrix_integrity(self):
        """1 - D_m (Eq. 13), as used by the stress.

        Returns:
            1 - min(D_m, max_degradation) (-), UFL.
        """
        return self._integrity(self.num_fibres)

    def _integrity(self, k):
        """1 - D of constituent k (fibres 0..n-1, then the matrix), D capped at max_degradation."""
        cap = self.parameters.max_degradation
        D = self._in_form[k]
        # at the default the form is Eq. 13 as written (and its compiled kernels stay valid)
        return 1.0 - (D if cap == 1 else ufl.min_value(D, cap))

    def internal_state(self) -> tuple:
        """The Functions that carry the damage state from step to step."""
        return (self.kappa, self.D, self.matrix_strain) + \
            (() if self._in_form is self.D else (self._in_form,)) + (() if self.F_sw is None else (self.F_sw,)) + \
            (() if self.kappa_local is None else (self.kappa_local,))

    # -- staggered update ----------------------------------------------------------------------
    def strain_expression(self, F, directions):
        """The local strains that drive damage, compiled at the damage points.

        The strain of each fibre (unit reference directions a0; fibre_strain of its stretch, in
        the parameters' measure), then the 6 entries of the right Cauchy-Green tensor (the
        matrix's principal log strains come from its eigenvalues, in numpy).

        Measured from the strain reference: from the stress-free mesh, the stretch ``|F a0|``
        and C = F^T F; from the swollen state F_sw, the stretch ``|F a0|`` / ``|F_sw a0|`` and C
        of F F_sw^-1.

        Args:
            F: the deformation gradient (UFL).
            directions: the fibres' unit reference directions a0 (UFL 3-vectors; none without
                fibres).

        Returns:
            A fem.Expression of n + 6 values per damage point (for local_strains).
        """
        measure = self.parameters.fibre_strain
        if self.F_sw is None:
            fibres = [fibre_strain(fibre_stretch(F, a0), measure) for a0 in directions]
            C = right_cauchy_green(F)
        else:
            fibres = [fibre_strain(fibre_stretch(F, a0) / fibre_stretch(self.F_sw, a0), measure) for a0 in directions]
            C = right_cauchy_green(F * ufl.inv(self.F_sw))
        entries = [C[0, 0], C[1, 1], C[2, 2], C[0, 1], C[0, 2], C[1, 2]]
        points = self.Q.element.interpolation_points
        return fem.Expression(ufl.as_vector(fibres + entries), points)

    def at_swollen_state(self, F, strain_expression) -> dict:
        """Called once the tissue is at its free-swollen equilibrium F (the pre-step's end).

        With strain_reference "swollen" this state becomes the damage strains' reference, so
        that they start from zero. With "reference" the damage the swollen state already causes
        is applied now, in the pre-step, without the step-increment limit (it is not part of the
        first load step).

        Args:
            F: the deformation gradient of the swollen state (UFL).
            strain_expression: the compiled strains of strain_expression().

        Returns:
            The damage summary of the swollen state (summary()).
        """
        if self.F_sw is not None:
            interpolate_expression(self.F_sw, F)
        self.trial_update(strain_expression)
        self.accept()
        return self.summary()

    def local_strains(self, strain_expression) -> np.ndarray:
        """(points, n) array: fibre strains and the matrix deviatoric strain (Eq. 12).

        Args:
            strain_expression: the compiled strains of strain_expression().

        Returns:
            One row per local damage point (incl. ghost cells), the n fibres' strains (in the
            parameters' fibre_strain measure) and then the matrix's deviatoric strain (-).
        """
        msh = self.Q.mesh
        num_cells = msh.topology.index_map(3).size_local + msh.topology.index_map(3).num_ghosts
        values = strain_expression.eval(msh, np.arange(num_cells, dtype=np.int32))
        values = values.reshape(-1, self.num_fibres + 6)
        c = values[:, self.num_fibres:]
        C = np.empty((c.shape[0], 3, 3))
        C[:, 0, 0], C[:, 1, 1], C[:, 2, 2] = c[:, 0], c[:, 1], c[:, 2]
        C[:, 0, 1] = C[:, 1, 0] = c[:, 3]
        C[:, 0, 2] = C[:, 2, 0] = c[:, 4]
        C[:, 1, 2] = C[:, 2, 1] = c[:, 5]
        principal = 0.5 * np.log(np.linalg.eigvalsh(C))  # Hencky strains ln(lambda_i)
        return np.column_stack([values[:, : self.num_fibres], deviatoric_strain(principal)])

    def average(self, strains: np.ndarray) -> np.ndarray:
        """Eq. 10 per column (or the strains themselves for local damage).

        Args:
            strains: the local strains of local_strains (one row per local point).

        Returns:
            The averaged strains, a new array of the same shape with the ghost rows updated (for
            local damage, strains itself).
        """
        if self.averaging is None:
            return strains
        self._work.x.array[:] = strains.ravel()
        self.averaging.apply(self._work, self._work)  # all columns in one pass; ghosts updated
        return self._work.x.array.reshape(strains.shape).copy()

    def trial_update(self, strain_expression) -> float:
        """Trial history and damage from the converged state; returns the largest damage increment.

        Args:
            strain_expression: the compiled strains of strain_expression().

        Returns:
            The largest increase of D over all points and ranks (-).
        """
        n = self.num_fibres + 1
        local = self.local_strains(strain_expression)
        self._trial_matrix_strain = local[:, -1].copy()
        kappa, self._trial_kappa_local = self.updated_history(local)
        D = np.maximum(self.D.x.array.reshape(-1, n), damage_from_history(kappa, self._onsets, self._failures))
        self._trial_kappa, self._trial_D = kappa.ravel(), D.ravel()
        owned = self.Q.dofmap.index_map.size_local * n
        self._trial_increment = global_max(self.Q.mesh.comm, self._trial_D[:owned] - self.D.x.array[:owned],
                                           empty=0.0)
        return self._trial_increment

    def updated_history(self, local: np.ndarray) -> tuple:
        """The history variables after a state of local strains (averaged_quantity decides how).

        "current_strain": kappa = max(kappa, avg(local)); "local_history": kappa_loc =
        max(kappa_loc, local), kappa = max(kappa, avg(kappa_loc)) (the max only guards roundoff:
        positive weights keep avg(kappa_loc) from decreasing).

        Args:
            local: the local strains, one row per local point (local_strains).

        Returns:
            (kappa, kappa_loc): new arrays shaped like local; kappa_loc None with "current_strain".
        """
        kappa = self.kappa.x.array.reshape(local.shape)
        if self.kappa_local is None:
            return np.maximum(kappa, self.average(local)), None
        kappa_local = np.maximum(self.kappa_local.x.array.reshape(local.shape), local)
        return np.maximum(kappa, self.average(kappa_local)), kappa_local

    def step_error(self, strain_expression) -> DamageIncrementError | None:
        """The trial update of a converged step, and the error that rejects the step, or None.

        The step is rejected where damage grows by more than max_increment somewhere, at a time
        step above snapback_time_step. Below snapback_time_step the increment is capped instead
        (module docstring).

        Args:
            strain_expression: the compiled strains of strain_expression().

        Returns:
            A DamageIncrementError (returned, not raised), or None to accept the step.
        """
        increment = self.trial_update(strain_expression)
        bound = self.parameters.max_increment
        if increment <= bound:
            return None
        dt = float(self._dt.value) if self._dt is not None else np.inf
        if dt > self.parameters.snapback_time_step:
            return DamageIncrementError(f"damage would grow by {increment:.3f} in one step (limit {bound})")
        self._trial_D = np.minimum(self._trial_D, self.D.x.array + bound)  # snap-back
        self._trial_increment = bound
        return None

    def next_step_limit(self, dt: float) -> float:
        """After an accepted step dt: the step that would damage by target_increment max_increment.

        Damage grows about in proportion to the step while the load rate is steady, so the step
        that keeps within the bound is predicted from the last one: dt target max_increment / dD,
        dD the largest increment of the last step. Not below snapback_time_step (there the
        increment is capped instead of the step cut).

        Args:
            dt: the step just accepted (s).

        Returns:
            The limit (s); inf without prediction or after a step without damage growth.
        """
        target = self.parameters.target_increment
        if target is None or not self.last_increment > 0:
            return np.inf
        limit = dt * target * self.parameters.max_increment / self.last_increment
        return max(limit, self.parameters.snapback_time_step)

    def accept(self) -> None:
        """Make the last trial update the state (nothing if no step was checked, e.g. swelling)."""
        if self._trial_D is None:
            return
        self.kappa.x.array[:] = self._trial_kappa
        if self.kappa_local is not None:
            self.kappa_local.x.array[:] = self._trial_kappa_local.ravel()
        self.D.x.array[:] = self._trial_D
        self.matrix_strain.x.array[:] = self._trial_matrix_strain
        self.last_increment = self._trial_increment
        self._trial_D = self._trial_kappa = None
        if self._in_form is not self.D:  # quadrature dofmaps are cell-major: cell means by reshape
            n = self.num_fibres + 1
            cells = self.D.x.array.size // (n * self.Q.element.interpolation_points.shape[0])
            means = self.D.x.array.reshape(cells, -1, n).mean(axis=1)
            self._in_form.x.array.reshape(cells, -1, n)[:] = means[:, None, :]

    # -- results -------------------------------------------------------------------------------
    def collagen_damage(self) -> np.ndarray:
        """D_c (Eq. 14) at the points (local array incl. ghost cells)."""
        D = self.D.x.array.reshape(-1, self.num_fibres + 1)
        return collagen_damage(D[:, :-1].T, self.C)

    def matrix_damage(self) -> np.ndarray:
        """D_m at the points (local array incl. ghost cells)."""
        return self.D.x.array.reshape(-1, self.num_fibres + 1)[:, -1]

    def summary(self, region=None) -> dict:
        """Damaged volume fraction (D > threshold) and maximum, for collagen (Eq. 14) and matrix.

        Over the body, or over the points whose reference coordinates satisfy region(x).

        Args:
            region: a function of the reference coordinates x, shape (3, n) in mm, returning a
                boolean mask of the n points; None for the whole body.

        Returns:
            A dict with collagen_damaged_volume_fraction and collagen_max_damage (with fibres),
            matrix_damaged_volume_fraction and matrix_max_damage; the fractions are of the
            region's reference volume (damaged_threshold sets "damaged").
        """
        owned = self._scalar.dofmap.index_map.size_local
        V = self.point_volumes[:owned]
        mask = np.ones(owned, dtype=bool)
        if region is not None:
            mask = np.asarray(region(self.points.T), dtype=bool)
        comm = self.Q.mesh.comm
        total = global_sum(comm, V[mask])
        result = {}
        constituents = [("matrix", self.matrix_damage()[:owned])]
        if self.num_fibres:
            constituents.insert(0, ("collagen", self.collagen_damage()[:owned]))
        for name, D in constituents:
            damaged = global_sum(comm, V[mask & (D > self.parameters.damaged_threshold)])
            result[f"{name}_damaged_volume_fraction"] = damaged / total if total > 0 else 0.0
            result[f"{name}_max_damage"] = global_max(comm, D[mask], empty=0.0)
        return result

    def output_fields(self) -> dict:
        """UFL expressions for the output writer.

        Returns:
            A dict of name to UFL expression of D_c, D_m, the history variables and the local
            matrix deviatoric strain (Eq. 12).
        """
        n, D = self.num_fibres, self.D
        fields = {"matrix_damage": D[n], "kappa_matrix": self.kappa[n],
                  "matrix_deviatoric_strain": self.matrix_strain}
        if n:
            fields["collagen_damage"] = collagen_damage([D[i] for i in range(n)], self.C)
            fields.update({f"kappa_fibre_{i + 1}": self.kappa[i] for i in range(n)})
        return fields
