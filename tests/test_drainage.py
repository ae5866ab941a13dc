"""How the top's drained set follows the contact (contact.DrainedOutsideContact): where a step
starts (IndentationStudy.drainage_prediction) and what counts as in contact at a pressure node
(IndentationStudy.drainage_criterion).

References: (1) the rule that defines the drained set, checked at every accepted step and
recomputed independently from the step's solution: the top drains exactly at the pressure nodes
with gap g > 0 ("gap"), or whose share of the contact force is zero ("contact_force"). Every
variant must end every step at a set that fits it. (2) The shares are a partition of the contact
force: the P1 shape functions sum to one, so over all nodes they add up to the integral of p_c
over the face, assembled on its own. The prediction starts nearer to the set that fits, so it
must not need more solves again than the last step's set. (The two criteria do not nest: a
vertex can touch the sphere while no quadrature point around it does, and the other way round.) Small plug of
test_resume, indented 5 % at 120 mm/min (the contact front crosses several surface nodes).
"""

import dataclasses

import pytest
from dolfinx import fem
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.geometry.plug import quarter_plug
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.indentation import IndentationStudy, run_study

STUDY = IndentationStudy(rate=120.0, indentation_depth=0.05, min_steps=8)
VARIANTS = {"gap": {"drainage_criterion": "gap"},
            "gap_predicted": {"drainage_criterion": "gap", "drainage_prediction": True},
            "contact_force": {"drainage_criterion": "contact_force"}}


def test_every_step_ends_at_a_drained_set_that_fits_its_solution(comm, tmp_path, monkeypatch):
    commit = BiphasicProblem.commit
    checks = {name: {"misfits": 0, "steps": 0, "share_error": 0.0, "largest_integral": 0.0} for name in VARIANTS}
    total_pressure = {}  # the integral of p_c over the face, compiled once per drainage

    def checked_commit(problem):
        check = checks[variant]
        for drainage in problem.contact_drainage:
            touching = drainage.gap() <= 0
            if drainage.condition.criterion == "gap":
                fits = drainage.drained == ~touching
            else:
                shares = drainage.contact_force_shares()
                fits = drainage.drained == (shares <= 0)
                total = comm.allreduce(float(shares[drainage.owned].sum()), op=MPI.SUM)
                if drainage not in total_pressure:
                    total_pressure[drainage] = fem.form(drainage.term.pressure_ufl * drainage.term.ds)
                integral = comm.allreduce(fem.assemble_scalar(total_pressure[drainage]), op=MPI.SUM)
                check["largest_integral"] = max(check["largest_integral"], integral)
                check["share_error"] = max(check["share_error"], abs(total - integral) / max(abs(integral), 1e-300))
            check["misfits"] += comm.allreduce(int((~fits).sum()))
        check["steps"] += 1
        commit(problem)

    monkeypatch.setattr(BiphasicProblem, "commit", checked_commit)
    summaries = {}
    for variant, changes in VARIANTS.items():
        summaries[variant] = run_study(dataclasses.replace(STUDY, **changes), tmp_path / variant, comm,
                                       domain=quarter_plug(comm, None, fine_size=0.4, coarse_size=1.0),
                                       swollen_cache=None)
        assert checks[variant]["steps"] >= summaries[variant]["steps"] > 0  # every step checked (and swelling's)
    solves = {name: summary["newton_solves"] for name, summary in summaries.items()}
    print(f"Newton solves: {solves}; force at 5 %: { {n: round(s['force_N'], 5) for n, s in summaries.items()} }")
    assert all(check["misfits"] == 0 for check in checks.values()), checks
    assert checks["contact_force"]["share_error"] < 1e-12 and checks["contact_force"]["largest_integral"] > 0
    assert solves["gap_predicted"] <= solves["gap"]
    assert solves["gap"] > summaries["gap"]["steps"]  # the front did move the set within steps


def test_an_unknown_drainage_criterion_is_refused():
    with pytest.raises(InputError, match="drainage_criterion must be one of \\('contact_force', 'gap'\\)"):
        IndentationStudy(drainage_criterion="pressure")
