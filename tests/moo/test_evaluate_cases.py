"""``evaluate_design`` is the one evaluation path: its cases run here or on workers
(``map_cases``, as ``cedo design`` runs them) with the same result, and the same as the live
design session's evaluation was before it went through ``evaluate_design`` (each case planned
in its own scene with ``plan_case``, scored with ``score_case``, aggregated by
``design_result``)."""

import pickle

import numpy as np
from joblib.executor import get_memmapping_executor

from ergo.evaluate import score_case
from moo.study import (
    CaseJob,
    build_scene,
    case_indices,
    design_result,
    evaluate_case,
    evaluate_design,
    plan_case,
)
from tests.moo import small_study


def _same(a, b) -> None:
    assert np.array_equal(a.x, b.x) and np.array_equal(a.F, b.F) and np.array_equal(a.G, b.G)
    assert [c.as_dict() for c in a.evaluation.cases] == [c.as_dict() for c in b.evaluation.cases]


def _before(study, x, seed):
    """The session's evaluation before this change: its worker job, then design_result."""
    x = study.space.canonical(x)
    scores = []
    for mi, ti in case_indices(study):
        scene = build_scene(study, study.space.decode(x))
        case = plan_case(study, scene, study.members[mi], mi, study.tasks[ti], ti, x, seed)
        scores.append(score_case(case, scene, study.evaluation))
    return design_result(study, x, scores, 0.0)


def test_the_cases_in_order_here_or_on_workers_give_the_same_design_result():
    study = small_study.LAYOUT
    x = study.space.encode({**study.space.decode(study.space.centre()), "triangle_1_x": 0.2, "block_y": 0.3})
    here = evaluate_design(study, x, 3)
    mapped = evaluate_design(study, x, 3, map_cases=lambda job, indices: [job(mi, ti) for mi, ti in indices])
    pool = get_memmapping_executor(2)
    on_workers = evaluate_design(study, x, 3, map_cases=lambda job, indices: [f.result() for f in
                                                                           [pool.submit(job, *i) for i in indices]])
    for other in (mapped, on_workers, _before(study, x, 3)):
        _same(here, other)


def test_a_case_is_the_one_evaluate_design_scores():
    study = small_study.STUDY
    x = study.space.canonical(study.space.centre())
    case, score = evaluate_case(study, x, 1, 0, 0)
    assert case.task == "pick" and evaluate_design(study, x, 1).evaluation.cases[0].as_dict() == score.as_dict()


def test_a_case_job_sent_to_a_worker_keeps_its_study_and_its_designs_scene():
    """What ``cedo design`` sends its workers for every case: unpickled in a process, a job of the
    same study finds the study the process kept (its people built once), and the cases of one
    design share the scene the process built for the first; designs that alternate give each
    the evaluation ``evaluate_design`` gives it."""
    study = small_study.LAYOUT
    centre = study.space.decode(study.space.centre())
    xs = [study.space.canonical(study.space.encode({**centre, "block_y": y})) for y in (0.3, -0.1)]
    a, b = (pickle.loads(pickle.dumps(CaseJob(study, x, 3))) for x in xs)
    assert a.study is b.study and a.study is not study and a.study.members[0] is b.study.members[0]
    assert a._design()[0] is a._design()[0] and b._design()[0] is not a._design()[0]
    for x in (xs[0], xs[1], xs[0]):
        job = pickle.loads(pickle.dumps(CaseJob(study, x, 3)))
        scores = [job(mi, ti)[1] for mi, ti in case_indices(study)]
        _same(design_result(study, x, scores, 0.0), evaluate_design(study, x, 3))
