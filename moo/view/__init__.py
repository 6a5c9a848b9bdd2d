"""The 3-D viewer of a results folder (``cedo view``), on viser: :mod:`moo.view.geometry`
(scenes and bodies as triangle meshes, plain numpy), :mod:`moo.view.app` (the server and its
callbacks) and :mod:`moo.view.operator` (the operator at a local minimum, in the browser)."""

from .app import Viewer, free_port
from .geometry import Mesh, body_meshes, scene_meshes, shape_mesh, shape_poses
from .operator import BrowserOperator, OperatorPanel, OperatorSession, replay_case

__all__ = ["BrowserOperator", "Mesh", "OperatorPanel", "OperatorSession", "Viewer", "body_meshes", "free_port",
           "replay_case", "scene_meshes", "shape_mesh", "shape_poses"]
