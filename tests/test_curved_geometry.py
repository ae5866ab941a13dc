"""Curved boundaries kept curved: the quarter plug and the dome with second-order geometry
(IndentationStudy.geometry_order, DomeParameters.order, `cartilage-fem mesh --order 2`).

References: the closed-form areas of the quarter cylinder's faces and its volume (lateral
pi R T / 2, top pi R^2 / 4, volume pi R^2 T / 4). Straight-sided cells facet the circular faces
(measured on the small plug of test_resume: the top's area 1.1 % short, the lateral face's
0.14 %, the volume 0.8 %); curved cells whose nodes lie on the cylinder leave errors of the
order h^4 (measured 3e-6 to 1e-5). The dome's spherical top likewise, against the area of its
spherical cap. The study runs on the curved plug and writes its XDMF file with
the geometry's second-order cells; a shallow indentation gives the straight plug's force to
within the faceting of its top near the axis (measured 0.11 %, asserted 1 %).
"""

import numpy as np
import pytest
import ufl
from dolfinx import fem
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.geometry.dome import DomeParameters, dome
from cartilage_fem.geometry.plug import quarter_plug
from cartilage_fem.studies.indentation import IndentationStudy, run_study

R, T = 2.75, 1.0
SMALL = {"fine_size": 0.4, "coarse_size": 1.0}


def relative_errors(domain) -> dict:
    comm = domain.mesh.comm
    metadata = {"quadrature_degree": 4}
    ds = ufl.Measure("ds", domain=domain.mesh, subdomain_data=domain.facet_tags, metadata=metadata)
    one = fem.Constant(domain.mesh, 1.0)

    def integral(measure):
        return comm.allreduce(fem.assemble_scalar(fem.form(one * measure)), op=MPI.SUM)

    return {"lateral": integral(ds(domain.tag("lateral"))) / (np.pi * R * T / 2) - 1,
            "top": integral(ds(domain.tag("top"))) / (np.pi * R**2 / 4) - 1,
            "volume": integral(ufl.dx(domain=domain.mesh, metadata=metadata)) / (np.pi * R**2 * T / 4) - 1}


def test_second_order_geometry_keeps_the_plugs_areas_and_volume(comm):
    straight = relative_errors(quarter_plug(comm, None, **SMALL))
    curved_domain = quarter_plug(comm, None, **SMALL, order=2)
    curved = relative_errors(curved_domain)
    print(f"straight {straight}, curved {curved}")
    assert curved_domain.mesh.geometry.cmaps[0].degree == 2
    for face in straight:
        assert abs(curved[face]) < 5e-5, face
        assert abs(straight[face]) > 20 * abs(curved[face]), face  # the faceting is what goes


def test_second_order_geometry_keeps_the_domes_spherical_surface(comm):
    # the top is a quarter of a spherical cap of radius Rs and polar angle a: pi Rs^2 (1 - cos a) / 2
    p = DomeParameters(fine_size=0.4, coarse_size=0.8)
    exact = np.pi * p.surface_radius**2 * (1 - np.cos(np.radians(p.rim_angle))) / 2
    errors = {}
    for order in (1, 2):
        domain = dome(comm, fine_size=0.4, coarse_size=0.8, order=order)
        ds = ufl.Measure("ds", domain=domain.mesh, subdomain_data=domain.facet_tags, metadata={"quadrature_degree": 4})
        area = comm.allreduce(fem.assemble_scalar(fem.form(fem.Constant(domain.mesh, 1.0) * ds(domain.tag("top")))),
                              op=MPI.SUM)
        errors[order] = area / exact - 1
    print(f"dome top area errors: {errors}")
    assert abs(errors[2]) < 5e-5 and abs(errors[1]) > 20 * abs(errors[2])


def test_the_study_runs_on_the_curved_plug(comm, tmp_path):
    forces = {}
    for order in (1, 2):
        study = IndentationStudy(rate=120.0, indentation_depth=0.02, min_steps=4, geometry_order=order)
        summary = run_study(study, tmp_path / str(order), comm, domain=quarter_plug(comm, None, **SMALL, order=order),
                            swollen_cache=None)
        forces[order] = summary["force_N"]
    assert forces[2] == pytest.approx(forces[1], rel=1e-2)
    assert 'TopologyType="Tetrahedron_10"' in (tmp_path / "2" / "solution.xdmf").read_text()


def test_a_layered_plug_has_no_second_order_geometry():
    with pytest.raises(InputError, match="geometry_order must be 1 or 2"):
        IndentationStudy(level="r1", geometry_order=2)
    with pytest.raises(InputError, match="the geometry's order must be 1 or 2"):
        quarter_plug(MPI.COMM_SELF, "coarse", order=3)
    with pytest.raises(InputError, match="dome order must be 1 or 2"):
        DomeParameters(order=3)


def test_the_mesh_command_curves_only_what_it_can(tmp_path, capsys):
    from cartilage_fem.cli import main

    assert main(["mesh", "--layered", "r1", "--order", "2", "--out", str(tmp_path / "r1.msh")]) == 2
    assert "the layered plugs are straight-sided" in capsys.readouterr().err
    assert not (tmp_path / "r1.msh").exists()
