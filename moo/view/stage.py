"""The stage both browser tools share (``cedo view``, ``cedo design``): a viser server on
127.0.0.1 showing one design's scene and its people playing their planned trajectories, with the
playback controls and the breakdown per (person, task).

:class:`Stage` holds what is shown (the scene, the planned cases and their scores, the frame,
the person shown) and draws it; its callbacks are plain methods (:meth:`Stage.set_frame`,
:meth:`Stage.play`, :meth:`Stage.pause`, :meth:`Stage.show_person`,
:meth:`Stage.look_through_eyes`) that the GUI's handles call and that tests call directly.
A tool (``moo.view.app.Viewer``, ``moo.view.design.DesignSession``) adds its own panel and
decides which design is shown (:meth:`Stage.show`). viser is an optional dependency
(``pip install "cedo[view]"``), imported when a server starts.
"""

from __future__ import annotations

import hashlib
import math
import socket
import threading
from typing import Any

import numpy as np

from ergo.evaluate import Case, CaseScore
from kinematics.draw import MODEL_COLOUR, PART_COLOURS, SCENE_COLOUR, TARGET_COLOUR, TRACE_COLOUR
from kinematics.errors import InputError, fail
from kinematics.model import Box, Capsule, PlanarRobot
from kinematics.scene import Scene

from ..geometry import effector_trace, eye_point, scene_meshes, shape_mesh, shape_poses, wxyz
from ..study import Study
from ..text import markdown_text
from .guard import TOKEN, guarded, new_token

ALL = "all"
FPS = 20.0                     # playback: frames (planner steps) per second
GAZE_COLOUR = (128, 0, 128)
TARGET_RADIUS = 0.02           # [m]
INSTALL = 'cedo view needs viser, an optional dependency: pip install "cedo[view]"'


def _rgb(colour: str) -> tuple[int, int, int]:
    """(r, g, b) 0-255 of a "#rrggbb" colour or one of the few names kinematics.draw uses."""
    named = {"green": "#008000", "crimson": "#dc143c", "purple": "#800080"}
    text = named.get(colour, colour).lstrip("#")
    return tuple(int(text[i:i + 2], 16) for i in (0, 2, 4))


def _part_rgb(part: str, planar: bool) -> tuple[int, int, int]:
    if planar:
        return _rgb(MODEL_COLOUR)
    for key, colour in PART_COLOURS.items():
        if part.endswith(key):
            return _rgb(colour)
    return (136, 136, 136)


def _digest(*arrays: np.ndarray) -> str:
    """What some arrays hold, as a short digest: equal for equal content."""
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _shape_key(shape: Capsule | Box) -> tuple:
    """What a body shape's mesh (``moo.geometry.shape_mesh``) depends on: its kind and sizes."""
    if isinstance(shape, Capsule):
        return ("capsule", float(np.linalg.norm(shape.p1 - shape.p0)), float(shape.radius))
    return ("box", *(float(h) for h in shape.half_extents))


def _add_shape(scene_api: Any, name: str, shape: Capsule | Box, planar: bool) -> Any:
    mesh = shape_mesh(shape)
    return scene_api.add_mesh_simple(name, mesh.vertices, mesh.faces, color=_part_rgb(shape.part, planar))


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port free on ``host`` now (the kernel's choice)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


VIEW_DIRECTION = np.array([1.0, -1.2, 0.9]) / np.linalg.norm([1.0, -1.2, 0.9])   # from the front left, above
FRAME_MARGIN = 1.1          # the bounding sphere fills the view's height to within 10 %


def framing(points: np.ndarray, fov: float) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, look-at) that frame some points (N, 3) [m] for a camera of vertical field
    of view ``fov`` [rad]: looking at the centre of their bounds from :data:`VIEW_DIRECTION`, as
    close as keeps their bounding sphere in view (radius at least 0.25 m)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.25)
    distance = FRAME_MARGIN * radius / math.sin(min(max(fov, 0.1), 3.0) / 2)
    return centre + distance * VIEW_DIRECTION, centre


def fmt(value: Any) -> str:
    """A value as a table shows it: floats to 4 significant digits."""
    return f"{value:.4g}" if isinstance(value, float) else str(value)


class Stage:
    """One design's scene and its population's trajectories on a viser server.

    Parameters
    ----------
    study : the study whose people are shown (their labels fill the person dropdown)
    """

    def __init__(self, study: Study) -> None:
        self.study = study
        self.scene: Scene | None = None
        self.cases: list[Case] = []
        self.scores: list[CaseScore] = []
        self.frame = 0
        self.person = ALL
        self.playing = False
        self.server: Any = None
        self._lock = threading.RLock()
        self._stopped = threading.Event()
        self._thread: threading.Thread | None = None
        self._scene_handles: list = []
        self._people: list[list] = []           # per case: its shapes' mesh handles
        self._gaze: list = []                   # per case: its gaze line's handle, or None
        self._nodes: dict = {}                  # scene node name -> (what it shows, its handle)
        self._gui: dict = {}

    # ----------------------------------------------------------------- what is shown
    @property
    def n_frames(self) -> int:
        """Frames on the timeline: the longest trajectory of the shown design's cases."""
        return max((len(c.result.path) for c in self.cases), default=1)

    def breakdown_markdown(self) -> str:
        """The shown design's breakdown per (person, task): status, reached, RULA, fatigue."""
        lines = ["| person | task | status | reached | RULA | fatigue |", "|---|---|---|---|---|---|"]
        for s in self.scores:
            md = markdown_text
            lines.append(f"| {md(s.label)} | {md(s.task)} | {md(s.status)} | {'yes' if s.reached else 'no'} | "
                         f"{md(s.rula)} | {s.fatigue:.3g} |")
        return "\n".join(lines)

    def show(self, scene: Scene, cases: list[Case], scores: list[CaseScore], *, reframe: bool = True) -> None:
        """Show a planned design: its scene, its cases and their scores, redrawn at frame 0.
        ``reframe``: the connected browsers' cameras frame it too (else only a browser that
        connects later starts framed on it)."""
        with self._lock:
            self.scene, self.cases, self.scores = scene, list(cases), list(scores)
            self.frame = 0
            if self.server is not None:
                self._draw_design(reframe=reframe)

    # ----------------------------------------------------------------- callbacks
    def set_frame(self, frame: int) -> None:
        """Move every person to the posture of ``frame`` (a person whose trajectory is shorter
        holds its last posture)."""
        with self._lock:
            self.frame = int(np.clip(int(frame), 0, self.n_frames - 1))
            if self.server is None:
                return
            with self.server.atomic():          # every person moves in the same browser frame
                for ci in range(len(self.cases)):
                    self._place(ci)
            self._sync("frame", self.frame)

    def tick(self) -> None:
        """One frame on, back to the start after the last."""
        with self._lock:
            self.set_frame((self.frame + 1) % self.n_frames)

    def play(self) -> None:
        self.playing = True
        self._label_play()

    def pause(self) -> None:
        self.playing = False
        self._label_play()

    def toggle(self) -> None:
        """Play when paused, pause when playing (the play/pause button)."""
        (self.pause if self.playing else self.play)()

    def show_person(self, label: str) -> None:
        """Show one person (by label) or everyone (``"all"``)."""
        labels = [m.label for m in self.study.members]
        if label != ALL and label not in labels:
            raise fail("person", label, "allowed: " + ", ".join([ALL, *labels]))
        with self._lock:
            self.person = label
            self._sync("person", label)
            for ci in range(len(self.cases)):
                shown = self.visible(ci)
                for h in self._people[ci] if ci < len(self._people) else ():
                    h.visible = shown
                if ci < len(self._gaze) and self._gaze[ci] is not None:
                    self._gaze[ci].visible = shown

    def visible(self, ci: int) -> bool:
        """Whether case ci's person is shown."""
        return self.person == ALL or self.cases[ci].label == self.person

    def posture(self, ci: int) -> np.ndarray:
        """Case ci's posture (n,) [rad] at the current frame."""
        path = self.cases[ci].result.path
        return path[min(self.frame, len(path) - 1)]

    def eye_camera(self, ci: int) -> tuple[np.ndarray, np.ndarray] | None:
        """(position, look-at) of a camera through case ci's eyes at the current frame, looking
        at its gaze target (else its target); None for a model without eyes."""
        case = self.cases[ci]
        eye = eye_point(case.model, self.posture(ci))
        if eye is None:
            return None
        return eye, (case.gaze_target if case.gaze_target is not None else case.target)

    def framed_points(self) -> np.ndarray:
        """(N, 3) what the camera frames [m]: the obstacles' bounds, the targets and the people's
        shapes at the current frame."""
        points = [m.bounds for m in scene_meshes(self.scene)] if self.scene.obstacles else []
        points += [[t.position] for t in self.scene.targets.values()]
        for ci, case in enumerate(self.cases):
            points.append(shape_poses(case.model, self.posture(ci))[:, :3, 3])
        return np.vstack(points) if points else np.zeros((1, 3))

    def look_through_eyes(self) -> None:
        """Every connected browser's camera through the eyes of the first shown person."""
        shown = [ci for ci in range(len(self.cases)) if self.visible(ci) and self.eye_camera(ci) is not None]
        if not shown or self.server is None:
            return
        eye, at = self.eye_camera(shown[0])
        for client in self.server.get_clients().values():
            client.camera.position = tuple(eye)
            client.camera.look_at = tuple(at)

    # ----------------------------------------------------------------- the server
    def _open_server(self, port: int | None, label: str) -> None:
        """The viser server on 127.0.0.1 (``port``, or a free one), with its grid. InputError
        naming the install command without viser."""
        try:
            import viser
        except ModuleNotFoundError as exc:
            if exc.name != "viser":
                raise
            raise InputError(INSTALL) from None
        wanted = free_port() if not port else int(port)
        self.token = new_token()
        with guarded(self.token):               # same-origin WebSockets with the session's token only
            self.server = viser.ViserServer(host="127.0.0.1", port=wanted, label=label, verbose=False)
        self.server.cedo_token = self.token
        if port and self.server.get_port() != wanted:   # viser moved on to the next port: not what was asked
            self.server.stop()
            self.server = None
            raise fail("port", port, "is taken on 127.0.0.1: choose another, or --port 0 for any free one")
        self.server.scene.add_grid("/grid", 4.0, 4.0, cell_size=0.1, section_size=0.5)

    def _start_playback(self) -> None:
        self._thread = threading.Thread(target=self._playback, name="cedo-view-playback", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server.get_port()}/?{TOKEN}={self.token}"

    def stop(self) -> None:
        """Stop playback and the server."""
        self._stopped.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        if self.server is not None:
            self.server.stop()

    def _playback(self) -> None:
        while not self._stopped.wait(1.0 / FPS):
            if self.playing:
                self.tick()

    def _build_playback_gui(self) -> None:
        """The Playback folder (person, frame, play/pause, eyes) and the Breakdown folder."""
        gui = self.server.gui
        with gui.add_folder("Playback"):
            self._gui["person"] = gui.add_dropdown("Person", [ALL, *[m.label for m in self.study.members]])
            self._gui["frame"] = gui.add_slider("Frame", 0, 1, 1, 0)
            self._gui["play"] = gui.add_button("Play")
            self._gui["eyes"] = gui.add_button("Through the eyes")
        with gui.add_folder("Breakdown"):
            self._gui["breakdown"] = gui.add_markdown("")
        self._gui["person"].on_update(lambda e: self.show_person(e.target.value))
        self._gui["frame"].on_update(lambda e: self.set_frame(e.target.value))
        self._gui["play"].on_click(lambda _: self.toggle())
        self._gui["eyes"].on_click(lambda _: self.look_through_eyes())

    def _sync(self, control: str, value: Any) -> None:
        """Show a value a method set in its GUI control (whose callback then finds it unchanged)."""
        handle = self._gui.get(control)
        if handle is not None and handle.value != value:
            handle.value = value

    def _label_play(self) -> None:
        button = self._gui.get("play")
        if button is not None:
            button.label = "Pause" if self.playing else "Play"

    def _draw_design(self, reframe: bool = False) -> None:
        """Show the shown design: a node whose content is the last design's (an obstacle that did
        not move, a target in place, a person's body) is kept, the others are replaced, and the
        whole change reaches a browser as one atomic update (no message flushed one by one).
        The initial camera frames it; ``reframe``: the connected browsers' cameras too."""
        with self.server.atomic():
            self._draw_nodes()
            self._frame_camera(reframe)
        slider = self._gui.get("frame")
        if slider is not None:
            slider.max = max(self.n_frames - 1, 1)
            slider.value = 0
        if "breakdown" in self._gui:
            self._gui["breakdown"].content = self.breakdown_markdown()

    def _draw_nodes(self) -> None:
        scene_api, nodes = self.server.scene, {}

        def node(name: str, signature: Any, build: Any) -> Any:
            old = self._nodes.get(name)
            if old is not None and old[0] == signature:
                handle = old[1]
            else:
                if old is not None:
                    old[1].remove()
                handle = build()
            nodes[name] = (signature, handle)
            return handle

        self._scene_handles, self._people, self._gaze, traces = [], [], [], []
        for m in scene_meshes(self.scene):
            self._scene_handles.append(node(f"/scene/{m.name}", _digest(m.vertices, m.faces), lambda m=m: (
                scene_api.add_mesh_simple(f"/scene/{m.name}", m.vertices, m.faces, color=_rgb(SCENE_COLOUR),
                                          opacity=0.6, side="double"))))
        for name, target in self.scene.targets.items():
            at = tuple(float(p) for p in target.position)
            self._scene_handles.append(node(f"/targets/{name}", at, lambda name=name, at=at: (
                scene_api.add_icosphere(f"/targets/{name}", TARGET_RADIUS, _rgb(TARGET_COLOUR), position=at))))
        for ci, case in enumerate(self.cases):
            planar = isinstance(case.model, PlanarRobot)
            self._people.append([node(f"/people/{ci}/{shape.name}", (_shape_key(shape), planar),
                                      lambda shape=shape, ci=ci, planar=planar: _add_shape(
                                          scene_api, f"/people/{ci}/{shape.name}", shape, planar))
                                 for shape in case.model.body.shapes])
            trace = effector_trace(case.model, case.result.path, case.effector)
            if len(trace) > 1:
                traces.append(np.stack([trace[:-1], trace[1:]], axis=1))
            gaze = None
            if case.gaze_target is not None:
                at = tuple(float(p) for p in case.gaze_target)
                self._scene_handles.append(node(f"/gaze_targets/{ci}", at, lambda ci=ci, at=at: (
                    scene_api.add_icosphere(f"/gaze_targets/{ci}", TARGET_RADIUS, GAZE_COLOUR, position=at))))
                if eye_point(case.model, case.model.q_home) is not None:
                    gaze = node(f"/gaze/{ci}", "gaze", lambda ci=ci: scene_api.add_line_segments(
                        f"/gaze/{ci}", np.zeros((1, 2, 3)), GAZE_COLOUR, thickness=0.003))
            self._gaze.append(gaze)
        if traces:              # every case's effector path in one node: one handle, one message
            segments = np.concatenate(traces)
            self._scene_handles.append(node("/traces", _digest(segments), lambda: scene_api.add_line_segments(
                "/traces", segments, _rgb(TRACE_COLOUR), thickness=0.004)))
        for name, (_, handle) in self._nodes.items():
            if name not in nodes:
                handle.remove()
        self._nodes = nodes
        self.show_person(self.person)
        for ci in range(len(self.cases)):
            self._place(ci)

    def _place(self, ci: int) -> None:
        """Case ci's shapes (and gaze line) at the current frame."""
        case, q = self.cases[ci], self.posture(ci)
        for h, pose in zip(self._people[ci], shape_poses(case.model, q), strict=True):
            if not np.array_equal(h.position, pose[:3, 3]):     # a shape that did not move costs nothing
                h.position = tuple(pose[:3, 3])
            rotation = wxyz(pose[:3, :3])
            if not np.array_equal(h.wxyz, rotation):
                h.wxyz = tuple(rotation)
        if self._gaze[ci] is not None:
            eye = eye_point(case.model, q)
            self._gaze[ci].points = np.array([[eye, case.gaze_target]])

    def _frame_camera(self, clients: bool) -> None:
        """The camera that frames the scene, its targets and its people from the front left,
        above: the initial one (a browser that connects), and with ``clients`` every connected
        browser's (each for its own field of view)."""
        pts = self.framed_points()
        cameras = [self.server.initial_camera]
        if clients:
            cameras += [client.camera for client in self.server.get_clients().values()]
        for camera in cameras:
            position, look_at = framing(pts, float(camera.fov))
            camera.position = tuple(position)   # a browser's camera carries its look-at along: set after
            camera.look_at = tuple(look_at)
