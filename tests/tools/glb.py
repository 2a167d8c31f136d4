"""A GLB reader for the tests: the container, the JSON, accessors as numpy arrays, and the
joint world matrices an animation poses, computed from the file alone (no engine code)."""

from __future__ import annotations

import json
import struct
from typing import Any

import numpy as np

COMPONENTS = {5126: "<f4", 5121: "u1", 5123: "<u2", 5125: "<u4"}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def parse_glb(data: bytes) -> tuple[dict[str, Any], bytes]:
    """The JSON document and the BIN chunk of a GLB file, checking the container's layout."""
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    json_len, json_type = struct.unpack_from("<II", data, 12)
    assert json_type == 0x4E4F534A and json_len % 4 == 0
    doc = json.loads(data[20 : 20 + json_len].decode("utf-8"))
    at = 20 + json_len
    bin_len, bin_type = struct.unpack_from("<II", data, at)
    assert bin_type == 0x004E4942 and bin_len % 4 == 0
    assert at + 8 + bin_len == len(data)
    return doc, data[at + 8 : at + 8 + bin_len]


def accessor(doc: dict[str, Any], blob: bytes, index: int) -> np.ndarray:
    """Accessor ``index`` as a (count, width) array (tightly packed views, as ours are)."""
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    width = WIDTHS[acc["type"]]
    dtype = np.dtype(COMPONENTS[acc["componentType"]])
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    flat = np.frombuffer(blob, dtype=dtype, count=acc["count"] * width, offset=start)
    return flat.reshape(acc["count"], width)


def quat_xyzw_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 4) x, y, z, w unit quaternions as (..., 3, 3) rotation matrices."""
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def node_parents(doc: dict[str, Any]) -> dict[int, int]:
    return {c: i for i, node in enumerate(doc["nodes"]) for c in node.get("children", [])}


def posed_joint_worlds(doc: dict[str, Any], blob: bytes, animation: int = 0) -> np.ndarray:
    """World matrices (T, J, 4, 4) of the skin's joints at every key of an animation.

    Channels override the node's translation and rotation (glTF 2.0 animations), the other
    nodes keep their own; world = parent world @ local down the node hierarchy.
    """
    anim = doc["animations"][animation]
    times = accessor(doc, blob, anim["samplers"][0]["input"])
    T = times.shape[0]
    n = len(doc["nodes"])
    trans = np.zeros((T, n, 3))
    quats = np.zeros((T, n, 4))
    quats[..., 3] = 1.0
    for i, node in enumerate(doc["nodes"]):
        trans[:, i] = node.get("translation", [0.0, 0.0, 0.0])
        quats[:, i] = node.get("rotation", [0.0, 0.0, 0.0, 1.0])
    for ch in anim["channels"]:
        sampler = anim["samplers"][ch["sampler"]]
        assert sampler["input"] == anim["samplers"][0]["input"]
        values = accessor(doc, blob, sampler["output"]).astype(np.float64)
        target = ch["target"]
        if target["path"] == "translation":
            trans[:, target["node"]] = values
        elif target["path"] == "rotation":
            quats[:, target["node"]] = values
    local = np.tile(np.eye(4), (T, n, 1, 1))
    local[..., :3, :3] = quat_xyzw_to_matrix(quats)
    local[..., :3, 3] = trans
    parents = node_parents(doc)
    world = np.empty_like(local)
    done: set[int] = set()

    def resolve(i: int) -> None:
        if i in done:
            return
        p = parents.get(i)
        if p is None:
            world[:, i] = local[:, i]
        else:
            resolve(p)
            world[:, i] = world[:, p] @ local[:, i]
        done.add(i)

    for i in range(n):
        resolve(i)
    return world[:, doc["skins"][0]["joints"]]
