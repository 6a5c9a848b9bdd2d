"""The layout of a glTF 2 file (``.glb`` or ``.gltf``), checked before trimesh reads it.

trimesh trusts a glTF's counts: an accessor's ``count`` sizes the array it builds, a buffer
view's ``byteOffset`` and ``byteLength`` slice the data, and where they disagree with the bytes
in the file it stops on an ``assert`` (an ``AssertionError``, or nothing at all under
``python -O``) or allocates what the count claims (an accessor without a buffer view becomes
``np.zeros(count)``: 10⁹ items is gigabytes). A mesh file may come from anyone, so
:func:`check_gltf_layout` reads the container and the JSON itself and refuses, with an
InputError naming the file and the entry, every count, offset or length that reaches past the
bytes the file holds, and more accessor data than :data:`MAX_ACCESSOR_BYTES` in all. Nothing is
allocated from a count before it is checked. What it leaves to trimesh (a glTF 1 file, a wrong
magic number, a mesh whose data are in range but not a surface) trimesh refuses on its own.

trimesh also reads geometry it cannot decode as if it were plain: a Draco-compressed primitive
(without the optional DracoPy) becomes placeholder zeros, meshopt-compressed views are read as
raw floats, and quantized positions (``KHR_mesh_quantization``: normalised integers) come out
32767 times too large. So a file whose ``extensionsRequired`` names an extension that changes
how geometry is stored, or one cedo does not know, is refused (the glTF 2 specification asks a
loader to refuse what it cannot honour), and so is a ``POSITION`` that is not plain floats.
"""

from __future__ import annotations

import base64
import binascii
import json
import os
import struct
from pathlib import Path
from typing import Any
from urllib.parse import unquote

from kinematics.errors import InputError, fail

_GLB_MAGIC, _JSON_CHUNK, _BIN_CHUNK = b"glTF", 0x4E4F534A, 0x004E4942
_COMPONENT_BYTES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}

# Required extensions that change the geometry's bytes: trimesh would misread them (see above).
_GEOMETRY_EXTENSIONS = {"KHR_draco_mesh_compression": "Draco compression",
                        "EXT_meshopt_compression": "meshopt compression",
                        "KHR_meshopt_compression": "meshopt compression",
                        "KHR_mesh_quantization": "quantized vertices",
                        "EXT_mesh_gpu_instancing": "GPU instancing"}
# Required extensions that only change how a surface looks: geometry reads the same without them.
_APPEARANCE_PREFIXES = ("KHR_materials_", "KHR_texture_", "EXT_texture_", "KHR_lights_", "KHR_xmp",
                        "EXT_lights_", "KHR_animation_pointer")
_FLOAT = 5126

# All the accessors of one file together may describe at most this much data: trimesh builds
# an array for each (a copy when it is strided, zeros when it has no buffer view), and many
# accessors may alias the same bytes. 1 GiB is some 90 million float triangles' corners,
# far past any obstacle a study collides with.
MAX_ACCESSOR_BYTES = 1 << 30


def check_gltf_layout(field_name: str, path: str, raw: bytes) -> None:
    """Refuse a glTF 2 file whose counts, offsets or lengths reach past its bytes.

    Parameters
    ----------
    field_name : str, names the mesh in error messages
    path : str, the file (``.glb`` binary container or ``.gltf`` JSON), named in the messages
    raw : bytes, the file's content

    Raises
    ------
    InputError
        The GLB container's chunks run past the file, the JSON is not JSON (or nested too
        deep), a buffer declares more bytes than the file (or its ``uri``) holds, a buffer
        view reaches past its buffer, an accessor reaches past its buffer view, an accessor's
        ``count``, ``componentType`` or ``type`` is not a glTF one, a ``uri`` names a file
        outside the glTF's folder, or the accessors describe more than
        :data:`MAX_ACCESSOR_BYTES`; the message names the file and the entry.
    """
    def bad(what: str) -> InputError:
        return fail(field_name, path, f"malformed glTF: {what}")

    if path.lower().endswith(".glb"):
        if len(raw) < 20 or raw[:4] != _GLB_MAGIC or struct.unpack_from("<I", raw, 4)[0] != 2:
            return          # not a GLB 2 container: trimesh says which (a wrong magic, glTF 1)
        declared, json_length, json_type = struct.unpack_from("<III", raw, 8)
        if declared > len(raw):
            raise bad(f"the header declares {declared} bytes, the file has {len(raw)} (truncated?)")
        if json_type != _JSON_CHUNK:
            return          # trimesh refuses a GLB without its JSON chunk first
        if 20 + json_length > len(raw):
            raise bad(f"the JSON chunk claims {json_length} bytes, the file has {len(raw) - 20} after the header")
        text, bin_chunks, at = raw[20:20 + json_length], [], 20 + json_length
        while at + 8 <= len(raw):
            length, kind = struct.unpack_from("<II", raw, at)
            if at + 8 + length > len(raw):
                raise bad(f"a chunk at byte {at} claims {length} bytes, the file has {len(raw) - at - 8} after it")
            if kind == _BIN_CHUNK:
                bin_chunks.append(length)
            at += 8 + length
    else:
        text, bin_chunks = raw, []
    try:
        tree = json.loads(text)
    except (ValueError, RecursionError) as exc:       # UnicodeDecodeError is a ValueError
        raise bad(f"its JSON does not parse ({type(exc).__name__}: {exc})") from None
    if not isinstance(tree, dict):
        raise bad(f"its JSON is a {type(tree).__name__}, expected an object")

    _check_extensions(tree, bad)
    folder = Path(path).parent
    chunks = iter(bin_chunks)
    buffers = _entries(tree, "buffers", bad)
    held = []                   # the bytes each buffer really has
    for i, b in enumerate(buffers):
        declared = _int(b, "byteLength", f"buffers[{i}]", bad, low=1)
        have = _uri_length(b["uri"], f"buffers[{i}]", folder, bad) if "uri" in b else next(chunks, 0)
        if declared > have:
            raise bad(f"buffers[{i}] declares {declared} bytes, the file holds {have} for it")
        held.append(declared)

    views = _entries(tree, "bufferViews", bad)
    view_length = []
    for i, v in enumerate(views):
        where = f"bufferViews[{i}]"
        buffer = _index(v, "buffer", where, len(buffers), "buffers", bad)
        offset = _int(v, "byteOffset", where, bad, default=0)
        length = _int(v, "byteLength", where, bad, low=1)
        if "byteStride" in v:
            _int(v, "byteStride", where, bad, low=4, high=252)
        if offset + length > held[buffer]:
            raise bad(f"{where} reaches byte {offset + length}, past the {held[buffer]} of buffers[{buffer}]")
        view_length.append(length)

    accessors = _entries(tree, "accessors", bad)
    total = 0
    for i, a in enumerate(accessors):
        where = f"accessors[{i}]"
        count = _int(a, "count", where, bad, low=1)
        component = a.get("componentType")
        if type(component) is not int or component not in _COMPONENT_BYTES:
            raise bad(f"{where}.componentType={component!r} is not a glTF one ({sorted(_COMPONENT_BYTES)})")
        shape = a.get("type")
        if not isinstance(shape, str) or shape not in _COMPONENTS:
            raise bad(f"{where}.type={shape!r} is not a glTF one ({', '.join(_COMPONENTS)})")
        item = _COMPONENT_BYTES[component] * _COMPONENTS[shape]
        total += count * item
        if total > MAX_ACCESSOR_BYTES:
            raise bad(f"{where}.count={count} brings the accessors to {total} bytes; "
                      f"cedo reads at most {MAX_ACCESSOR_BYTES} from one file")
        if "bufferView" in a:
            view = _index(a, "bufferView", where, len(views), "bufferViews", bad)
            offset = _int(a, "byteOffset", where, bad, default=0)
            stride = views[view].get("byteStride", item)
            need = offset + (count - 1) * max(stride, item) + item
            if need > view_length[view]:
                raise bad(f"{where} needs {need} bytes ({count} items of {item} from offset {offset}), "
                          f"bufferViews[{view}] holds {view_length[view]}")

    for i, m in enumerate(_entries(tree, "meshes", bad)):
        prims = m.get("primitives", [])
        if not isinstance(prims, list) or not all(isinstance(p, dict) for p in prims):
            raise bad(f"meshes[{i}].primitives is not a list of objects")
        for j, p in enumerate(prims):
            where = f"meshes[{i}].primitives[{j}]"
            attributes = p.get("attributes", {})
            if not isinstance(attributes, dict):
                raise bad(f"{where}.attributes is not an object")
            for name in attributes:
                _index(attributes, name, f"{where}.attributes", len(accessors), "accessors", bad)
            if "POSITION" in attributes:
                position = accessors[attributes["POSITION"]]
                if position.get("componentType") != _FLOAT or position.get("normalized", False):
                    raise bad(f"{where}'s POSITION (accessors[{attributes['POSITION']}]) is "
                              f"componentType={position.get('componentType')}"
                              f"{' normalized' if position.get('normalized') else ''}, "
                              f"expected plain floats ({_FLOAT}); export the mesh without quantization")
            if "indices" in p:
                _index(p, "indices", where, len(accessors), "accessors", bad)


def _check_extensions(tree: dict, bad) -> None:
    """Refuse a required extension that changes the geometry's bytes, or one cedo does not know."""
    required = tree.get("extensionsRequired", [])
    if not isinstance(required, list) or not all(isinstance(name, str) for name in required):
        raise bad("extensionsRequired is not a list of names")
    for name in required:
        if name in _GEOMETRY_EXTENSIONS:
            raise bad(f"it requires {name} ({_GEOMETRY_EXTENSIONS[name]}), which cedo's reader (trimesh) "
                      f"does not decode; export the mesh uncompressed")
        if not name.startswith(_APPEARANCE_PREFIXES):
            raise bad(f"it requires the extension {name!r}, which cedo does not know; export the mesh "
                      f"without it (extensions that only change a surface's look are fine)")


def _entries(tree: dict, key: str, bad) -> list[dict]:
    got = tree.get(key, [])
    if not isinstance(got, list) or not all(isinstance(e, dict) for e in got):
        raise bad(f"{key} is not a list of objects")
    return got


def _int(entry: dict, key: str, where: str, bad, *, low: int = 0, high: int | None = None,
         default: int | None = None) -> int:
    value = entry.get(key, default)
    if type(value) is not int or value < low or (high is not None and value > high):
        allowed = f"an integer >= {low}" + (f" and <= {high}" if high is not None else "")
        raise bad(f"{where}.{key}={value!r}, expected {allowed}")
    return value


def _index(entry: dict, key: str, where: str, n: int, of: str, bad) -> int:
    value = entry.get(key)
    if type(value) is not int or not 0 <= value < n:
        raise bad(f"{where}.{key}={value!r} is not an index into the {n} {of}")
    return value


def _uri_length(uri: Any, where: str, folder: Path, bad) -> int:
    """The bytes a buffer's ``uri`` holds: a base64 ``data:`` URI decoded, or a file beside the
    glTF (no absolute path, no ``..``, no scheme: a mesh file may not read the disk at large)."""
    if not isinstance(uri, str):
        raise bad(f"{where}.uri={uri!r} is not a string")
    at = uri.find("base64,")
    if at >= 0:
        try:
            return len(base64.b64decode(uri[at + 7:]))
        except (binascii.Error, ValueError):
            raise bad(f"{where}.uri holds base64 data that does not decode") from None
    # trimesh's resolver takes the uri as a file name as it stands (not percent-decoded); the
    # decoded name is checked too, so that "%2e%2e/" is no way out either
    for name in {uri, unquote(uri)}:
        if os.path.isabs(name) or ".." in Path(name).parts or ":" in name or "\\" in name:
            raise bad(f"{where}.uri={uri!r} names a file outside the glTF's folder")
    if (folder / uri).is_file():
        return (folder / uri).stat().st_size
    raise bad(f"{where}.uri={uri!r}: no such file beside the glTF")


__all__ = ["MAX_ACCESSOR_BYTES", "check_gltf_layout"]
