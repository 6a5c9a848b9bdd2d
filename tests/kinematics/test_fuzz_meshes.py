"""The mesh loaders under fuzzing: STL (ascii and binary), OBJ, PLY (ascii and binary), OFF, GLB
and glTF (its buffer embedded) files written here with trimesh, then damaged.
``Scene.add_mesh_file`` may only answer a scene or an InputError naming the file;
:func:`check_mesh_arrays` only arrays or an InputError naming the field. Each bug the fuzzer
found keeps a plain regression test with its minimal input below.
"""

from __future__ import annotations

import atexit
import base64
import json
import re
import shutil
import struct
import tempfile
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from kinematics.errors import InputError
from kinematics.scene import Scene
from kinematics.scene.gltf_layout import MAX_ACCESSOR_BYTES
from kinematics.scene.meshes import check_mesh_arrays, read_mesh_file
from tests.fuzzing import FUZZ, time_limit

WORK = Path(tempfile.mkdtemp(prefix="cedo-fuzz-meshes-"))
atexit.register(shutil.rmtree, WORK, True)
_BOX = trimesh.creation.box((0.2, 0.3, 0.4))
FILES = {
    "ascii.stl": _BOX.export(file_type="stl_ascii").encode("ascii"),
    "binary.stl": _BOX.export(file_type="stl"),
    "box.obj": _BOX.export(file_type="obj").encode("ascii"),
    "ascii.ply": _BOX.export(file_type="ply", encoding="ascii"),
    "binary.ply": _BOX.export(file_type="ply"),
    "box.off": _BOX.export(file_type="off").encode("ascii"),
    "box.glb": _BOX.export(file_type="glb"),
    "box.gltf": trimesh.exchange.gltf.export_gltf(_BOX, embed_buffers=True)["model.gltf"],
}
NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
NASTY = (b"nan", b"inf", b"-inf", b"1e309", b"1e308", b"-1", b"-99999999", b"99999999999999999999", b"0",
         b"abc", b"", b"4294967296", b"2.5")


def _load(path: Path):
    try:
        with time_limit(10.0):
            return Scene("fuzz").add_mesh_file("part", path)
    except InputError as exc:
        assert str(path) in str(exc), f"the message does not name the file: {exc}"
        return exc


def _mutate(raw: bytes, data) -> bytes:
    op = data.draw(st.sampled_from(["flip", "truncate", "numbers", "lines", "crafted"]), label="mutation")
    if op == "flip":
        b = bytearray(raw)
        for _ in range(data.draw(st.integers(1, 8), label="flips")):
            b[data.draw(st.integers(0, len(b) - 1))] = data.draw(st.integers(0, 255))
        return bytes(b)
    if op == "truncate":
        return raw[:data.draw(st.integers(0, len(raw)), label="cut")]
    if op == "numbers":
        for _ in range(data.draw(st.integers(1, 4), label="numbers replaced")):
            spans = [m.span() for m in NUMBER.finditer(raw)]
            if not spans:
                break
            a, b = spans[data.draw(st.integers(0, len(spans) - 1), label="number")]
            raw = raw[:a] + data.draw(st.sampled_from(NASTY), label="replacement") + raw[b:]
        return raw
    if op == "lines":
        lines = raw.split(b"\n")
        i = data.draw(st.integers(0, len(lines) - 1), label="line")
        what = data.draw(st.sampled_from(["delete", "duplicate", "insert"]), label="line op")
        if what == "delete":
            del lines[i:i + data.draw(st.integers(1, 5))]
        elif what == "duplicate":
            lines.insert(i, lines[i])
        else:
            lines.insert(i, data.draw(st.sampled_from([b"f 1 2 99999999", b"f -5 1 2", b"v nan 0 0", b"v inf 1 1",
                                                       b"f 1", b"f", b"3 0 1 99999", b"facet normal 0 0 1",
                                                       b"vertex 1e400 0 0", b"endsolid", b"element vertex 99999"])))
        return b"\n".join(lines)
    return data.draw(st.sampled_from([
        b"", b"\n", b"solid x\nendsolid x\n", b"OFF\n0 0 0\n", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967296\n", b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", b"v 0 0 0\nv 1e308 0 0\nv 0 -1e308 0\nf 1 2 3\n",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        b"element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2000000000\n",
        b"\x00" * 84, b"\x00" * 80 + b"\xff\xff\xff\x7f",
    ]), label="crafted")


@FUZZ
@given(data=st.data())
def test_mesh_files_under_fuzzing(data):
    name = data.draw(st.sampled_from(sorted(FILES)), label="format")
    path = WORK / f"mutant_{name}"
    path.write_bytes(_mutate(FILES[name], data))
    out = _load(path)
    assert isinstance(out, (Scene, InputError))


_values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10).map(float))


@FUZZ
@given(vertices=st.one_of(hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=3, max_side=5),
                                     elements=_values),
                          st.lists(st.one_of(st.none(), st.text(max_size=2), st.floats()), max_size=4)),
       faces=st.one_of(hnp.arrays(st.sampled_from([np.int64, np.float64, np.int8, np.uint64, np.bool_]),
                                  hnp.array_shapes(min_dims=0, max_dims=3, max_side=5)),
                       st.lists(st.one_of(st.none(), st.integers(-2**70, 2**70), st.text(max_size=2)), max_size=4)))
def test_mesh_arrays_under_fuzzing(vertices, faces):
    try:
        V, F = check_mesh_arrays("part", vertices, faces)
    except InputError as exc:
        assert str(exc).startswith("part"), exc
        return
    assert np.all(np.isfinite(V)) and F.min() >= 0 and F.max() < len(V)


# ---------------------------------------------------------------------- regressions found by fuzzing
# read_mesh_file used to catch every Exception; it now catches what trimesh raises on damaged
# files. Each input below is a minimal one the fuzzer found for one of those families.
_PLY_HEAD = (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
             b"element face 1\nproperty list uchar int vertex_indices\nend_header\n")


@pytest.mark.parametrize(("name", "raw", "cause"), [
    ("bad_header.ply", _PLY_HEAD.replace(b"property float y\n", b"property float\n"), "KeyError"),
    ("missing_y.ply", _PLY_HEAD.replace(b"property float y\n", b"") + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "KeyError"),
    ("inf_count.ply", _PLY_HEAD.replace(b"element vertex 3", b"element vertex inf"), "Error"),
    ("far_index.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967296\n", "Error"),
    ("missing_vertex.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "Error|indices"),
    ("nan_vertex.obj", b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "no triangles|finite"),
    ("empty.stl", b"solid x\nendsolid x\n", "no triangles|Error"),
    ("gltf1.glb", b"glTF" + b"\x01" * 40, "NotImplementedError"),
])
def test_damaged_mesh_file_is_an_input_error_naming_it(name, raw, cause):
    path = WORK / name
    path.write_bytes(raw)
    with pytest.raises(InputError, match=re.escape(str(path)) + f".*({cause})"):
        Scene("s").add_mesh_file("part", path)


def test_a_text_mesh_in_latin1_loads_whatever_else_is_installed():
    """A CAD export with an accented comment (Latin-1, not UTF-8) reads as the same triangle as
    its UTF-8 twin; how trimesh guesses encodings (an optional package) does not decide it."""
    for ext, body in (("obj", b"# caf\xe9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
                      ("off", b"OFF\n# caf\xe9\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")):
        latin1, utf8 = WORK / f"latin1.{ext}", WORK / f"utf8.{ext}"
        latin1.write_bytes(body)
        utf8.write_bytes(body.replace(b"\xe9", b"e"))
        V, F = read_mesh_file("mesh", latin1)
        V8, F8 = read_mesh_file("mesh", utf8)
        assert np.array_equal(V, V8) and np.array_equal(F, F8) and len(F) == 1


# ---------------------------------------------------------------------- glTF counts past the bytes
# trimesh sizes its arrays by a glTF's counts and checks its buffer views with assert: a view past
# its buffer or a strided accessor past its view was an AssertionError (issue 26), an accessor
# without a buffer view became np.zeros(count). kinematics.scene.gltf_layout refuses them first.
def _glb_parts(raw: bytes) -> tuple[dict, bytes]:
    """(JSON tree, BIN chunk) of a GLB that trimesh wrote."""
    json_length = struct.unpack_from("<I", raw, 12)[0]
    bin_length = struct.unpack_from("<I", raw, 20 + json_length)[0]
    return json.loads(raw[20:20 + json_length]), raw[28 + json_length:28 + json_length + bin_length]


def _glb(tree: dict, binary: bytes, *, declared: int | None = None) -> bytes:
    """A GLB 2 container of ``tree`` and ``binary``, both padded to 4 bytes as the format wants."""
    text = json.dumps(tree).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<III", 0x46546C67, 2, 12 + len(body) if declared is None else declared) + body


def _cut(raw: bytes, n: int) -> bytes:
    """``raw`` less its last ``n`` bytes, its header's length saying so (a chunk then runs past)."""
    return raw[:8] + struct.pack("<I", len(raw) - n) + raw[12:len(raw) - n]


_TREE, _BIN = _glb_parts(FILES["box.glb"])     # accessors[0]: 36 uint32 indices, [1]: 8 float VEC3


def _edited(edit) -> bytes:
    tree = json.loads(json.dumps(_TREE))
    binary = edit(tree) or _BIN
    return _glb(tree, binary)


def _set(where: str, key: str, value, i: int = 0):
    def edit(tree):
        if value is None:
            del tree[where][i][key]
        else:
            tree[where][i][key] = value
    return edit


def _chain(*edits):
    def edit(tree):
        for e in edits:
            e(tree)
    return edit


def _many_bufferless(tree):
    """17 accessors of 64 MiB each without a buffer view, none over the budget alone: the 16th
    of them (accessors[17]) brings the file past 1 GiB."""
    tree["accessors"] += [{"componentType": 5126, "type": "MAT4", "count": 2**20}] * 17


def _requires(extension: str):
    def edit(tree):
        tree["extensionsUsed"] = tree["extensionsRequired"] = [extension]
    return edit


_HUGE = 10**9
_GLTF_CASES = {
    # the two AssertionErrors of issue 26
    "view_past_buffer": (_edited(_set("bufferViews", "byteLength", _HUGE)), r"bufferViews\[0\] reaches byte"),
    "strided_past_view": (_edited(_chain(_set("bufferViews", "byteStride", 12, 1), _set("accessors", "count", 9, 1))),
                          r"accessors\[1\] needs 108 bytes"),
    # counts that would allocate what they claim
    "huge_count": (_edited(_set("accessors", "count", _HUGE, 1)), r"accessors\[1\]\.count=1000000000"),
    "huge_bufferless": (_edited(_chain(_set("accessors", "bufferView", None, 1), _set("accessors", "count", _HUGE, 1))),
                        r"accessors\[1\]\.count=1000000000.*at most"),
    "many_bufferless": (_edited(_many_bufferless), r"accessors\[17\]\.count=1048576 brings the accessors to"),
    "count_past_view": (_edited(_set("accessors", "count", 37)), r"accessors\[0\] needs 148 bytes"),
    "offset_past_view": (_edited(_set("accessors", "byteOffset", 4, 1)), r"accessors\[1\] needs 100 bytes"),
    # counts and indices of the wrong kind
    "zero_count": (_edited(_set("accessors", "count", 0)), r"count=0, expected an integer >= 1"),
    "negative_offset": (_edited(_set("bufferViews", "byteOffset", -8, 1)), r"byteOffset=-8"),
    "string_count": (_edited(_set("accessors", "count", "36")), r"count='36'"),
    "float_count": (_edited(_set("accessors", "count", 36.5)), r"count=36.5"),
    "bool_length": (_edited(_set("bufferViews", "byteLength", True)), r"byteLength=True"),
    "zero_stride": (_edited(_set("bufferViews", "byteStride", 0)), r"byteStride=0"),
    "component_type": (_edited(_set("accessors", "componentType", 5130)), r"componentType=5130"),
    "accessor_type": (_edited(_set("accessors", "type", "VEC9")), r"type='VEC9'"),
    "view_index": (_edited(_set("accessors", "bufferView", 7)), r"bufferView=7 is not an index"),
    "buffer_index": (_edited(_set("bufferViews", "buffer", -1)), r"buffer=-1 is not an index"),
    "attribute_index": (_edited(lambda t: t["meshes"][0]["primitives"][0]["attributes"].update(POSITION=99)),
                        r"POSITION=99 is not an index into the 2 accessors"),
    "indices_index": (_edited(lambda t: t["meshes"][0]["primitives"][0].update(indices=-1)), r"indices=-1"),
    "accessors_not_list": (_edited(lambda t: t.update(accessors={"0": 1})), r"accessors is not a list"),
    # the container and the buffers against the file's bytes
    "buffer_past_chunk": (_edited(_set("buffers", "byteLength", 241)),
                          r"buffers\[0\] declares 241 bytes, the file holds 240"),
    "no_bin_chunk": (_glb(_TREE, b""), r"buffers\[0\] declares 240 bytes, the file holds 0"),
    "declared_past_file": (_glb(_TREE, _BIN, declared=_HUGE), r"declares 1000000000 bytes, the file has"),
    "chunk_past_file": (_cut(_glb(_TREE, _BIN), 40), r"a chunk at byte \d+ claims 240 bytes"),
    "json_past_file": (_cut(_glb(_TREE, _BIN), len(_glb(_TREE, _BIN)) - 40), r"the JSON chunk claims"),
    "json_broken": (_glb(_TREE, _BIN).replace(b'"accessors"', b'"accessors\x00'), r"does not parse"),
    "json_deep": (struct.pack("<III", 0x46546C67, 2, 20 + 400_000) + struct.pack("<II", 400_000, 0x4E4F534A)
                  + b"[" * 400_000, r"does not parse \(RecursionError"),
    "json_array": (_glb([], b""), r"its JSON is a list"),
    "uri_outside": (_edited(lambda t: t["buffers"][0].update(uri="../../etc/passwd")), r"outside the glTF's folder"),
    "uri_absolute": (_edited(lambda t: t["buffers"][0].update(uri="/etc/passwd")), r"outside the glTF's folder"),
    "uri_missing": (_edited(lambda t: t["buffers"][0].update(uri="nowhere.bin")), r"no such file beside"),
    # geometry trimesh would misread: compressed, quantized, or an extension nobody knows (issue 26)
    "draco": (_edited(_requires("KHR_draco_mesh_compression")), r"requires KHR_draco_mesh_compression \(Draco"),
    "meshopt": (_edited(_requires("EXT_meshopt_compression")), r"requires EXT_meshopt_compression \(meshopt"),
    "quantized": (_edited(_requires("KHR_mesh_quantization")), r"requires KHR_mesh_quantization"),
    "unknown_extension": (_edited(_requires("VENDOR_secret_geometry")), r"extension 'VENDOR_secret_geometry'"),
    "required_not_names": (_edited(lambda t: t.update(extensionsRequired="KHR_draco_mesh_compression")),
                           r"extensionsRequired is not a list of names"),
    "short_positions": (_edited(lambda t: t["accessors"][1].update(componentType=5122)),
                        r"POSITION \(accessors\[1\]\) is componentType=5122, expected plain floats"),
    "normalized_positions": (_edited(lambda t: t["accessors"][1].update(normalized=True)),
                             r"componentType=5126 normalized, expected plain floats"),
    "uri_base64_short": (_edited(lambda t: t["buffers"][0].update(
        uri="data:application/octet-stream;base64," + base64.b64encode(_BIN[:100]).decode())),
        r"buffers\[0\] declares 240 bytes, the file holds 100"),
}


@pytest.mark.parametrize("name", sorted(_GLTF_CASES))
def test_a_gltf_whose_counts_reach_past_its_bytes_is_an_input_error_before_any_allocation(name):
    raw, message = _GLTF_CASES[name]
    path = WORK / f"{name}.glb"
    path.write_bytes(raw)
    tracemalloc.start()
    try:
        with time_limit(10.0), pytest.raises(InputError, match=re.escape(str(path)) + ".*malformed glTF: .*" + message):
            read_mesh_file("part", path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    # the files are at most 400 kB; a count trusted would have allocated up to gigabytes
    assert peak < MAX_ACCESSOR_BYTES // 64, f"{peak} bytes allocated reading {name}"


def test_a_gltf_with_its_buffer_beside_it_loads_and_a_short_one_is_refused(tmp_path):
    """The .gltf + .bin layout, read through the buffer's uri: whole, it is the box; with the .bin
    cut short, the views past its end are refused before trimesh slices them."""
    tree = json.loads(json.dumps(_TREE))
    tree["buffers"][0]["uri"] = "box.bin"
    (tmp_path / "box.gltf").write_text(json.dumps(tree))
    (tmp_path / "box.bin").write_bytes(_BIN)
    V, F = read_mesh_file("part", tmp_path / "box.gltf")
    assert len(F) == 12 and np.allclose(np.ptp(V, axis=0), (0.2, 0.3, 0.4))
    (tmp_path / "short.gltf").write_text(json.dumps(tree))
    (tmp_path / "box.bin").write_bytes(_BIN[:100])
    short = re.escape(str(tmp_path / "short.gltf")) + ".*declares 240 bytes, the file holds 100"
    with pytest.raises(InputError, match=short):
        read_mesh_file("part", tmp_path / "short.gltf")


def test_a_gltf_requiring_only_a_look_loads_as_the_box(tmp_path):
    """A required extension that changes only how a surface looks leaves the geometry as it is."""
    tree = json.loads(json.dumps(_TREE))
    tree["extensionsUsed"] = tree["extensionsRequired"] = ["KHR_materials_unlit", "KHR_texture_transform"]
    (tmp_path / "unlit.glb").write_bytes(_glb(tree, _BIN))
    V, F = read_mesh_file("part", tmp_path / "unlit.glb")
    assert len(F) == 12 and np.allclose(np.ptp(V, axis=0), (0.2, 0.3, 0.4))
