"""Motion capture: one reader per format (BVH, C3D), skeleton landmarks, the body frame, and
retargeting a recorded arm to the mannequin or the planar robots. Knows nothing of planners.

A capture becomes a :class:`Demonstration` (a joint-space path of a cedo model) in four steps:

1. Read it: :func:`read_bvh` (``bvh.py``) gives a :class:`Motion` (a skeleton and its world joint
   positions per frame); :func:`read_c3d` (``c3d.py``) gives a :class:`MarkerSet` (labelled
   marker trajectories). Positions are in metres.
2. Name it: both answer ``landmark("right_shoulder")`` etc. (``landmarks.py``, :data:`LANDMARKS`),
   whatever the file's naming convention (plain BVH names such as
   ``LeftShoulder/LeftElbow/LeftWrist``, ``mixamorig:``/CMU names such as
   ``LeftArm/LeftForeArm/LeftHand``, Plug-in-Gait-like markers).
3. Orient it: :func:`body_frame` (``body_frame.py``) estimates the subject's axes, so captured
   vectors are read in cedo's axes (x forward, y left, z up) whatever the file's axes.
4. Retarget it: :func:`retarget_arm` (``retarget.py``) scales the captured arm to a mannequin's
   segment lengths and follows it with warm-started IK; :func:`retarget_planar` (``planar.py``)
   reads the arm as the paper's planar RRR in the sagittal plane.
"""

from kinematics.mocap.body_frame import BODY_FRAMES, BodyFrame, body_frame
from kinematics.mocap.bvh import CHANNEL_NAMES, Motion, read_bvh
from kinematics.mocap.c3d import MarkerSet, read_c3d
from kinematics.mocap.capture import Capture
from kinematics.mocap.demonstration import Demonstration
from kinematics.mocap.files import UNITS, PathLike
from kinematics.mocap.landmarks import (
    ARM_LANDMARKS,
    FRAME_LANDMARKS,
    LANDMARKS,
    OPTIONAL_ARM_LANDMARKS,
    PLUG_IN_GAIT,
    TRUNK_LANDMARKS,
    require_landmarks,
    skeleton_landmarks,
)
from kinematics.mocap.planar import retarget_planar, sagittal_arm
from kinematics.mocap.retarget import RetargetedArm, arm_angles, retarget_arm, scale_arm
from kinematics.model.human import Side

SIDES = tuple(s.value for s in Side)    # 0.1's kinematics.mocap.SIDES (deprecated: use kinematics.model.Side)

__all__ = ["ARM_LANDMARKS", "BODY_FRAMES", "BodyFrame", "CHANNEL_NAMES", "Capture", "Demonstration", "FRAME_LANDMARKS",
           "LANDMARKS", "MarkerSet", "Motion", "OPTIONAL_ARM_LANDMARKS", "PLUG_IN_GAIT", "PathLike", "RetargetedArm",
           "SIDES", "TRUNK_LANDMARKS", "UNITS", "arm_angles", "body_frame", "read_bvh", "read_c3d",
           "require_landmarks", "retarget_arm", "retarget_planar", "sagittal_arm", "scale_arm", "skeleton_landmarks"]
