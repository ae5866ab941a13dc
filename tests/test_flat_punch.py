"""A flat-ended punch (RigidSphereContact with flat_radius b: the sphere of radius R swept over a
disc of radius b) in contact.

References: (1) the punch's geometry by hand: under the flat face the gap is the height above it,
beside it the distance to the rounded edge (the ring of radius b at the centre's height) less R;
the UFL gap of the weak form and the numpy gap of the drainage agree with both. (2) A punch whose
flat face covers the whole top of a confined column is a frictionless platen: the drained column
deforms homogeneously (which Q2 represents exactly), so the punch force must equal Eq. 2's
uniaxial-strain stress at the top's stretch times the top's area (to the Newton tolerance),
and the penetration must be that stress over the penalty.
"""

import numpy as np
import pytest
from dolfinx import fem
from mpi4py import MPI
from reference_solutions import neo_hookean_uniaxial_strain_stress

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.contact import RigidSphereContact, punch_gap, punch_gap_values
from cartilage_fem.errors import InputError
from cartilage_fem.geometry import create_box
from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confinement
from cartilage_fem.time_stepping import TimeStepping, run

G, N_S0 = 0.7722, 0.2  # Table 1's matrix
WIDTH, HEIGHT, PENALTY = 0.2, 1.0, 1.0e4


def test_the_punch_gap_is_the_distance_to_the_flat_face_or_the_rounded_edge(comm):
    msh = create_box(MPI.COMM_SELF, (1.0, 1.0, 1.0), (1, 1, 1), "tetrahedron").mesh
    centre, R, b = np.array([0.1, -0.2, 2.0]), 0.3, 0.5
    points = np.array([[0.1, -0.2, 1.0],     # under the centre: 1 below the flat face's height 1.7
                       [0.4, 0.2, 1.6],      # under the flat face (rho = 0.5 = b): 0.1 below it
                       [1.1, -0.2, 2.0],     # beside the edge, at the centre's height: rho - b - R
                       [0.1, 0.7, 1.2]])     # below and beyond the rim: from the ring point (rho = b)
    expected = [1.0 - R, 0.4 - R, 1.0 - b - R, np.hypot(0.9 - b, 0.8) - R]
    np.testing.assert_allclose(punch_gap_values(points, centre, R, b), expected, rtol=1e-12)
    V = fem.functionspace(msh, ("Lagrange", 1, (3,)))
    x = fem.Function(V)  # a constant "position" field per point, evaluated by an Expression
    for point, value in zip(points, expected):
        x.interpolate(lambda X, p=point: np.tile(p[:, None], (1, X.shape[1])))
        gap, normal = punch_gap(x, fem.Constant(msh, centre), R, b)
        evaluated = fem.Expression(gap, np.zeros((1, 3))).eval(msh, np.array([0], dtype=np.int32))
        assert evaluated.ravel()[0] == pytest.approx(value, rel=1e-10)
    # b = 0 is the sphere
    assert punch_gap_values(points, centre, R, 0.0) == pytest.approx(np.linalg.norm(points - centre, axis=1) - R)


def test_a_punch_over_the_whole_top_of_a_confined_column_is_a_platen(comm):
    # the flat face (b = 0.5) covers the 0.2 x 0.2 top; the column drains through it. The punch is
    # 2R thick: with full Newton steps and R = 0.05 the first step overshot it and the surface
    # came to rest above it (no contact); R = 0.5 keeps it thick against a step's overshoot.
    R, depth, ramp_time = 0.5, 0.1, 10.0
    punch = RigidSphereContact("top", R, lambda t: (0.0, 0.0, HEIGHT + R - depth * min(t / ramp_time, 1.0)),
                               PENALTY, flat_radius=0.5)
    problem = BiphasicProblem(
        create_box(comm, (WIDTH, WIDTH, HEIGHT), (1, 1, 3), "hexahedron"),
        NeoHookeanMatrix(G, N_S0),
        StrainDependentPermeability(alpha=0.1767, n_f0=1 - N_S0),  # tau ~ 1 s
        confinement() + [punch, bc.Drained("top")],
        petsc_options={"snes_linesearch_type": "basic", "snes_atol": 1e-13},
    )
    run(problem, 200.0, TimeStepping(dt_initial=0.5, dt_max=lambda t: 0.5 if t < ramp_time else 20.0))
    term = problem.contacts[0]
    top = problem.domain.facets(problem.domain.tag("top"))
    uz = problem.displacement.collapse().x.array.reshape(-1, 3)[:, 2]
    top_dofs = fem.locate_dofs_topological(problem.displacement.function_space.collapse()[0], 2, top)
    surface = comm.allreduce(float(uz[top_dofs].mean()) if top_dofs.size else 0.0, op=MPI.SUM) / comm.allreduce(
        1 if top_dofs.size else 0, op=MPI.SUM)
    stretch = 1.0 + surface / HEIGHT
    stress = neo_hookean_uniaxial_strain_stress(stretch, G, N_S0)[0]  # axial, MPa (< 0); the top keeps its area
    force = -term.force()  # N, pushing down
    print(f"stretch {stretch:.6f}, force {force:.6e} N, closed form {-stress * WIDTH**2:.6e} N, "
          f"penetration {term.penetration():.3e} mm")
    assert stretch < 0.92
    assert force == pytest.approx(-stress * WIDTH**2, rel=1e-8)
    assert term.penetration() == pytest.approx(-stress / PENALTY, rel=1e-6)


def test_the_study_with_a_flat_punch_touches_across_its_flat_face(comm, tmp_path):
    # A punch of radius 0.5 mm (flat face 0.3 mm, edge 0.2 mm) indents the coarse plug by 5 %: the
    # whole flat face must be in contact (the outermost node in contact at >= b), and the contact
    # reach beyond it no further than the edge's circle at this depth, b + sqrt(2 R d).
    from cartilage_fem.studies.indentation import IndentationStudy, run_study

    b, R, d = 0.3, 0.2, 0.05
    summary = run_study(IndentationStudy(rate=120.0, indentation_depth=d, indenter_radius=R, indenter_flat_radius=b,
                                         min_steps=5), tmp_path, comm)
    inside, outside = summary["contact_radius_inside_mm"], summary["contact_radius_outside_mm"]
    print(f"contact radius between {inside:.3f} and {outside:.3f} mm, force {summary['force_N']:.3f} N")
    assert b <= inside < outside <= b + np.sqrt(2 * R * d) + 0.05  # + the face's node spacing there


def test_a_negative_flat_radius_is_refused():
    from cartilage_fem.studies.indentation import IndentationStudy

    with pytest.raises(InputError, match="flat_radius"):
        RigidSphereContact("top", 1.0, lambda t: (0, 0, 0), 10.0, flat_radius=-0.1)
    with pytest.raises(InputError, match="indenter_flat_radius"):
        IndentationStudy(indenter_flat_radius=-0.1)
    with pytest.raises(InputError, match="smaller than the plug"):
        IndentationStudy(indenter_flat_radius=2.0)
