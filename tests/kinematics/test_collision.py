"""CollisionChecker: identical verdicts to the plain FCL loop, analytic cases, margins, distances,
first_free order semantics, the prefilter, pickling and build-once FCL state."""

import math
import pickle

import fcl
import numpy as np
import pytest
import trimesh

import kinematics.scene.collision as collision
import kinematics.scene.collision_kernels as kernels
import kinematics.scene.scene as scene_module
from kinematics import InputError
from kinematics.model.anthropometry import Anthropometry
from kinematics.model.body import Body, Box, Capsule
from kinematics.model.human import mannequin
from kinematics.model.robots import planar_robot
from kinematics.scene.collision import (
    PREFILTER_BAND,
    CollisionChecker,
    CollisionReport,
    reference_in_collision,
    shape_geometry,
    shape_local_pose,
)
from kinematics.scene.scene import Scene


# --------------------------------------------------------------------------- helpers
def random_rotation(rng):
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def pose(p=(0.0, 0.0, 0.0), R=None):
    M = np.eye(4)
    if R is not None:
        M[:3, :3] = R
    M[:3, 3] = p
    return M


def frames(*poses):
    """T (N, 1, 4, 4) for a body whose shapes all sit in frame 0."""
    return np.array(poses, dtype=float)[:, None]


def random_scene(rng, n=8):
    """Boxes, spheres, cylinders, capsules and meshes in front of and beside a standing mannequin."""
    s = Scene("random")
    lo, hi = np.array([0.15, -0.7, 0.2]), np.array([0.9, 0.7, 1.9])
    kinds = ["box", "sphere", "cylinder", "capsule", "mesh"]
    for i in range(n):
        kind = kinds[i % len(kinds)]
        P = pose(rng.uniform(lo, hi), random_rotation(rng))
        if kind == "box":
            s.add_box(f"o{i}", rng.uniform(0.02, 0.4, 3), P)
        elif kind == "sphere":
            s.add_sphere(f"o{i}", rng.uniform(0.02, 0.2), P[:3, 3])
        elif kind == "cylinder":
            s.add_cylinder(f"o{i}", rng.uniform(0.01, 0.15), rng.uniform(0.05, 0.8), P)
        elif kind == "capsule":
            s.add_capsule(f"o{i}", rng.uniform(0.01, 0.15), rng.uniform(0.05, 0.8), P)
        else:
            s.add_mesh(f"o{i}", trimesh.creation.icosphere(1, rng.uniform(0.05, 0.2)), P)
    return s


def random_prisms(rng, n=4):
    s = Scene("prisms")
    for i in range(n):
        K = int(rng.integers(3, 8))
        ang = (np.arange(K) + rng.uniform(-0.35, 0.35, K)) * 2 * np.pi / K
        rad = rng.uniform(0.03, 0.12, K)
        c = rng.uniform(-0.45, 0.45, 2)
        s.add_prism(f"p{i}", c + np.c_[rad * np.cos(ang), rad * np.sin(ang)], z=(-0.05, 0.05))
    return s


@pytest.fixture(scope="module")
def man():
    return mannequin(Anthropometry(1.755, 84.6, "male"))


@pytest.fixture(scope="module")
def rrr():
    return planar_robot((0.2, 0.1, 0.2))


def mannequin_postures(man, rng, n):
    """A quarter anywhere within the limits, the rest near the rest posture: both verdicts occur."""
    lo, hi = man.tree.qlim[:, 0], man.tree.qlim[:, 1]
    Q = rng.uniform(lo, hi, size=(n, man.tree.n))
    Q[n // 4:] = np.clip(man.q_home + rng.normal(0, 0.3, size=(n - n // 4, man.tree.n)), lo, hi)
    return Q


# --------------------------------------------------------------------------- against the reference
@pytest.mark.parametrize("self_collision", [False, True])
@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_mannequin_random_scenes_match_reference(man, self_collision, margin):
    rng = np.random.default_rng(11 + int(self_collision) + int(margin * 1000))
    verdicts = []
    for _ in range(3):
        s = random_scene(rng)
        T = man.fk(mannequin_postures(man, rng, 80))
        ref = reference_in_collision(s, man.body, T, self_collision, margin)
        tested = {}
        for prefilter in (True, False):
            c = CollisionChecker(s, man.body, self_collision=self_collision, margin=margin, prefilter=prefilter)
            report = c.check(T)
            np.testing.assert_array_equal(report.in_collision, ref)
            tested[prefilter] = report.pairs_tested
        assert tested[True] < tested[False] / 5             # the screening does most of the work
        verdicts.append(ref)
    v = np.concatenate(verdicts)
    assert len(v) >= 200 and 0.1 < v.mean() < 0.9          # both verdicts well represented


@pytest.mark.parametrize("self_collision", [False, True])
@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_rrr_among_random_prisms_matches_reference(rrr, self_collision, margin):
    rng = np.random.default_rng(5)
    verdicts = []
    for _ in range(2):
        s = random_prisms(rng)
        T = rrr.fk(rng.uniform(-np.pi, np.pi, size=(120, 3)))
        ref = reference_in_collision(s, rrr.body, T, self_collision, margin)
        for prefilter in (True, False):
            c = CollisionChecker(s, rrr.body, self_collision=self_collision, margin=margin, prefilter=prefilter)
            np.testing.assert_array_equal(c.check(T).in_collision, ref)
        verdicts.append(ref)
    v = np.concatenate(verdicts)
    assert len(v) >= 200 and 0.1 < v.mean() < 0.9


def test_rrr_self_collision_only_counts_non_adjacent_links(rrr):
    # Folded back on itself: link 3 lies on link 1 (link 2 is adjacent to both, never tested).
    T = rrr.fk(np.array([[0.0, math.pi, math.pi], [0.0, 0.3, 0.3]]))
    empty = Scene()
    assert CollisionChecker(empty, rrr.body, self_collision=True).check(T).in_collision.tolist() == [True, False]
    assert CollisionChecker(empty, rrr.body).check(T).in_collision.tolist() == [False, False]
    assert reference_in_collision(empty, rrr.body, T, True).tolist() == [True, False]


def test_near_contact_the_kernel_agrees_with_fcl():
    """Capsules and boxes placed at gaps around the kernel's bands give FCL's verdict."""
    rng = np.random.default_rng(2)
    margin = 5e-3
    # the kernel decides every gap beyond the band: +-3e-5 and +-1e-4 m (the band until it
    # was narrowed) check that FCL's collide agrees there too
    gaps = [-1e-3, -1e-4, -3e-5, -2 * PREFILTER_BAND, -PREFILTER_BAND, -1e-6, 0.0, 1e-6, PREFILTER_BAND,
            2 * PREFILTER_BAND, 3e-5, 1e-4, 1e-3, margin - PREFILTER_BAND, margin, margin + PREFILTER_BAND,
            margin + 2 * PREFILTER_BAND, 1e-2]
    kinds = ["box", "sphere", "cylinder", "capsule", "mesh"]
    n_cases = placed = 0
    for trial in range(100):
        s = Scene()
        kind = kinds[trial % len(kinds)]
        P = pose(R=random_rotation(rng))
        if kind == "box":
            s.add_box("o", rng.uniform(0.05, 0.5, 3), P)
        elif kind == "sphere":
            s.add_sphere("o", rng.uniform(0.02, 0.2))
        elif kind == "cylinder":
            s.add_cylinder("o", rng.uniform(0.02, 0.2), rng.uniform(0.05, 0.8), P)
        elif kind == "capsule":
            s.add_capsule("o", rng.uniform(0.02, 0.2), rng.uniform(0.05, 0.8), P)
        else:
            size = rng.uniform(0.05, 0.5, 3)
            s.add_mesh("o", trimesh.creation.box(size), P)
            # FCL gives a mesh's nearest points in local frames: aim with the solid box instead
            aim = Scene().add_box("o", size, P).fcl_objects()[0]
        if trial % 3 == 2:
            mover = Box("b", 0, (0.0, 0.0, 0.0), rng.uniform(0.01, 0.1, 3))
        else:
            mover = Capsule("c", 0, (0, 0, 0), (0, 0, rng.uniform(0.0, 0.4)), rng.uniform(0.01, 0.1))
        body = Body((mover, Capsule("far", 0, (5, 0, 0), (5, 0, 0.1), 0.01)))
        obstacle = aim if kind == "mesh" else s.fcl_objects()[0]
        local = shape_local_pose(mover)
        T0 = pose(rng.normal(size=3) * 0.6, random_rotation(rng))
        # Close in on contact in steps: FCL's GJK distance overestimates by up to ~8 %; stop
        # once touching (the nearest-point direction of a touching pair is noise).
        d, u = None, None
        for approach in (0.02, 0.0, 0.0, 0.0):
            W = T0 @ local
            o = fcl.CollisionObject(shape_geometry(mover), fcl.Transform(W[:3, :3], W[:3, 3]))
            result = fcl.DistanceResult()
            d = fcl.distance(o, obstacle, fcl.DistanceRequest(enable_nearest_points=True), result)
            if d < 1e-7:
                break
            u = (result.nearest_points[1] - result.nearest_points[0]) / d
            T0 = pose(T0[:3, 3] + u * (d - approach), T0[:3, :3])
        if u is None or d < -1e-7:
            continue                          # started in collision
        T = frames(*[pose(T0[:3, 3] - u * gap, T0[:3, :3]) for gap in gaps])
        verdicts = {}
        for m in (0.0, margin):
            ref = reference_in_collision(s, body, T, False, m)
            got = CollisionChecker(s, body, margin=m).check(T).in_collision
            np.testing.assert_array_equal(got, ref, err_msg=f"{kind} vs {type(mover).__name__}, margin {m}")
            verdicts[m] = ref
            n_cases += len(gaps)
        assert np.all(verdicts[margin] >= verdicts[0.0])          # a margin only adds collisions
        # the placement worked (FCL's aim can be off): in at the deepest gap, out at the widest
        placed += bool(verdicts[0.0][0] and not verdicts[margin][-1])
    assert n_cases >= 1000 and placed >= 0.8 * n_cases / (2 * len(gaps))


# --------------------------------------------------------------------------- analytic cases
CAPSULE = Capsule("c", 0, (0, 0, 0), (0, 0, 0.4), 0.05)


@pytest.mark.parametrize("prefilter", [True, False])
def test_sphere_capsule_touching_and_just_apart(prefilter):
    body = Body((CAPSULE,))
    gaps = [1e-6, 0.0, -1e-6]
    scenes = [Scene().add_sphere("s", 0.1, (0.15 + g, 0, 0.2)) for g in gaps]
    for g, s in zip(gaps, scenes, strict=True):
        r = CollisionChecker(s, body, prefilter=prefilter).check(frames(np.eye(4)), distance=True)
        assert r.in_collision[0] == (g <= 0) == reference_in_collision(s, body, frames(np.eye(4)))[0]
        if g > 0:
            assert r.min_distance[0] == pytest.approx(g, abs=1e-9)
        else:
            assert r.min_distance[0] <= 1e-9    # FCL reports touching sphere-capsule as a collision (-1)


@pytest.mark.parametrize("prefilter", [True, False])
def test_box_capsule_touching_and_just_apart(prefilter):
    body = Body((CAPSULE,))
    for g in (1e-6, 0.0, -1e-6):
        s = Scene().add_box("b", (0.2, 0.2, 0.2), pose((0.15 + g, 0, 0.2)))
        r = CollisionChecker(s, body, prefilter=prefilter).check(frames(np.eye(4)), distance=True)
        assert r.in_collision[0] == reference_in_collision(s, body, frames(np.eye(4)))[0]
        if g > 0:
            assert not r.in_collision[0] and r.min_distance[0] == pytest.approx(g, abs=1e-8)
        elif g == 0:
            assert abs(r.min_distance[0]) < 1e-8          # distance 0 to FCL's tolerance
        else:
            assert r.in_collision[0] and r.min_distance[0] <= 0


def test_the_convex_search_ends_at_a_proven_hit_or_apart_with_the_full_searchs_verdict():
    """A box's or cylinder's golden-section search stops once a point proves the hit, or once
    the bracket is proven farther than free_above; its value is then classed (hit, free or
    FCL's band) as the full search's is, for segments placed from deep inside to well outside."""
    rng = np.random.default_rng(5)
    free_above, hit_below = 1e-3, -1e-4
    early = {"hit": 0, "free": 0}
    for trial in range(400):
        P = pose(rng.normal(size=3) * 0.1, random_rotation(rng))
        if trial % 2:
            kind, g = kernels.part_parameters(Scene().add_box("o", rng.uniform(0.05, 0.5, 3), P).obstacles[0])
        else:
            obstacle = Scene().add_cylinder("o", rng.uniform(0.02, 0.2), rng.uniform(0.05, 0.8), P).obstacles[0]
            kind, g = kernels.part_parameters(obstacle)
        p = rng.normal(size=3) * 0.2
        q = p + rng.normal(size=3) * 0.3
        r = rng.uniform(0.0, 0.1)
        full = kernels._capsule_part(p, q, r, kind, g, -math.inf, math.inf)
        got = kernels._capsule_part(p, q, r, kind, g, hit_below, free_above)

        def cls(d):
            return "hit" if d < hit_below else "free" if d > free_above else "band"
        assert cls(got) == cls(full), (trial, got, full)
        assert got >= full - 1e-12 and (cls(full) != "band" or got == full)
        if got != full:
            early[cls(full)] += 1
    assert early["hit"] > 30 and early["free"] > 30          # both early ends are exercised


def test_contained_shapes():
    small_box = Body((Box("b", 0, (0, 0, 0), (0.01, 0.02, 0.03)),))
    small_capsule = Body((Capsule("c", 0, (0, 0, -0.05), (0, 0, 0.05), 0.01),))
    solid = Scene().add_box("big", (1.0, 1.0, 1.0))
    hollow = Scene().add_mesh("big", trimesh.creation.box((1.0, 1.0, 1.0)))
    T = frames(pose((0.1, 0.2, 0.1), random_rotation(np.random.default_rng(0))))
    for body in (small_box, small_capsule):
        assert CollisionChecker(solid, body).check(T).in_collision[0]
        assert reference_in_collision(solid, body, T)[0]
        # A mesh is a surface for FCL: a shape wholly inside touches none of its triangles.
        assert not CollisionChecker(hollow, body).check(T).in_collision[0]
        assert not reference_in_collision(hollow, body, T)[0]
    prism = Scene().add_prism("p", [(-1, -1), (1, -1), (1, 1), (-1, 1)], z=(-1, 1))
    assert CollisionChecker(prism, small_box).check(T).in_collision[0]          # prisms are solid


def test_capsule_through_a_thin_plate():
    plate = Scene().add_box("plate", (1.0, 1.0, 0.001))
    rod = Body((Capsule("rod", 0, (0, 0, -0.25), (0, 0, 0.25), 0.01),))
    T = frames(np.eye(4),                                                    # straight through
               pose((0.3, -0.2, 0), random_rotation(np.random.default_rng(4))),
               pose((0, 0, 0.0005 + 0.01 + 0.001), [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]))   # 1 mm above
    assert CollisionChecker(plate, rod).check(T).in_collision.tolist() == [True, True, False]
    assert CollisionChecker(plate, rod, margin=0.002).check(T).in_collision.tolist() == [True, True, True]
    np.testing.assert_array_equal(reference_in_collision(plate, rod, T), [True, True, False])


@pytest.mark.parametrize("kind", ["sphere", "box", "cylinder", "capsule", "mesh", "prism"])
def test_margin_semantics(kind):
    gap = 0.005
    s = Scene()
    if kind == "sphere":
        s.add_sphere("o", 0.1, (0.15 + gap, 0, 0.2))
    elif kind == "box":
        s.add_box("o", (0.2, 0.2, 0.2), pose((0.15 + gap, 0, 0.2)))
    elif kind == "cylinder":
        s.add_cylinder("o", 0.1, 0.5, pose((0.15 + gap, 0, 0.2)))
    elif kind == "capsule":
        s.add_capsule("o", 0.1, 0.5, pose((0.15 + gap, 0, 0.2)))
    elif kind == "mesh":
        s.add_mesh("o", trimesh.creation.box((0.2, 0.2, 0.2)), pose((0.15 + gap, 0, 0.2)))
    else:
        s.add_prism("o", [(0.05 + gap, -0.1), (0.25, -0.1), (0.25, 0.1), (0.05 + gap, 0.1)], z=(0, 0.4))
    body = Body((CAPSULE,))
    T = frames(np.eye(4))
    for margin, expected in [(0.0, False), (0.004, False), (0.006, True)]:
        for prefilter in (True, False):
            c = CollisionChecker(s, body, margin=margin, prefilter=prefilter)
            assert c.check(T).in_collision[0] == expected, (margin, prefilter)
        assert reference_in_collision(s, body, T, margin=margin)[0] == expected
    d = CollisionChecker(s, body).check(T, distance=True).min_distance[0]
    assert d == pytest.approx(gap, abs=1e-6)


def test_min_distance_against_hand_computed_values():
    body = Body((Capsule("a", 0, (0, 0, 0), (0, 0, 1), 0.1), Capsule("b", 1, (0.5, 0, 0), (0.5, 0, 1), 0.05)))
    s = Scene().add_sphere("ball", 0.2, (1.0, 0, 0.5)).add_box("lid", (1, 1, 1), pose((0, 0, 3)))
    T = np.repeat(np.eye(4)[None, None], 3, axis=0).repeat(2, axis=1)
    T[1, :, 0, 3] = 0.2               # both frames 0.2 m towards the ball
    T[2, 1, 0, 3] = -0.3              # only capsule b moves, towards capsule a (0.2 between axes)
    no_self = CollisionChecker(s, body).check(T, distance=True)
    # capsule b (radius 0.05, axis x = 0.5): ball at 1.0 r 0.2 -> 0.5 - 0.25 = 0.25; a -> 1.0 - 0.3 = 0.7
    # lid bottom at z = 2.5: a's top at 1.1 -> 1.4; b's top at 1.05 -> 1.45
    np.testing.assert_allclose(no_self.min_distance, [0.25, 0.05, 0.55], atol=1e-6)
    with_self = CollisionChecker(s, body, self_collision=True).check(T, distance=True)
    # a-b: 0.5 - 0.15 = 0.35, then 0.35, then 0.2 - 0.15 = 0.05
    np.testing.assert_allclose(with_self.min_distance, [0.25, 0.05, 0.05], atol=1e-6)
    assert not with_self.in_collision.any()
    assert with_self.pairs_tested >= 3 * (2 * 2 + 1)      # every pair is measured for distances


def test_min_distance_of_rrr_boxes(rrr):
    s = Scene().add_box("block", (0.1, 0.1, 0.1), pose((0.65, 0, 0)))
    r = CollisionChecker(s, rrr.body).check(rrr.fk(np.zeros(3)), distance=True)
    assert r.min_distance[0] == pytest.approx(0.1, abs=1e-6)    # tip at x = 0.5, block face at 0.6
    T = rrr.fk(np.array([[0.0, 0.0, 0.0], [math.pi / 2, 0.0, 0.0]]))
    r = CollisionChecker(Scene().add_box("wall", (0.02, 1, 1), pose((0.45, 0, 0))), rrr.body).check(T, distance=True)
    assert r.in_collision.tolist() == [True, False]
    assert r.min_distance[0] <= 0 and r.min_distance[1] == pytest.approx(0.44 - 0.01, abs=1e-6)


def test_report_types_and_no_pairs():
    body = Body((CAPSULE,))
    T = frames(np.eye(4), np.eye(4))
    r = CollisionChecker(Scene(), body).check(T)
    assert isinstance(r, CollisionReport) and r.min_distance is None and r.pairs_tested == 0
    assert r.in_collision.dtype == bool and r.in_collision.shape == (2,)
    r = CollisionChecker(Scene(), body, self_collision=True).check(T, distance=True)
    assert r.min_distance.dtype == float and np.all(r.min_distance == math.inf)
    with pytest.raises(AttributeError):
        r.pairs_tested = 5                                      # frozen


# --------------------------------------------------------------------------- first_free
def wall_case(rrr):
    s = Scene().add_prism("wall", [(0.3, -0.05), (0.6, -0.05), (0.6, 0.05), (0.3, 0.05)], z=(-0.1, 0.1))
    Q = np.array([[0.0, 0, 0], [0.05, 0, 0], [1.0, 0, 0], [-1.0, 0, 0], [0.02, 0.01, 0], [2.0, 0.5, 0.5]])
    T = rrr.fk(Q)
    return s, T, reference_in_collision(s, rrr.body, T)


def test_first_free_order_semantics(rrr):
    s, T, ref = wall_case(rrr)
    assert ref.tolist() == [True, True, False, False, True, False]
    c = CollisionChecker(s, rrr.body)
    assert c.first_free(T, [0, 1, 2, 3]) == (2, 3)
    assert c.first_free(T, [3, 2]) == (3, 1)
    assert c.first_free(T, np.array([4, 1, 0, 5, 2])) == (5, 4)
    assert c.first_free(T, [0, 0, 1, 4]) == (-1, 4)              # repeats allowed; all collide
    assert c.first_free(T, []) == (-1, 0)
    rng = np.random.default_rng(0)
    for _ in range(30):
        order = rng.permutation(len(T))[:rng.integers(1, len(T) + 1)]
        free = [i for i in order if not ref[i]]
        expected = (free[0], list(order).index(free[0]) + 1) if free else (-1, len(order))
        got = c.first_free(T, order)
        assert got == expected and all(isinstance(x, int) for x in got)


def test_first_free_on_mannequin_candidates_agrees_with_check(man):
    rng = np.random.default_rng(8)
    s = random_scene(rng)
    joints = list(man.joints(["spine", "right_arm"]))
    for margin in (0.0, 0.01):
        c = CollisionChecker(s, man.body, self_collision=True, margin=margin)
        q = man.q_home.copy()
        for _ in range(15):
            C = np.repeat(q[None], 2 * len(joints), axis=0)
            for i, j in enumerate(joints):
                C[2 * i, j] += 0.3
                C[2 * i + 1, j] -= 0.3
            T = man.fk(C)
            hit = reference_in_collision(s, man.body, T, True, margin)
            order = rng.permutation(len(C))
            k, n = c.first_free(T, order)
            free_in_order = [i for i in order if not hit[i]]
            assert k == (free_in_order[0] if free_in_order else -1)
            assert n == (list(order).index(k) + 1 if k >= 0 else len(order))
            q = C[k] if k >= 0 else man.q_home.copy()


@pytest.mark.parametrize("self_collision", [False, True])
@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_check_of_postures_moving_some_joints_from_a_free_one_skips_the_other_pairs(man, self_collision, margin):
    """check_moved: postures that move only the spine and right arm from a collision-free start
    (the other frames the start's, bit for bit) get check's verdicts, the reference's, with the
    pairs of the shapes those joints do not carry skipped (fewer FCL rows without the prefilter)."""
    rng = np.random.default_rng(21 + int(self_collision) + int(margin * 1000))
    joints = list(man.joints(["spine", "right_arm"]))
    frames = np.concatenate([[False], man.tree.arrays.moves[joints].any(axis=0)])
    verdicts = []
    while len(verdicts) < 3:
        s = random_scene(rng)
        starts = mannequin_postures(man, rng, 40)
        ok = np.flatnonzero(~reference_in_collision(s, man.body, man.fk(starts), self_collision, margin))
        if not len(ok):
            continue                                          # no free start in this scene
        q0 = starts[ok[0]]
        Q = np.repeat(q0[None], 60, axis=0)
        Q[:, joints] += rng.normal(0, 0.5, size=(60, len(joints)))
        T = man.fk(Q)
        T[:, ~frames] = man.fk(q0)[0][~frames]                # the caller's promise, kept exactly
        ref = reference_in_collision(s, man.body, T, self_collision, margin)
        tested = {}
        for prefilter in (True, False):
            c = CollisionChecker(s, man.body, self_collision=self_collision, margin=margin, prefilter=prefilter)
            whole, masked = c.check(T), c.check_moved(T, frames)
            np.testing.assert_array_equal(masked.in_collision, ref)
            np.testing.assert_array_equal(whole.in_collision, ref)
            assert masked.pairs_tested <= whole.pairs_tested
            tested[prefilter] = whole.pairs_tested, masked.pairs_tested
        assert tested[False][1] < tested[False][0]              # without screening: the skipped pairs
        verdicts.append(ref)
    v = np.concatenate(verdicts)
    assert 0.1 < v.mean() < 0.9                               # both verdicts well represented


@pytest.mark.parametrize("self_collision", [False, True])
@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_check_of_postures_built_over_a_free_one_as_they_are_screened_ischeck_moved(man, self_collision, margin):
    """check_over: the postures' frames built row by row over the free start's and screened as
    they are built give check_moved's verdicts and FCL pairs on the frames built in full (and the
    reference's verdicts), with and without the prefilter (every row then goes to FCL)."""
    rng = np.random.default_rng(31 + int(self_collision) + int(margin * 1000))
    joints = list(man.joints(["spine", "right_arm"]))
    frames = np.concatenate([[False], man.tree.arrays.moves[joints].any(axis=0)])
    verdicts, fcl_rows = [], 0
    while len(verdicts) < 3:
        s = random_scene(rng)
        starts = mannequin_postures(man, rng, 40)
        ok = np.flatnonzero(~reference_in_collision(s, man.body, man.fk(starts), self_collision, margin))
        if not len(ok):
            continue
        q0 = starts[ok[0]]
        Q = np.repeat(q0[None], 60, axis=0)
        Q[:, joints] += rng.normal(0, 0.5, size=(60, len(joints)))
        T = man.fk(Q)
        ref = reference_in_collision(s, man.body, T, self_collision, margin)
        for prefilter in (True, False):
            c = CollisionChecker(s, man.body, self_collision=self_collision, margin=margin, prefilter=prefilter)
            want = c.check_moved(T, frames)
            got = c.check_over(man.tree, man.fk(q0)[0], Q, frames)
            np.testing.assert_array_equal(got.in_collision, want.in_collision)
            np.testing.assert_array_equal(got.in_collision, ref)
            assert got.pairs_tested == want.pairs_tested
            fcl_rows += want.pairs_tested > 0
        verdicts.append(ref)
    assert 0.1 < np.concatenate(verdicts).mean() < 0.9 and fcl_rows


@pytest.mark.parametrize("order, msg", [
    ([0, 6], "0..5"), ([-1], "0..5"), ([0.5, 1.0], "integer"), ([[0, 1]], "1-D"), (["a"], "integer"),
])
def test_first_free_rejects_bad_orders(rrr, order, msg):
    s, T, _ = wall_case(rrr)
    with pytest.raises(InputError, match=msg):
        CollisionChecker(s, rrr.body).first_free(T, order)


# --------------------------------------------------------------------------- the kernel's data layout
def test_part_codes_and_shape_packing():
    R = random_rotation(np.random.default_rng(4))
    s = (Scene().add_sphere("s", 0.1, (1, 2, 3)).add_capsule("c", 0.05, 0.4, pose((1, 0, 0), R))
         .add_box("b", (0.2, 0.4, 0.6), pose((0, 1, 0), R)).add_cylinder("y", 0.1, 0.5, pose((0, 0, 1), R))
         .add_prism("p", [(0, 0), (1, 0), (0, 1)]).add_mesh("m", trimesh.creation.box((1, 1, 1))))
    codes = {o.name: kernels.part_parameters(o) for o in s.obstacles}
    assert {n: c for n, (c, _) in codes.items()} == {
        "s": kernels.PART_SPHERE, "c": kernels.PART_CAPSULE, "b": kernels.PART_BOX,
        "y": kernels.PART_CYLINDER, "p": kernels.PART_FCL, "m": kernels.PART_FCL}
    assert len({kernels.PART_FCL, kernels.PART_SPHERE, kernels.PART_CAPSULE, kernels.PART_BOX,
                kernels.PART_CYLINDER}) == 5 and kernels.SHAPE_CAPSULE != kernels.SHAPE_BOX
    assert all(g.shape == (kernels.PART_PARAMETERS,) for _, g in codes.values())
    np.testing.assert_array_equal(codes["s"][1][:4], [1, 2, 3, 0.1])
    np.testing.assert_allclose(codes["c"][1][:7], [*(np.array([1, 0, 0]) - 0.2 * R[:, 2]),
                                                   *(np.array([1, 0, 0]) + 0.2 * R[:, 2]), 0.05])
    np.testing.assert_array_equal(codes["b"][1], [0, 1, 0, *R.ravel(), 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(codes["y"][1][:8], [0, 0, 1, *R[:, 2], 0.1, 0.25])
    assert not codes["p"][1].any() and not codes["m"][1].any()
    body = Body((Capsule("c", 2, (0, 0, 0), (0, 0, 0.4), 0.05), Box("b", 1, (0.1, 0, 0), (0.2, 0.1, 0.05))))
    shape_f, shape_i = kernels.pack_shapes(body.shapes)
    assert shape_i.tolist() == [[2, kernels.SHAPE_CAPSULE], [1, kernels.SHAPE_BOX]]
    np.testing.assert_array_equal(shape_f, [[0, 0, 0, 0, 0, 0.4, 0.05], [0.1, 0, 0, 0.2, 0.1, 0.05, 0]])


# --------------------------------------------------------------------------- build once, pickle
def test_fcl_objects_are_built_once_and_only_lazily(monkeypatch, man):
    counts = {"obstacle": 0, "shape": 0}
    real_obstacle, real_shape = scene_module.Obstacle.fcl_objects, collision.shape_geometry

    def count_obstacle(self):
        counts["obstacle"] += 1
        return real_obstacle(self)

    def count_shape(shape):
        counts["shape"] += 1
        return real_shape(shape)

    monkeypatch.setattr(scene_module.Obstacle, "fcl_objects", count_obstacle)
    monkeypatch.setattr(collision, "shape_geometry", count_shape)
    body = pickle.loads(pickle.dumps(man.body))     # as in a fresh process: nothing derived kept yet
    s = random_scene(np.random.default_rng(1))
    c = CollisionChecker(s, body, self_collision=True)
    assert counts == {"obstacle": 0, "shape": 0}                          # the constructor builds nothing
    rng = np.random.default_rng(2)
    for _ in range(5):
        T = man.fk(mannequin_postures(man, rng, 10))
        c.check(T)
        c.first_free(T, range(10))
    assert counts == {"obstacle": len(s.obstacles), "shape": len(body.shapes)}
    # Another checker of the body in another scene (the next design) builds only that scene's.
    s2 = random_scene(np.random.default_rng(3))
    c2 = CollisionChecker(s2, body, self_collision=True)
    got = c2.check(T).in_collision
    assert counts == {"obstacle": len(s.obstacles) + len(s2.obstacles), "shape": len(body.shapes)}
    assert got.tolist() == reference_in_collision(s2, body, T, self_collision=True).tolist()


def test_checker_pickles_before_and_after_use(man):
    rng = np.random.default_rng(6)
    s = random_scene(rng)
    T = man.fk(mannequin_postures(man, rng, 40))
    c = CollisionChecker(s, man.body, self_collision=True, margin=0.005)
    fresh = pickle.loads(pickle.dumps(c))
    expected = c.check(T).in_collision
    used = pickle.loads(pickle.dumps(c))
    assert used._fcl is None and c._fcl is not None
    for again in (fresh, used):
        np.testing.assert_array_equal(again.check(T).in_collision, expected)
        assert again.first_free(T, range(40)) == c.first_free(T, range(40))
        assert again.margin == 0.005 and again.self_collision


def test_checker_sees_the_scene_as_built():
    s = Scene().add_sphere("a", 0.1, (1, 0, 0))
    c = CollisionChecker(s, Body((CAPSULE,)))
    s.add_sphere("late", 0.1, (0, 0, 0.2))                              # on top of the capsule
    assert not c.check(frames(np.eye(4))).in_collision[0]
    assert CollisionChecker(s, Body((CAPSULE,))).check(frames(np.eye(4))).in_collision[0]


# --------------------------------------------------------------------------- bad input
def test_bad_inputs(rrr):
    s = Scene().add_box("b", (0.1, 0.1, 0.1), pose((0.3, 0.3, 0)))
    c = CollisionChecker(s, rrr.body)
    T = rrr.fk(np.zeros((2, 3)))
    for bad, msg in [(T[:, :3], "n\\+1 >= 4"), (T[0], "shape"), (T[..., :3], "shape"), ("frames", "array")]:
        for call in (lambda bad=bad: c.check(bad), lambda bad=bad: c.first_free(bad, [0]),
                     lambda bad=bad: reference_in_collision(s, rrr.body, bad)):
            with pytest.raises(InputError, match=msg):
                call()
    T_nan = T.copy()
    T_nan[1, 2, 0, 3] = np.nan                     # frame 2 carries link 2
    with pytest.raises(InputError, match="finite"):
        c.check(T_nan)
    with pytest.raises(InputError, match="finite"):
        c.first_free(T_nan, [1])
    assert c.first_free(T_nan, [0]) == (0, 1)      # posture 0 is fine and comes first
    with pytest.raises(InputError, match="finite"):
        reference_in_collision(s, rrr.body, T_nan)
    for kwargs, msg in [({"margin": -0.1}, "margin"), ({"margin": math.nan}, "margin"),
                        ({"self_collision": "yes"}, "self_collision"), ({"prefilter": 1}, "prefilter")]:
        with pytest.raises(InputError, match=msg):
            CollisionChecker(s, rrr.body, **kwargs)
    with pytest.raises(InputError, match="Scene"):
        CollisionChecker("scene", rrr.body)
    with pytest.raises(InputError, match="Body"):
        CollisionChecker(s, rrr)


@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_prism_pieces_are_decided_by_separating_axes(rrr, margin):
    """Boxes and capsules against convex prism pieces: the kernel's separating-axis bounds give
    FCL's verdict on every posture and leave few pairs to FCL."""
    rng = np.random.default_rng(12)
    s = random_prisms(rng, n=6)
    capsules = Body((Capsule("c", 0, (0.0, 0.0, -0.06), (0.0, 0.0, 0.06), 0.02),
                     Box("b", 0, (0.0, 0.05, 0.0), (0.03, 0.02, 0.04))))
    poses = [pose((*rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.12, 0.12)), random_rotation(rng)) for _ in range(300)]
    cases = [(rrr.body, rrr.fk(rng.uniform(-np.pi, np.pi, size=(300, 3)))), (capsules, frames(*poses))]
    for body, T in cases:
        ref = reference_in_collision(s, body, T, margin=margin)
        assert 0.1 < ref.mean() < 0.9
        screened = CollisionChecker(s, body, margin=margin).check(T)
        np.testing.assert_array_equal(screened.in_collision, ref)
        every = CollisionChecker(s, body, margin=margin, prefilter=False).check(T)
        assert screened.pairs_tested < 0.25 * every.pairs_tested, (screened.pairs_tested, every.pairs_tested)


@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_meshes_are_measured_triangle_by_triangle(margin):
    """Capsules against a torus, an icosphere and an open sheet (meshes are surfaces for FCL: a
    capsule wholly inside is free): the kernel gives FCL's verdict and leaves few pairs to FCL."""
    rng = np.random.default_rng(13)
    sheet = trimesh.Trimesh([[-0.2, -0.2, 0], [0.2, -0.2, 0], [0.2, 0.2, 0], [-0.2, 0.2, 0]], [[0, 1, 2], [0, 2, 3]])
    s = (Scene().add_mesh("ring", trimesh.creation.torus(0.15, 0.04), pose((0.0, 0.0, 0.0), random_rotation(rng)))
         .add_mesh("ball", trimesh.creation.icosphere(2, 0.12), pose((0.3, 0.1, 0.05)))
         .add_mesh("sheet", sheet, pose((-0.25, 0.2, 0.0), random_rotation(rng))))
    body = Body((Capsule("c", 0, (0.0, 0.0, -0.05), (0.0, 0.0, 0.05), 0.015),))
    poses = [pose(rng.uniform([-0.5, -0.2, -0.2], [0.5, 0.45, 0.2]), random_rotation(rng)) for _ in range(400)]
    poses.append(pose((0.3, 0.1, 0.05)))          # inside the ball, touching none of its triangles
    T = frames(*poses)
    ref = reference_in_collision(s, body, T, margin=margin)
    assert 0.1 < ref.mean() < 0.9 and not ref[-1]
    screened = CollisionChecker(s, body, margin=margin).check(T)
    np.testing.assert_array_equal(screened.in_collision, ref)
    every = CollisionChecker(s, body, margin=margin, prefilter=False).check(T)
    assert screened.pairs_tested < 0.25 * every.pairs_tested, (screened.pairs_tested, every.pairs_tested)


def test_checkers_of_one_scene_share_its_obstacles_packed_once_and_see_only_theirs():
    """A design's members' checkers share the scene's packed obstacles; a checker built after an
    obstacle was added packs the new set (and sees it), the earlier one still does not."""
    arm, other = planar_robot((0.2, 0.1, 0.2)), planar_robot((0.3, 0.3, 0.3))
    scene = Scene("shared").add_box("box", (0.1, 0.1, 0.1), pose=np.array(
        [[1, 0, 0, 0.45], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    a, b = CollisionChecker(scene, arm.body), CollisionChecker(scene, other.body)
    assert a._part_f is b._part_f and a._parts is b._parts and a.part_owner == b.part_owner == (0,)
    scene.add_sphere("ball", 0.05, [0.0, 0.35, 0.0])
    c = CollisionChecker(scene, arm.body)
    assert c._parts is not a._parts and c.part_owner == (0, 1) and len(a._parts) == 1
    T = arm.tree.fk(np.radians([[0.0, 0.0, 0.0], [90.0, 0.0, 0.0]]))   # along x (the box), along y (the ball)
    assert a.check(T).in_collision.tolist() == [True, False]
    assert c.check(T).in_collision.tolist() == reference_in_collision(scene, arm.body, T).tolist() == [True, True]


def test_screen_inputs_is_a_deprecated_name_of_screen_arrays():
    robot = planar_robot((0.2, 0.1, 0.2))
    checker = CollisionChecker(Scene("s").add_box("b", (0.1, 0.1, 0.1)), robot.body)
    with pytest.warns(DeprecationWarning, match="screen_arrays"):
        assert checker.screen_inputs() is checker.screen_arrays
