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
