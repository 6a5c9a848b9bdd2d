"""``pose(x, y, z, ...)``: the (4, 4) rigid transform the scene methods take, written the way
study files and the tutorial (docs/tutorial.md) place obstacles."""

from __future__ import annotations

import math

import numpy as np


def pose(x: float = 0.0, y: float = 0.0, z: float = 0.0, pitch: float = 0.0, *, yaw: float = 0.0,
         roll: float = 0.0) -> np.ndarray:
    """A rigid pose at (x, y, z) [m], turned by ``yaw`` about z, ``pitch`` about y and ``roll``
    about x [rad] (R = Rz(yaw) Ry(pitch) Rx(roll); ``pose(x, y, z, pitch)`` is the office study's).

    Returns
    -------
    (4, 4) float
    """
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry @ Rx
    T[:3, 3] = (x, y, z)
    return T
