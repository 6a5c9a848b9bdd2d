"""The 3-D browser tools on viser: :mod:`moo.view.stage` (a design's scene and people on the
server, the playback and the breakdown, shared by the tools), :mod:`moo.view.app` (``cedo
view``, the viewer of a results folder), :mod:`moo.view.design` (``cedo design``, the live
design session) and :mod:`moo.view.operator` (the operator at a local minimum, in the browser).
Scenes and bodies as triangle meshes are :mod:`moo.geometry`'s (the report's replay uses them
too). The viewers evaluate through ``moo.study.evaluate_design`` and show the designs the
report selects (``moo.report.decision``)."""

from ..geometry import Mesh, body_meshes, scene_meshes, shape_mesh, shape_poses
from .app import Viewer, free_port
from .design import DesignSession
from .operator import BrowserOperator, OperatorPanel, OperatorSession, replay_case
from .stage import Stage

__all__ = ["BrowserOperator", "DesignSession", "Mesh", "OperatorPanel", "OperatorSession", "Stage", "Viewer",
           "body_meshes", "free_port", "replay_case", "scene_meshes", "shape_mesh", "shape_poses"]
