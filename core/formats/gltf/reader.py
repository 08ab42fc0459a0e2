"""Reading glTF 2.0 / VRM avatars (``.glb``, ``.gltf``, ``.vrm``) with limits checked first.

:func:`read_avatar` returns an :class:`Avatar`: the node tree (local and world rest matrices),
the skinned joints (union of the skins, their inverse bind matrices), the skinned meshes
(rest vertices in world space, per-vertex joint indices and weights, triangles, the
materials' base colours), the VRM humanoid bones (VRM 0.x ``VRM`` or VRM 1.0 ``VRMC_vrm``)
and the VRM version.  Nothing is trusted before it is checked: the file size, the GLB
header and chunk lengths, every buffer's claimed length against what is there, external
URIs (they must stay inside the file's folder) and ``data:`` URIs (decoded with a limit).
Every problem is one :class:`~core.errors.FormatError` line naming the file.

The rest pose is the node tree's own (the pose the skin is authored in); the mesh is put
in it by linear blend skinning (``v = sum_j w_j G_j IBM_j v_bind``), so skeleton and surface
agree whatever the inverse bind matrices' scale (FBX2GLTF-style centimetre rigs).  Each
mesh also keeps, per vertex influence, ``G_j IBM_j v_bind`` (:attr:`Mesh.bound`): where the
bind pose is not the rest pose (RobotExpressive's hands) they differ, and skinning them
(:mod:`core.model.skinning`) is the glTF skinning of any pose.
"""

from __future__ import annotations

import base64
import json
import struct
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import FormatError
from ...io.paths import inside

#: largest avatar file read (bytes)
MAX_FILE_BYTES = 256 * 1024 * 1024
#: largest buffer claim honoured (bytes), and the most all buffers together may claim
MAX_BUFFER_BYTES = 256 * 1024 * 1024
#: largest JSON chunk / .gltf text
MAX_JSON_BYTES = 32 * 1024 * 1024
#: most nodes / accessors / vertices accepted
MAX_NODES = 20000
MAX_VERTICES = 5_000_000

GLB_MAGIC = b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942

_COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16,
               5125: np.uint32, 5126: np.float32}
_NORM = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
_TYPES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}

#: VRM 0.x humanoid bone names are VRM 1.0's with these exceptions
VRM0_RENAME = {"leftThumbProximal": "leftThumbMetacarpal",
               "leftThumbIntermediate": "leftThumbProximal",
               "rightThumbProximal": "rightThumbMetacarpal",
               "rightThumbIntermediate": "rightThumbProximal"}


@dataclass
class Mesh:
    """One skinned primitive, in the rest pose, world space (metres, the file's axes)."""

    vertices: np.ndarray       # (V, 3) rest, world
    joints: np.ndarray         # (V, 4) indices into Avatar.joints
    weights: np.ndarray        # (V, 4), rows sum to 1
    triangles: np.ndarray      # (T, 3)
    color: tuple = (0.8, 0.8, 0.8, 1.0)
    name: str = ""
    uv: np.ndarray | None = None   # (V, 2) the base colour texture's coordinates (glTF: v down)
    texture: int = -1              # the base colour texture's image index, -1: none
    image: bytes = b""             # that image's encoded bytes (PNG/JPEG), b"" if unreadable
    double_sided: bool = False     # the material's doubleSided (glTF: back faces culled if not)
    #: (V, 4, 3) per influence, where its joint alone puts the vertex in the rest pose
    #: (``G_k(rest) IBM_k v_bind``; ``vertices`` is their weighted sum): each is the vertex
    #: itself where the bind pose is the rest pose; :mod:`core.model.skinning` skins with
    #: them (the glTF skinning whatever the bind pose); None: all are ``vertices``
    bound: np.ndarray | None = None


@dataclass
class Avatar:
    """A glTF/VRM avatar as read (see module docstring)."""

    path: str
    gltf: object                       # the pygltflib.GLTF2 document
    names: list                        # node names (unique, never empty)
    parent: np.ndarray                 # (N,) node parent, -1 for scene roots
    local: np.ndarray                  # (N, 4, 4) rest local matrices
    world: np.ndarray                  # (N, 4, 4) rest world matrices
    joints: list                       # node indices of the skinned joints (union of skins)
    ibm: np.ndarray                    # (J, 4, 4) inverse bind matrix per joint
    meshes: list = field(default_factory=list)
    humanoid: dict = field(default_factory=dict)   # VRM 1.0 bone name -> node index
    vrm: str = ""                      # "", "0.x" or "1.0"
    blob: bytes = b""                  # the binary buffer (GLB) or buffer 0 (.gltf)

    def joint_parent(self) -> np.ndarray:
        """Per skinned joint, the index (in :attr:`joints`) of its nearest joint ancestor, -1."""
        where = {n: k for k, n in enumerate(self.joints)}
        out = np.full(len(self.joints), -1, dtype=np.int64)
        for k, n in enumerate(self.joints):
            p = self.parent[n]
            while p >= 0 and p not in where:
                p = self.parent[p]
            out[k] = where.get(p, -1)
        return out


def _size(n: int) -> str:
    return f"{n / 2**20:.0f} MB" if n >= 2**20 else f"{n} bytes"


def _err(msg, path):
    return FormatError(msg, path)


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _uint(d: dict, key: str, default, path, what: str) -> int:
    """A non-negative integer field (``default`` when absent), else one line."""
    v = d.get(key, default)
    if not _is_int(v) or v < 0:
        raise _err(f"{what}: {key} is {v!r}, not a non-negative integer", path)
    return v


def _read_file(path: Path) -> bytes:
    try:
        if not path.is_file():
            raise _err("no such avatar file" if not path.exists() else "not a file", path)
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise _err(f"avatar file is {size / 1e6:.0f} MB, more than the "
                       f"{MAX_FILE_BYTES // 2**20} MiB accepted", path)
        return path.read_bytes()
    except OSError as e:
        raise _err(f"cannot read the avatar file ({e.strerror or e})", path) from None


def _split_glb(data: bytes, path) -> tuple:
    """(JSON text, BIN chunk or None) of a GLB container, every length checked."""
    if len(data) < 20:
        raise _err(f"truncated GLB file ({len(data)} bytes; a header needs 20)", path)
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != GLB_MAGIC:
        raise _err("not a binary glTF (GLB) file: it does not start with 'glTF'", path)
    if version != 2:
        raise _err(f"GLB version {version} (only glTF 2.0 is read)", path)
    if length != len(data):
        raise _err(f"truncated or padded GLB file: the header says {length} bytes, the file "
                   f"has {len(data)}", path)
    off, js, bin_ = 12, None, None
    while off < length:
        if off + 8 > length:
            raise _err("truncated GLB chunk header", path)
        clen, ctype = struct.unpack_from("<II", data, off)
        if off + 8 + clen > length:
            raise _err(f"truncated GLB file: a chunk claims {clen} bytes, "
                       f"{length - off - 8} remain", path)
        chunk = data[off + 8: off + 8 + clen]
        if ctype == CHUNK_JSON and js is None:
            if clen > MAX_JSON_BYTES:
                raise _err("GLB JSON chunk too large", path)
            js = chunk
        elif ctype == CHUNK_BIN and bin_ is None:
            bin_ = chunk
        off += 8 + clen
    if js is None:
        raise _err("GLB file has no JSON chunk", path)
    try:
        return js.decode("utf-8").rstrip(" \x00"), bin_
    except UnicodeDecodeError:
        raise _err("GLB JSON chunk is not UTF-8", path) from None


def _document(path: Path, data: bytes):
    """(pygltflib.GLTF2, raw JSON dict, BIN chunk or None)."""
    from pygltflib import GLTF2
    if data[:4] == GLB_MAGIC:
        text, bin_ = _split_glb(data, path)
    else:
        if len(data) > MAX_JSON_BYTES:
            raise _err("glTF JSON file too large", path)
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError:
            raise _err("not a glTF file (neither GLB nor UTF-8 JSON)", path) from None
        bin_ = None
    try:
        raw = json.loads(text)
    except (ValueError, RecursionError) as e:
        raise _err(f"glTF JSON is malformed ({str(e).splitlines()[0][:80]})", path) from None
    if not isinstance(raw, dict) or not isinstance(raw.get("asset"), dict):
        raise _err("not a glTF file: the JSON has no 'asset'", path)
    ver = str(raw["asset"].get("version", ""))
    if not ver.startswith("2"):
        raise _err(f"glTF version {ver!r} (only 2.0 is read)", path)
    try:
        with warnings.catch_warnings():    # dataclasses_json warns on optional fields
            warnings.simplefilter("ignore")
            doc = GLTF2.from_dict(raw)
    except Exception as e:  # noqa: BLE001 - pygltflib raises assorted types on bad JSON
        raise _err(f"glTF JSON does not follow the schema ({type(e).__name__})", path) from None
    return doc, raw, bin_


def _buffers(path: Path, raw: dict, bin_) -> list:
    """The bytes of every buffer, each claim checked before anything is read or decoded."""
    out, total = [], 0
    folder = path.resolve().parent
    bufs = raw.get("buffers") or []
    if not isinstance(bufs, list):
        raise _err("'buffers' is not a list", path)
    for k, b in enumerate(bufs):
        if not isinstance(b, dict):
            raise _err(f"buffer {k} is not an object", path)
        n = b.get("byteLength")
        if not isinstance(n, int) or isinstance(n, bool) or n < 0:
            raise _err(f"buffer {k} has no valid byteLength", path)
        total += n
        if n > MAX_BUFFER_BYTES or total > MAX_BUFFER_BYTES:
            raise _err(f"buffer {k} claims {n / 1e6:.0f} MB, more than the "
                       f"{MAX_BUFFER_BYTES // 2**20} MiB accepted", path)
        uri = b.get("uri")
        if uri is None:
            if k != 0 or bin_ is None:
                raise _err(f"buffer {k} has no uri and there is no GLB binary chunk", path)
            data = bin_
        elif not isinstance(uri, str):
            raise _err(f"buffer {k} uri is not a string", path)
        elif uri.startswith("data:"):
            head, _, payload = uri.partition(",")
            if len(payload) > 4 * (n // 3 + 4) + 16:
                raise _err(f"buffer {k}: its data: URI is longer than its byteLength allows",
                           path)
            if not head.endswith(";base64"):
                raise _err(f"buffer {k}: only base64 data: URIs are read", path)
            try:
                data = base64.b64decode(payload, validate=True)
            except ValueError:
                raise _err(f"buffer {k}: its data: URI is not valid base64", path) from None
        else:
            from urllib.parse import unquote
            ref = unquote(uri)
            if "://" in ref or ref.startswith(("/", "\\")) or (len(ref) > 1 and ref[1] == ":"):
                raise _err(f"buffer {k}: external URI {uri!r} is not a file inside the "
                           "avatar's folder", path)
            target = (folder / ref).resolve()
            if not inside(target, folder):
                raise _err(f"buffer {k}: URI {uri!r} points outside the avatar's folder", path)
            if not target.is_file():
                raise _err(f"buffer {k}: its file {uri!r} is missing", path)
            if target.stat().st_size < n:
                raise _err(f"buffer {k}: {uri!r} has {target.stat().st_size} bytes, "
                           f"the buffer claims {n}", path)
            with open(target, "rb") as fh:
                data = fh.read(n)
        if len(data) < n:
            raise _err(f"buffer {k} claims {_size(n)}, the file holds {_size(len(data))} "
                       "(truncated, or a false claim)", path)
        out.append(data[:n])
    return out


class _Access:
    """Reads accessors from checked buffers."""

    def __init__(self, path, raw, buffers):
        self.path, self.raw, self.buffers = path, raw, buffers

    def __call__(self, k) -> np.ndarray:
        acc = (self.raw.get("accessors") or [])
        if not isinstance(k, int) or not 0 <= k < len(acc):
            raise _err(f"accessor {k!r} does not exist", self.path)
        a = acc[k]
        if not isinstance(a, dict):
            raise _err(f"accessor {k} is not an object", self.path)
        ct, tp, count = a.get("componentType"), a.get("type"), a.get("count")
        if (not _is_int(ct) or ct not in _COMPONENTS or not isinstance(tp, str)
                or tp not in _TYPES or not _is_int(count) or count < 0):
            raise _err(f"accessor {k} has a bad componentType/type/count", self.path)
        if count > MAX_VERTICES * 4:
            raise _err(f"accessor {k} claims {count} elements", self.path)
        dt = np.dtype(_COMPONENTS[ct]).newbyteorder("<")
        width = _TYPES[tp]
        if "bufferView" not in a:
            out = np.zeros((count, width), dt)
        else:
            views = self.raw.get("bufferViews") or []
            v = a["bufferView"]
            if not _is_int(v) or not 0 <= v < len(views) or not isinstance(views[v], dict):
                raise _err(f"accessor {k}: bufferView {v!r} does not exist", self.path)
            bv = views[v]
            b = bv.get("buffer")
            if not _is_int(b) or not 0 <= b < len(self.buffers):
                raise _err(f"bufferView {v}: buffer {b!r} does not exist", self.path)
            buf = self.buffers[b]
            what = f"bufferView {v}"
            start = (_uint(bv, "byteOffset", 0, self.path, what)
                     + _uint(a, "byteOffset", 0, self.path, f"accessor {k}"))
            elem = dt.itemsize * width
            stride = _uint(bv, "byteStride", 0, self.path, what) or elem
            need = start + (count - 1) * stride + elem if count else start
            vend = (_uint(bv, "byteOffset", 0, self.path, what)
                    + _uint(bv, "byteLength", 0, self.path, what))
            if need > min(len(buf), vend) or stride < elem:
                raise _err(f"accessor {k} reads past the end of its buffer view", self.path)
            if count == 0:
                out = np.zeros((0, width), dt)
            else:
                rows = np.lib.stride_tricks.as_strided(
                    np.frombuffer(buf, np.uint8, offset=start, count=need - start),
                    shape=(count, elem), strides=(stride, 1))
                out = np.ascontiguousarray(rows).view(dt).reshape(count, width)
        out = out.astype(np.float64) if ct == 5126 or a.get("normalized") else out.copy()
        if a.get("normalized") and ct in _NORM:
            out = out / _NORM[ct]
        if a.get("sparse"):
            sp = a["sparse"]
            n = int(sp.get("count", 0))
            ia = sp["indices"]
            iv = self.raw["bufferViews"][ia["bufferView"]]
            idt = np.dtype(_COMPONENTS[ia["componentType"]]).newbyteorder("<")
            o = int(iv.get("byteOffset", 0)) + int(ia.get("byteOffset", 0))
            idx = np.frombuffer(self.buffers[iv["buffer"]], idt, n, o).astype(np.int64)
            va = sp["values"]
            vv = self.raw["bufferViews"][va["bufferView"]]
            o = int(vv.get("byteOffset", 0)) + int(va.get("byteOffset", 0))
            vals = np.frombuffer(self.buffers[vv["buffer"]], dt, n * width, o).reshape(n, width)
            if np.any(idx >= count) or np.any(idx < 0):
                raise _err(f"accessor {k}: sparse index out of range", self.path)
            out = out.astype(np.float64) if out.dtype != np.float64 and ct == 5126 else out
            out[idx] = vals
        if tp.startswith("MAT"):
            m = int(round(width ** 0.5))
            out = out.reshape(count, m, m).transpose(0, 2, 1)   # column-major -> rows
        return out


def trs_matrix(t=None, r=None, s=None) -> np.ndarray:
    """4x4 from glTF translation, rotation (quaternion x, y, z, w) and scale."""
    M = np.eye(4)
    if r is not None:
        M[:3, :3] = quat_to_matrix(np.asarray(r, float))
    if s is not None:
        M[:3, :3] = M[:3, :3] * np.asarray(s, float)[None, :]
    if t is not None:
        M[:3, 3] = t
    return M


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) in glTF order x, y, z, w."""
    q = np.asarray(q, float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def matrix_to_quat(R) -> np.ndarray:
    """Unit quaternions (..., 4), x, y, z, w with w >= 0, of rotation matrices (..., 3, 3)."""
    R = np.asarray(R, float)
    shp = R.shape[:-2]
    R = R.reshape(-1, 3, 3)
    q = np.empty((R.shape[0], 4))
    tr = np.trace(R, axis1=1, axis2=2)
    for i in range(R.shape[0]):
        m = R[i]
        if tr[i] > 0:
            s = 2.0 * np.sqrt(tr[i] + 1.0)
            q[i] = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
        else:
            k = int(np.argmax(np.diag(m)))
            a, b = (k + 1) % 3, (k + 2) % 3
            s = 2.0 * np.sqrt(1.0 + m[k, k] - m[a, a] - m[b, b])
            v = np.empty(4)
            v[k] = s / 4
            v[a] = (m[a, k] + m[k, a]) / s
            v[b] = (m[b, k] + m[k, b]) / s
            v[3] = (m[b, a] - m[a, b]) / s
            q[i] = v
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1
    return q.reshape(shp + (4,))


def _node_tree(path, raw) -> tuple:
    nodes = raw.get("nodes") or []
    if not isinstance(nodes, list) or not nodes:
        raise _err("not a humanoid avatar: the file has no nodes", path)
    if len(nodes) > MAX_NODES:
        raise _err(f"{len(nodes)} nodes, more than the {MAX_NODES} accepted", path)
    N = len(nodes)
    parent = np.full(N, -1, dtype=np.int64)
    local = np.empty((N, 4, 4))
    names, seen = [], set()
    for i, n in enumerate(nodes):
        if not isinstance(n, dict):
            raise _err(f"node {i} is not an object", path)
        kids = n.get("children") or []
        if not isinstance(kids, list):
            raise _err(f"node {i}: children is not a list", path)
        for c in kids:
            if not _is_int(c) or not 0 <= c < N or parent[c] >= 0 or c == i:
                raise _err(f"node {i} has a bad child {c!r} (not a tree)", path)
            parent[c] = i
        try:
            if "matrix" in n:
                local[i] = np.asarray(n["matrix"], float).reshape(4, 4).T
            else:
                local[i] = trs_matrix(n.get("translation"), n.get("rotation"), n.get("scale"))
        except (ValueError, TypeError):
            raise _err(f"node {i} has a malformed transform", path) from None
        if not np.all(np.isfinite(local[i])):
            raise _err(f"node {i} has a non-finite transform", path)
        nm = str(n.get("name") or f"node{i}")
        base, k = nm, 1
        while nm in seen:
            k += 1
            nm = f"{base}.{k}"
        seen.add(nm)
        names.append(nm)
    world = np.empty_like(local)
    done = np.zeros(N, bool)
    order = []

    def visit(i, depth=0):
        stack = [i]
        while stack:
            j = stack.pop()
            if done[j]:
                continue
            p = parent[j]
            world[j] = local[j] if p < 0 else world[p] @ local[j]
            done[j] = True
            order.append(j)
            stack.extend(nodes[j].get("children") or [])

    for i in range(N):
        if parent[i] < 0:
            visit(i)
    if not done.all():
        raise _err("the node hierarchy has a cycle", path)
    return names, parent, local, world


def _humanoid(path, raw, N) -> tuple:
    ext = raw.get("extensions") or {}
    bones = {}
    if isinstance(ext.get("VRMC_vrm"), dict):
        hb = ((ext["VRMC_vrm"].get("humanoid") or {}).get("humanBones")) or {}
        if not isinstance(hb, dict):
            raise _err("VRMC_vrm humanoid.humanBones is not an object", path)
        for name, v in hb.items():
            node = v.get("node") if isinstance(v, dict) else None
            if not isinstance(node, int) or not 0 <= node < N:
                raise _err(f"VRM humanoid bone {name!r} names no node", path)
            bones[name] = node
        return bones, "1.0"
    if isinstance(ext.get("VRM"), dict):
        hb = (ext["VRM"].get("humanoid") or {}).get("humanBones") or []
        if not isinstance(hb, list):
            raise _err("VRM humanoid.humanBones is not a list", path)
        for v in hb:
            if not isinstance(v, dict):
                continue
            name, node = v.get("bone"), v.get("node")
            if not isinstance(name, str):
                continue
            if not isinstance(node, int) or not 0 <= node < N:
                raise _err(f"VRM humanoid bone {name!r} names no node", path)
            bones[VRM0_RENAME.get(name, name)] = node
        return bones, "0.x"
    return {}, ""


#: VRM humanoid bones an avatar must have (VRM's own required set, less the legs)
VRM_REQUIRED = ("hips", "spine", "head", "leftUpperArm", "leftLowerArm", "leftHand",
                "rightUpperArm", "rightLowerArm", "rightHand")


def read_document(path) -> tuple:
    """(path, GLTF2, raw JSON, buffers) of a glTF/GLB/VRM file, every limit checked."""
    p = Path(path)
    data = _read_file(p)
    doc, raw, bin_ = _document(p, data)
    return p, doc, raw, _buffers(p, raw, bin_)


def read_avatar(path, need_skin: bool = True) -> Avatar:
    """:func:`_read_avatar`; anything malformed that slipped past the checks is still one
    line naming the file."""
    try:
        return _read_avatar(path, need_skin)
    except FormatError:
        raise
    except (TypeError, ValueError, IndexError, KeyError, AttributeError, OverflowError,
            np.linalg.LinAlgError) as e:
        raise _err(f"malformed glTF file ({type(e).__name__}: {str(e)[:80]})", path) from None


def _read_avatar(path, need_skin: bool = True) -> Avatar:
    """The :class:`Avatar` in a ``.glb``/``.gltf``/``.vrm`` file (see module docstring).

    ``need_skin``: a file without a skin is refused (one line); else its humanoid bones
    (a VRM) and node tree are still read (no meshes)."""
    p, doc, raw, buffers = read_document(path)
    names, parent, local, world = _node_tree(p, raw)
    humanoid, vrm = _humanoid(p, raw, len(names))
    if vrm:
        missing = [b for b in VRM_REQUIRED if b not in humanoid]
        if missing:
            raise _err(f"not a humanoid avatar: the VRM humanoid lacks the bone"
                       f"{'s' if len(missing) > 1 else ''} {', '.join(missing)}", p)
    acc = _Access(p, raw, buffers)
    skins = raw.get("skins") or []
    if not skins:
        if need_skin:
            raise _err("not a skinned avatar: the file has no skin (a mesh bound to a "
                       "skeleton)", p)
        return Avatar(str(p), doc, names, parent, local, world, [], np.zeros((0, 4, 4)),
                      [], humanoid, vrm, buffers[0] if buffers else b"")
    joints, ibm = [], []
    skin_maps = []
    for si, s in enumerate(skins):
        js = s.get("joints") or []
        if not js or not all(isinstance(j, int) and 0 <= j < len(names) for j in js):
            raise _err(f"skin {si} has no valid joints", p)
        mats = acc(s["inverseBindMatrices"]) if "inverseBindMatrices" in s else \
            np.broadcast_to(np.eye(4), (len(js), 4, 4))
        if len(mats) < len(js):
            raise _err(f"skin {si} has fewer inverse bind matrices than joints", p)
        m = []
        for j, M in zip(js, mats):
            if j not in joints:
                joints.append(j)
                ibm.append(np.asarray(M, float))
            m.append((joints.index(j), np.asarray(M, float)))
        skin_maps.append(m)
    meshes = _meshes(p, raw, acc, world, joints, skin_maps)
    if not meshes:
        raise _err("not a skinned avatar: no mesh is bound to its skin", p)
    return Avatar(str(p), doc, names, parent, local, world, joints, np.array(ibm), meshes,
                  humanoid, vrm, buffers[0] if buffers else b"")


def _color(raw, mat) -> tuple:
    mats = raw.get("materials") or []
    if isinstance(mat, int) and 0 <= mat < len(mats):
        f = (mats[mat].get("pbrMetallicRoughness") or {}).get("baseColorFactor")
        if isinstance(f, list) and len(f) == 4:
            return tuple(float(x) for x in f)
    return (0.8, 0.8, 0.8, 1.0)


def _material(p, raw, acc, prim, images: dict) -> dict:
    """The ``Mesh`` fields of a primitive's material: base colour, base colour texture
    (image index, encoded bytes, ``TEXCOORD_n``) and doubleSided.  A texture that cannot be
    read is left out (the base colour is drawn): it only matters for drawing."""
    mat = prim.get("material")
    out = {"color": _color(raw, mat)}
    mats = raw.get("materials") or []
    if not (_is_int(mat) and 0 <= mat < len(mats) and isinstance(mats[mat], dict)):
        return out
    m = mats[mat]
    out["double_sided"] = m.get("doubleSided") is True
    tex = (m.get("pbrMetallicRoughness") or {}).get("baseColorTexture")
    if not isinstance(tex, dict):
        return out
    texs, imgs = raw.get("textures") or [], raw.get("images") or []
    t, coord = tex.get("index"), tex.get("texCoord", 0)
    if not (_is_int(t) and 0 <= t < len(texs) and isinstance(texs[t], dict) and _is_int(coord)):
        return out
    src = texs[t].get("source")
    at = prim.get("attributes") or {}
    if not (_is_int(src) and 0 <= src < len(imgs)) or f"TEXCOORD_{coord}" not in at:
        return out
    if src not in images:
        images[src] = _image_bytes(p, raw, acc.buffers, imgs[src])
    if not images[src]:
        return out
    try:
        uv = acc(at[f"TEXCOORD_{coord}"]).astype(float)
    except FormatError:
        return out
    if uv.ndim != 2 or uv.shape[1] != 2:
        return out
    out.update(uv=uv, texture=src, image=images[src])
    return out


def _image_bytes(p, raw, buffers, img) -> bytes:
    """The encoded bytes of a glTF image (buffer view, base64 ``data:`` URI or a file inside
    the avatar's folder), b"" when it cannot be read within the limits."""
    if not isinstance(img, dict):
        return b""
    if "bufferView" in img:
        views, v = raw.get("bufferViews") or [], img["bufferView"]
        if not (_is_int(v) and 0 <= v < len(views) and isinstance(views[v], dict)):
            return b""
        bv = views[v]
        b, o, n = bv.get("buffer"), bv.get("byteOffset", 0), bv.get("byteLength")
        if not (_is_int(b) and 0 <= b < len(buffers) and _is_int(o) and _is_int(n)
                and o >= 0 and n > 0 and o + n <= len(buffers[b])):
            return b""
        return bytes(buffers[b][o:o + n])
    uri = img.get("uri")
    if not isinstance(uri, str):
        return b""
    if uri.startswith("data:"):
        head, _, payload = uri.partition(",")
        if not head.endswith(";base64") or len(payload) > 4 * MAX_BUFFER_BYTES // 3:
            return b""
        try:
            return base64.b64decode(payload, validate=True)
        except ValueError:
            return b""
    from urllib.parse import unquote
    ref = unquote(uri)
    if "://" in ref or ref.startswith(("/", "\\")) or (len(ref) > 1 and ref[1] == ":"):
        return b""
    folder = p.resolve().parent
    target = (folder / ref).resolve()
    if not inside(target, folder) or not target.is_file() or target.stat().st_size > MAX_BUFFER_BYTES:
        return b""
    return target.read_bytes()


def _meshes(p, raw, acc, world, joints, skin_maps) -> list:
    """Every skinned primitive in the rest pose (world space)."""
    out, total, images = [], 0, {}
    G = world[joints]
    parent = np.full(len(world), -1)
    for i, n in enumerate(raw.get("nodes") or []):
        for c in n.get("children") or []:
            parent[c] = i
    where = {j: k for k, j in enumerate(joints)}
    for ni, n in enumerate(raw.get("nodes") or []):
        if "mesh" not in n:
            continue
        if "skin" not in n:
            # a rigid part (a robot's head, a prop): moves with its nearest joint ancestor
            a = ni
            while a >= 0 and a not in where:
                a = parent[a]
            if a >= 0:
                out += _rigid(p, raw, acc, world[ni], where[a], n["mesh"], images)
            continue
        skin = n["skin"]
        if not isinstance(skin, int) or not 0 <= skin < len(skin_maps):
            raise _err(f"node {ni} names a skin that does not exist", p)
        smap = skin_maps[skin]
        glob = np.array([k for k, _ in smap])
        # per skin joint: G_j IBM_j (the skin's own inverse bind matrices)
        SK = np.stack([G[k] @ M for k, M in smap])
        meshes = raw.get("meshes") or []
        if not isinstance(n["mesh"], int) or not 0 <= n["mesh"] < len(meshes):
            raise _err(f"node {ni} names a mesh that does not exist", p)
        for prim in meshes[n["mesh"]].get("primitives") or []:
            at = prim.get("attributes") or {}
            if "POSITION" not in at or "JOINTS_0" not in at or "WEIGHTS_0" not in at:
                continue
            if prim.get("mode", 4) != 4:
                continue
            v = acc(at["POSITION"])
            total += len(v)
            if total > MAX_VERTICES:
                raise _err(f"more than {MAX_VERTICES} skinned vertices", p)
            j = acc(at["JOINTS_0"]).astype(np.int64)
            w = acc(at["WEIGHTS_0"]).astype(float)
            if len(j) != len(v) or len(w) != len(v) or j.shape[1] != 4 or w.shape[1] != 4:
                raise _err(f"mesh {n['mesh']}: JOINTS_0/WEIGHTS_0 do not match POSITION", p)
            if j.size and (j.min() < 0 or j.max() >= len(smap)):
                raise _err(f"mesh {n['mesh']}: a vertex names a joint the skin lacks", p)
            ws = w.sum(1, keepdims=True)
            w = np.where(ws > 1e-9, w / np.where(ws > 1e-9, ws, 1), [[1, 0, 0, 0]])
            vh = np.concatenate([v, np.ones((len(v), 1))], 1)
            # per influence k: G_k IBM_k v_bind, the rest pose's vertex as k alone puts it
            bound = np.einsum("vkab,vb->vka", SK[j][..., :3, :], vh)
            rest = np.einsum("vk,vka->va", w, bound)
            if "indices" in prim:
                tri = acc(prim["indices"]).reshape(-1).astype(np.int64)
            else:
                tri = np.arange(len(v))
            tri = tri[: len(tri) // 3 * 3].reshape(-1, 3)
            if tri.size and (tri.min() < 0 or tri.max() >= len(v)):
                raise _err(f"mesh {n['mesh']}: an index is out of range", p)
            out.append(Mesh(rest, glob[j], w, tri,
                            name=str(meshes[n["mesh"]].get("name") or f"mesh{n['mesh']}"),
                            bound=bound,
                            **_uv_checked(_material(p, raw, acc, prim, images), len(v))))
    return out


def _uv_checked(fields: dict, n: int) -> dict:
    """``fields`` without the texture when its coordinates do not match the ``n`` vertices."""
    if fields.get("uv") is not None and len(fields["uv"]) != n:
        fields = {k: v for k, v in fields.items() if k not in ("uv", "texture", "image")}
    return fields


def _rigid(p, raw, acc, M, joint, mesh, images=None) -> list:
    """The primitives of an unskinned ``mesh`` under a joint, weighted wholly to it."""
    meshes = raw.get("meshes") or []
    if not isinstance(mesh, int) or not 0 <= mesh < len(meshes):
        raise _err(f"a node names mesh {mesh!r}, which does not exist", p)
    out = []
    for prim in meshes[mesh].get("primitives") or []:
        at = prim.get("attributes") or {}
        if "POSITION" not in at or prim.get("mode", 4) != 4:
            continue
        v = acc(at["POSITION"])
        if len(v) > MAX_VERTICES:
            raise _err(f"more than {MAX_VERTICES} vertices", p)
        rest = v @ M[:3, :3].T + M[:3, 3]
        tri = (acc(prim["indices"]).reshape(-1).astype(np.int64) if "indices" in prim
               else np.arange(len(v)))
        tri = tri[: len(tri) // 3 * 3].reshape(-1, 3)
        if tri.size and (tri.min() < 0 or tri.max() >= len(v)):
            raise _err(f"mesh {mesh}: an index is out of range", p)
        J = np.zeros((len(v), 4), dtype=np.int64)
        J[:, 0] = joint
        W = np.zeros((len(v), 4))
        W[:, 0] = 1.0
        out.append(Mesh(rest, J, W, tri, name=str(meshes[mesh].get("name") or f"mesh{mesh}"),
                        bound=np.repeat(rest[:, None], 4, axis=1),
                        **_uv_checked(_material(p, raw, acc, prim, {} if images is None else images),
                                      len(v))))
    return out
