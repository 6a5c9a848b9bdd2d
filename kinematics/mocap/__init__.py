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

from kinematics.lazy import lazy_names

# body_frame is a function and a module: imported now, so that the module never binds over the
# function (kinematics.lazy)
from kinematics.mocap.body_frame import BODY_FRAMES, BodyFrame, body_frame

__all__ = ["ARM_LANDMARKS", "BODY_FRAMES", "BodyFrame", "CHANNEL_NAMES", "Capture", "Demonstration", "FRAME_LANDMARKS",
           "LANDMARKS", "MarkerSet", "Motion", "OPTIONAL_ARM_LANDMARKS", "PLUG_IN_GAIT", "PathLike", "RetargetedArm",
           "SIDES", "TRUNK_LANDMARKS", "UNITS", "arm_angles", "body_frame", "read_bvh", "read_c3d",
           "require_landmarks", "retarget_arm", "retarget_planar", "sagittal_arm", "scale_arm", "skeleton_landmarks"]

__getattr__, __dir__ = lazy_names(__name__, {
    "kinematics.mocap.bvh": ("CHANNEL_NAMES", "Motion", "read_bvh"),
    "kinematics.mocap.c3d": ("MarkerSet", "read_c3d"),
    "kinematics.mocap.capture": ("Capture",),
    "kinematics.mocap.demonstration": ("Demonstration",),
    "kinematics.mocap.files": ("UNITS", "PathLike"),
    "kinematics.mocap.landmarks": ("ARM_LANDMARKS", "FRAME_LANDMARKS", "LANDMARKS", "OPTIONAL_ARM_LANDMARKS",
                                   "PLUG_IN_GAIT", "SIDES", "TRUNK_LANDMARKS", "require_landmarks",
                                   "skeleton_landmarks"),
    "kinematics.mocap.planar": ("retarget_planar", "sagittal_arm"),
    "kinematics.mocap.retarget": ("RetargetedArm", "arm_angles", "retarget_arm", "scale_arm"),
})
