"""The fast planner returns the trajectory of the plain reference (kinematics.planning.reference).

The fast path (incremental FK, candidates checked in order of D with the compiled prefilter,
stopping at the first free one) must make the same choice at every step as the reference, which
computes the full FK of every candidate and asks FCL about every (candidate, shape, obstacle)
pair. Both run on seeded random scenes, as plain SOO and as SOO with step escalation; the paths
must agree within PATH_TOL (1e-9 rad, tests/kinematics/plain_reference.py) and the statuses be
the same. The scenes are checked to be non-trivial
(collisions change the greedy choice in many of them, some plans end in a local minimum, some
reach), and the comparison is checked to have teeth: a planner that misses one obstacle, or
escalates by another factor, diverges from the reference in many scenes.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest

from kinematics import planar_robot
from kinematics.model import Anthropometry, mannequin
from kinematics.planning import CooperationPolicy, Gaze, PlannerSettings, PlanStatus, Reach, StepEscalation, plan
from kinematics.planning.reference import Escalation, reference_plan
from kinematics.scene import CollisionChecker, Scene, reference_in_collision
from tests.kinematics.plain_reference import same_path

RRR = planar_robot((0.2, 0.2, 0.25))
MAN = mannequin(Anthropometry(1.755, 84.6, "male"))
# The cases' start: the arms hanging 10 deg abducted, the scenes drawn around it (fixed here,
# so that the cases do not change with the rest posture, which the model derives).
START = MAN.q_home.copy()
START[[MAN.tree.index(f"{s}_shoulder_abduction") for s in ("right", "left")]] = math.radians(10.0)
ACTIVE = MAN.joints(["spine", "neck", "right_arm"])
RRR_SEEDS = range(40)
HUMAN_SEEDS = range(20)
# The default motion resolution (0.02 rad) checks postures between q and each candidate too; None
# checks the candidates only (the paper's rule).
RRR_SETTINGS = {res: PlannerSettings(step=0.08, eps=0.01, max_steps=300, motion_resolution=res)
                for res in (None, 0.02)}
HUMAN_SETTINGS = PlannerSettings(step=0.04, eps=0.02, max_steps=200, motion_resolution=0.02)


@dataclass(frozen=True)
class Case:
    seed: int
    model: object
    obstacles: tuple          # (kind, name, args) for Scene.add_<kind>(name, *args)
    q0: np.ndarray
    terms: tuple
    active: tuple | None
    settings: PlannerSettings
    self_collision: bool = False

    def scene(self, skip: int = 0) -> Scene:
        """The scene, without its first ``skip`` obstacles."""
        return build_scene(self.obstacles[skip:])


def build_scene(obstacles) -> Scene:
    scene = Scene()
    for kind, name, args in obstacles:
        getattr(scene, f"add_{kind}")(name, *args)
    return scene


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=4)
    w, x, y, z = v / np.linalg.norm(v)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def pose(R: np.ndarray, c) -> np.ndarray:
    P = np.eye(4)
    P[:3, :3], P[:3, 3] = R, c
    return P


def rrr_case(seed: int, motion_resolution: float | None) -> Case:
    """Three random prisms (triangles and blocks, some of them thin slats) around the RRR, a free
    start, a target in reach."""
    rng = np.random.default_rng([7, seed])
    obstacles = []
    for i in range(3):
        r, a = rng.uniform(0.15, 0.5), rng.uniform(-math.pi, math.pi)
        c = r * np.array([math.cos(a), math.sin(a)])
        if rng.random() < 0.5:
            angles = rng.uniform(0, 2 * math.pi) + np.array([0.0, 2.1, 4.2]) + rng.uniform(-0.3, 0.3, 3)
            radii = rng.uniform(0.04, 0.11, 3)
            polygon = c + np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
        else:
            w, h, t = rng.uniform(0.04, 0.15), rng.uniform(0.04, 0.15), rng.uniform(0, math.pi)
            if rng.random() < 0.5:           # a thin slat, which a long step could jump
                w, h = rng.uniform(0.003, 0.01), rng.uniform(0.1, 0.25)
            corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
            polygon = c + corners @ np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]).T
        obstacles.append(("prism", f"prism{i}", (polygon, (-0.05, 0.05))))
    scene = build_scene(obstacles)
    while True:
        q0 = rng.uniform(-math.pi, math.pi, 3)
        if not reference_in_collision(scene, RRR.body, RRR.fk(q0))[0]:
            break
    r, a = rng.uniform(0.15, 0.6), rng.uniform(-math.pi, math.pi)
    terms = (Reach("tip", [r * math.cos(a), r * math.sin(a), 0.0]),)
    return Case(seed, RRR, tuple(obstacles), q0, terms, None, RRR_SETTINGS[motion_resolution])


def human_case(seed: int) -> Case:
    """Nine to eleven boxes (some of them thin panels), cylinders and spheres in front of the
    mannequin, none touching its rest posture; a target in front of the body within reach; a gaze
    term in some scenes and the self-collision check in some."""
    rng = np.random.default_rng([11, seed])
    T0 = MAN.fk(START)
    n_obstacles = int(rng.integers(9, 12))
    obstacles = []
    while len(obstacles) < n_obstacles:
        kind = ("box", "cylinder", "sphere")[len(obstacles) % 3]
        c = np.array([rng.uniform(0.15, 0.8), rng.uniform(-0.75, 0.35), rng.uniform(0.7, 1.8)])
        if kind == "box":
            size = rng.uniform(0.04, 0.3, 3)
            if rng.random() < 0.5:           # a thin panel, which a long step could jump
                size[rng.integers(3)] = rng.uniform(0.004, 0.012)
            args = (size, pose(random_rotation(rng), c))
        elif kind == "cylinder":
            args = (rng.uniform(0.02, 0.08), rng.uniform(0.1, 0.5), pose(random_rotation(rng), c))
        else:
            args = (rng.uniform(0.03, 0.12), c)
        spec = (kind, f"{kind}{len(obstacles)}", args)
        if not reference_in_collision(build_scene([spec]), MAN.body, T0)[0]:
            obstacles.append(spec)
    centre = T0[0, 1, :3, 3]                     # the spine's pivot: the reach envelope's centre
    while True:
        target = np.array([rng.uniform(0.25, 0.7), rng.uniform(-0.65, 0.2), rng.uniform(0.85, 1.6)])
        if np.linalg.norm(target - centre) < 1.0:
            break
    terms = (Reach("right_hand", target),)
    if rng.random() < 0.4:
        terms += (Gaze(target, weight=0.05),)
    self_collision = bool(rng.random() < 0.3)
    return Case(seed, MAN, tuple(obstacles), START, terms, ACTIVE, HUMAN_SETTINGS, self_collision)


RRR_CASES = {res: [rrr_case(s, res) for s in RRR_SEEDS] for res in RRR_SETTINGS}
HUMAN_CASES = [human_case(s) for s in HUMAN_SEEDS]


# --------------------------------------------------------------------------- running and comparing
def fast_plan(case: Case, escalate: bool, *, skip: int = 0, factor: float = 1.25, settings=None):
    """The fast planner on a case; ``skip``, ``factor`` and ``settings`` make it wrong on purpose."""
    checker = CollisionChecker(case.scene(skip), case.model.body, self_collision=case.self_collision)
    policy = CooperationPolicy([StepEscalation(factor)]) if escalate else None
    return plan(case.model, checker, case.q0, case.terms, active=case.active,
                settings=case.settings if settings is None else settings, policy=policy)


def reference(case: Case, escalate: bool):
    return reference_plan(case.model, case.scene(), case.q0, case.terms, active=case.active,
                          settings=case.settings, escalation=Escalation() if escalate else None,
                          self_collision=case.self_collision)


def differ(fast, ref, escalate: bool) -> str:
    """Why a fast result and a reference result differ, or ''."""
    if fast.status is not ref.status:
        return f"status {fast.status.value} != reference {ref.status.value}"
    if not same_path(fast.path, ref.path):          # within PATH_TOL (1e-9 rad), not bitwise
        n = min(len(fast.path), len(ref.path))
        k = next((i for i in range(n) if not same_path(fast.path[i], ref.path[i])), n)
        return f"paths of {len(fast.path)} and {len(ref.path)} postures differ from posture {k}"
    if not np.allclose(fast.distances, ref.distances, rtol=0.0, atol=1e-12):
        return "distances differ"
    if escalate and len(fast.interventions) != ref.n_interventions:
        return f"{len(fast.interventions)} interventions != reference {ref.n_interventions}"
    return ""


def run_all(cases, escalate: bool):
    """[(fast, reference)] for every case; fails naming the seeds where they differ."""
    rows, failures = [], []
    for case in cases:
        fast, ref = fast_plan(case, escalate), reference(case, escalate)
        rows.append((fast, ref))
        why = differ(fast, ref, escalate)
        if why:
            failures.append(f"seed {case.seed}: {why}")
    assert not failures, "the fast planner diverged from the reference:\n" + "\n".join(failures)
    return rows


def assert_non_trivial(rows, deflected_share: float) -> None:
    statuses = [f.status for f, _ in rows]
    deflected = [r.n_deflected > 0 for _, r in rows]
    # A collision changed the greedy choice (the nearest candidate was in collision) in a good
    # share of the plans; there the fast planner checked more postures than it moved through.
    assert np.mean(deflected) >= deflected_share, np.mean(deflected)
    assert all(f.n_collision_checks > f.n_steps + 1 for (f, _), d in zip(rows, deflected, strict=True) if d)
    assert statuses.count(PlanStatus.NO_PATH) >= 3, statuses
    assert statuses.count(PlanStatus.REACHED) >= 3, statuses
    assert sum(f.n_steps for f, _ in rows) >= 20 * len(rows)


def share_diverging(cases, rows, escalate: bool, **mutation) -> float:
    """The share of cases where a mutated fast planner differs from the stored reference."""
    return float(np.mean([bool(differ(fast_plan(c, escalate, **mutation), ref, escalate))
                          for c, (_, ref) in zip(cases, rows, strict=True)]))


# --------------------------------------------------------------------------- the planar RRR
@pytest.mark.parametrize("motion_resolution", list(RRR_SETTINGS))
def test_rrr_among_prisms_plain_soo_equals_the_reference(motion_resolution):
    cases = RRR_CASES[motion_resolution]
    rows = run_all(cases, escalate=False)
    assert_non_trivial(rows, deflected_share=0.3)
    assert share_diverging(cases, rows, False, skip=1) >= 0.1          # missing an obstacle shows


@pytest.mark.parametrize("motion_resolution", list(RRR_SETTINGS))
def test_rrr_among_prisms_step_escalation_equals_the_reference(motion_resolution):
    cases = RRR_CASES[motion_resolution]
    rows = run_all(cases, escalate=True)
    assert_non_trivial(rows, deflected_share=0.3)
    events = [e for f, _ in rows for e in f.interventions]
    assert len(events) >= 20
    # Escalation got plans past their minimum, where the base step was restored: such a plan may
    # escalate again from the base step (more escalations than the 4 from 0.08 to the cap 0.16).
    assert sum(e.helped for e in events) >= 5
    assert sum(r.n_interventions > 4 for _, r in rows) >= 2
    plain = [fast_plan(c, False) for c in cases]
    assert any(p.status is not f.status for p, (f, _) in zip(plain, rows, strict=True))
    assert share_diverging(cases, rows, True, factor=1.3) >= 0.15      # another factor shows
    if motion_resolution is not None:
        # Some candidates were free but their motion was not (a slat in between).
        assert sum(r.n_motion_blocked > 0 for _, r in rows) >= 2


# --------------------------------------------------------------------------- the 28-DOF mannequin
@pytest.fixture(scope="module")
def human_plain():
    return run_all(HUMAN_CASES, escalate=False)


def test_mannequin_plain_soo_equals_the_reference(human_plain):
    assert_non_trivial(human_plain, deflected_share=0.4)
    assert any(len(c.terms) == 2 for c in HUMAN_CASES) and any(c.self_collision for c in HUMAN_CASES)
    assert share_diverging(HUMAN_CASES, human_plain, False, skip=1) >= 0.1
    # Some candidates were free but their motion was not (a thin panel in between), and a
    # planner that checks the candidates only diverges there.
    assert sum(r.n_motion_blocked > 0 for _, r in human_plain) >= 2
    paper_rule = dataclasses.replace(HUMAN_SETTINGS, motion_resolution=None)
    assert share_diverging(HUMAN_CASES, human_plain, False, settings=paper_rule) > 0
    still = [j for j in range(MAN.tree.n) if j not in ACTIVE]
    for f, _ in human_plain:                                   # the inactive joints never moved
        assert np.array_equal(f.path[:, still], np.broadcast_to(START[still], (len(f.path), len(still))))


def test_mannequin_step_escalation_equals_the_reference(human_plain):
    rows = run_all(HUMAN_CASES, escalate=True)
    assert_non_trivial(rows, deflected_share=0.4)
    events = [e for f, _ in rows for e in f.interventions]
    assert len(events) >= 20 and sum(e.helped for e in events) >= 2
    # Up to plain SOO's local minimum both follow the same path; there the escalated plan
    # usually goes on.
    went_on = []
    for (p, _), (f, _) in zip(human_plain, rows, strict=True):
        assert np.array_equal(f.path[: len(p.path)], p.path)
        if p.status is PlanStatus.NO_PATH:
            went_on.append(f.n_steps > p.n_steps)
    assert len(went_on) >= 3 and np.mean(went_on) >= 0.5
