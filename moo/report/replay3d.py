"""The report's 3-D replay of a design: its scene and its people playing their planned
trajectories, in a few hundred KB of the page, drawn by a small WebGL viewer
(``replay3d.js``, package data, inlined) that needs nothing but the page.

The payload (:func:`replay_payload`) is JSON. Its arrays are little-endian typed arrays in
base64 (``blobs``), each distinct array stored once and referred to by ``{"blob", "dtype",
"shape"}`` (:func:`decode`): a shape that two people or two tasks share, or two identical
trajectories, are one blob.

* geometries: triangle meshes from :mod:`moo.geometry` (a scene's obstacles in the world,
  a model's shapes in their own frames); vertices as uint16 over the mesh's own box, faces as
  uint16 (uint32 beyond 65,535 vertices). A scene mesh above ``MAX_MESH_FACES`` triangles is
  thinned by vertex clustering (:func:`bounded_mesh`).
* cases: one per (person, task), its shapes' poses at every kept frame, positions as uint16 over
  the payload's box and rotations as int16 unit quaternions (w, x, y, z); its effector's trace
  and, when it has eyes and a gaze target, its eye point per frame.
* frames: every ``stride``-th planner step of each trajectory and its last one, the stride
  chosen so that no case keeps more than ``MAX_FRAMES``.

:func:`make_replay` re-plans the knee design (``moo.study.plan_design``, the archive's seed: the
trajectories of the run) and writes ``plots/replay_knee.json``; read without the study's code,
it keeps the file the run wrote, as the report keeps the run's pictures.
:func:`replay_html` is the page fragment: the canvas, its controls, the payload, the viewer.
"""

from __future__ import annotations

import base64
import json
import math
import re
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np
import trimesh

from ergo.evaluate import Case
from kinematics import draw
from kinematics.errors import InputError
from kinematics.model import PlanarRobot
from kinematics.scene import Scene

from ..folder import check_entry, make_dir, write_file
from ..geometry import Mesh, effector_trace, eye_point, scene_meshes, shape_mesh, shape_poses, wxyz
from ..search.results import StudyResult
from ..study import Study, plan_design
from ..text import css_colour, html_text, terminal_text
from .decision import select_designs
from .style import COLOURS

FORMAT = "cedo-replay/1"
REPLAY = "replay_knee.json"
MAX_FRAMES = 120            # per case: a long trajectory is shown every stride-th step
MAX_MESH_FACES = 20_000     # per scene mesh: CAD beyond this is thinned for the page
FPS = 20.0                  # planner steps per second when playing, as in ``cedo view``
MARKER_RADIUS = 0.02        # [m] the targets' spheres
U16 = 65535
I16 = 32767


def _colour(name: str) -> str:
    named = {"green": "#008000", "crimson": "#dc143c", "purple": "#800080"}
    return named.get(name, name)


# --------------------------------------------------------------------------- arrays
class _Blobs:
    """Distinct arrays as base64, and distinct geometries, each stored once."""

    def __init__(self) -> None:
        self.items: list[str] = []
        self._index: dict[str, int] = {}
        self.geometries: list[dict] = []
        self._geometry_index: dict[str, int] = {}

    def geometry(self, mesh: Mesh) -> int:
        """The index of a mesh's geometry, added unless an equal one is there."""
        g = _geometry(self, mesh)
        k = self._geometry_index.setdefault(json.dumps(g), len(self.geometries))
        if k == len(self.geometries):
            self.geometries.append(g)
        return k

    def ref(self, array: np.ndarray, dtype: str) -> dict:
        a = np.ascontiguousarray(array, dtype=np.dtype(dtype).newbyteorder("<"))
        text = base64.b64encode(a.tobytes()).decode("ascii")
        k = self._index.setdefault(text, len(self.items))
        if k == len(self.items):
            self.items.append(text)
        return {"blob": k, "dtype": dtype, "shape": list(a.shape)}


def decode(payload: dict, ref: dict) -> np.ndarray:
    """The array a payload's ``{"blob", "dtype", "shape"}`` refers to."""
    raw = base64.b64decode(payload["blobs"][ref["blob"]])
    return np.frombuffer(raw, dtype=np.dtype(ref["dtype"]).newbyteorder("<")).reshape(ref["shape"])


def quantise(points: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Points (..., 3) [m] as uint16 over a box (2, 3)."""
    lo, span = box[0], np.maximum(box[1] - box[0], 1e-9)
    return np.round(np.clip((points - lo) / span, 0.0, 1.0) * U16).astype(np.uint16)


def unquantise(values: np.ndarray, box: Sequence) -> np.ndarray:
    """The points [m] that :func:`quantise` stored (within half a step: box size / 131,070)."""
    box = np.asarray(box, float)
    return box[0] + np.asarray(values, float) / U16 * np.maximum(box[1] - box[0], 1e-9)


def bounded_mesh(mesh: Mesh, max_faces: int = MAX_MESH_FACES) -> Mesh:
    """The mesh, or above ``max_faces`` triangles a coarser one: vertices merged on a grid
    (vertex clustering), the grid's cell doubled until few enough triangles remain."""
    if len(mesh.faces) <= max_faces:
        return mesh
    lo, hi = mesh.bounds
    cell = float(np.linalg.norm(hi - lo)) / math.sqrt(max_faces)
    while True:
        keys = np.floor((mesh.vertices - lo) / cell).astype(np.int64)
        _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.reshape(-1)
        faces = inverse[mesh.faces]
        faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]
        faces = np.unique(faces, axis=0)
        if len(faces) <= max_faces:
            vertices = np.zeros((len(first), 3))
            np.add.at(vertices, inverse, mesh.vertices)
            vertices /= np.bincount(inverse, minlength=len(first))[:, None]
            return Mesh(mesh.name, vertices, faces)
        cell *= 2.0


def _geometry(blobs: _Blobs, mesh: Mesh) -> dict:
    lo, hi = mesh.bounds
    box = np.array([lo, np.maximum(hi, lo + 1e-9)])
    faces = np.asarray(mesh.faces)
    return {"vertices": blobs.ref(quantise(mesh.vertices, box), "uint16"),
            "faces": blobs.ref(faces, "uint16" if len(mesh.vertices) <= U16 + 1 else "uint32"),
            "box": box.round(6).tolist()}


# --------------------------------------------------------------------------- the payload
def kept_frames(length: int, stride: int) -> np.ndarray:
    """The planner steps a trajectory of ``length`` postures keeps: every stride-th and the last."""
    steps = np.arange(0, length, stride)
    return steps if steps[-1] == length - 1 else np.append(steps, length - 1)


def _case_text(case: Case) -> str:
    r = case.result
    text = f"{case.label} / {case.task}: {r.status.value.replace('_', ' ')} in {r.n_steps} steps"
    return text if r.reached else text + f", {r.distance:.3f} m short"


def replay_payload(scene: Scene, cases: Sequence[Case], *, title: str = "") -> dict:
    """The replay of a planned design (``moo.study.plan_design``'s scene and cases) as JSON.

    Returns
    -------
    dict : ``format``, ``title``, ``fps``, ``stride``, ``n_frames`` (the timeline's length),
        ``box`` (2, 3) [m], ``floor`` [m], ``blobs``, ``geometries``, ``scene``, ``markers``,
        ``marker``, ``people``, ``tasks``, ``cases`` (see the module's description)
    """
    blobs = _Blobs()
    longest = max((len(c.result.path) for c in cases), default=1)
    stride = max(1, math.ceil((longest - 1) / (MAX_FRAMES - 1)))
    meshes = [bounded_mesh(m) for m in scene_meshes(scene)]
    markers = [{"name": name, "kind": "target", "position": np.asarray(t.position, float).tolist(),
                "colour": _colour(draw.TARGET_COLOUR)} for name, t in scene.targets.items()]
    for c in cases:
        if c.gaze_target is not None and all(not np.allclose(m["position"], c.gaze_target) for m in markers):
            markers.append({"name": f"gaze of {c.label} / {c.task}", "kind": "gaze",
                            "position": np.asarray(c.gaze_target, float).tolist(), "colour": _colour(draw.GAZE_COLOUR)})
    planned = []
    points = [m.vertices for m in meshes] + [np.array([m["position"] for m in markers]).reshape(-1, 3)]
    for c in cases:
        steps = kept_frames(len(c.result.path), stride)
        poses = np.array([shape_poses(c.model, c.result.path[s]) for s in steps])       # (n, S, 4, 4)
        trace = effector_trace(c.model, c.result.path[steps], c.effector)
        eyes = None
        if c.gaze_target is not None and eye_point(c.model, c.model.q_home) is not None:
            eyes = np.array([eye_point(c.model, c.result.path[s]) for s in steps])
        planned.append((c, steps, poses, trace, eyes))
        points += [poses[:, :, :3, 3].reshape(-1, 3), trace] + ([eyes] if eyes is not None else [])
        # the shapes' extent about their centres, so that the box holds the people whole
        reach = max((float(np.abs(shape_mesh(s).vertices).max()) for s in c.model.body.shapes), default=0.0)
        centres = poses[:, :, :3, 3].reshape(-1, 3)
        points += [centres.min(axis=0, keepdims=True) - reach, centres.max(axis=0, keepdims=True) + reach]
    P = np.vstack([p for p in points if len(p)]) if any(len(p) for p in points) else np.zeros((1, 3))
    box = np.array([P.min(axis=0) - 0.05, P.max(axis=0) + 0.05])
    people = list(dict.fromkeys(c.label for c in cases))
    out_cases = []
    for c, steps, poses, trace, eyes in planned:
        planar = isinstance(c.model, PlanarRobot)
        person = people.index(c.label)
        shapes = []
        for shape in c.model.body.shapes:
            colour = COLOURS[person % len(COLOURS)] if planar else draw.part_colour(shape.part)
            shapes.append({"name": shape.name, "geometry": blobs.geometry(shape_mesh(shape)),
                           "colour": colour})
        quats = np.array([[wxyz(p[:3, :3]) for p in frame] for frame in poses])
        quats *= np.where(quats[..., :1] < 0, -1.0, 1.0)                    # w >= 0: one sign per rotation
        out_cases.append({
            "label": c.label, "task": c.task, "person": person, "robot": planar, "status": c.result.status.value,
            "reached": bool(c.result.reached), "n_steps": int(c.result.n_steps), "text": _case_text(c),
            "steps": blobs.ref(steps, "uint32"), "shapes": shapes,
            "positions": blobs.ref(quantise(poses[:, :, :3, 3], box), "uint16"),
            "rotations": blobs.ref(np.round(quats * I16).astype(np.int16), "int16"),
            "trace": blobs.ref(quantise(trace, box), "uint16"),
            "eyes": None if eyes is None else blobs.ref(quantise(eyes, box), "uint16"),
            "gaze": None if c.gaze_target is None else np.asarray(c.gaze_target, float).tolist(),
            "target": np.asarray(c.target, float).tolist(),
        })
    scene_items = [{"name": m.name, "geometry": blobs.geometry(m), "colour": draw.SCENE_COLOUR}
                   for m in meshes]
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=MARKER_RADIUS)
    marker = blobs.geometry(Mesh("marker", np.asarray(sphere.vertices), np.asarray(sphere.faces)))
    return {
        "format": FORMAT, "title": title, "fps": FPS, "stride": stride,
        "n_frames": max((len(kept_frames(len(c.result.path), stride)) for c in cases), default=1),
        "box": box.round(6).tolist(), "floor": float(min(0.0, box[0, 2] + 0.05)),
        "blobs": blobs.items, "geometries": blobs.geometries, "scene": scene_items, "markers": markers,
        "marker": marker, "people": people, "tasks": list(dict.fromkeys(c.task for c in cases)),
        "trace_colour": _colour(draw.TRACE_COLOUR), "gaze_colour": _colour(draw.GAZE_COLOUR), "cases": out_cases,
        "legend": _legend(out_cases, scene_items, markers),
    }


def _legend(cases: list, scene_items: list, markers: list) -> list:
    """[(colour, text)]: the body parts (or the robots), the scene, the targets, the lines."""
    items: dict = {}
    for c in cases:
        for s in c["shapes"]:
            part = s["name"].removeprefix("left_").removeprefix("right_").replace("_", " ")
            text = c["label"] if c["robot"] else part
            items.setdefault((s["colour"], text), None)
    out = [list(k) for k in items]
    if scene_items:
        out.append([draw.SCENE_COLOUR, "scene (see-through)"])
    out += [[m["colour"], f"{m['kind']}: {m['name']}"] for m in markers]
    out.append([_colour(draw.TRACE_COLOUR), "effector's path so far"])
    if any(c["gaze"] is not None for c in cases):
        out.append([_colour(draw.GAZE_COLOUR), "line of sight"])
    return out


def case_poses(payload: dict, k: int) -> np.ndarray:
    """(n, S, 4, 4) the poses of case k's shapes at its kept frames, decoded from the payload."""
    case = payload["cases"][k]
    positions = unquantise(decode(payload, case["positions"]), payload["box"])
    q = decode(payload, case["rotations"]).astype(float) / I16
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    out = np.zeros(q.shape[:-1] + (4, 4))
    out[..., 0, :3] = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1)
    out[..., 1, :3] = np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1)
    out[..., 2, :3] = np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)
    out[..., :3, 3] = positions
    out[..., 3, 3] = 1.0
    return out


# --------------------------------------------------------------------------- the file and the page
def make_replay(result: StudyResult, folder: str | Path) -> Path | None:
    """Write the knee design's replay, ``folder/replay_knee.json``; return its path.

    The design is re-planned from the result's seed when the study's code is at hand; without
    it (a ``StudySummary``) the file the run wrote is kept, here or in ``result.out / "plots"``.
    None when there is no front, or no code and no file.
    """
    folder = Path(folder)
    selected = select_designs(result)
    if "knee" not in selected:
        return None
    if not isinstance(result.study, Study):
        places = [folder] + ([Path(result.out) / "plots"] if result.out is not None else [])
        return next((p / REPLAY for p in places if (p / REPLAY).is_file()), None)
    index = selected["knee"]
    labels = [name for name, i in selected.items() if i == index]
    scene, cases = plan_design(result.study, result.X[index], result.seed)
    payload = replay_payload(scene, cases, title=f"design #{index} ({', '.join(labels)})")
    folder = make_dir(folder.parent, folder.name)
    return write_file(folder, REPLAY, json.dumps(payload, separators=(",", ":")))


MAX_REPLAY_BYTES = 200_000_000      # a replay file beyond this is not one cedo wrote
_DTYPES = {"uint8": 1, "uint16": 2, "int16": 2, "uint32": 4, "float32": 4}
_B64 = re.compile(r"[A-Za-z0-9+/]*={0,2}")


class _BadReplay(Exception):
    """What is wrong with a replay file (turned into one InputError naming it)."""


def _need(ok: bool, what: str) -> None:
    if not ok:
        raise _BadReplay(what)


def _str(value: object, what: str, limit: int = 10_000) -> str:
    _need(isinstance(value, str) and len(value) <= limit, f"{what} is not text")
    return value


def _int(value: object, what: str, low: int, high: int) -> int:
    _need(isinstance(value, int) and not isinstance(value, bool) and low <= value <= high,
          f"{what} is not an integer {low}..{high}")
    return value


def _finite(value: object, what: str, n: int | None = None) -> list:
    values = value if n is not None else [value]
    _need(isinstance(values, list) and (n is None or len(values) == n)
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values),
          f"{what} is not {'a finite number' if n is None else f'{n} finite numbers'}")
    return value


def _list(value: object, what: str, limit: int = 100_000) -> list:
    _need(isinstance(value, list) and len(value) <= limit, f"{what} is not a list (of at most {limit})")
    return value


def _dict(value: object, what: str) -> dict:
    _need(isinstance(value, dict), f"{what} is not an object")
    return value


def _colour_of(value: object, what: str) -> str:
    try:
        return css_colour(value, what)
    except InputError as exc:
        raise _BadReplay(str(exc)) from None


def check_replay(payload: object) -> dict:
    """A replay payload checked against its schema (types, finite numbers, indices in range,
    arrays whose bytes match their shape) with every colour parsed and written as ``#rrggbb``:
    the payload as the page may embed it. A ``_BadReplay`` names what is wrong."""
    p = _dict(payload, "the payload")
    _need(p.get("format") == FORMAT, f"its format is not {FORMAT!r}")
    _str(p.get("title", ""), "title")
    _finite(p.get("fps"), "fps")
    _need(p["fps"] > 0, "fps is not positive")
    _int(p.get("stride"), "stride", 1, 10**9)
    _int(p.get("n_frames"), "n_frames", 1, 10**6)
    _need(isinstance(p.get("box"), list) and len(p["box"]) == 2, "box is not two corners")
    for k in (0, 1):
        _finite(p["box"][k], f"box[{k}]", 3)
    _finite(p.get("floor"), "floor")
    blobs = _list(p.get("blobs"), "blobs")
    sizes = []
    for k, b in enumerate(blobs):
        _need(isinstance(b, str) and len(b) % 4 == 0 and _B64.fullmatch(b) is not None, f"blobs[{k}] is not base64")
        sizes.append(len(b) // 4 * 3 - len(b) + len(b.rstrip("=")))

    def ref(value: object, what: str, width: int | None = None) -> None:
        r = _dict(value, what)
        _need(r.get("dtype") in _DTYPES, f"{what}.dtype is not one of {', '.join(_DTYPES)}")
        _int(r.get("blob"), f"{what}.blob", 0, len(blobs) - 1)
        shape = _list(r.get("shape"), f"{what}.shape", 8)
        _need(all(isinstance(n, int) and not isinstance(n, bool) and 0 <= n <= 10**9 for n in shape),
              f"{what}.shape is not a list of sizes")
        _need(math.prod(shape) * _DTYPES[r["dtype"]] == sizes[r["blob"]], f"{what}: its blob does not hold its shape")
        _need(width is None or (len(shape) >= 1 and shape[-1] == width), f"{what}: its last axis is not {width}")

    geometries = _list(p.get("geometries"), "geometries")
    for k, g in enumerate(geometries):
        _dict(g, f"geometries[{k}]")
        ref(g.get("vertices"), f"geometries[{k}].vertices", 3)
        ref(g.get("faces"), f"geometries[{k}].faces", 3)
        _need(isinstance(g.get("box"), list) and len(g["box"]) == 2, f"geometries[{k}].box is not two corners")
        for j in (0, 1):
            _finite(g["box"][j], f"geometries[{k}].box[{j}]", 3)
    n_geometries = len(geometries)
    _int(p.get("marker"), "marker", 0, max(n_geometries - 1, 0))
    for k, item in enumerate(_list(p.get("scene"), "scene")):
        _dict(item, f"scene[{k}]")
        _str(item.get("name"), f"scene[{k}].name")
        _int(item.get("geometry"), f"scene[{k}].geometry", 0, n_geometries - 1)
        item["colour"] = _colour_of(item.get("colour"), f"scene[{k}].colour")
    for k, m in enumerate(_list(p.get("markers"), "markers")):
        _dict(m, f"markers[{k}]")
        _str(m.get("name"), f"markers[{k}].name")
        _str(m.get("kind"), f"markers[{k}].kind")
        _finite(m.get("position"), f"markers[{k}].position", 3)
        m["colour"] = _colour_of(m.get("colour"), f"markers[{k}].colour")
    for key in ("people", "tasks"):
        for k, v in enumerate(_list(p.get(key), key)):
            _str(v, f"{key}[{k}]")
    p["trace_colour"] = _colour_of(p.get("trace_colour"), "trace_colour")
    p["gaze_colour"] = _colour_of(p.get("gaze_colour"), "gaze_colour")
    for k, c in enumerate(_list(p.get("cases"), "cases")):
        what = f"cases[{k}]"
        _dict(c, what)
        for key in ("label", "task", "status", "text"):
            _str(c.get(key), f"{what}.{key}")
        _int(c.get("person"), f"{what}.person", 0, max(len(p["people"]) - 1, 0))
        _need(isinstance(c.get("robot"), bool) and isinstance(c.get("reached"), bool), f"{what}: robot, reached")
        _int(c.get("n_steps"), f"{what}.n_steps", 0, 10**9)
        ref(c.get("steps"), f"{what}.steps")
        ref(c.get("positions"), f"{what}.positions", 3)
        ref(c.get("rotations"), f"{what}.rotations", 4)
        ref(c.get("trace"), f"{what}.trace", 3)
        if c.get("eyes") is not None:
            ref(c["eyes"], f"{what}.eyes", 3)
        for key in ("gaze", "target"):
            if c.get(key) is not None:
                _finite(c[key], f"{what}.{key}", 3)
        for j, shape in enumerate(_list(c.get("shapes"), f"{what}.shapes")):
            _dict(shape, f"{what}.shapes[{j}]")
            _str(shape.get("name"), f"{what}.shapes[{j}].name")
            _int(shape.get("geometry"), f"{what}.shapes[{j}].geometry", 0, n_geometries - 1)
            shape["colour"] = _colour_of(shape.get("colour"), f"{what}.shapes[{j}].colour")
    legend = _list(p.get("legend"), "legend")
    for k, item in enumerate(legend):
        _need(isinstance(item, list) and len(item) == 2, f"legend[{k}] is not [colour, text]")
        legend[k] = [_colour_of(item[0], f"legend[{k}] colour"), _str(item[1], f"legend[{k}] text")]
    return p


def read_replay(path: str | Path) -> dict:
    """A replay file read and checked (:func:`check_replay`); an InputError naming it otherwise."""
    path = Path(path)
    check_entry(path)
    try:
        if path.stat().st_size > MAX_REPLAY_BYTES:
            raise _BadReplay(f"it is larger than {MAX_REPLAY_BYTES} bytes")
        payload = json.loads(path.read_bytes().decode("utf-8"), parse_constant=_not_json)
        return check_replay(payload)
    except (_BadReplay, ValueError, RecursionError) as exc:
        why = str(exc) if isinstance(exc, _BadReplay) else f"it is not JSON ({type(exc).__name__})"
        raise InputError(f"replay file={terminal_text(repr(str(path)))}: {terminal_text(why)}; it is not a replay "
                         "cedo wrote (delete it, or redraw it with 'cedo report --study')") from None


def _not_json(name: str) -> None:
    raise ValueError(f"{name} is not JSON")


def viewer_script() -> str:
    """The viewer's JavaScript (package data)."""
    return resources.files(__package__).joinpath("replay3d.js").read_text(encoding="utf-8")


def _options(values: Sequence[str], first: str | None, selected: int | None = None) -> str:
    """Options "" (``first``: every one) then 0, 1, ... for the values; ``selected`` chosen."""
    items = [f'<option value="">{html_text(first)}</option>'] if first else []
    items += [f'<option value="{k}"{" selected" if k == selected else ""}>{html_text(v)}</option>'
              for k, v in enumerate(values)]
    return "".join(items)


def replay_html(path: str | Path, *, script: bool = True) -> str:
    """The page fragment of a replay file: canvas, controls, the payload (JSON in a script
    element of its own type, never run) and, with ``script``, the viewer."""
    payload = read_replay(path)
    # the checked payload, its colours parsed: JSON that cannot close its script element
    safe = json.dumps(payload, separators=(",", ":")).replace("<", "\\u003c")
    tasks = payload.get("tasks", [])
    return (
        '<div class="cedo-replay">'
        '<canvas class="cedo-replay-canvas" width="960" height="540"></canvas>'
        '<div class="cedo-replay-controls">'
        '<button type="button" class="cedo-replay-play">Play</button> '
        f'<input type="range" class="cedo-replay-frame" min="0" max="{max(payload["n_frames"] - 1, 0)}" value="0" '
        'step="1" aria-label="frame"> '
        '<label>person <select class="cedo-replay-person">'
        f'{_options(payload.get("people", []), "everyone")}</select></label> '
        '<label>task <select class="cedo-replay-task">'
        f'{_options(tasks, "every task" if len(tasks) > 1 else None, 0)}</select></label> '
        '<span class="cedo-replay-status note"></span></div>'
        '<div class="cedo-replay-legend note"></div>'
        f'<script type="application/json" class="cedo-replay-data">{safe}</script>'
        + (f"<script>{viewer_script()}</script>" if script else "")
        + "</div>"
    )
