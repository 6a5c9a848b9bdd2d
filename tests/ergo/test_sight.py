"""Graded visibility of objects: surface samples, the visual field's weights, occlusion by the
scene and by the person's own body, checked against trimesh's ray casting."""

import math

import numpy as np
import pytest
import trimesh
from trimesh.ray.ray_triangle import RayMeshIntersector

from ergo import visual_field as vf
from ergo.sight import ScreenFace, SightTarget, Surface, mesh_target, point_target, rectangle_target
from ergo.visibility import (
    _body_arrays,
    _cone_cull,
    _posed_pairs,
    body_ray_hits,
    model_object_visibility,
    object_visibility,
    ray_hits,
)
from kinematics import InputError
from kinematics.model import Anthropometry, mannequin
from kinematics.model.body import world_points
from kinematics.model.human import JOINT_NAMES
from kinematics.scene import Scene

EYE = np.zeros((1, 3))
DOWN = math.radians(20)                    # the line of sight, inside ISO 9241-5's zone below eye level
LOS = np.array([math.cos(DOWN), 0.0, -math.sin(DOWN)])
AHEAD = LOS[None]
SIDE = np.array([0.0, 1.0, 0.0])
M50 = mannequin(Anthropometry(1.755, 84.6, "male"), label="M50")


def screen(distance=0.6, width=0.1, height=0.06, turn_deg=0.0, grid=(10, 6)):
    """A small display on the line of sight of an eye at the origin, facing it, turned about
    the vertical by ``turn_deg``."""
    c, s = math.cos(math.radians(turn_deg)), math.sin(math.radians(turn_deg))
    normal = -(c * LOS + s * SIDE)
    return rectangle_target(distance * LOS, normal, width, height, grid=grid, display=True,
                            character_height=0.0035)


def box_pose(x, y, z):
    P = np.eye(4)
    P[:3, 3] = (x, y, z)
    return P


# --------------------------------------------------------------------------- the field's weights
def test_field_weights_are_continuous_ramps_between_the_cited_figures():
    a = np.radians([0, 15, 25, 35, 40])
    assert vf.eye_rotation_weight(a).tolist() == pytest.approx([1, 1, 0.5, 0, 0])
    assert vf.facing_weight(np.cos(np.radians([0, 45, 67.5, 90, 120]))).tolist() == pytest.approx([1, 1, 0.5, 0, 0])
    # declination below the horizontal: the ISO 9241-5 zone 0..60 deg, 15 deg fall-off outside
    assert vf.zone_weight(np.radians([-20, -7.5, 0, 35, 60, 67.5, 80])).tolist() == pytest.approx(
        [0, 0.5, 1, 1, 1, 0.5, 0])
    near, far = vf.best_distances(0.0035)
    assert vf.character_arcmin(near, 0.0035) == pytest.approx(24)
    assert vf.character_arcmin(far, 0.0035) == pytest.approx(16)
    assert 0.49 < near < 0.51 and 0.74 < far < 0.76
    d = np.array([0.2, near, 0.6, far, 2.0])
    assert vf.distance_weight(d, 0.0035).tolist() == pytest.approx([0, 1, 1, 1, 0])
    assert 0 < vf.distance_weight(1.0, 0.0035) < 1 and 0 < vf.distance_weight(0.35, 0.0035) < 1


# --------------------------------------------------------------------------- the samples
def test_a_rectangle_is_a_regular_grid_and_a_mesh_is_sampled_by_area_with_a_fixed_seed():
    t = rectangle_target((1.0, 0.0, 0.5), (-1.0, 0.0, 0.0), 0.4, 0.2, grid=(4, 2))
    assert t.n_samples == 8 and t.weights.sum() == pytest.approx(1.0)
    assert t.centre == pytest.approx([1.0, 0.0, 0.5])
    assert np.ptp(t.points[:, 1]) == pytest.approx(0.3) and np.ptp(t.points[:, 2]) == pytest.approx(0.1)
    assert np.allclose(t.normals, [-1, 0, 0]) and np.allclose(t.points[:, 0], 1.0)
    # Two boxes, one with 4x the area: about 4/5 of the samples on it; the same seed, the same samples.
    big = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    small = trimesh.creation.box(extents=(1.0, 1.0, 1.0),
                                 transform=trimesh.transformations.translation_matrix((5, 0, 0)))
    m = trimesh.util.concatenate([big, small])
    a, b = mesh_target(m, samples=500, seed=3), mesh_target(m, samples=500, seed=3)
    assert np.array_equal(a.points, b.points)
    assert np.mean(a.points[:, 0] < 2.5) == pytest.approx(0.8, abs=0.05)
    assert not np.array_equal(a.points, mesh_target(m, samples=500, seed=4).points)
    p = point_target((1.0, 2.0, 3.0))
    assert p.n_samples == 1 and p.normals is None


def test_a_screen_face_is_the_box_face_its_normal_names():
    s = Scene().add_box("screen", (0.02, 0.5, 0.3), box_pose(0.8, 0.0, 1.0))
    t = ScreenFace("screen", face="-x", grid=(5, 3)).build(s)
    assert t.display and t.n_samples == 15 and np.allclose(t.normals, [-1, 0, 0])
    assert np.allclose(t.points[:, 0], 0.79) and t.centre == pytest.approx([0.79, 0, 1.0])
    assert np.ptp(t.points[:, 1]) == pytest.approx(0.4) and np.ptp(t.points[:, 2]) == pytest.approx(0.2)
    surface = Surface("screen", samples=50).build(s)
    assert surface.n_samples == 50 and not surface.display


# --------------------------------------------------------------------------- grading
def test_a_screen_half_hidden_behind_an_obstacle_is_about_half_seen():
    t = screen()
    free = object_visibility(EYE, AHEAD, t, None)
    assert free.held == pytest.approx(1.0)
    # A plate covering the screen's left half (y > 0), half-way to it.
    s = Scene().add_box("plate", (0.01, 0.2, 0.2), box_pose(*(0.3 * LOS + [0.0, 0.1, 0.0])))
    half = object_visibility(EYE, AHEAD, t, s)
    assert half.held == pytest.approx(0.5, abs=0.05)
    assert half.occluded_scene.mean() == pytest.approx(0.5, abs=0.05)
    assert np.all(half.occluded_scene[0] == (t.points[:, 1] > 0))


def test_a_screen_too_close_or_too_far_is_seen_less():
    seen = {d: object_visibility(EYE, AHEAD, screen(distance=d, width=0.01, height=0.01), None).held
            for d in (0.3, 0.6, 1.0, 1.5)}
    assert seen[0.6] == pytest.approx(1.0)
    assert 0 < seen[0.3] < 1 and 0 < seen[1.0] < 1 and seen[1.5] == 0


def test_a_screen_seen_edge_on_or_from_behind_is_not_seen():
    def seen(deg):
        return object_visibility(EYE, AHEAD, screen(turn_deg=deg), None).held
    assert seen(0) == pytest.approx(1.0) and seen(40) == pytest.approx(1.0)
    assert 0 < seen(70) < seen(55) < 1
    assert seen(90) == 0 and seen(150) == 0


def test_an_object_off_the_line_of_sight_or_above_eye_level_is_seen_less():
    straight = object_visibility(EYE, AHEAD, screen(), None).held
    off = math.cos(math.radians(25)) * LOS + math.sin(math.radians(25)) * SIDE      # 25 deg aside
    aside = object_visibility(EYE, AHEAD, rectangle_target(0.6 * off, -off, 0.01, 0.01), None).held
    assert straight == pytest.approx(1.0) and aside == pytest.approx(0.5, abs=0.01)
    # A screen seen straight on, its line of sight 10 deg above eye level: outside ISO 9241-5's zone.
    up = np.array([math.cos(math.radians(10)), 0.0, math.sin(math.radians(10))])
    high = rectangle_target(0.6 * up, -up, 0.01, 0.01, display=True, character_height=0.0035)
    assert object_visibility(EYE, up[None], high, None).held == pytest.approx(1 / 3, abs=0.02)


def test_a_hand_raised_in_front_of_the_eyes_hides_the_screen():
    """Self-occlusion on the real mannequin: the forearm and hand capsules of the collision
    model, posed by the frame's kinematics. The hand is flat: its palm turned to the eyes hides
    the screen, its edge (the thumb-forward forearm) far less."""
    T = M50.fk(M50.q_home[None])
    eye, los = M50.effector("eyes").position(T)[0], M50.effector("eyes").world_direction(T)[0]
    t = rectangle_target(eye + 0.6 * los, -los, 0.25, 0.15, grid=(10, 6), display=True, character_height=0.0035)
    raised = M50.q_home.copy()
    for name, deg in (("right_shoulder_flexion", 80), ("right_elbow_flexion", 120), ("right_shoulder_rotation", 45)):
        raised[JOINT_NAMES.index(name)] = math.radians(deg)
    palm_on = raised.copy()
    palm_on[JOINT_NAMES.index("right_forearm_pronation")] = math.radians(80)
    Q = np.stack([M50.q_home, palm_on, raised])
    v = model_object_visibility(M50, Q, t, None)
    assert v.per_frame[0] == pytest.approx(1.0) and v.per_frame[1] < 0.2
    assert v.occluded_body[1].mean() > 0.8 and not v.occluded_body[0].any() and not v.occluded_scene.any()
    assert v.per_frame[2] > v.per_frame[1] + 0.5                     # edge-on, the thin hand hides little
    blind = model_object_visibility(M50, Q, t, None, self_occlusion=False)
    assert blind.per_frame.tolist() == pytest.approx([1.0, 1.0, 1.0])


def test_the_hand_around_what_it_grips_does_not_hide_it():
    q = M50.q_home.copy()
    q[JOINT_NAMES.index("right_shoulder_flexion")] = math.radians(60)     # the hand held out in front
    T = M50.fk(q[None])
    grip = M50.effector("right_hand").position(T)[0]
    v = model_object_visibility(M50, q[None], point_target(grip), None, half_angle=math.pi)
    assert v.field[0, 0] > 0 and not v.occluded_body.any()
    eye = M50.effector("eyes").position(T)[0]
    behind = grip + 0.15 * (grip - eye) / np.linalg.norm(grip - eye)      # 15 cm beyond it, behind the hand
    assert model_object_visibility(M50, q[None], point_target(behind), None, half_angle=math.pi).occluded_body.all()


# --------------------------------------------------------------------------- against trimesh
def test_scene_rays_agree_with_trimesh_ray_casting_on_a_mesh():
    rng = np.random.default_rng(0)
    mesh = trimesh.creation.torus(major_radius=0.3, minor_radius=0.08)
    mesh.apply_translation((1.0, 0.0, 0.0))
    s = Scene().add_mesh("torus", mesh)
    o = rng.uniform(-0.3, 0.3, (400, 3))
    d = (1.0 + rng.uniform(-0.45, 0.45, (400, 3))) * [1, 0, 0] + rng.uniform(-0.45, 0.45, (400, 3)) * [0, 1, 1]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    ours = ray_hits(s, o, d)
    loc, idx, _ = RayMeshIntersector(mesh).intersects_location(o, d, multiple_hits=True)
    theirs = np.full(len(o), np.inf)
    np.minimum.at(theirs, idx, np.einsum("ij,ij->i", loc - o[idx], d[idx]))
    hit = np.isfinite(theirs)
    assert 50 < hit.sum() < 350                                  # both hits and misses are tested
    assert np.array_equal(np.isfinite(ours), hit)
    assert np.allclose(ours[hit], theirs[hit], atol=1e-9)


def test_body_rays_agree_with_trimesh_on_the_capsule_meshes():
    """The compiled ray-capsule test against trimesh's ray casting on a fine capsule mesh: the
    same rays hit, and at the same distance to within the tessellation."""
    rng = np.random.default_rng(1)
    q = M50.q_home.copy()
    q[JOINT_NAMES.index("right_shoulder_flexion")] = math.radians(80)
    T = M50.fk(q[None])
    arm = M50.body.shape("right_upper_arm")
    a, b = (p[0] for p in arm.world_segment(T))
    L = float(np.linalg.norm(b - a))
    cap = trimesh.creation.capsule(height=L, radius=arm.radius, count=[64, 64])
    z = (b - a) / L
    R = trimesh.geometry.align_vectors([0, 0, 1], z)
    R[:3, 3] = (a + b) / 2
    cap.apply_transform(R)
    origin = np.array([1.0, -0.6, 1.9])                          # outside the body, looking at the arm
    aim = a + rng.uniform(-0.1, 1.1, (300, 1)) * (b - a) + rng.normal(0, 0.05, (300, 3))
    d = aim - origin
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.broadcast_to(origin, d.shape).copy()
    ours = body_ray_hits(M50, T, o, d, np.zeros(len(o), dtype=np.int64), np.full(len(o), 5.0))
    loc, idx, _ = RayMeshIntersector(cap).intersects_location(o, d, multiple_hits=True)
    theirs = np.full(len(o), np.inf)
    np.minimum.at(theirs, idx, np.einsum("ij,ij->i", loc - o[idx], d[idx]))
    # Only the rays whose first body hit is this arm (others may meet the torso or the head first).
    other = [s for s in M50.body.shapes if s.name != "right_upper_arm"]
    only_arm = type(M50.body)(tuple(other))
    rest = body_ray_hits(type(M50)(**{**M50.__dict__, "body": only_arm}), T, o, d,
                         np.zeros(len(o), dtype=np.int64), np.full(len(o), 5.0))
    clear = (rest > np.minimum(ours, theirs) + 0.01) | ~np.isfinite(rest)
    sure = clear & (np.isfinite(theirs) == np.isfinite(ours))
    assert clear.sum() > 100 and sure.sum() >= clear.sum() - 3       # grazing rays may differ
    both = sure & np.isfinite(theirs)
    assert both.sum() > 30 and np.abs(ours[both] - theirs[both]).max() < 2e-3


# --------------------------------------------------------------------------- bad input
def test_bad_input_names_the_field():
    flat = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]], process=False)
    with pytest.raises(InputError, match="mesh.*area"):
        mesh_target(flat)
    with pytest.raises(InputError, match="points"):
        SightTarget("x", [[np.nan, 0, 0]], None, [1.0])
    with pytest.raises(InputError, match="width"):
        rectangle_target((0, 0, 0), (1, 0, 0), 0.0, 0.1)
    with pytest.raises(InputError, match="normal"):
        rectangle_target((0, 0, 0), (0, 0, 0), 0.1, 0.1)
    with pytest.raises(InputError, match="character_height"):
        rectangle_target((0, 0, 0), (1, 0, 0), 0.1, 0.1, display=True)
    with pytest.raises(InputError, match="sight.face"):
        ScreenFace("screen", face="front")
    with pytest.raises(InputError, match="sight.samples"):
        Surface("filter", samples=0)
    s = Scene().add_sphere("ball", 0.1, (1.0, 0.0, 0.0))
    with pytest.raises(InputError, match="ScreenFace needs a box"):
        ScreenFace("ball").build(s)
    with pytest.raises(InputError, match="obstacle"):
        Surface("nothing").build(s)
    with pytest.raises(InputError, match="target"):
        object_visibility(EYE, AHEAD, (1.0, 0.0, 0.0), None)
    with pytest.raises(InputError, match="sight"):
        object_visibility(EYE, np.zeros((1, 3)), point_target((1, 0, 0)), None)


# --------------------------------------------------------------------------- compiled = numpy
def _numpy_field(E, U, target, optimum, maximum):
    """The field weights as the numpy functions of ergo.visual_field compose them."""
    V = target.points[None, :, :] - E[:, None, :]
    dist = np.linalg.norm(V, axis=2)
    D = V / np.maximum(dist, 1e-12)[..., None]
    field = vf.eye_rotation_weight(np.arccos(np.clip(np.einsum("fsk,fk->fs", D, U), -1.0, 1.0)),
                                   optimum=optimum, maximum=maximum)
    if target.normals is not None:
        field = field * vf.facing_weight(-np.einsum("fsk,sk->fs", D, target.normals))
    if target.display:
        field = field * vf.zone_weight(np.arcsin(np.clip(-D[..., 2], -1.0, 1.0)))
        field = field * vf.distance_weight(dist, target.character_height)
    return D, dist, np.where(dist > 1e-12, field, 0.0)


@pytest.mark.parametrize("cone", [(math.radians(15), math.radians(35)), (0.6, 0.3)], ids=["ramp", "hard"])
def test_compiled_field_weights_are_the_numpy_weights(cone):
    # The kernel against its numpy reference at 1e-12 (unit rays, metres, weights in [0, 1]).
    rng = np.random.default_rng(11)
    targets = [screen(), screen(distance=0.25, turn_deg=50), point_target([0.5, 0.1, -0.2]),
               mesh_target(trimesh.creation.box((0.2, 0.3, 0.1)), samples=40, seed=2)]
    for target in targets:
        E = rng.normal(0.0, 0.15, (60, 3))
        E[0] = target.points[0]                                  # a sample at the eye: weight 0
        U = LOS + rng.normal(0.0, 0.4, (60, 3))
        U /= np.linalg.norm(U, axis=1, keepdims=True)
        D0, dist0, field0 = _numpy_field(E, U, target, *cone)
        D, dist = vf.rays_to(E, target.points)
        facing = np.empty((0, 0)) if target.normals is None else -np.einsum("fsk,sk->fs", D, target.normals)
        field = vf.field_weights(np.einsum("fsk,fk->fs", D, U), facing, -D[..., 2], dist, target.display,
                                 target.character_height or 0.0, *cone)
        for got, want in ((D, D0), (dist, dist0), (field, field0)):
            np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)
        assert 0 < np.count_nonzero(field) < field.size              # both sides of the ramps were met


def test_body_rays_cast_together_or_one_by_one_give_the_same_hits():
    """The body pass keeps the parts holding a ray's origin while rays share a frame and an
    origin; rays from the eyes (inside the head) mixed with rays from elsewhere, across frames,
    in any order, meet what each ray meets cast alone."""
    rng = np.random.default_rng(4)
    q = M50.q_home.copy()
    q2 = q.copy()
    q2[JOINT_NAMES.index("right_shoulder_flexion")] = math.radians(80)
    T = M50.fk(np.stack([q, q2]))
    eyes = M50.effector("eyes").position(T)
    frame = rng.integers(0, 2, 400)
    o = np.where(rng.random((400, 1)) < 0.5, eyes[frame], eyes[frame] + rng.normal(0.0, 0.4, (400, 3)))
    order = np.argsort(frame, kind="stable")                       # runs of one frame, origins mixed
    o, frame = o[order], frame[order]
    d = rng.normal(0.0, 1.0, (400, 3)) + [0.3, 0.0, -1.0]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    far = rng.uniform(0.2, 2.0, 400)
    together = body_ray_hits(M50, T, o, d, frame, far)
    alone = [body_ray_hits(M50, T, o[i:i + 1], d[i:i + 1], frame[i:i + 1], far[i:i + 1])[0] for i in range(400)]
    assert np.array_equal(together, alone)
    assert 20 < np.isfinite(together).sum() < 380                 # some rays hit the body, some do not
    shuffled = rng.permutation(400)
    assert np.array_equal(body_ray_hits(M50, T, o[shuffled], d[shuffled], frame[shuffled], far[shuffled]),
                          together[shuffled])


def test_body_rays_from_one_eye_meet_what_each_ray_meets_alone():
    """A run of rays from the eyes of one frame is cast with the capsules outside its cone of
    directions left out; a ray cast alone has a cone of its own direction only. The two meet the
    same capsules at the same distances, for narrow runs (towards the hand) and wide ones."""
    rng = np.random.default_rng(8)
    q = M50.q_home.copy()
    q[JOINT_NAMES.index("right_shoulder_flexion")] = math.radians(70)
    T = M50.fk(q[None])
    eye = M50.effector("eyes").position(T)[0]
    hand = M50.effector("right_hand").position(T)[0]
    for spread in (0.05, 0.3, 3.0):
        d = (hand - eye) + rng.normal(0.0, spread, (300, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        o = np.broadcast_to(eye, d.shape).copy()
        frame, far = np.zeros(300, dtype=np.int64), rng.uniform(0.3, 2.0, 300)
        run = body_ray_hits(M50, T, o, d, frame, far)
        alone = [body_ray_hits(M50, T, o[i:i + 1], d[i:i + 1], frame[:1], far[i:i + 1])[0] for i in range(300)]
        assert np.array_equal(run, alone)
        assert np.isfinite(run).sum() > 10                           # the arm (or more) was met


def test_the_cone_cull_leaves_out_only_capsules_off_the_rays():
    A = np.array([[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])   # ahead, behind, at the eye
    B = A + [0.0, 0.0, 0.1]
    d = np.array([[1.0, 0.0, 0.0], [1.0, 0.05, 0.0]])
    culled = np.zeros(3, dtype=bool)
    posed = np.ones((1, 3), dtype=bool)
    end = _cone_cull(np.zeros((2, 3)), d, 0, np.zeros(2, dtype=np.int64), A, B, np.full(3, 0.05), culled, posed)
    assert end == 2 and culled.tolist() == [False, True, False]
    posed[0, 0] = False                                       # not posed: culled, its ends unread
    _cone_cull(np.zeros((2, 3)), d, 0, np.zeros(2, dtype=np.int64), A, B, np.full(3, 0.05), culled, posed)
    assert culled.tolist() == [True, True, False]


def test_only_capsules_the_cone_cull_would_leave_out_go_unposed():
    """body_ray_hits poses (world_point_pairs) only the capsules whose sphere about their
    frame's origin meets a run's cone: every pair it leaves out, the cull on the posed ends
    leaves out too, over frames, eyes and runs narrow and wide."""
    rng = np.random.default_rng(5)
    Q = np.repeat(M50.q_home[None], 6, axis=0) + rng.normal(0.0, 0.5, (6, len(M50.q_home)))
    T = M50.fk(Q)
    eyes, hand = M50.effector("eyes").position(T), M50.effector("right_hand").position(T)
    _, _, caps, (frames, points), radius, reach = _body_arrays(M50.body)
    K = len(caps)
    AB = world_points(T, frames, points)
    A, B = np.ascontiguousarray(AB[:, :K]), np.ascontiguousarray(AB[:, K:])
    left_out = 0
    for spread in (0.05, 0.3, 3.0):
        frame = np.repeat(np.arange(6), 50)
        d = (hand - eyes)[frame] + rng.normal(0.0, spread, (300, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        o = eyes[frame].copy()
        posed = _posed_pairs(o, d, frame, T, frames[:K], reach)
        for f in range(6):
            culled = np.zeros(K, dtype=bool)
            _cone_cull(o, d, 50 * f, frame, A, B, radius, culled, np.ones((6, K), dtype=bool))
            assert np.all(culled[~posed[f]])
            left_out += int((~posed[f]).sum())
    assert left_out > 0


def test_frames_sharing_their_eyes_see_the_scene_as_each_frame_alone():
    """The scene's rays are cast once per distinct eye position (frames where only the arm
    moves share them) and their verdicts read in every frame: each frame's occlusion, field and
    share seen are those of the frame scored alone, also where the line of sight turns (another
    set of cast samples from the same eyes)."""
    t = screen(grid=(12, 8))
    s = Scene().add_box("plate", (0.01, 0.2, 0.2), box_pose(*(0.3 * LOS + [0.0, 0.1, 0.0])))
    s = s.add_box("bar", (0.01, 0.01, 0.3), box_pose(*(0.45 * LOS + [0.0, -0.02, 0.0])))
    turned = LOS + 0.65 * SIDE                     # 33 deg: part of the screen beyond the cone
    E = np.array([[0.0, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [-0.0, 0.0, 0.0],
                  [0.0, 0.02, 0.0]])
    U = np.array([LOS, LOS, turned, LOS, turned, 0.5 * turned + 0.5 * LOS])
    together = object_visibility(E, U, t, s)
    assert together.occluded_scene.any() and not together.occluded_scene.all()
    assert not np.array_equal(together.field[0] > 0, together.field[2] > 0)    # the turn casts other samples
    for f in range(len(E)):
        alone = object_visibility(E[f:f + 1], U[f:f + 1], t, s)
        assert np.array_equal(together.occluded_scene[f], alone.occluded_scene[0])
        assert np.array_equal(together.field[f], alone.field[0])
        assert together.per_frame[f] == alone.per_frame[0]


def test_a_surface_has_the_bits_of_mesh_target_of_the_obstacles_trimesh():
    # Surface.build samples without a Trimesh: it must give mesh_target's samples, bit for bit.
    from kinematics.scene import pose

    tilted = pose(0.4, -0.2, 1.1, -0.7, yaw=1.9, roll=0.3)
    m = trimesh.creation.torus(0.12, 0.025)
    scene = (Scene().add_cylinder("cylinder", 0.07, 0.2, tilted).add_box("box", (0.3, 0.1, 0.05), tilted)
             .add_sphere("sphere", 0.1, (1.0, 0.0, 0.5)).add_capsule("capsule", 0.04, 0.3, tilted)
             .add_prism("prism", [(0, 0), (0.4, 0), (0.4, 0.3), (0.2, 0.1), (0, 0.3)], (0.0, 0.2), tilted)
             .add_mesh("torus", m, tilted))
    for ob in scene.obstacles:
        for samples, seed in ((64, 0), (7, 3)):
            got = Surface(ob.name, samples=samples, seed=seed).build(scene)
            want = mesh_target(ob.mesh(), samples=samples, seed=seed, name=ob.name)
            for a, b in ((got.points, want.points), (got.normals, want.normals), (got.weights, want.weights)):
                assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("cone", [(math.radians(15), math.radians(35)), (0.6, 0.3)], ids=["ramp", "hard"])
def test_field_weights_at_the_cone_edge_are_the_numpy_weights(cone):
    # The compiled weights skip the arc cosine well outside the cone: at and around its edge
    # (cosines within 1e-6 of cos(maximum)) they stay the numpy weight, within 1e-12.
    edge = math.cos(cone[1])
    c = edge + np.concatenate([np.linspace(-1e-6, 1e-6, 401), [-1e-9, -1.000001e-9, -0.999999e-9, 0.0]])
    c = np.concatenate([c, np.nextafter(edge, -2.0) - np.arange(200) * 2.0 ** -52, [-1.0, 1.0]])[None]
    field = vf.field_weights(c, np.empty((0, 0)), np.zeros_like(c), np.ones_like(c), False, 0.0, *cone)
    want = vf.eye_rotation_weight(np.arccos(np.clip(c, -1.0, 1.0)), optimum=cone[0], maximum=cone[1])
    np.testing.assert_allclose(field, want, rtol=0.0, atol=1e-12)
    assert (field == 0.0).any() and (field > 0.0).any()
