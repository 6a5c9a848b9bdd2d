"""The 3-D browser tools on viser: :mod:`moo.view.stage` (a design's scene and people on the
server, the playback and the breakdown, shared by the tools), :mod:`moo.view.app` (``cedo
view``, the viewer of a results folder), :mod:`moo.view.design` (``cedo design``, the live
design session) and :mod:`moo.view.operator` (the operator at a local minimum, in the browser).
Scenes and bodies as triangle meshes are :mod:`moo.geometry`'s (the report's replay uses them
too). The viewers evaluate through ``moo.study.evaluate_design`` and show the designs the
report selects (``moo.report.decision``)."""

from kinematics.lazy import lazy_names

__all__ = ["BrowserOperator", "DesignSession", "Mesh", "OperatorPanel", "OperatorSession", "Stage", "Viewer",
           "body_meshes", "free_port", "replay_case", "scene_meshes", "shape_mesh", "shape_poses"]

__getattr__, __dir__ = lazy_names(__name__, {
    "..geometry": ("Mesh", "body_meshes", "scene_meshes", "shape_mesh", "shape_poses"),
    ".app": ("Viewer", "free_port"),
    ".design": ("DesignSession",),
    ".operator": ("BrowserOperator", "OperatorPanel", "OperatorSession", "replay_case"),
    ".stage": ("Stage",),
})
