"""The chunked mesh distance of the collision screening against the triangle-by-triangle pass."""

from __future__ import annotations

import numpy as np
import trimesh

from kinematics.scene.collision_kernels import MESH_CHUNK, _segment_mesh, mesh_chunks


def test_chunked_mesh_distance_equals_one_pass_over_every_triangle():
    tri = np.ascontiguousarray(trimesh.creation.torus(0.12, 0.025).triangles)
    ordered, chunks = mesh_chunks(tri)
    assert sorted(map(tuple, ordered.reshape(len(tri), 9))) == sorted(map(tuple, tri.reshape(len(tri), 9)))
    assert len(chunks) > 1 and chunks[:, 7].max() <= MESH_CHUNK and chunks[:, 7].sum() == len(tri)
    for c in chunks:                      # each box holds its triangles
        T = ordered[int(c[6]):int(c[6] + c[7])]
        assert np.all(T.min(axis=(0, 1)) >= c[:3]) and np.all(T.max(axis=(0, 1)) <= c[3:6])
    whole = np.array([[*tri.min(axis=(0, 1)), *tri.max(axis=(0, 1)), 0.0, len(tri)]])   # the old pass
    rng = np.random.default_rng(3)
    finite = crossing = 0
    for _ in range(400):
        p = rng.uniform(-0.2, 0.2, 3)
        q = p + rng.normal(0.0, 0.05, 3)
        r = 0.02
        lo, hi = np.minimum(p, q) - r, np.maximum(p, q) + r
        for cutoff in (0.0, 0.01):
            a = _segment_mesh(p, q, lo, hi, ordered, chunks, 0, len(chunks), cutoff)
            b = _segment_mesh(p, q, lo, hi, tri, whole, 0, 1, cutoff)
            assert a == b
            finite += np.isfinite(a) and a > 0
            crossing += a == 0.0
    assert finite > 20 and crossing > 5
