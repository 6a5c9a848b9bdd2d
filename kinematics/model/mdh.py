"""Batched forward kinematics of trees in modified Denavit-Hartenberg form.

Convention (Khalil & Kleinfinger 1986, "A new geometric notation for open and closed-loop
robots", IEEE ICRA): the frame of joint j relative to the frame of its parent a(j) is

    T = Rz(gamma) Tz(b) Rx(alpha) Tx(a) Rz(theta) Tz(d)

with the joint variable added to ``theta`` (revolute) or ``d`` (prismatic). ``gamma = b = 0``
gives Craig's modified DH for serial chains. Joint j moves about (or along) the z axis of its
own frame, through its own origin.

The hot path loops over joints (the short axis) and vectorises over configurations.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kinematics.errors import check_choice, check_finite_array, check_finite_number, fail, frozen_array, is_int
from kinematics.frozen import DerivedCache
from kinematics.model.fk_kernels import TreeArrays, fk_batch, fk_candidates


class JointKind(str, enum.Enum):
    """How a joint moves: q turns it about (revolute) or slides it along (prismatic) its z axis.

    A str, so ``joint.kind == "prismatic"`` and ``MDHJoint(kind="revolute")`` keep working.
    """

    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"


KINDS = tuple(k.value for k in JointKind)


@dataclass(frozen=True, kw_only=True)
class MDHJoint:
    """One joint of a kinematic tree in modified DH form.

    Parameters
    ----------
    alpha, a, theta, d, gamma, b : float
        The six Khalil-Kleinfinger parameters [rad, m]; ``theta`` and ``d`` are the values at
        q = 0 (offsets).
    kind : JointKind or {"revolute", "prismatic"}
        Whether q is added to ``theta`` [rad] or to ``d`` [m]; stored as a JointKind.
    qlim : (float, float)
        Lower and upper joint limits [rad or m], finite, low <= high.
    parent : int or None
        Index of the parent joint; -1 for the base; None for the previous joint in the list.
    name : str
        A name, unique within a tree.
    """

    alpha: float
    a: float
    theta: float
    d: float
    gamma: float = 0.0
    b: float = 0.0
    kind: JointKind = JointKind.REVOLUTE
    qlim: tuple[float, float] = (-math.pi, math.pi)
    parent: int | None = None
    name: str = ""

    def __post_init__(self) -> None:
        label = f"joint {self.name!r}" if self.name else "joint"
        for key in ("alpha", "a", "theta", "d", "gamma", "b"):
            object.__setattr__(self, key, check_finite_number(f"{label}.{key}", getattr(self, key)))
        object.__setattr__(self, "kind", JointKind(check_choice(f"{label}.kind", self.kind, KINDS)))
        try:
            lo, hi = self.qlim
        except (TypeError, ValueError):
            raise fail(f"{label}.qlim", self.qlim, "expected a pair (low, high)") from None
        lo = check_finite_number(f"{label}.qlim[0]", lo)
        hi = check_finite_number(f"{label}.qlim[1]", hi)
        if lo > hi:
            raise fail(f"{label}.qlim", self.qlim, "low must be <= high")
        object.__setattr__(self, "qlim", (lo, hi))
        if self.parent is not None and (not is_int(self.parent) or self.parent < -1):
            raise fail(f"{label}.parent", self.parent,
                       "expected a joint index, -1 for the base, or None for the previous joint")

    @classmethod
    def from_transform(cls, M: np.ndarray, **fields: Any) -> MDHJoint:
        """The joint whose frame, at q = 0, sits at the rigid transform ``M`` from its parent.

        Any rigid transform can be written ``Rz(gamma) Tz(b) Rx(alpha) Tx(a) Rz(theta) Tz(d)``;
        this solves for the six parameters (ZXZ Euler angles for the rotation, then a 3x3
        linear solve for b, a, d). Degenerate cases (joint axis parallel to the parent's z)
        put the offset in ``gamma``/``a`` and ``b``, with ``d = 0``.

        Parameters
        ----------
        M : (4, 4) float
            Homogeneous transform from the parent frame to this joint's frame at q = 0 [m].
        **fields
            ``kind``, ``qlim``, ``parent``, ``name`` as for the constructor.
        """
        M = _check_transform("M", M)
        extra = set(fields) - {"kind", "qlim", "parent", "name"}
        if extra:
            raise fail("from_transform field", sorted(extra)[0],
                       "allowed: 'kind', 'qlim', 'parent', 'name' (the six parameters come from M)")
        R, p = M[:3, :3], M[:3, 3]
        candidates = [_parallel_params(R, p)] if math.hypot(R[0, 2], R[1, 2]) < 1e-6 else []
        if math.hypot(R[0, 2], R[1, 2]) > 1e-15:
            candidates.append(_general_params(R, p))
        # Nearly parallel axes push b and d towards infinity: keep whichever form rebuilds M best.
        best, error = None, math.inf
        for params in candidates:
            e = np.abs(_mdh_matrix(*params) - M).max()
            if e < error:
                best, error = params, e
        if error > 1e-9:
            raise fail("M", M.round(6).tolist(),
                       "its z axis is within ~1e-6 rad of its parent's without being parallel, which "
                       "the MDH form cannot represent to 1e-9; make the axes exactly parallel or tilt them more")
        gamma, b, alpha, a, theta, d = best
        return cls(alpha=alpha, a=a, theta=theta, d=d, gamma=gamma, b=b, **fields)

    def constant_transform(self) -> np.ndarray:
        """``Rz(gamma) Tz(b) Rx(alpha) Tx(a)``, the part that does not depend on q; (4, 4)."""
        cg, sg = math.cos(self.gamma), math.sin(self.gamma)
        ca, sa = math.cos(self.alpha), math.sin(self.alpha)
        return np.array([
            [cg, -sg * ca, sg * sa, self.a * cg],
            [sg, cg * ca, -cg * sa, self.a * sg],
            [0.0, sa, ca, self.b],
            [0.0, 0.0, 0.0, 1.0],
        ])


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _general_params(R: np.ndarray, p: np.ndarray) -> tuple[float, ...]:
    """(gamma, b, alpha, a, theta, d) for non-parallel z axes: ZXZ Euler angles, then b, a, d."""
    sin_alpha = math.hypot(R[0, 2], R[1, 2])
    alpha = math.atan2(sin_alpha, R[2, 2])
    gamma = math.atan2(R[0, 2], -R[1, 2])
    theta = math.atan2(R[2, 0], R[2, 1])
    u = np.array([math.cos(gamma), math.sin(gamma), 0.0])       # the common normal
    b, a, d = np.linalg.solve(np.column_stack([[0.0, 0.0, 1.0], u, R[:, 2]]), p)
    return gamma, float(b), alpha, float(a), _wrap(theta), float(d)


def _parallel_params(R: np.ndarray, p: np.ndarray) -> tuple[float, ...]:
    """(gamma, b, alpha, a, theta, d) for parallel z axes: gamma is free, so it aims the
    common normal at the offset, and d = 0."""
    gamma = math.atan2(p[1], p[0]) if math.hypot(p[0], p[1]) > 1e-15 else 0.0
    a = math.hypot(p[0], p[1])
    if R[2, 2] > 0:
        alpha, theta = 0.0, math.atan2(R[1, 0], R[0, 0]) - gamma
    else:
        alpha, theta = math.pi, math.atan2(-R[1, 0], R[0, 0]) + gamma
    return gamma, float(p[2]), alpha, a, _wrap(theta), 0.0


def _mdh_matrix(gamma, b, alpha, a, theta, d) -> np.ndarray:
    """Rz(gamma) Tz(b) Rx(alpha) Tx(a) Rz(theta) Tz(d) as one (4, 4) matrix."""
    def rz(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def rx(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def tr(x, z):
        M = np.eye(4)
        M[0, 3], M[2, 3] = x, z
        return M

    return rz(gamma) @ tr(0, b) @ rx(alpha) @ tr(a, 0) @ rz(theta) @ tr(0, d)


def _check_transform(field_name: str, M) -> np.ndarray:
    M = check_finite_array(field_name, M, (4, 4))
    R = M[:3, :3]
    if (np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or abs(np.linalg.det(R) - 1.0) > 1e-9
            or np.abs(M[3] - [0, 0, 0, 1]).max() > 0):
        raise fail(field_name, M.round(6).tolist(),
                   "expected a rigid homogeneous transform (orthonormal rotation, det 1, last row 0 0 0 1)")
    return M


@dataclass(frozen=True, eq=False)
class KinematicTree(DerivedCache):
    """A tree of MDH joints on a fixed base, with batched forward kinematics and Jacobians.

    Parameters
    ----------
    joints : sequence of MDHJoint
        In topological order: every joint's parent comes before it.
    base : (4, 4) float, optional
        World pose of the base frame; identity when omitted.

    Attributes
    ----------
    n : int
        Number of joints.
    parents : (n,) int
        Resolved parent index of each joint (-1 for the base).
    qlim : (n, 2) float
        Joint limits [rad or m].
    names : tuple of str
    arrays : TreeArrays
        The MDH constants as the compiled kernels read them (read-only, built once).
    """

    joints: tuple[MDHJoint, ...]
    base: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        joints = tuple(self.joints)
        if not joints:
            raise fail("joints", joints, "a tree needs at least one joint")
        for j, joint in enumerate(joints):
            if not isinstance(joint, MDHJoint):
                raise fail(f"joints[{j}]", joint, "expected an MDHJoint")
        object.__setattr__(self, "joints", joints)
        base = np.eye(4) if self.base is None else _check_transform("base", self.base)
        object.__setattr__(self, "base", frozen_array(base))

        parents = []
        for j, joint in enumerate(joints):
            p = j - 1 if joint.parent is None else int(joint.parent)
            if p >= j:
                raise fail(f"joints[{j}].parent", joint.parent,
                           f"must be -1 or the index of an earlier joint (< {j})")
            parents.append(p)
        names = tuple(joint.name or f"q{j}" for j, joint in enumerate(joints))
        if len(set(names)) != len(names):
            dup = sorted({x for x in names if names.count(x) > 1})
            raise fail("joints.name", dup, "joint names must be unique (an unnamed joint j is called 'q<j>')")

        n = len(joints)
        # ancestors[k, j]: joint j moves frame k (frame 0 is the base, frame j+1 is joint j).
        ancestors = np.zeros((n + 1, n), dtype=bool)
        for j in range(n):
            ancestors[j + 1] = ancestors[parents[j] + 1]
            ancestors[j + 1, j] = True
        object.__setattr__(self, "n", n)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "parents", frozen_array(np.array(parents, dtype=np.intp)))
        object.__setattr__(self, "qlim", frozen_array(np.array([jt.qlim for jt in joints], dtype=float)))
        object.__setattr__(self, "ancestors", frozen_array(ancestors))
        # moves[a, j]: joint a carries the frame of joint j (a is j or one of its ancestors).
        object.__setattr__(self, "arrays", TreeArrays(
            base=self.base, const=frozen_array(np.stack([jt.constant_transform() for jt in joints])),
            theta=frozen_array(np.array([jt.theta for jt in joints])),
            d=frozen_array(np.array([jt.d for jt in joints])),
            revolute=frozen_array(np.array([jt.kind is JointKind.REVOLUTE for jt in joints])), parents=self.parents,
            moves=frozen_array(np.ascontiguousarray(ancestors[1:].T)), lo=frozen_array(self.qlim[:, 0]),
            hi=frozen_array(self.qlim[:, 1])))

    # ------------------------------------------------------------------ queries
    def index(self, name: str) -> int:
        """Index of the joint called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise fail("joint name", name, "allowed: " + ", ".join(self.names)) from None

    def content_key(self) -> bytes:
        """The tree's geometry and limits as bytes: equal for trees that move alike (a cache key)."""
        a = self.arrays
        parts = (self.base, a.const, a.theta, a.d, a.revolute, self.parents, self.qlim)
        return b"".join(np.ascontiguousarray(p).tobytes() for p in parts)

    def with_base(self, base: np.ndarray) -> KinematicTree:
        """The same joints on another base pose (4, 4)."""
        return KinematicTree(self.joints, base)

    def check_q(self, Q: np.ndarray, field_name: str = "Q") -> np.ndarray:
        """Validate joint vectors: returns a float64 (N, n) array; accepts (n,) as N = 1."""
        if type(Q) is np.ndarray and Q.dtype == np.float64 and Q.ndim == 2 and Q.shape[1] == self.n:
            if np.isfinite(Q).all():      # the planner's own arrays: what the general path returns
                return Q
        Q = check_finite_array(field_name, Q)
        if Q.ndim == 1:
            Q = Q[None, :]
        if Q.ndim != 2 or Q.shape[1] != self.n:
            raise fail(field_name, f"array of shape {Q.shape}", f"expected shape (N, {self.n}) or ({self.n},)")
        return Q

    # ------------------------------------------------------------------ kinematics
    def local_transforms(self, Q: np.ndarray) -> np.ndarray:
        """Transforms of every joint relative to its parent.

        Parameters
        ----------
        Q : (N, n) or (n,) float, joint values [rad or m]

        Returns
        -------
        L : (N, n, 4, 4) float
        """
        Q = self.check_q(Q)
        return self._local(Q)

    def _local(self, Q: np.ndarray) -> np.ndarray:
        rev = self.arrays.revolute
        th = self.arrays.theta + np.where(rev, Q, 0.0)
        dd = self.arrays.d + np.where(rev, 0.0, Q)
        c, s = np.cos(th)[..., None], np.sin(th)[..., None]
        C = self.arrays.const
        # C @ Rz(th) Tz(dd), written out: only two columns of C mix.
        L = np.empty(Q.shape + (4, 4))
        L[..., 0] = C[..., 0] * c + C[..., 1] * s
        L[..., 1] = C[..., 1] * c - C[..., 0] * s
        L[..., 2] = C[..., 2]
        L[..., 3] = C[..., 2] * dd[..., None] + C[..., 3]
        return L

    def fk(self, Q: np.ndarray) -> np.ndarray:
        """World frames of the base and of every joint.

        Parameters
        ----------
        Q : (N, n) or (n,) float, joint values [rad or m]; (n,) is read as N = 1.

        Returns
        -------
        T : (N, n + 1, 4, 4) float
            ``T[:, 0]`` is the base, ``T[:, j + 1]`` the frame of joint j.
        """
        Q = self.check_q(Q)
        # C-contiguous and writable, as the planner's own arrays: one compiled fk_batch, not three
        return fk_batch(self.arrays, np.require(Q, np.float64, ("C", "W")))

    def frames(self, Q: np.ndarray, T: np.ndarray | None = None) -> np.ndarray:
        """The frames of postures Q: ``T`` when the caller already has them, else :meth:`fk`.

        Lets the scoring compute a trajectory's forward kinematics once and hand the frames to
        every measure that reads them.

        Parameters
        ----------
        Q : (N, n) or (n,) float, joint values [rad or m] (already checked)
        T : (N, n + 1, 4, 4) float or None, frames computed by :meth:`fk` for Q

        Returns
        -------
        T : (N, n + 1, 4, 4) float
        """
        if T is None:
            return self.fk(Q)
        N = 1 if np.ndim(Q) == 1 else len(Q)
        if not isinstance(T, np.ndarray) or T.shape != (N, self.n + 1, 4, 4):
            raise fail("frames", f"array of shape {np.shape(T)}",
                       f"expected the ({N}, {self.n + 1}, 4, 4) frames of fk(Q), or None")
        return T

    def fk_candidates(self, T0: np.ndarray, q: np.ndarray, joints: np.ndarray, deltas: np.ndarray) -> np.ndarray:
        """Frames of ``q`` with one joint moved per candidate, recomputing only what moves.

        Parameters
        ----------
        T0 : (n + 1, 4, 4) float, the frames of q (``fk(q)[0]``)
        q : (n,) float, joint values [rad or m]
        joints : (K,) int, the joint each candidate moves
        deltas : (K,) float, by how much [rad or m]

        Returns
        -------
        T : (K, n + 1, 4, 4) float, bitwise equal to ``fk`` of the moved postures.

        Notes
        -----
        The planner's hot path: inputs are trusted (no validation).
        """
        return fk_candidates(T0, q, joints, deltas, self.arrays)

    def points(self, T: np.ndarray, frame: int, point: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """World position of a point fixed in a frame.

        Parameters
        ----------
        T : (N, n + 1, 4, 4) float, frames from :meth:`fk`
        frame : int, frame index (0 the base, j + 1 joint j)
        point : (3,) float, coordinates in that frame [m]

        Returns
        -------
        p : (N, 3) float [m]
        """
        frame = self._check_frame(frame)
        point = check_finite_array("point", point, (3,))
        F = T[:, frame]
        return F[:, :3, :3] @ point + F[:, :3, 3]

    def _check_frame(self, frame) -> int:
        if not is_int(frame) or not 0 <= frame <= self.n:
            raise fail("frame", frame, f"expected a frame index in 0..{self.n} (0 the base, j + 1 joint j)")
        return int(frame)

    def jacobian(self, Q: np.ndarray, frame: int, point: Sequence[float] = (0.0, 0.0, 0.0),
                 T: np.ndarray | None = None) -> np.ndarray:
        """Point Jacobian d p / d q of a point fixed in a frame.

        Parameters
        ----------
        Q : (N, n) or (n,) float, joint values
        frame : int, frame index carrying the point (0 the base, j + 1 joint j)
        point : (3,) float, the point in that frame [m]
        T : (N, n + 1, 4, 4) float, optional, frames already computed by :meth:`fk` for Q

        Returns
        -------
        J : (N, 3, n) float
            Column j is zero for joints that do not move the frame.
        """
        Q = self.check_q(Q)
        frame = self._check_frame(frame)
        if T is None:
            T = self.fk(Q)
        p = self.points(T, frame, point)                 # (N, 3)
        z = T[:, 1:, :3, 2]                              # (N, n, 3) joint axes
        o = T[:, 1:, :3, 3]                              # (N, n, 3) joint origins
        cols = np.where(self.arrays.revolute[None, :, None], np.cross(z, p[:, None, :] - o), z)
        cols *= self.ancestors[frame][None, :, None]
        return np.ascontiguousarray(cols.transpose(0, 2, 1))

    def clip(self, Q: np.ndarray) -> np.ndarray:
        """Q clipped into the joint limits; (N, n)."""
        return np.clip(self.check_q(Q), self.qlim[:, 0], self.qlim[:, 1])

    def within_limits(self, Q: np.ndarray) -> np.ndarray:
        """Whether each configuration lies within the joint limits; (N,) bool."""
        Q = self.check_q(Q)
        return np.all((Q >= self.qlim[:, 0]) & (Q <= self.qlim[:, 1]), axis=1)


def chain(joints: Sequence[MDHJoint], base: np.ndarray | None = None) -> KinematicTree:
    """A serial chain: a tree whose joints each hang off the previous one."""
    return KinematicTree(tuple(joints), base)
