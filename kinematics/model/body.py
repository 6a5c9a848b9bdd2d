"""What hangs on a kinematic tree: body-part geometry, end effectors and segment masses.

Every item is fixed in one frame of the tree (frame 0 the base, frame j + 1 joint j) and is
given in that frame's coordinates, so its world pose is one product with the frames of
:meth:`KinematicTree.fk`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from kinematics.errors import check_finite_array, check_finite_number, fail, frozen_array
from kinematics.frozen import DerivedCache
from kinematics.model.mdh import KinematicTree


def _vec3(name: str, value) -> np.ndarray:
    return frozen_array(check_finite_array(name, value, (3,)))


def to_world(T: np.ndarray, frame: int, p: np.ndarray) -> np.ndarray:
    F = T[:, frame]
    return F[:, :3, :3] @ p + F[:, :3, 3]


def world_points(T: np.ndarray, frames: np.ndarray, local: np.ndarray) -> np.ndarray:
    """K points at once in the world, each fixed in its own frame.

    T : (N, n+1, 4, 4) frames; frames : (K,) int, the frame of each point; local : (K, 3) the
    points in their frames [m]. Returns (N, K, 3) [m]: the stacked matrix product rounds as
    each point's own ``R @ p + t`` (``to_world``), so the same bits, in one call.
    """
    F = T[:, frames]
    return (F[:, :, :3, :3] @ local[:, :, None])[..., 0] + F[:, :, :3, 3]


def world_point_pairs(T: np.ndarray, rows: np.ndarray, frames: np.ndarray, local: np.ndarray) -> np.ndarray:
    """P points, each fixed in its own frame of its own posture: point i is ``local[i]`` (3,) in
    frame ``frames[i]`` of posture ``rows[i]`` of T (N, n+1, 4, 4). Returns (P, 3) [m]: the
    stacked product rounds as :func:`world_points` (each point's own ``R @ p + t``), the same
    bits, for the pairs asked for alone."""
    F = T[rows, frames]
    return (F[:, :3, :3] @ local[:, :, None])[..., 0] + F[:, :3, 3]


@dataclass(frozen=True, eq=False)
class Capsule:
    """A shape: the points within ``radius`` of the segment p0-p1, fixed in ``frame``.

    p0, p1 : (3,) float [m] in the frame; radius [m] > 0; ``part`` names the body part it
    belongs to (defaults to ``name``; a lower arm is a forearm and a hand shape).
    """

    name: str
    frame: int
    p0: np.ndarray
    p1: np.ndarray
    radius: float
    part: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "part", self.part or self.name)
        object.__setattr__(self, "p0", _vec3(f"{self.name}.p0", self.p0))
        object.__setattr__(self, "p1", _vec3(f"{self.name}.p1", self.p1))
        object.__setattr__(self, "radius",
                           check_finite_number(f"{self.name}.radius", self.radius, low=0.0, low_open=True))

    def world_segment(self, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End points in the world; T (N, n+1, 4, 4) -> two (N, 3) arrays [m]."""
        return to_world(T, self.frame, self.p0), to_world(T, self.frame, self.p1)


@dataclass(frozen=True, eq=False)
class Box:
    """A shape: a box with ``half_extents`` about ``center``, axes along its frame's axes.

    ``part`` names the body part it belongs to (defaults to ``name``).
    """

    name: str
    frame: int
    center: np.ndarray
    half_extents: np.ndarray
    part: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "part", self.part or self.name)
        object.__setattr__(self, "center", _vec3(f"{self.name}.center", self.center))
        h = _vec3(f"{self.name}.half_extents", self.half_extents)
        if np.any(h <= 0):
            raise fail(f"{self.name}.half_extents", h.tolist(), "every half extent must be > 0 [m]")
        object.__setattr__(self, "half_extents", h)

    def world_pose(self, T: np.ndarray) -> np.ndarray:
        """World pose of the box centre; T (N, n+1, 4, 4) -> (N, 4, 4)."""
        local = np.eye(4)
        local[:3, 3] = self.center
        return T[:, self.frame] @ local


@dataclass(frozen=True, eq=False)
class Effector:
    """A point that must reach something (a hand, the tip of a tool, the eyes).

    offset : (3,) float, the point in ``frame`` [m]
    direction : (3,) float or None, a unit direction in ``frame`` (the line of sight of the eyes)
    """

    name: str
    frame: int
    offset: np.ndarray
    direction: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset", _vec3(f"{self.name}.offset", self.offset))
        if self.direction is not None:
            d = _vec3(f"{self.name}.direction", self.direction)
            norm = float(np.linalg.norm(d))
            if norm < 1e-12:
                raise fail(f"{self.name}.direction", d.tolist(), "must be a non-zero vector")
            d = d / norm
            d.setflags(write=False)
            object.__setattr__(self, "direction", d)

    def position(self, T: np.ndarray) -> np.ndarray:
        """World position; T (N, n+1, 4, 4) -> (N, 3) [m]."""
        return to_world(T, self.frame, self.offset)

    def world_direction(self, T: np.ndarray) -> np.ndarray:
        """World direction (unit); T (N, n+1, 4, 4) -> (N, 3). Needs ``direction``."""
        if self.direction is None:
            raise fail(f"effector {self.name!r}.direction", None, "this effector has no direction")
        return T[:, self.frame, :3, :3] @ self.direction


@dataclass(frozen=True, eq=False)
class Segment:
    """A rigid segment for statics: its mass and centre of mass, fixed in ``frame``.

    proximal, distal, com : (3,) float [m] in the frame; mass_kg >= 0.
    """

    name: str
    frame: int
    proximal: np.ndarray
    distal: np.ndarray
    com: np.ndarray
    mass_kg: float

    def __post_init__(self) -> None:
        for key in ("proximal", "distal", "com"):
            object.__setattr__(self, key, _vec3(f"{self.name}.{key}", getattr(self, key)))
        object.__setattr__(self, "mass_kg",
                           check_finite_number(f"{self.name}.mass_kg", self.mass_kg, low=0.0))

    def world_com(self, T: np.ndarray) -> np.ndarray:
        """World centre of mass; T (N, n+1, 4, 4) -> (N, 3) [m]."""
        return to_world(T, self.frame, self.com)


@dataclass(frozen=True, eq=False)
class Body(DerivedCache):
    """The geometry of a model: its shapes, grouped into body parts, and which parts touch.

    shapes : sequence of Capsule or Box, names unique
    adjacent : pairs of part names excluded from self-collision (they share a joint); shapes of
        one part are never checked against each other either
    """

    shapes: tuple
    adjacent: frozenset = field(default_factory=frozenset)

    def __post_init__(self) -> None:
        shapes = tuple(self.shapes)
        for s in shapes:
            if not isinstance(s, (Capsule, Box)):
                raise fail("body.shapes", s, "expected Capsule or Box shapes")
        names = [s.name for s in shapes]
        if len(set(names)) != len(names):
            raise fail("body.shapes", names, "shape names must be unique")
        parts = tuple(dict.fromkeys(s.part for s in shapes))
        pairs = set()
        for pair in self.adjacent:
            for x in pair:
                if x not in parts:
                    raise fail("body.adjacent", x, "allowed: " + ", ".join(parts))
            pairs.add(frozenset(pair))
        object.__setattr__(self, "shapes", shapes)
        object.__setattr__(self, "adjacent", frozenset(pairs))
        object.__setattr__(self, "parts", parts)

    def shape(self, name: str) -> Capsule | Box:
        """The shape called ``name``."""
        for s in self.shapes:
            if s.name == name:
                return s
        raise fail("body shape", name, "allowed: " + ", ".join(s.name for s in self.shapes))

    def self_collision_pairs(self) -> list[tuple[int, int]]:
        """Index pairs of shapes that may collide: different, non-adjacent parts."""
        out = []
        for i, a in enumerate(self.shapes):
            for k in range(i + 1, len(self.shapes)):
                b = self.shapes[k]
                if a.part != b.part and frozenset((a.part, b.part)) not in self.adjacent:
                    out.append((i, k))
        return out


@dataclass(frozen=True, eq=False)
class ArticulatedModel(DerivedCache):
    """A kinematic tree with its body, end effectors and named joint groups.

    Attributes
    ----------
    label : str
    tree : KinematicTree
    body : Body
    effectors : mapping name -> Effector
    groups : mapping name -> tuple of joint indices
    q_home : (n,) float, the rest posture [rad]
    segments : tuple of Segment (masses for statics; may be empty)
    """

    label: str
    tree: KinematicTree
    body: Body
    effectors: Mapping[str, Effector]
    groups: Mapping[str, tuple[int, ...]]
    q_home: np.ndarray
    segments: tuple = ()

    def effector(self, name: str) -> Effector:
        """The effector called ``name``; InputError listing the allowed names otherwise."""
        try:
            return self.effectors[name]
        except KeyError:
            raise fail("effector", name, "allowed: " + ", ".join(self.effectors)) from None

    def joints(self, groups: str | Sequence[str]) -> tuple[int, ...]:
        """Sorted joint indices of one group name or several (e.g. ``["spine", "right_arm"]``)."""
        if isinstance(groups, str):
            groups = [groups]
        out: set[int] = set()
        for g in groups:
            if g not in self.groups:
                raise fail("joint group", g, "allowed: " + ", ".join(self.groups))
            out.update(self.groups[g])
        return tuple(sorted(out))

    def fk(self, Q: np.ndarray) -> np.ndarray:
        """Shortcut for ``self.tree.fk``; (N, n+1, 4, 4)."""
        return self.tree.fk(Q)


def check_tree_frames(tree: KinematicTree, items: Sequence, what: str) -> None:
    """Every item's frame index must exist in the tree."""
    for it in items:
        if not (0 <= it.frame <= tree.n):
            raise fail(f"{what} {it.name!r}.frame", it.frame, f"expected a frame index in 0..{tree.n}")
