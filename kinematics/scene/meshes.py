"""Triangle meshes for obstacles: validated (vertices, faces) arrays from trimesh objects, pairs
of arrays, or CAD files: what trimesh reads (STL, OBJ, PLY, OFF, GLB/glTF) through trimesh, and
3DS, COLLADA (.dae) and FBX through assimp (the ``assimp-py`` binding, which carries the assimp
library in its wheel). Both are imported only when a mesh is read."""

from __future__ import annotations

import io
import os
import struct
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import InputError, check_finite_array, fail
from kinematics.scene.gltf_layout import check_gltf_layout


def check_mesh_arrays(field_name: str, vertices: ArrayLike, faces: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Validate a triangle mesh.

    Parameters
    ----------
    field_name : str, names the mesh in error messages
    vertices : (V, 3) float, finite, non-empty [m]
    faces : (F, 3) integer vertex indices (floats holding whole numbers are accepted), non-empty,
        with at least one face of non-zero area

    Returns
    -------
    vertices : (V, 3) float64 [m]
    faces : (F, 3) int64
    """
    V = check_finite_array(f"{field_name}.vertices", vertices)
    if V.ndim != 2 or V.shape[1] != 3 or len(V) == 0:
        raise fail(f"{field_name}.vertices", f"array of shape {V.shape}", "expected a non-empty (V, 3) array [m]")
    try:
        F0 = np.asarray(faces)
    except (TypeError, ValueError):
        raise fail(f"{field_name}.faces", faces, "expected an integer (F, 3) array") from None
    if F0.ndim != 2 or F0.shape[1] != 3 or len(F0) == 0:
        raise fail(f"{field_name}.faces", f"array of shape {F0.shape}", "expected a non-empty (F, 3) array "
                                                                        "of vertex indices (an empty mesh has none)")
    if not np.issubdtype(F0.dtype, np.integer):
        if not (np.issubdtype(F0.dtype, np.floating) and np.all(np.isfinite(F0)) and np.all(F0 == np.round(F0))):
            raise fail(f"{field_name}.faces", f"array of dtype {F0.dtype}", "expected integer vertex indices")
    F = F0.astype(np.int64)
    if F.min() < 0 or F.max() >= len(V):
        raise fail(f"{field_name}.faces", f"indices in {F.min()}..{F.max()}", f"expected indices in 0..{len(V) - 1}")
    area = np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    if not np.any(area > 0):
        raise fail(f"{field_name}", f"{len(F)} faces", "every face is degenerate (zero area); the mesh is empty")
    return V, F


def mesh_arrays(field_name: str, mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3) [m], faces (F, 3) int64) of a ``trimesh.Trimesh``, a ``trimesh.Scene``
    (its geometry concatenated in the scene's frame) or a pair (vertices, faces), validated by
    :func:`check_mesh_arrays`."""
    import trimesh

    if isinstance(mesh, trimesh.Scene):
        mesh = mesh.to_geometry() if hasattr(mesh, "to_geometry") else mesh.dump(concatenate=True)
    if isinstance(mesh, trimesh.Trimesh):
        return check_mesh_arrays(field_name, mesh.vertices, mesh.faces)
    if isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        return check_mesh_arrays(field_name, mesh[0], mesh[1])
    raise fail(field_name, mesh, "expected a trimesh.Trimesh, a trimesh.Scene or (vertices (V, 3), faces (F, 3))")


# What trimesh's decoders raise on a damaged file (found by fuzzing, tests/kinematics/
# test_fuzz_meshes.py): ValueError, KeyError and IndexError on a malformed header or body,
# struct.error and OSError (EINVAL from numpy.fromfile) on bad counts in a binary file,
# OverflowError on an inf count, UnboundLocalError from the PLY header parser on a missing element,
# TypeError from numpy on a PLY property type it does not know, NotImplementedError on a format
# version trimesh does not read (a glTF 1 header), AssertionError from the glTF reader, which checks
# its buffer views with assert (gltf_layout refuses those files first; the assert stays a backstop).
_TRIMESH_READ_ERRORS = (ValueError, KeyError, IndexError, TypeError, struct.error, OSError, OverflowError,
                        UnboundLocalError, NotImplementedError, AssertionError)
_GLTF_FORMATS = ("glb", "gltf")


# Formats read through assimp rather than trimesh (trimesh reads none of them without optional
# packages; 3DS is the paper's own format).
ASSIMP_FORMATS = ("3ds", "dae", "fbx")
_TEXT_ONLY_FORMATS = ("obj", "off")    # always text (STL and PLY may be binary)

# assimp's scene is Y-up by its convention (it turns a Z-up 3DS or a Z_UP COLLADA file so that
# their up is +Y, in the root node's transform); cedo is Z-up: +Y up becomes +Z up.
_Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
UP_AXES = ("z", "y")


# The mesh files last read, by file version (_read_cached): a study reads a few files into every
# design; a bound so that a long session reading many files does not grow without end.
_READ_KEEP = 32
_READ: OrderedDict = OrderedDict()


def read_mesh_file(field_name: str, path: Any, up: str = "z") -> tuple[np.ndarray, np.ndarray]:
    """Read a triangle mesh from a CAD file: STL, OBJ, PLY, OFF, GLB/glTF (trimesh), 3DS, DAE,
    FBX (assimp).

    Scene files (GLB, glTF, multi-object OBJ, 3DS, DAE, FBX) are flattened into one mesh with
    their node transforms applied. An assimp file comes out in the frame its own header
    declares, turned into cedo's Z-up: a 3DS file is Z-up, a COLLADA file's ``<unit>`` and
    ``<up_axis>`` are honoured (assimp applies them), an FBX file's axes are as assimp reads them.

    Parameters
    ----------
    field_name : str, names the path in error messages
    path : str or os.PathLike
    up : "z" (default) keeps the coordinates as read; "y" says the model was drawn with +Y up
        (as glTF and many modelling tools are) and turns it so that its +Y is cedo's +Z

    Returns
    -------
    vertices : (V, 3) float64, in the file's units
    faces : (F, 3) int64

    Raises
    ------
    InputError
        The file is missing, not a file, of a format trimesh cannot read, unreadable,
        corrupt, or holds no triangles; the message names the file.
    """
    import trimesh

    if up not in UP_AXES:
        raise fail(f"{field_name}.up", up, "expected 'z' (the file is Z-up, as cedo) or 'y' (turned to Z-up)")
    try:
        path = os.fspath(path)
    except TypeError:
        raise fail(field_name, path, "expected a file path (str or os.PathLike)") from None
    if not os.path.exists(path):
        raise fail(field_name, path, "no such file")
    if not os.path.isfile(path):
        raise fail(field_name, path, "not a regular file")
    if os.path.getsize(path) == 0:
        raise fail(field_name, path, "the file is empty")
    ext = os.path.basename(path).lower().rsplit(".", 1)[-1] if "." in os.path.basename(path) else ""
    formats = sorted(set(trimesh.available_formats()) | set(ASSIMP_FORMATS))
    if ext not in formats:
        raise fail(field_name, path, "unknown mesh format; readable: " + ", ".join(formats))
    V, F = _read_cached(field_name, path, ext)
    if up == "y":
        V = V @ _Y_UP_TO_Z_UP.T
    return V, F


def _read_cached(field_name: str, path: str, ext: str) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a file, read once per version of it and process: a study builds the
    same mesh files into every design's scene, and parsing them is most of a scene's build.
    A version is the file's (device, inode, size, modification time in ns), so an edited file
    is read again. Returns fresh copies (the caller may write to them)."""
    st = os.stat(path)
    key = (os.path.realpath(path), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
    got = _READ.get(key)
    if got is None:
        got = _read_with_assimp(field_name, path) if ext in ASSIMP_FORMATS else _read_with_trimesh(field_name, path)
        _READ[key] = got
        while len(_READ) > _READ_KEEP:
            _READ.popitem(last=False)
    else:
        _READ.move_to_end(key)
    return got[0].copy(), got[1].copy()


def _read_with_trimesh(field_name: str, path: str) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a file trimesh reads, validated; InputError naming the file."""
    import trimesh

    source, kind, ext = path, {}, path.lower().rsplit(".", 1)[-1]
    if ext in _TEXT_ONLY_FORMATS:
        raw = Path(path).read_bytes()
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError:
            # trimesh would guess the encoding with charset_normalizer when that optional package
            # is installed, and fail without it; Latin-1 (CAD comments in an accented language)
            # reads every byte, so the result no longer depends on what else is installed.
            source, kind = io.BytesIO(raw.decode("latin-1").encode("utf-8")), {"file_type": ext}
    elif ext in _GLTF_FORMATS:
        # a glTF's counts are checked against its bytes before trimesh sizes arrays by them;
        # its materials are not read (cedo takes the geometry only, and an image is one more
        # decoder fed with the file's bytes)
        check_gltf_layout(field_name, path, Path(path).read_bytes())
        kind = {"skip_materials": True}
    try:
        loaded = trimesh.load(source, force="mesh", **kind)
    except _TRIMESH_READ_ERRORS as exc:
        raise fail(field_name, path, f"trimesh could not read it ({type(exc).__name__}: {exc})") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise fail(field_name, path, "the file holds no triangles (empty or corrupt mesh)")
    try:
        return check_mesh_arrays(field_name, loaded.vertices, loaded.faces)
    except InputError as exc:
        raise fail(field_name, path, f"the mesh read from it is invalid: {exc}") from None


def _read_with_assimp(field_name: str, path: str) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a file assimp reads, every mesh of every node placed by the node's
    transform (composed from the root), in cedo's Z-up; InputError naming the file."""
    try:
        import assimp_py
    except ImportError:
        raise fail(field_name, path, "reading .3ds, .dae and .fbx needs the assimp-py package: "
                                     "pip install assimp-py") from None
    try:
        scene = assimp_py.import_file(path, assimp_py.Process_Triangulate)
    except (RuntimeError, ValueError, OSError, MemoryError) as exc:
        raise fail(field_name, path, f"assimp could not read it ({type(exc).__name__}: {exc})") from None
    meshes = list(scene.meshes)
    parts_V, parts_F, n = [], [], 0
    stack = [(scene.root_node, np.eye(4))] if scene.root_node is not None else []
    while stack:
        node, parent = stack.pop()
        # assimp's matrices are row-major with the translation in the last column
        M = parent @ np.asarray(node.transformation, dtype=float)
        for i in node.mesh_indices:
            mesh = meshes[i]
            V = np.asarray(mesh.vertices, dtype=float).reshape(-1, 3)
            idx = np.asarray(mesh.indices, dtype=np.int64)
            if len(V) == 0 or len(idx) == 0 or len(idx) % 3:
                continue            # points or lines, or a polygon Triangulate left: not a surface
            parts_V.append(V @ M[:3, :3].T + M[:3, 3])
            parts_F.append(idx.reshape(-1, 3) + n)
            n += len(V)
        stack.extend((child, M) for child in node.children)
    if not parts_V:
        raise fail(field_name, path, "the file holds no triangles (empty or corrupt mesh)")
    V = np.concatenate(parts_V) @ _Y_UP_TO_Z_UP.T
    try:
        return check_mesh_arrays(field_name, V, np.concatenate(parts_F))
    except InputError as exc:
        raise fail(field_name, path, f"the mesh read from it is invalid: {exc}") from None
