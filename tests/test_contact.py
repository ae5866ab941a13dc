"""Penalty contact with a rigid sphere, checked where it has a closed form.

A sphere of radius 1000 mm over a 0.2 mm wide confined column is a flat platen to within its
sagitta (0.2^2 / 2000 = 2e-5 mm, 0.02 % of the indentation). Lowered by delta into the column it
compresses it homogeneously; at drained equilibrium the contact pressure eps (delta - s), with s the
column's shortening, balances the Eq. 2 axial stress at stretch 1 - s/H. That scalar equation,
solved here with brentq, is the reference for the contact force, the contact area and the
penetration p / eps.
"""

import numpy as np
import pytest
from dolfinx import fem
from reference_solutions import neo_hookean_uniaxial_strain_stress
from scipy.optimize import brentq

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.contact import RigidSphereContact
from cartilage_fem.errors import InputError
from cartilage_fem.geometry import create_box
from cartilage_fem.materials import ConstantPermeability, NeoHookeanMatrix
from cartilage_fem.parallel import global_max
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confined_column, confinement
from cartilage_fem.time_stepping import TimeStepping, run

G, N_S0, WIDTH, HEIGHT, RADIUS, PENALTY, DEPTH = 0.7722, 0.2, 0.2, 1.0, 1000.0, 50.0, 0.1


def test_flat_sphere_contact_matches_the_confined_equilibrium(comm):
    centre = lambda t: (WIDTH / 2, WIDTH / 2, HEIGHT + RADIUS - DEPTH * min(t / 10.0, 1.0))  # noqa: E731
    contact = RigidSphereContact("top", RADIUS, centre, PENALTY)
    problem = BiphasicProblem(
        confined_column(comm, width=WIDTH, cells_z=3, cells_xy=1, cell_type="hexahedron"),
        NeoHookeanMatrix(G, N_S0), ConstantPermeability(1.0), confinement() + [contact, bc.Drained("top")],
        petsc_options={"snes_atol": 1e-13})
    # Newton from the last state (not extrapolated, which overshoots where the ramp ends): the
    # iteration count then measures the tangent alone
    history = run(problem, 60.0, TimeStepping(dt_initial=1.0, dt_max=5.0, extrapolate=False))
    assert max(step.newton_iterations for step in history) <= 4  # measured 3: the tangent is consistent

    def balance(shortening):
        stress = neo_hookean_uniaxial_strain_stress(1 - shortening / HEIGHT, G, N_S0)[0]
        return PENALTY * (DEPTH - shortening) + stress  # pressure = -stress

    shortening = brentq(balance, 0.0, DEPTH, xtol=1e-15)
    pressure = PENALTY * (DEPTH - shortening)
    assert DEPTH - shortening > 1e-3  # the penetration is real (and is p / eps)
    # measured 3.7e-5 relative: the sphere is not quite flat (sagitta 2e-5 mm against a 3.7e-3 mm
    # penetration), asserted at 1e-3
    force = problem.contacts[0].force()
    assert force == pytest.approx(-pressure * WIDTH**2, rel=1e-3)
    assert problem.boundary_force("bottom", 2) == pytest.approx(pressure * WIDTH**2, rel=1e-3)
    assert problem.contacts[0].contact_area() == pytest.approx(WIDTH**2, rel=1e-12)


def test_bad_contact_input():
    with pytest.raises(InputError, match="radius"):
        RigidSphereContact("top", -1.0, lambda t: (0, 0, 0), 10.0)
    with pytest.raises(InputError, match="3-vector"):
        RigidSphereContact("top", 1.0, lambda t: (0, 0), 10.0)


def test_augmented_lagrangian_drives_the_penetration_below_its_tolerance(comm):
    # Same column and load; Uzawa updates of the multiplier until the penetration is < 1e-5 mm
    # (pure penalty: 3.7e-3 mm). Reference: the Eq. 2 stress at the shortening the indenter then
    # imposes, delta - penetration (the sagitta, 2e-5 mm, bounds the agreement: 1e-3 relative).
    tolerance = 1e-5
    centre = lambda t: (WIDTH / 2, WIDTH / 2, HEIGHT + RADIUS - DEPTH * min(t / 10.0, 1.0))  # noqa: E731
    contact = RigidSphereContact("top", RADIUS, centre, PENALTY, augmentations=20, penetration_tolerance=tolerance)
    problem = BiphasicProblem(
        confined_column(comm, width=WIDTH, cells_z=3, cells_xy=1, cell_type="hexahedron"),
        NeoHookeanMatrix(G, N_S0), ConstantPermeability(1.0), confinement() + [contact, bc.Drained("top")],
        petsc_options={"snes_atol": 1e-13})
    run(problem, 60.0, TimeStepping(dt_initial=1.0, dt_max=5.0))
    term = problem.contacts[0]
    penetration = term.penetration()
    assert penetration <= tolerance
    stress = neo_hookean_uniaxial_strain_stress(1 - (DEPTH - penetration) / HEIGHT, G, N_S0)[0]
    assert term.force() == pytest.approx(stress * WIDTH**2, rel=1e-3)
    assert problem.boundary_force("bottom", 2) == pytest.approx(-stress * WIDTH**2, rel=1e-3)


def test_bad_augmentation_input():
    with pytest.raises(InputError, match="augmentations"):
        RigidSphereContact("top", 1.0, lambda t: (0, 0, 0), 10.0, augmentations=-1)


def test_the_contact_pressure_field_and_radius_bracket_are_the_closed_form_at_the_nodes(comm):
    # The undeformed top of a box (z = HEIGHT) and a sphere lowered by DEPTH into it: at a face
    # node at radius r the gap is sqrt(r^2 + (R - DEPTH)^2) - R, so p_c = eps <-gap>_+ there, and
    # the contact's edge is at a = sqrt(2 R DEPTH - DEPTH^2); the nodes either side bracket it.
    radius, depth = 1.0, 0.05
    domain = create_box(comm, (0.6, 0.6, HEIGHT), (12, 12, 2))
    contact = RigidSphereContact("top", radius, lambda t: (0.0, 0.0, HEIGHT + radius - depth), PENALTY)
    problem = BiphasicProblem(domain, NeoHookeanMatrix(G, N_S0), ConstantPermeability(1.0),
                              [bc.Displacement("bottom"), contact])
    term = problem.contacts[0]
    field = term.pressure()
    V = field.function_space
    top = fem.locate_dofs_topological(V, 2, domain.facets(domain.tag("top")))
    x = V.tabulate_dof_coordinates()
    r = np.hypot(x[top, 0], x[top, 1])
    expected = PENALTY * np.maximum(radius - np.sqrt(r**2 + (radius - depth) ** 2), 0.0)
    assert np.max(np.abs(field.x.array[top] - expected)) <= 1e-12 * PENALTY * depth
    others = np.setdiff1d(np.arange(field.x.array.size), top)
    assert np.all(field.x.array[others] == 0.0)
    edge = np.sqrt(2 * radius * depth - depth**2)
    inside, outside = term.contact_radius_bracket()
    assert inside == pytest.approx(global_max(comm, r[r < edge]), rel=1e-12)
    assert outside == pytest.approx(-global_max(comm, -r[r > edge]), rel=1e-12)
    assert inside < edge < outside


@pytest.mark.mpi
def test_the_contact_pressure_field_and_radius_bracket_on_several_ranks(comm):
    test_the_contact_pressure_field_and_radius_bracket_are_the_closed_form_at_the_nodes(comm)
