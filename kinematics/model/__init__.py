"""The body models: batched modified-DH trees, bodies of capsules and boxes, the 28-DOF
mannequin, the paper's RRR robots, anthropometry and populations, and inverse kinematics.
Knows nothing of scenes or planners."""

from kinematics.lazy import lazy_names

__all__ = ["ARM_JOINTS", "Anthropometry", "ArticulatedModel", "Body", "Box", "Capsule", "Effector",
           "IKPathResult", "IKResult", "IKSolver", "JOINT_NAMES", "JointKind", "KinematicTree", "MDHJoint",
           "Mannequin", "PAPER_LENGTHS", "PlanarRobot", "Population", "Segment", "Side", "chain", "joint_limits",
           "mannequin", "percentile_codes", "planar_robot"]

__getattr__, __dir__ = lazy_names(__name__, {
    "kinematics.model.anthropometry": ("Anthropometry",),
    "kinematics.model.body": ("ArticulatedModel", "Body", "Box", "Capsule", "Effector", "Segment"),
    "kinematics.model.human": ("ARM_JOINTS", "JOINT_NAMES", "Mannequin", "Side", "joint_limits", "mannequin"),
    "kinematics.model.ik": ("IKPathResult", "IKResult", "IKSolver"),
    "kinematics.model.mdh": ("JointKind", "KinematicTree", "MDHJoint", "chain"),
    "kinematics.model.population": ("Population", "percentile_codes"),
    "kinematics.model.robots": ("PAPER_LENGTHS", "PlanarRobot", "planar_robot"),
})
