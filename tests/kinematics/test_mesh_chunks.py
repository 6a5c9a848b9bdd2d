"""The chunked mesh distance of the collision screening against a plain pass over every triangle."""

from __future__ import annotations

import numpy as np
import trimesh

from kinematics.scene.collision_kernels import (
    MESH_CHUNK,
    _point_triangle_plane,
    _segment_crosses_triangle,
    _segment_mesh,
    _segment_segment,
    mesh_chunks,
)


def test_chunked_mesh_distance_classes_as_the_exact_nearest_triangle():
    tri = np.ascontiguousarray(trimesh.creation.torus(0.12, 0.025).triangles)
    ordered, chunks = mesh_chunks(tri)
    assert sorted(map(tuple, ordered.reshape(len(tri), 9))) == sorted(map(tuple, tri.reshape(len(tri), 9)))
    assert len(chunks) > 1 and chunks[:, 7].max() <= MESH_CHUNK and chunks[:, 7].sum() == len(tri)
    for c in chunks:                      # each box holds its triangles
        T = ordered[int(c[6]):int(c[6] + c[7])]
        assert np.all(T.min(axis=(0, 1)) >= c[:3]) and np.all(T.max(axis=(0, 1)) <= c[3:6])
    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(300):
        p = rng.uniform(-0.2, 0.2, 3)
        q = p + rng.normal(0.0, 0.05, 3)
        r = rng.uniform(0.005, 0.03)
        lo, hi = np.minimum(p, q) - r, np.maximum(p, q) + r
        exact = min(_plain(p, q, t) for t in tri)          # every triangle, no culling
        for free_above, hit_below in ((1e-4, -1e-4), (0.0101, -1e-4)):
            d = _segment_mesh(p, q, lo, hi, ordered, chunks, 0, len(chunks), r, free_above, hit_below) - r
            want = "free" if exact - r > free_above else "hit" if exact - r < hit_below else "band"
            got = "free" if d > free_above else "hit" if d < hit_below else "band"
            assert got == want
            if want == "band":
                assert d == exact - r                     # FCL's pairs keep the exact distance
            seen.add(want)
    assert seen == {"free", "hit", "band"}


def _plain(p, q, t):
    a, b, c = t
    if _segment_crosses_triangle(p, q, a, b, c):
        return 0.0
    d = min(_segment_segment(p, q, a, b), _segment_segment(p, q, b, c), _segment_segment(p, q, c, a))
    return min(d, _point_triangle_plane(p, a, b, c), _point_triangle_plane(q, a, b, c))


def _halving_in_numpy(tri: np.ndarray, first: int) -> tuple[np.ndarray, np.ndarray]:
    """mesh_chunks as it was written in numpy, one leaf at a time (the compiled halving and
    chunk boxes must give its values)."""
    order, leaves = [], []
    cen = tri.mean(axis=1)
    stack = [np.arange(len(tri))]
    while stack:
        idx = stack.pop()
        if len(idx) <= MESH_CHUNK:
            leaves.append((len(order), len(idx)))
            order.extend(idx.tolist())
            continue
        c = cen[idx]
        axis = int(np.argmax(c.max(axis=0) - c.min(axis=0)))
        idx = idx[np.argsort(c[:, axis], kind="stable")]
        stack.extend([idx[len(idx) // 2:], idx[:len(idx) // 2]])
    out = np.ascontiguousarray(tri[np.array(order, dtype=np.int64)])
    chunks = np.zeros((len(leaves), 12))
    for c, (start, count) in enumerate(leaves):
        T = out[start:start + count]
        chunks[c, :3], chunks[c, 3:6] = T.min(axis=(0, 1)), T.max(axis=(0, 1))
        chunks[c, 6:8] = first + start, count
        centre = (chunks[c, :3] + chunks[c, 3:6]) / 2
        chunks[c, 8:11], chunks[c, 11] = centre, np.linalg.norm(T - centre, axis=2).max() * (1 + 1e-12)
    return out, chunks


def test_mesh_chunks_gives_the_plain_halvings_order_and_chunks():
    rng = np.random.default_rng(11)
    meshes = [np.ascontiguousarray(trimesh.creation.torus(0.12, 0.025).triangles)]
    for k in range(60):
        tri = rng.normal(size=(int(rng.integers(1, 400)), 3, 3)) * rng.uniform(0.01, 2.0) + rng.normal(size=3)
        meshes.append(np.round(tri, 1) if k % 3 == 0 else tri)        # rounded: equal centroids, equal widths
    for k, tri in enumerate(meshes):
        want, got = _halving_in_numpy(tri, k), mesh_chunks(tri, k)
        assert got[0].tobytes() == want[0].tobytes()
        # Equal values: numpy's min of a 0.0 and a -0.0 may give either, the compiled loop the
        # first; the sign of a zero bound changes no comparison the screening or the rays make.
        assert np.array_equal(got[1], want[1])
