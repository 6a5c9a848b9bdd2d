"""The compiled scene pass of ``ergo.raycast.ray_hits`` against its plain numpy form, obstacle
by obstacle (``reference_ray_hits``): the same hits and misses and the same distances on rays
of every kind (random, axis-aligned, from inside a box) against every kind of obstacle; bit for
bit on boxes and meshes, within 1e-12 m on turned spheres, cylinders and capsules (numpy's
matrix product turning the rays into their frame may fuse its multiply-adds)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from ergo.raycast import ray_hits, reference_ray_hits
from kinematics.errors import InputError
from kinematics.scene import Scene


def _turned(rng: np.random.Generator, centre) -> np.ndarray:
    q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    M = np.eye(4)
    M[:3, :3] = q * np.sign(np.linalg.det(q))
    M[:3, 3] = centre
    return M


def _scene(rng: np.random.Generator) -> Scene:
    s = Scene("every kind")
    s.add_box("box", (0.4, 0.2, 0.3), _turned(rng, (1.0, 0.2, 0.1)))
    s.add_box("straight box", (0.3, 0.3, 0.3))                       # around the origin: rays start inside
    s.add_sphere("sphere", 0.15, (0.8, -0.5, 0.3))
    s.add_cylinder("cylinder", 0.1, 0.5, _turned(rng, (0.6, 0.6, -0.2)))
    s.add_capsule("capsule", 0.08, 0.4, _turned(rng, (-0.7, 0.3, 0.4)))
    s.add_prism("prism", [(0, 0), (0.3, 0), (0.3, 0.2), (0.1, 0.1), (0, 0.3)], (-0.1, 0.1),
                _turned(rng, (-0.5, -0.6, 0.0)))
    s.add_mesh("mesh", trimesh.creation.icosphere(subdivisions=2, radius=0.2), _turned(rng, (0.0, 0.9, 0.6)))
    s.add_mesh("torus", trimesh.creation.torus(0.25, 0.05), _turned(rng, (-0.2, -0.2, 1.0)))
    return s


def _same(ours: np.ndarray, ref: np.ndarray, exact: bool) -> None:
    np.testing.assert_array_equal(np.isinf(ours), np.isinf(ref))
    if exact:
        np.testing.assert_array_equal(ours, ref)
    else:
        np.testing.assert_allclose(ours, ref, rtol=0.0, atol=1e-12)


def _rays(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    o = rng.uniform(-1.2, 1.2, (n, 3))
    d = rng.normal(size=(n, 3))
    k = n // 4                                   # rays along the axes: the slabs' 0 x inf
    d[:k] = np.eye(3)[rng.integers(0, 3, k)] * rng.choice([-1.0, 1.0], (k, 1))
    o[k:2 * k] = rng.uniform(-0.1, 0.1, (k, 3))  # inside the straight box
    return o, d


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_compiled_pass_is_the_numpy_one(seed):
    rng = np.random.default_rng(seed)
    scene = _scene(rng)
    o, d = _rays(rng, 4000)
    ours, ref = ray_hits(scene, o, d), reference_ray_hits(scene, o, d)
    assert np.isfinite(ours).mean() > 0.2 and np.isinf(ours).mean() > 0.05      # hits and misses
    _same(ours, ref, exact=False)
    for ob in scene.obstacles:                   # every kind alone, so none hides behind another
        alone = Scene(ob.name)
        alone._obstacles[ob.name] = ob
        t = ray_hits(alone, o, d)
        assert np.isfinite(t).sum() > 20, ob.name
        _same(t, reference_ray_hits(alone, o, d), exact=False)     # kernel vs reference: 1e-12 m
    limit = rng.uniform(0.0, 2.0, len(o))        # a mesh beyond what a ray looks at is skipped
    _same(ray_hits(scene, o, d, max_distance=limit), reference_ray_hits(scene, o, d, max_distance=limit),
          exact=False)


def test_an_empty_scene_hides_nothing_and_bad_rays_are_refused():
    o, d = np.zeros((2, 3)), np.array([[1.0, 0, 0], [0, 0, 1.0]])
    assert np.all(np.isinf(ray_hits(Scene(), o, d)))
    with pytest.raises(InputError, match="directions"):
        ray_hits(_scene(np.random.default_rng(0)), o, np.zeros((2, 3)))


def test_an_obstacle_added_after_a_cast_is_met():
    """The pack of a scene's obstacles is kept between casts, not past a change of the scene."""
    s = Scene("growing").add_box("far", (0.1, 1.0, 1.0), np.array([[1, 0, 0, 2.0], [0, 1, 0, 0], [0, 0, 1, 0],
                                                                    [0, 0, 0, 1.0]]))
    o, d = np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]])
    assert ray_hits(s, o, d)[0] == pytest.approx(1.95)
    s.add_sphere("near", 0.1, (1.0, 0.0, 0.0))
    assert ray_hits(s, o, d)[0] == pytest.approx(0.9)


def test_a_ray_from_inside_a_meshs_box_meets_the_triangle_before_its_target():
    # one mesh of two plates, at x = 0 and x = 1.5, and a speck at x = 3 (its box spans x 0..3);
    # a ray from x = 1, inside the box, toward +x meets a plate at 0.5 m, before its target at
    # 1 m, though it leaves the box only at 2 m: the cull must not skip the mesh
    plate = trimesh.creation.box((0.01, 2.0, 2.0))
    two = trimesh.util.concatenate([plate.copy().apply_translation((0.0, 0, 0)),
                                    plate.copy().apply_translation((1.5, 0, 0)),
                                    trimesh.creation.box((0.01, 0.01, 0.01)).apply_translation((3.0, 0, 0))])
    scene = Scene("plates").add_mesh("plates", two)
    o, d = np.array([[1.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])
    for cast in (ray_hits, reference_ray_hits):
        assert cast(scene, o, d, max_distance=[1.0])[0] == pytest.approx(0.495)
        assert cast(scene, o, -d, max_distance=[1.0])[0] == pytest.approx(0.995)


@pytest.mark.parametrize("spread", [0.05, 0.4, 3.0])
def test_runs_of_rays_from_one_eye_meet_what_the_numpy_pass_meets(spread):
    """Rays from one origin in a row (an eye to an object's samples) leave out the obstacles
    outside their cone: narrow and wide runs, from eyes outside and inside obstacles, meet the
    same obstacles at the same distances as the numpy pass, and as each ray cast alone."""
    rng = np.random.default_rng(9)
    scene = _scene(rng)
    eyes = [np.array([1.5, -1.2, 0.8]), np.array([-1.4, 1.3, -0.6]), np.zeros(3)]  # the last in a box
    for eye, aim in zip(eyes, [(0.8, -0.5, 0.3), (-0.7, 0.3, 0.4), (1.0, 0.2, 0.1)], strict=True):
        d = (np.asarray(aim) - eye) + rng.normal(0.0, spread, (400, 3))
        o = np.broadcast_to(eye, d.shape).copy()
        ours = ray_hits(scene, o, d)
        _same(ours, reference_ray_hits(scene, o, d), exact=False)
        _same(ours, np.array([ray_hits(scene, o[i:i + 1], d[i:i + 1])[0] for i in range(len(o))]), exact=True)
        assert np.isfinite(ours).sum() > 10


@pytest.mark.parametrize("seed", [0, 1])
def test_an_occlusion_query_gives_every_rays_verdict_and_a_hit_below_its_limit(seed):
    """any_below: a ray leaves its obstacles at its first hit closer than its limit, so it may
    report that hit rather than the nearest; whether something lies before the limit is the
    full pass's verdict, ray by ray, from scattered rays and from runs of one eye alike."""
    rng = np.random.default_rng(seed)
    scene = _scene(rng)
    o, d = _rays(rng, 4000)
    eye = np.array([1.5, -1.2, 0.8])
    o = np.vstack([o, np.broadcast_to(eye, (400, 3))])
    d = np.vstack([d, (np.array([-0.2, 0.5, 0.4]) - eye) + rng.normal(0.0, 0.6, (400, 3))])
    limit = rng.uniform(0.0, 3.0, len(o))
    full = ray_hits(scene, o, d, max_distance=limit)
    quick = ray_hits(scene, o, d, max_distance=limit, any_below=True)
    np.testing.assert_array_equal(quick < limit, full < limit)
    hidden = full < limit
    assert 0.1 < hidden.mean() < 0.9                      # both verdicts occur
    assert np.all(quick[hidden] >= full[hidden]) and np.any(quick[hidden] > full[hidden])  # it stopped early
    ref = reference_ray_hits(scene, o, d, max_distance=limit, any_below=True)   # the nearest: a valid answer
    np.testing.assert_array_equal(ref < limit, full < limit)
