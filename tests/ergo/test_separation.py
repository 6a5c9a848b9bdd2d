"""The parts a held posture is held apart from (``ergo.separation``): each convex part's support
points hold the part (so a plane that separates them separates it), a mesh's surface points are
dense enough, and the pairs near a posture are the ones FCL finds near."""

import math

import fcl
import numpy as np
import trimesh

from ergo.separation import CYLINDER_SIDES, MESH_SPACING_M, near_pairs, part_supports
from kinematics.scene import CollisionChecker, Scene
from tests.moo import keyboard_study as kb


def _pose(x, y, z):
    P = np.eye(4)
    P[:3, 3] = x, y, z
    return P


def _scene():
    s = Scene("parts")
    s.add_box("box", (0.2, 0.4, 0.1), _pose(0.5, 0.0, 1.0))
    s.add_cylinder("can", 0.05, 0.3, _pose(0.5, -0.4, 1.0))
    s.add_sphere("ball", 0.07, (0.5, 0.4, 1.2))
    tube = trimesh.creation.cylinder(radius=0.03, height=1.2, sections=6)     # long thin triangles
    s.add_mesh("pipe", (np.asarray(tube.vertices), np.asarray(tube.faces)), _pose(0.6, 0.2, 0.8))
    return s


def test_convex_supports_hold_their_part():
    checker = CollisionChecker(_scene(), kb.person("M50").body)
    supports = dict(zip([checker.obstacles[i].name for i in checker.part_owner], part_supports(checker), strict=True))
    V, rho = supports["box"]
    assert rho == 0 and len(V) == 8
    assert np.allclose(np.unique(V[:, 0]), [0.4, 0.6]) and np.allclose(np.unique(V[:, 2]), [0.95, 1.05])
    V, rho = supports["ball"]
    assert rho == 0.07 and np.allclose(V, [[0.5, 0.4, 1.2]])
    V, rho = supports["can"]         # the circumscribed prism: its sides' midpoints on the circle
    ring = V[:CYLINDER_SIDES, :2] - [0.5, -0.4]
    mids = (ring + np.roll(ring, -1, axis=0)) / 2
    assert np.allclose(np.linalg.norm(mids, axis=1), 0.05)
    assert np.allclose(np.linalg.norm(ring, axis=1), 0.05 / math.cos(math.pi / CYLINDER_SIDES))
    assert supports["pipe"] is None


def test_near_pairs_are_fcls_near_pairs_with_dense_mesh_points():
    m = kb.person("M50")
    checker = CollisionChecker(_scene(), m.body)
    T = m.fk(m.q_home[None])
    everything = tuple(range(len(m.body.shapes)))
    far = near_pairs(checker, T, everything, 0.01)
    assert far.items == ()                    # the rest posture is far from every part
    pairs = near_pairs(checker, T, everything, 10.0)
    assert len(pairs.items) == len(everything) * len(checker.part_owner)
    assert list(pairs.gaps) == sorted(pairs.gaps) and all(g > 0 for g in pairs.gaps)
    pipe = [o for o, i in enumerate(checker.part_owner) if checker.obstacles[i].name == "pipe"][0]
    for _, o, n, _, V, rho in pairs.items:
        assert abs(np.linalg.norm(n) - 1) < 1e-12
        if o == pipe:                          # surface points, not the 14 vertices only
            assert len(V) == 16 and rho == 0.0
            spacing = np.linalg.norm(V[:, None] - V[None], axis=-1) + np.eye(len(V))
            assert spacing.min(axis=1).max() <= MESH_SPACING_M * 1.5 + 1e-9


def test_parts_round_a_target_are_paired_with_the_shapes_that_will_be_there():
    # the hand's shapes at the rest posture are far from the box; a reach target 3 cm over its
    # top pairs them with it (and with every part within range of the point) before any answer
    # goes there, at the point's distance; the shapes not named get no pair from the target
    m = kb.person("M50")
    checker = CollisionChecker(_scene(), m.body)
    T = m.fk(m.q_home[None])
    names = [s.name for s in m.body.shapes]
    hand = (names.index("right_hand_radial"), names.index("right_hand_ulnar"))
    target = np.array([0.5, 0.0, 1.08])            # the box's top is at z 1.05
    assert near_pairs(checker, T, hand, 0.15).items == ()
    pairs = near_pairs(checker, T, hand, 0.15, targets=[(target, hand)])
    owner = {o: checker.obstacles[i].name for o, i in enumerate(checker.part_owner)}
    found = {(names[s], owner[o]): d for (s, o, *_), d in zip(pairs.items, pairs.gaps, strict=True)}
    assert set(found) == {(n, "box") for n in ("right_hand_radial", "right_hand_ulnar")}
    assert all(abs(d - 0.03) < 1e-6 for d in found.values())
    (_, _, n, mid, V, rho), *_ = pairs.items
    assert n[2] < -0.5 and len(V) == 8 and rho == 0.0      # the plane's guess: the box is below
    everything = near_pairs(checker, T, hand, 10.0, targets=[(target, hand)])
    assert {owner[o] for _, o, *_ in everything.items} == set(owner.values())


def test_the_box_screen_drops_no_pair_fcl_finds_near():
    # near_pairs asks FCL only for the parts whose AABB is within range of the shape's: the AABB
    # gap is a lower bound of the distance, so the pairs are FCL's own over every part
    m = kb.person("M50")
    checker = CollisionChecker(_scene(), m.body)
    everything = tuple(range(len(m.body.shapes)))
    rng = np.random.default_rng(4)
    Q = np.repeat(m.q_home[None], 6, axis=0)
    arm = list(m.joints(["right_arm", "left_arm"]))
    Q[:, arm] = rng.uniform(m.tree.qlim[arm, 0], m.tree.qlim[arm, 1], (6, len(arm)))
    for within in (0.05, 0.3):
        for T in m.fk(Q):
            got = near_pairs(checker, T[None], everything, within)
            brute = {(s, o): max(0.0, fcl.distance(checker.posed_shape(T, s), part, fcl.DistanceRequest(),
                                                   fcl.DistanceResult()))
                     for s in everything for o, part in enumerate(checker.fcl_parts())}
            near = {k for k, d in brute.items() if d < within}
            assert got.pairs == near
            assert all(abs(brute[s, o] - d) < 1e-12 for (s, o, *_), d in zip(got.items, got.gaps, strict=True))
