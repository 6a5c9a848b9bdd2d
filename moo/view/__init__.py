"""The 3-D browser tools on viser: :mod:`moo.view.geometry` (scenes and bodies as triangle
meshes, plain numpy), :mod:`moo.view.stage` (a design's scene and people on the server, the
playback and the breakdown, shared by the tools), :mod:`moo.view.app` (``cedo view``, the
viewer of a results folder), :mod:`moo.view.design` (``cedo design``, the live design session)
and :mod:`moo.view.operator` (the operator at a local minimum, in the browser)."""

from .app import Viewer, free_port
from .geometry import Mesh, body_meshes, scene_meshes, shape_mesh, shape_poses
from .operator import BrowserOperator, OperatorPanel, OperatorSession, replay_case
from .stage import Stage

__all__ = ["BrowserOperator", "Mesh", "OperatorPanel", "OperatorSession", "Stage", "Viewer", "body_meshes",
           "free_port", "replay_case", "scene_meshes", "shape_mesh", "shape_poses"]
