"""Where a step's drained set starts (IndentationStudy.drainage_prediction; contact.DrainedOutsideContact).

Reference: the rule that defines the drained set, checked at every accepted step: the top drains
(p = 0) exactly at the pressure nodes with gap g > 0, recomputed independently from the step's
solution. Either start must end every step at a set that fits it; the prediction starts nearer
to it, so it must not need more solves again than the last step's set. Small plug of test_resume,
indented 5 % at 120 mm/min (the contact front crosses several surface nodes).
"""

import dataclasses

from cartilage_fem.geometry.plug import quarter_plug
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.indentation import IndentationStudy, run_study

STUDY = IndentationStudy(rate=120.0, indentation_depth=0.05, min_steps=8)


def test_every_step_ends_at_a_drained_set_that_fits_its_solution(comm, tmp_path, monkeypatch):
    commit = BiphasicProblem.commit
    misfits, steps = {}, {}

    def checked_commit(problem):
        for drainage in problem.contact_drainage:
            misfits[variant] += int(comm.allreduce(int((drainage.drained != (drainage.gap() > 0)).sum())))
        steps[variant] += 1
        commit(problem)

    monkeypatch.setattr(BiphasicProblem, "commit", checked_commit)
    solves = {}
    for variant in (False, True):
        misfits[variant], steps[variant] = 0, 0
        summary = run_study(dataclasses.replace(STUDY, drainage_prediction=variant), tmp_path / str(variant), comm,
                            domain=quarter_plug(comm, None, fine_size=0.4, coarse_size=1.0), swollen_cache=None)
        solves[variant] = summary["newton_solves"]
        assert steps[variant] >= summary["steps"] > 0  # every step was checked (and the swelling's)
    print(f"Newton solves: {solves[False]} from the last step's set, {solves[True]} from the prediction")
    assert misfits == {False: 0, True: 0}
    assert solves[True] <= solves[False]
    assert solves[False] > summary["steps"]  # the front did move the set within steps

