"""The dome-shaped cap (geometry.dome) and the study's depth from the mesh (depth_from = "mesh").

References: the quarter cap's face areas and volume in closed form (spherical caps, a conical
rim, annular sectors); the faceted first-order mesh falls short of them by the chord error,
measured 0.4 % on the top face and 0.3 % in volume with the default sizes, asserted to 1 %. On
the coarse plug the Laplace depth is the coordinate depth (exact for P1 on a mesh whose
lateral facets are vertical; test_depth) and its normal e_z, so the study's material built
with depth_from = "mesh" has the coordinate study's composition and fibres, to the Laplace
solve's tolerance (asserted to 1e-10; a short run of each then agrees to 3e-12 in force and
damage).
"""

import dataclasses
import math

import numpy as np
import pytest
import ufl
from dolfinx import fem

from cartilage_fem.errors import InputError
from cartilage_fem.geometry import DomeParameters, dome, quarter_plug
from cartilage_fem.geometry.depth import depth_from_surfaces
from cartilage_fem.materials import DamageParameters
from cartilage_fem.parallel import global_max
from cartilage_fem.studies.indentation import IndentationStudy, build


def exact_measures(p: DomeParameters) -> dict:
    R, r, a = p.surface_radius, p.bone_radius, math.radians(p.rim_angle)
    return {"top": math.pi / 2 * R**2 * (1 - math.cos(a)), "bottom": math.pi / 2 * r**2 * (1 - math.cos(a)),
            "lateral": math.pi / 4 * math.sin(a) * (R**2 - r**2), "symmetry_x": a / 2 * (R**2 - r**2),
            "symmetry_y": a / 2 * (R**2 - r**2), "volume": math.pi / 6 * (R**3 - r**3) * (1 - math.cos(a))}


def test_the_dome_has_the_caps_faces_and_volume(comm):
    p = DomeParameters()
    domain = dome(comm)
    msh = domain.mesh
    ds = ufl.Measure("ds", domain=msh, subdomain_data=domain.facet_tags)
    one = fem.Constant(msh, 1.0)
    exact = exact_measures(p)
    for name in ("top", "bottom", "lateral", "symmetry_x", "symmetry_y"):
        area = msh.comm.allreduce(fem.assemble_scalar(fem.form(one * ds(domain.tag(name)))))
        assert area == pytest.approx(exact[name], rel=1e-2), name
    volume = msh.comm.allreduce(fem.assemble_scalar(fem.form(one * ufl.dx(domain=msh))))
    assert volume == pytest.approx(exact["volume"], rel=1e-2)
    assert global_max(msh.comm, msh.geometry.x[:, 2]) == pytest.approx(p.thickness, abs=1e-12)  # the apex
    # the Laplace depth is the radial harmonic of a spherical shell (test_depth): check its range
    depth = depth_from_surfaces(domain, "top", "bottom")
    assert global_max(msh.comm, depth.x.array) == pytest.approx(1.0, abs=1e-9)
    assert global_max(msh.comm, -depth.x.array) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("sizes, message", [
    ({"thickness": 7.0}, r"dome thickness \(7.0 mm\) must be below the surface radius \(6.0 mm\)"),
    ({"rim_angle": 95.0}, r"dome rim_angle must be below 90 degrees"),
    ({"fine_size": -0.1}, r"dome fine_size must be a positive number, got -0.1"),
    ({"fine_size": 0.6}, r"dome fine_size \(0.6\) must not exceed coarse_size \(0.5\)"),
    ({"radius": 3.0}, r"unknown dome parameter\(s\) \['radius'\]"),
])
def test_bad_dome_sizes_are_refused(comm, sizes, message):
    with pytest.raises(InputError, match=message):
        dome(comm, **sizes)


def test_a_study_takes_the_flat_plugs_depth_from_the_mesh_as_from_the_coordinate(comm):
    study = IndentationStudy(rate=120.0, indentation_depth=0.02, min_steps=4,
                             damage=DamageParameters(strain_reference="reference"))
    plug = quarter_plug(comm, "coarse")  # vertical lateral facets: the linear depth is the discrete one
    materials = [build(dataclasses.replace(study, depth_from=source), comm, plug).problem.solid
                 for source in ("coordinate", "mesh")]
    for name in ("fluid_fraction", "fixed_charge_density", "collagen_fraction"):
        a, b = (getattr(m.composition, name).x.array for m in materials)
        assert np.max(np.abs(b - a)) <= 1e-10 * np.max(np.abs(a)), name
    for a, b in zip(*(m.fibres.directions for m in materials)):
        assert np.max(np.abs(b.x.array - a.x.array)) <= 1e-10, a.name


def test_an_unknown_depth_source_is_refused():
    with pytest.raises(InputError, match=r"depth_from must be one of \('coordinate', 'mesh'\), got 'laplace'"):
        IndentationStudy(depth_from="laplace")
