"""Scene: primitives, prisms (ear clipping, convex pieces), meshes and mesh files, targets,
validation and pickling."""

import math
import pickle

import fcl
import numpy as np
import pytest
import trimesh

from kinematics import InputError
from kinematics.scene import Obstacle, ObstacleKind, Scene, Target
from kinematics.scene.polygon import clean_polygon


def rot_z(a, p=(0.0, 0.0, 0.0)):
    c, s = math.cos(a), math.sin(a)
    M = np.eye(4)
    M[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    M[:3, 3] = p
    return M


def rot_x(a, p=(0.0, 0.0, 0.0)):
    c, s = math.cos(a), math.sin(a)
    M = np.eye(4)
    M[:3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]
    M[:3, 3] = p
    return M


def polygon_area(P):
    x, y = P[:, 0], P[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def probe_hits(scene, point, radius=1e-3):
    """Whether a small sphere at ``point`` touches any FCL object of the scene."""
    probe = fcl.CollisionObject(fcl.Sphere(radius), fcl.Transform(np.eye(3), np.asarray(point, float)))
    return any(fcl.collide(probe, o, fcl.CollisionRequest(), fcl.CollisionResult()) for o in scene.fcl_objects())


# --------------------------------------------------------------------------- primitives
def test_primitives_geometry_aabb_and_meshes():
    s = (Scene("prims")
         .add_box("box", (0.4, 0.2, 0.1), rot_z(math.pi / 4, (1, 0, 0.5)))
         .add_sphere("ball", 0.1, (0, 1, 0))
         .add_cylinder("pipe", 0.05, 1.0, rot_x(math.pi / 2, (0, 0, 2)))
         .add_capsule("rail", 0.02, 0.5, rot_x(math.pi / 2, (2, 0, 1))))
    assert [o.name for o in s.obstacles] == ["box", "ball", "pipe", "rail"]
    assert [o.kind for o in s.obstacles] == ["box", "sphere", "cylinder", "capsule"]
    assert [o.kind for o in s.obstacles] == [ObstacleKind.BOX, ObstacleKind.SPHERE, ObstacleKind.CYLINDER,
                                             ObstacleKind.CAPSULE]
    assert all(isinstance(o, Obstacle) for o in s.obstacles)

    box = s.obstacle("box")
    assert box.geometry["size"].tolist() == [0.4, 0.2, 0.1]
    half = (0.4 + 0.2) / 2 / math.sqrt(2)               # 45 deg about z
    np.testing.assert_allclose(box.aabb, [[1 - half, -half, 0.45], [1 + half, half, 0.55]], atol=1e-12)
    np.testing.assert_allclose(s.obstacle("ball").aabb, [[-0.1, 0.9, -0.1], [0.1, 1.1, 0.1]])
    # cylinder axis along world -y after rot_x(90 deg)
    np.testing.assert_allclose(s.obstacle("pipe").aabb, [[-0.05, -0.5, 1.95], [0.05, 0.5, 2.05]], atol=1e-12)
    np.testing.assert_allclose(s.obstacle("rail").aabb, [[1.98, -0.27, 0.98], [2.02, 0.27, 1.02]], atol=1e-12)

    meshes = dict(s.meshes())
    assert set(meshes) == {"box", "ball", "pipe", "rail"}
    assert meshes["box"].volume == pytest.approx(0.4 * 0.2 * 0.1)
    assert meshes["ball"].volume == pytest.approx(4 / 3 * math.pi * 0.1 ** 3, rel=0.02)
    assert meshes["pipe"].volume == pytest.approx(math.pi * 0.05 ** 2 * 1.0, rel=0.01)
    assert meshes["rail"].volume == pytest.approx(math.pi * 0.02 ** 2 * 0.5 + 4 / 3 * math.pi * 0.02 ** 3, rel=0.02)
    for name, m in meshes.items():
        ob = s.obstacle(name)
        # the tessellation lies inside the exact AABB and fills it up to the tessellation error
        assert np.all(m.bounds[0] >= ob.aabb[0] - 1e-9) and np.all(m.bounds[1] <= ob.aabb[1] + 1e-9)
        np.testing.assert_allclose(m.bounds, ob.aabb, atol=2e-3)
    np.testing.assert_allclose(s.bounds, [[-0.1, -0.5, -0.1], [2.02, 1.1, 2.05]], atol=1e-12)


def test_fcl_objects_are_in_world_pose():
    s = (Scene().add_box("b", (0.2, 0.2, 0.2), rot_z(0.3, (1, 0, 0)))
         .add_cylinder("c", 0.1, 1.0, rot_x(math.pi / 2, (0, 2, 0))))
    assert probe_hits(s, (1.0, 0, 0.09)) and not probe_hits(s, (1.0, 0, 0.2))
    assert probe_hits(s, (0, 2.45, 0)) and not probe_hits(s, (0, 2.0, 0.2))    # axis along y now
    assert s.fcl_objects() is not s.fcl_objects()                                  # a fresh list...
    assert s.fcl_objects()[0] is s.fcl_objects()[0]                                # ...of cached objects
    s.add_sphere("late", 0.1, (5, 5, 5))                                           # invalidates the cache
    assert len(s.fcl_objects()) == 3 and probe_hits(s, (5, 5, 5))


def test_obstacle_kind_is_a_string_enum():
    s = (Scene().add_box("b", (1, 1, 1)).add_prism("p", [(0, 0), (1, 0), (0, 1)])
         .add_mesh("m", trimesh.creation.box((1, 1, 1))))
    kinds = [o.kind for o in s.obstacles]
    assert kinds == [ObstacleKind.BOX, ObstacleKind.PRISM, ObstacleKind.MESH]
    assert all(isinstance(k, ObstacleKind) and isinstance(k, str) for k in kinds)
    # existing code compares with, prints and looks up by the plain string
    assert kinds[0] == "box" and "box" == kinds[0] and kinds[0] != "sphere"
    assert str(kinds[0]) == f"{kinds[0]}" == "box" and {"box": 1}[kinds[0]] == 1
    assert ObstacleKind("mesh") is ObstacleKind.MESH
    assert [k.value for k in ObstacleKind] == ["box", "sphere", "cylinder", "capsule", "prism", "mesh"]
    again = pickle.loads(pickle.dumps(s))
    assert [o.kind for o in again.obstacles] == kinds and again.obstacle("b").kind is ObstacleKind.BOX


def test_sphere_center_or_pose():
    a = Scene().add_sphere("s", 0.5, pose=rot_z(1.0, (1, 2, 3))).obstacle("s")
    b = Scene().add_sphere("s", 0.5, center=(1, 2, 3)).obstacle("s")
    np.testing.assert_allclose(a.aabb, b.aabb)
    assert Scene().add_sphere("s", 0.5).obstacle("s").pose.tolist() == np.eye(4).tolist()
    with pytest.raises(InputError, match="either center or pose"):
        Scene().add_sphere("s", 0.5, (0, 0, 0), pose=np.eye(4))


# --------------------------------------------------------------------------- prisms
def test_convex_prism_is_one_solid_piece():
    tri = [(0.25, 0.10), (0.40, 0.05), (0.35, 0.25)]
    s = Scene().add_prism("tri", tri, z=(-0.05, 0.05))
    ob = s.obstacle("tri")
    assert ob.kind == "prism" and len(ob.geometry["pieces"]) == 1
    assert polygon_area(ob.geometry["polygon"]) > 0                                # stored counter-clockwise
    m = ob.mesh()
    assert m.is_watertight and m.volume == pytest.approx(abs(polygon_area(np.array(tri))) * 0.1)
    np.testing.assert_allclose(ob.aabb, [[0.25, 0.05, -0.05], [0.40, 0.25, 0.05]])
    centroid = np.mean(tri, axis=0)
    assert probe_hits(s, (*centroid, 0.0))                                         # a solid: the inside collides
    assert not probe_hits(s, (0.3, 0.3, 0.0))


def test_nonconvex_prism_is_split_into_convex_pieces():
    L = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
    s = Scene().add_prism("L", L[::-1], z=(0, 0.5), pose=rot_z(0.5, (1, 1, 0)))     # clockwise input
    ob = s.obstacle("L")
    P = ob.geometry["polygon"]
    assert polygon_area(P) == pytest.approx(3.0)
    pieces = ob.geometry["pieces"]
    assert len(pieces) == 2 == len(s.fcl_objects()) and s.fcl_owners == (0, 0)
    assert sum(polygon_area(P[r]) for r in pieces) == pytest.approx(3.0)
    assert ob.part_aabbs().shape == (2, 2, 3)
    m = ob.mesh()
    assert m.is_watertight and m.volume == pytest.approx(1.5)

    def world(x, y, z):
        return (rot_z(0.5, (1, 1, 0)) @ [x, y, z, 1])[:3]

    assert probe_hits(s, world(0.5, 1.5, 0.25)) and probe_hits(s, world(1.5, 0.5, 0.25))
    assert not probe_hits(s, world(1.5, 1.5, 0.25))                                 # the notch is empty


def test_ear_clipping_of_random_star_polygons():
    rng = np.random.default_rng(3)
    for _ in range(40):
        K = int(rng.integers(4, 14))
        # star-shaped about the origin (angular gaps < 180 deg), so always simple
        ang = (np.arange(K) + rng.uniform(-0.4, 0.4, K)) * 2 * np.pi / K
        rad = rng.uniform(0.2, 1.0, K)
        poly = np.c_[rad * np.cos(ang), rad * np.sin(ang)]
        ob = Scene().add_prism("p", poly, z=(0, 1)).obstacle("p")
        P, tris = ob.geometry["polygon"], ob.geometry["triangles"]
        area = polygon_area(P)
        assert len(tris) == len(P) - 2
        assert sum(polygon_area(P[t]) for t in tris) == pytest.approx(area)
        assert all(polygon_area(P[t]) > 0 for t in tris)
        assert sum(polygon_area(P[r]) for r in ob.geometry["pieces"]) == pytest.approx(area)
        for r in ob.geometry["pieces"]:                  # every piece convex
            Q = P[r]
            e = np.roll(Q, -1, axis=0) - Q
            assert np.all(e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1) >= -1e-12)
        assert ob.mesh().is_watertight and ob.mesh().volume == pytest.approx(area)


def test_polygon_cleaning():
    sq = [(0, 0), (1, 0), (1, 0.5), (1, 1), (0, 1), (0, 1), (0, 0)]   # collinear, repeated, closed
    P = clean_polygon("p", sq)
    assert len(P) == 4 and polygon_area(P) == pytest.approx(1.0)
    for bad, msg in [([(0, 0), (1, 1)], "at least 3"),
                     ([(0, 0), (1, 1), (2, 2)], "collinear"),
                     ([(0, 0), (1, 0), (0, 1), (1, 1)], "intersect"),                     # bow tie
                     ([(0, 0), (1, 0), (1, 1), (0, 1), (0, 2), (0, 1.5)], "doubles back|intersect"),
                     ([(0, 0), (1, 0), (np.nan, 1)], "finite"),
                     ([(0, 0, 0), (1, 0, 0), (0, 1, 0)], "shape")]:
        with pytest.raises(InputError, match=msg):
            Scene().add_prism("p", bad)
    with pytest.raises(InputError, match="z0 < z1"):
        Scene().add_prism("p", [(0, 0), (1, 0), (0, 1)], z=(1, 1))


# --------------------------------------------------------------------------- meshes
def test_add_mesh_from_trimesh_arrays_and_scene():
    box = trimesh.creation.box((1, 2, 3))
    s = Scene().add_mesh("m", box, rot_z(0.0, (10, 0, 0))).add_mesh("arr", (box.vertices, box.faces))
    np.testing.assert_allclose(s.obstacle("m").aabb, [[9.5, -1, -1.5], [10.5, 1, 1.5]])
    assert s.obstacle("arr").geometry["faces"].dtype == np.int64
    assert dict(s.meshes())["m"].volume == pytest.approx(6.0)
    sc = trimesh.Scene([box, trimesh.creation.box((1, 1, 1), transform=rot_z(0, (5, 0, 0)))])
    s.add_mesh("scene", sc)
    assert s.obstacle("scene").mesh().volume == pytest.approx(7.0)
    assert probe_hits(s, (10.5, 0, 0)) and not probe_hits(s, (10.0, 0, 0))        # a surface: hollow inside


@pytest.mark.parametrize("bad, msg", [
    ((np.zeros((0, 3)), np.zeros((0, 3), int)), "non-empty"),
    ((np.eye(3), np.zeros((0, 3), int)), "empty mesh"),
    ((np.eye(3), [[0, 1, 5]]), "0..2"),
    ((np.eye(3), [[0, 1.5, 2]]), "integer"),
    ((np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]]), [[0, 1, 2]]), "degenerate"),
    ((np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]), [[0, 1, 2]]), "finite"),
    ("a string", "expected a trimesh"),
])
def test_bad_meshes(bad, msg):
    with pytest.raises(InputError, match=msg):
        Scene().add_mesh("m", bad)


@pytest.mark.parametrize("ext", ["stl", "obj", "ply", "off", "glb"])
def test_mesh_files_round_trip(tmp_path, ext):
    mesh = trimesh.creation.annulus(r_min=0.1, r_max=0.3, height=0.2)
    path = tmp_path / f"part.{ext}"
    mesh.export(path)
    pose = rot_z(0.7, (1, 2, 3))
    s = Scene().add_mesh_file("part", path, pose=pose)
    ob = s.obstacle("part")
    assert ob.kind == "mesh"
    local = trimesh.Trimesh(ob.geometry["vertices"], ob.geometry["faces"])
    assert local.volume == pytest.approx(mesh.volume, rel=1e-6)
    np.testing.assert_allclose(local.bounds, mesh.bounds, atol=1e-6)
    np.testing.assert_allclose(ob.mesh().bounds, mesh.copy().apply_transform(pose).bounds, atol=1e-6)
    path.unlink()                                                # the scene no longer needs the file
    again = pickle.loads(pickle.dumps(s))
    np.testing.assert_array_equal(again.obstacle("part").geometry["vertices"], ob.geometry["vertices"])
    scaled = Scene().add_mesh_file("mm", _write(tmp_path, mesh, f"mm.{ext}", 1000.0), scale=0.001)
    assert scaled.obstacle("mm").mesh().volume == pytest.approx(mesh.volume, rel=1e-6)


def _write(tmp_path, mesh, name, factor):
    path = tmp_path / name
    mesh.copy().apply_scale(factor).export(path)
    return path


def test_glb_scene_is_concatenated(tmp_path):
    sc = trimesh.Scene()
    sc.add_geometry(trimesh.creation.box((1, 1, 1)), node_name="a")
    sc.add_geometry(trimesh.creation.box((1, 1, 1)), node_name="b", transform=rot_z(0, (3, 0, 0)))
    path = tmp_path / "two.glb"
    sc.export(path)
    ob = Scene().add_mesh_file("two", str(path)).obstacle("two")
    assert ob.mesh().volume == pytest.approx(2.0)
    np.testing.assert_allclose(ob.aabb, [[-0.5, -0.5, -0.5], [3.5, 0.5, 0.5]], atol=1e-6)


@pytest.mark.parametrize("name, content, msg", [
    ("empty.stl", b"", "empty"),
    ("empty.obj", b"", "empty"),
    ("garbage.stl", b"\x00" * 50 + b"garbage" * 10, "no triangles|could not read"),
    ("garbage.glb", b"glTF" + b"\x01" * 40, "could not read"),
    ("broken.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n", "could not read"),
    ("broken.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "could not read|0..2"),
    ("points.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no triangles"),
    ("part.xyz123", b"solid", "unknown mesh format"),
])
def test_bad_mesh_files_name_the_file(tmp_path, name, content, msg):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(InputError, match=msg) as info:
        Scene().add_mesh_file("m", path)
    assert name in str(info.value)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(InputError, match="no such file") as info:
        Scene().add_mesh_file("m", tmp_path / "nothere.stl")
    assert "nothere.stl" in str(info.value)
    with pytest.raises(InputError, match="not a regular file"):
        Scene().add_mesh_file("m", tmp_path)
    with pytest.raises(InputError, match="scale"):
        Scene().add_mesh_file("m", tmp_path / "x.stl", scale=-1.0)


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize("call, msg", [
    (lambda s: s.add_box("b", (1, -1, 1)), r"b\.size.*> 0"),
    (lambda s: s.add_box("b", (1, 0, 1)), r"b\.size.*> 0"),
    (lambda s: s.add_box("b", (1, np.nan, 1)), r"b\.size.*finite"),
    (lambda s: s.add_box("b", (1, 1)), r"b\.size.*shape"),
    (lambda s: s.add_sphere("s", -0.1), r"s\.radius.*> 0"),
    (lambda s: s.add_sphere("s", float("nan")), r"s\.radius.*finite"),
    (lambda s: s.add_sphere("s", 0.1, (0, 0)), r"s\.center.*shape"),
    (lambda s: s.add_cylinder("c", 0.1, 0.0), r"c\.height.*> 0"),
    (lambda s: s.add_cylinder("c", "wide", 1.0), r"c\.radius.*number"),
    (lambda s: s.add_capsule("k", 0.1, -1.0), r"k\.length.*> 0"),
    (lambda s: s.add_capsule("k", math.inf, 1.0), r"k\.radius.*finite"),
    (lambda s: s.add_box("", (1, 1, 1)), "non-empty string"),
    (lambda s: s.add_box(3, (1, 1, 1)), "non-empty string"),
])
def test_bad_sizes_and_names(call, msg):
    with pytest.raises(InputError, match=msg):
        call(Scene())


@pytest.mark.parametrize("pose, msg", [
    (np.diag([1.0, 1.0, -1.0, 1.0]), "rigid"),                  # a reflection
    (np.diag([2.0, 1.0, 1.0, 1.0]), "rigid"),                   # a scaling
    (np.vstack([np.eye(4)[:3], [0, 0, 1, 1]]), "rigid"),        # bad last row
    (np.eye(3), "shape"),
    (np.full((4, 4), np.nan), "finite"),
    ("identity", "numbers"),
])
def test_bad_poses(pose, msg):
    for call in (lambda s: s.add_box("b", (1, 1, 1), pose), lambda s: s.add_cylinder("b", 1, 1, pose),
                 lambda s: s.add_capsule("b", 1, 1, pose), lambda s: s.add_sphere("b", 1, pose=pose),
                 lambda s: s.add_prism("b", [(0, 0), (1, 0), (0, 1)], pose=pose),
                 lambda s: s.add_mesh("b", trimesh.creation.box(), pose)):
        with pytest.raises(InputError, match=msg) as info:
            call(Scene())
        assert "b.pose" in str(info.value)


def test_duplicate_names_and_separate_namespaces():
    s = Scene().add_box("table", (1, 1, 1))
    for call in (lambda: s.add_sphere("table", 1.0), lambda: s.add_mesh("table", trimesh.creation.box())):
        with pytest.raises(InputError, match="unique.*table"):
            call()
    s.add_target("table", (0, 0, 1))                              # targets have their own names
    with pytest.raises(InputError, match="unique"):
        s.add_target("table", (0, 0, 2))
    assert len(s.obstacles) == 1 and list(s.targets) == ["table"]
    with pytest.raises(InputError, match="allowed: table"):
        s.obstacle("chair")


# --------------------------------------------------------------------------- targets
def test_targets():
    R = rot_z(0.3)[:3, :3]
    s = (Scene().add_target("point", (1, 2, 3)).add_target("framed", (0, 0, 1), R)
         .add_target("pose4", (0, 0, 1), rot_z(0.3)).add_target("from_pose", rot_z(0.3, (4, 5, 6)))
         .add_target("same_t", (4, 5, 6), rot_z(0.3, (4, 5, 6))))
    p = s.target("point")
    assert isinstance(p, Target) and p.position.tolist() == [1, 2, 3] and p.rotation is None
    for name in ("framed", "pose4", "from_pose", "same_t"):
        np.testing.assert_allclose(s.target(name).rotation, R)
    np.testing.assert_allclose(s.target("from_pose").pose, rot_z(0.3, (4, 5, 6)))
    assert list(s.targets) == ["point", "framed", "pose4", "from_pose", "same_t"]
    with pytest.raises(TypeError):
        s.targets["new"] = p                                   # read-only mapping
    with pytest.raises(AttributeError):
        p.name = "other"                                       # frozen
    with pytest.raises(ValueError):
        p.position[0] = 5.0                                    # read-only array
    with pytest.raises(InputError, match="allowed: point, framed") as info:
        s.target("filter")
    assert "filter" in str(info.value)
    with pytest.raises(InputError, match="no targets"):
        Scene().target("x")


@pytest.mark.parametrize("position, rotation, msg", [
    ((1, 2), None, "expected \\(3,\\)"),
    ((1, 2, np.nan), None, "finite"),
    ((1, 2, 3), np.eye(3) * 2, "rotation"),
    ((1, 2, 3), np.diag([1, 1, -1.0]), "rotation"),
    ((1, 2, 3), rot_z(0.1, (9, 9, 9)), "zero translation"),
    ((1, 2, 3), np.eye(2), "expected \\(3, 3\\)"),
    (rot_z(0.1, (1, 2, 3)), np.eye(3), "no rotation"),
])
def test_bad_targets(position, rotation, msg):
    with pytest.raises(InputError, match=msg):
        Scene().add_target("t", position, rotation)


def test_bounds_of_an_empty_scene_is_an_error():
    with pytest.raises(InputError, match="no obstacles"):
        _ = Scene("empty").bounds
    assert Scene().meshes() == [] and Scene().fcl_objects() == []


# --------------------------------------------------------------------------- pickling
def test_scene_pickles_before_and_after_fcl_objects(tmp_path):
    path = tmp_path / "m.stl"
    trimesh.creation.icosphere(radius=0.1).export(path)
    s = (Scene("bay").add_box("b", (1, 1, 1), rot_z(0.2, (2, 0, 0))).add_sphere("s", 0.1, (0, 2, 0))
         .add_cylinder("c", 0.1, 1.0).add_capsule("k", 0.05, 0.3, rot_x(1.0, (0, -2, 0)))
         .add_prism("L", [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], z=(3, 4))
         .add_mesh_file("m", path, pose=rot_z(0.0, (5, 5, 5)))
         .add_target("t", (1, 1, 1), np.eye(3)))
    fresh = pickle.loads(pickle.dumps(s))
    objs = s.fcl_objects()
    assert len(objs) == 7 and s.fcl_owners == (0, 1, 2, 3, 4, 4, 5)
    used = pickle.loads(pickle.dumps(s))
    for again in (fresh, used):
        assert again.name == "bay" and [o.name for o in again.obstacles] == [o.name for o in s.obstacles]
        for a, b in zip(again.obstacles, s.obstacles, strict=True):
            assert a.kind == b.kind
            np.testing.assert_array_equal(a.pose, b.pose)
            np.testing.assert_array_equal(a.aabb, b.aabb)
        assert again.target("t").position.tolist() == [1, 1, 1]
        np.testing.assert_array_equal(again.bounds, s.bounds)
        assert len(again.fcl_objects()) == 7                       # rebuilt in this "process"
        assert probe_hits(again, (5.1, 5, 5)) and probe_hits(again, (0.5, 1.5, 3.5))
        assert not probe_hits(again, (1.5, 1.5, 3.5))


def test_a_mesh_placed_twice_answers_fcl_as_a_fresh_bvh_would():
    # The BVH is built once per mesh content and shared (kinematics.scene.scene._mesh_bvh): the
    # second design's copy must measure every distance with the bits of its own fresh BVH.
    m = trimesh.creation.torus(0.12, 0.025)
    V, F = np.array(m.vertices), np.array(m.faces)
    poses = [np.eye(4), np.eye(4)]
    poses[1][:3, 3] = (0.3, -0.1, 0.9)
    rng = np.random.default_rng(4)
    probes = rng.uniform(-0.3, 1.2, (40, 3))
    for pose in poses:
        shared = Scene().add_mesh("m", (V, F), pose).fcl_objects()[0]
        fresh_bvh = fcl.BVHModel()
        fresh_bvh.beginModel(len(F), len(V))
        fresh_bvh.addSubModel(V, F)
        fresh_bvh.endModel()
        fresh = fcl.CollisionObject(fresh_bvh, fcl.Transform(pose[:3, :3], pose[:3, 3]))
        for p in probes:
            ball = fcl.CollisionObject(fcl.Sphere(0.05), fcl.Transform(p))
            d = [fcl.distance(o, ball, fcl.DistanceRequest(), fcl.DistanceResult()) for o in (shared, fresh)]
            hit = [fcl.collide(o, ball, fcl.CollisionRequest(), fcl.CollisionResult()) for o in (shared, fresh)]
            assert d[0] == d[1] and hit[0] == hit[1]


def test_a_primitive_tessellation_is_the_callers_own_copy():
    s = Scene().add_cylinder("c", 0.05, 0.2).add_cylinder("d", 0.05, 0.2)
    V, F = s.obstacle("c").local_mesh_data()
    V0 = V.copy()
    V[:] = 0.0                                  # the caller's to change: the next one is untouched
    V2, F2 = s.obstacle("d").local_mesh_data()
    assert V2.tobytes() == V0.tobytes() and F2.tobytes() == F.tobytes()
    m = trimesh.creation.cylinder(radius=0.05, height=0.2, sections=48)
    assert V2.tobytes() == np.array(m.vertices).tobytes()        # the tessellation trimesh gives
