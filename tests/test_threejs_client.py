"""three.js as a real client of the exported animation (issue 23): a page
(tests/clients/threejs/: three.js and three-vrm from the npm registry, pinned by its
package-lock.json) in Debian's headless Chromium, driven by Playwright, loads the ``.glb``
with three's GLTFLoader and plays it with an AnimationMixer, or loads the ``.vrm`` avatar with
three-vrm and plays the ``.vrma`` on it (createVRMAnimationClip), and reports the joints' world
positions and the skinned vertices at every frame time; they must equal the engine's.

The folder is served by a local ``http.server`` (ES modules do not load from file://).  The
browser tests are slow and skipped, with the reason, without Playwright, Chromium or the
client's node_modules (``npm ci`` in tests/clients/threejs, which ``packaging/bootstrap.sh
test`` runs).  What they found in the .vrma exporter is also checked without them: a VRM
0.x avatar's animation faced -Z (VRMC_vrm_animation's rest pose is the VRM T-pose, facing
+Z), the eyes were written as humanoid bones (the specification leaves them to lookAt), and
a helper node between two humanoid bones was kept, which three-vrm's mapping (each bone's
rotation under its humanoid parent's rest) ignores."""

import functools
import http.server
import shutil
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from avatar_generator import make_avatar  # noqa: E402
from conftest import real_data_dir  # noqa: E402
from test_avatars import HERE, engine_file_positions, _retarget_onto  # noqa: E402

from core import formats  # noqa: E402
from core.formats.gltf.convert import build_rig, import_rig  # noqa: E402
from core.formats.gltf.export import node_matrices  # noqa: E402
from core.formats.gltf.reader import read_avatar  # noqa: E402
from core.model.skinning import skin  # noqa: E402

CLIENT = Path(__file__).parent / "clients" / "threejs"
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
#: .glb through GLTFLoader: the round trip's tolerance (m), 0.1 mm
TOL_GLB = 1e-4
#: .vrma through three-vrm's normalized humanoid (m): 1 mm
TOL_VRMA = 1e-3
#: the hand joints reported by name (our joint names)
HAND = ("l_wrist", "r_wrist", "l_index3", "r_index3", "l_thumb3", "r_thumb3")
SUFFIX = {"vrm1": ".vrm", "vrm0": ".vrm", "gltf": ".glb"}


def _missing() -> str:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (the test extra)"
    if not Path(CHROMIUM).exists():
        return f"no Chromium at {CHROMIUM} (apt-get install chromium)"
    for f in ("three/build/three.module.js", "@pixiv/three-vrm/lib/three-vrm.module.js",
              "@pixiv/three-vrm-animation/lib/three-vrm-animation.module.js"):
        if not (CLIENT / "node_modules" / f).is_file():
            return (f"three.js client not installed ({CLIENT / 'node_modules' / f} missing): "
                    f"run `npm ci` in {CLIENT} (packaging/bootstrap.sh test does when npm "
                    "and the registry are reachable)")
    return ""


class _Handler(http.server.SimpleHTTPRequestHandler):
    """The client folder at /, the files under test at /files/."""

    files: Path = Path(".")

    def translate_path(self, path):
        clean = path.split("?", 1)[0].split("#", 1)[0]
        if clean.startswith("/files/"):
            return str(self.files / Path(clean[len("/files/"):]).name)
        return super().translate_path(path)

    def end_headers(self):
        self.send_header("Cache-Control", "no-store")     # a file of the same name is new
        super().end_headers()

    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """(the client page in Chromium, the folder served at /files/)."""
    why = _missing()
    if why:
        pytest.skip(why)
    from playwright.sync_api import sync_playwright
    files = tmp_path_factory.mktemp("threejs_files")
    handler = type("H", (_Handler,), {"files": files})
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0),
                                             functools.partial(handler, directory=str(CLIENT)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    errors = []
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
            try:
                pg = browser.new_page()
                pg.on("pageerror", lambda e: errors.append(str(e)))
                pg.on("console", lambda m: errors.append(m.text) if m.type in ("error", "warning") else None)
                pg.goto(f"http://127.0.0.1:{server.server_address[1]}/index.html")
                pg.wait_for_function("window.clientReady === true", timeout=60_000)
                pg.errors = errors
                yield pg, files
            finally:
                browser.close()
    finally:
        server.shutdown()
        server.server_close()


def _serve(files: Path, *paths) -> list:
    out = []
    for p in paths:
        shutil.copy(p, files / Path(p).name)
        out.append(f"/files/{Path(p).name}")
    return out


def _world_all(av, nodes, G) -> np.ndarray:
    """(F, N, 4, 4) every node's world matrix: ``G`` for the animated ``nodes``, the rest
    local under the parent's for the others (as a client's scene graph has them)."""
    F = G.shape[0]
    W = np.zeros((F, len(av.names), 4, 4))
    have = {}
    for k, nd in enumerate(nodes):
        W[:, int(nd)] = G[:, k]
        have[int(nd)] = True

    def world(i):
        if i not in have:
            p = int(av.parent[i])
            W[:, i] = av.local[i] if p < 0 else world(p) @ av.local[i]
            have[i] = True
        return W[:, i]

    for i in range(len(av.names)):
        world(i)
    return W


def _fingertip_vertex(av, rig, sk) -> int:
    """The vertex weighted most to the right index finger's distal joint (the hand's, on an
    avatar without fingers), farthest from it at rest: the fingertip on the mesh."""
    node = rig.nodes[sk.idx["r_index3" if "r_index3" in sk.idx else "r_wrist"]]
    k = av.joints.index(node)
    J = np.concatenate([m.joints for m in av.meshes])
    Wt = np.concatenate([m.weights for m in av.meshes])
    V = np.concatenate([m.vertices for m in av.meshes])
    w = np.where(J == k, Wt, 0.0).sum(1)
    cand = np.nonzero(w >= w.max() - 1e-6)[0]
    d = np.linalg.norm(V[cand] - av.world[node, :3, 3], axis=1)
    return int(cand[np.argmax(d)])


def _expected(avatar_path, res, target):
    av = read_avatar(avatar_path)
    rig = build_rig(av)
    sk = import_rig(rig)
    want = engine_file_positions(res, target, sk, rig)
    nodes, G = node_matrices(res.clip, target, av, rig, sk)
    return av, rig, sk, want, _world_all(av, nodes, G)


def _report(name, what, got, want, rig, sk, av):
    """{our joint name: max |difference| (m)} over the frames, and the max over every joint."""
    per = {}
    for node, x in want.items():
        y = np.array(got[node], dtype=float)
        per[node] = float(np.abs(y - x).max())
    hand = {j: per[rig.nodes[sk.idx[j]]] for j in HAND if j in sk.idx and rig.nodes[sk.idx[j]] in per}
    worst = max(per.values())
    print(f"{name} {what}: max joint difference {worst * 1000:.5f} mm over {len(per)} joints; hands "
          + ", ".join(f"{j} {e * 1000:.5f}" for j, e in hand.items()) + " mm")
    return worst, hand


def _primitive_keys(av) -> list:
    """``"NODE/PRIMITIVE"`` of each of ``av.meshes``, in the reader's order: the nodes in order,
    a skinned node's triangle primitives with joints and weights, an unskinned node's below a
    joint (core.formats.gltf.reader._meshes)."""
    g, joints = av.gltf, set(av.joints)
    keys = []
    for ni, nd in enumerate(g.nodes):
        if nd.mesh is None:
            continue
        if nd.skin is None:
            a = int(av.parent[ni])
            while a >= 0 and a not in joints:
                a = int(av.parent[a])
            if a < 0:
                continue
        for k, prim in enumerate(g.meshes[nd.mesh].primitives):
            at = prim.attributes
            at = at if isinstance(at, dict) else vars(at)
            if at.get("POSITION") is None or (prim.mode if prim.mode is not None else 4) != 4:
                continue
            if nd.skin is not None and (at.get("JOINTS_0") is None or at.get("WEIGHTS_0") is None):
                continue
            keys.append(f"{ni}/{k}")
    assert len(keys) == len(av.meshes)
    return keys


def _spec_skin(av, W, vframes) -> np.ndarray:
    """(F', V, 3) the glTF specification's skinning of the file's own mesh-space vertices by
    the engine's node world matrices ``W`` (F, N, 4, 4): sum_k w_k W_k IBM_k v for a skinned
    primitive (its node's transform ignored), W_node v for a rigid one; ``av.meshes``' order."""
    from avatar_readback import _acc
    g, out = av.gltf, []
    Wf = W[list(vframes)]
    for key, m in zip(_primitive_keys(av), av.meshes):
        ni, k = (int(x) for x in key.split("/"))
        nd = g.nodes[ni]
        at = g.meshes[nd.mesh].primitives[k].attributes
        at = at if isinstance(at, dict) else vars(at)
        vh = np.c_[_acc(g, av.blob, at["POSITION"]), np.ones(len(m.vertices))]
        if nd.skin is None:
            out.append(np.einsum("fab,vb->fva", Wf[:, ni], vh)[..., :3])
            continue
        sk = g.skins[nd.skin]
        ibm = _acc(g, av.blob, sk.inverseBindMatrices).reshape(-1, 4, 4).transpose(0, 2, 1)
        local = {n: i for i, n in enumerate(sk.joints)}
        x = np.zeros((len(vframes), len(vh), 3))
        for q in range(m.joints.shape[1]):
            nodes = np.array(av.joints)[m.joints[:, q]]
            M = Wf[:, nodes] @ ibm[[local[int(n)] for n in nodes]]
            x += m.weights[:, q][None, :, None] * np.einsum("fvab,vb->fva", M, vh)[..., :3]
        out.append(x)
    return np.concatenate(out, axis=1)


def _bind_is_rest(av, tol=1e-6) -> bool:
    """Whether every skin joint's rest world matrix times its inverse bind matrix is the
    same (the bind pose is the nodes' rest pose)."""
    M = av.world[av.joints] @ av.ibm
    return bool(np.abs(M - M[:1]).max() < tol * max(1.0, float(np.abs(M).max())))


def _vertex_check(name, got_v, W, av, vframes, tip):
    """Chromium's skinned vertices at ``vframes`` against the specification's skinning by the
    engine's joints, and against ours (core.model.skinning, the panes' and penetration's):
    (max difference to the specification, at the fingertip vertex, max difference to ours)."""
    keys = _primitive_keys(av)
    theirs = np.array([np.concatenate([np.array(fr[k], dtype=float) for k in keys]) for fr in got_v])
    spec = _spec_skin(av, W, vframes)
    ours = skin(av, W[:, av.joints], frames=vframes)
    assert theirs.shape == spec.shape == ours.shape, (theirs.shape, spec.shape, ours.shape)
    err = float(np.abs(theirs - spec).max())
    tip_err = float(np.abs(theirs[:, tip] - spec[:, tip]).max())
    ours_err = float(np.abs(theirs - ours).max())
    print(f"{name}: skinned vertices ({spec.shape[1]}, {len(vframes)} frames) max difference "
          f"{err * 1000:.5f} mm to the glTF skinning of our joints, fingertip vertex {tip} "
          f"{tip_err * 1000:.5f} mm; {ours_err * 1000:.5f} mm to core.model.skinning")
    return err, tip_err, ours_err


def _glb_in_threejs(page, name, avatar, res, target, out):
    pg, files = page
    av, rig, sk, want, W = _expected(avatar, res, target)
    n, fps = res.clip.n_frames, res.clip.fps
    times = [f / fps for f in range(n)]
    vframes = sorted({0, n // 3, n // 2, (2 * n) // 3, n - 1})
    nodes = [int(x) for x in want]
    (url,) = _serve(files, out)
    del pg.errors[:]
    got = pg.evaluate("job => window.measureGlb(job)",
                      {"url": url, "times": times, "nodes": nodes,
                       "vertexTimes": [times[f] for f in vframes]})
    assert not pg.errors, f"{name}: the page reported {pg.errors}"   # errors and warnings
    assert got["clip"] == res.clip.gloss and got["duration"] == pytest.approx((n - 1) / fps, abs=1e-5)
    assert len(got["frames"]) == n
    pos = {nd: [row[k] for row in got["frames"]] for k, nd in enumerate(nodes)}
    assert all(None not in v for v in pos.values()), "a joint node is missing in three.js's scene"
    worst, hand = _report(name, f".glb in three.js r{got['revision']}", pos, want, rig, sk, av)
    tip = _fingertip_vertex(av, rig, sk)
    return (worst, hand) + _vertex_check(name, got["vertices"], W, av, vframes, tip)


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["vrm1", "vrm0", "gltf"])
def test_glb_plays_in_threejs_with_our_joint_and_fingertip_positions(page, tmp_path, variant):
    p = make_avatar(tmp_path / f"tj_{variant}{SUFFIX[variant]}", "Joe", variant)
    target, res = _retarget_onto(p)
    out = tmp_path / f"tj_{variant}_word.glb"
    formats.save_motion(out, res.clip, target, rig=str(p))
    worst, hand, verr, tip_err, ours_err = _glb_in_threejs(page, variant, p, res, target, out)
    assert worst < TOL_GLB and max(hand.values()) < TOL_GLB
    assert verr < TOL_GLB and tip_err < TOL_GLB and ours_err < TOL_GLB


REAL = real_data_dir()


@pytest.mark.slow
@pytest.mark.skipif(REAL is None or not (REAL / "real_avatars" / "cesium_man").is_dir(),
                    reason="real avatar data absent (set SIGNRETARGET_REAL_DATA)")
@pytest.mark.parametrize("folder,name,word", [("cesium_man", "CesiumMan", "chin"),
                                              ("robot_expressive", "RobotExpressive", "cheek")])
def test_real_avatar_glb_plays_in_threejs_with_our_positions(page, tmp_path, folder, name, word):
    from test_avatars import ROOT
    from core.model.characters import get_character
    from core.retarget import RetargetSettings, retarget
    src = REAL / "real_avatars" / folder / f"{name}.glb"
    if not src.is_file():
        pytest.skip(f"{src} absent")
    shutil.copy(src, tmp_path)
    shutil.copy(HERE / folder / f"{name}.mapping.json", tmp_path)
    p = tmp_path / f"{name}.glb"
    target = formats.load_character(str(p))
    clip = formats.load_motion(ROOT / "resources" / "library" / f"{word}.sgclip").clip
    res = retarget(clip, get_character(clip.character), target, RetargetSettings())
    out = tmp_path / f"{name}_word.glb"
    formats.save_motion(out, res.clip, target, rig=str(p))
    worst, hand, verr, tip_err, ours_err = _glb_in_threejs(page, name, p, res, target, out)
    assert worst < TOL_GLB and max(hand.values()) < TOL_GLB
    assert verr < TOL_GLB and tip_err < TOL_GLB
    # core.model.skinning is the glTF skinning whatever the bind pose: RobotExpressive's
    # hands are bound in another pose than the nodes' rest (the rest-relative blend on the
    # blended rest vertex was 9.4 mm from three.js at blended hand vertices)
    print(f"{name}: bind pose {'is' if _bind_is_rest(read_avatar(p)) else 'is not'} the rest "
          f"pose; core.model.skinning is {ours_err * 1000:.5f} mm from three.js's skinning")
    assert ours_err < TOL_GLB


def _vrma_in_three_vrm(page, name, avatar, res, target, out):
    pg, files = page
    av, rig, sk, want, W = _expected(avatar, res, target)
    n, fps = res.clip.n_frames, res.clip.fps
    times = [f / fps for f in range(n)]
    vframes = sorted({0, n // 3, n // 2, (2 * n) // 3, n - 1})
    bone_of = {nd: b for b, nd in av.humanoid.items()}
    nodes = [nd for nd in want if nd in bone_of]
    vrm_url, vrma_url = _serve(files, avatar, out)
    del pg.errors[:]
    got = pg.evaluate("job => window.measureVrma(job)",
                      {"vrm": vrm_url, "vrma": vrma_url, "times": times,
                       "bones": [bone_of[nd] for nd in nodes],
                       "vertexTimes": [times[f] for f in vframes]})
    assert not pg.errors, f"{name}: the page reported {pg.errors}"   # errors and warnings
    assert len(got["raw"]) == n
    res_ = {}
    for which in ("raw", "normalized"):
        pos = {nd: [row[k] for row in got[which]] for k, nd in enumerate(nodes)}
        assert all(None not in v for v in pos.values()), f"a {which} humanoid bone is missing"
        res_[which] = _report(name, f".vrma through three-vrm ({which} bones, VRM {got['metaVersion']})",
                              pos, {nd: want[nd] for nd in nodes}, rig, sk, av)
    tip = _fingertip_vertex(av, rig, sk)
    return (res_,) + _vertex_check(name + " .vrma", got["vertices"], W, av, vframes, tip)


@pytest.mark.slow
@pytest.mark.parametrize("variant,extra", [("vrm1", ""), ("vrm0", ""), ("vrm1", "eyes+helper"),
                                           ("vrm0", "eyes+helper")])
def test_vrma_plays_through_three_vrm_on_the_avatar_with_our_positions(page, tmp_path, variant, extra):
    stem = f"tv_{variant}{'_' + extra.replace('+', '_') if extra else ''}"
    p = _with_legs(make_avatar(tmp_path / f"{stem}.vrm", "Joe", variant), variant,
                   eyes=bool(extra), between="rightHand" if extra else None)
    target, res = _retarget_onto(p)
    out = tmp_path / f"{stem}_word.vrma"
    formats.save_motion(out, res.clip, target, rig=str(p))
    r, verr, tip_err, ours_err = _vrma_in_three_vrm(page, variant, p, res, target, out)
    for which in ("raw", "normalized"):
        worst, hand = r[which]
        assert worst < TOL_VRMA and max(hand.values()) < TOL_VRMA, which
    assert verr < TOL_VRMA and tip_err < TOL_VRMA and ours_err < TOL_VRMA


def _with_legs(path, variant, eyes=False, between=None):
    """The generated VRM with the legs VRM requires (hips > upper leg > lower leg > foot, no
    mesh) and, for VRM 1.0, the meta's required authors and licence: our skeleton is the upper
    body, and three-vrm refuses a humanoid without legs or a meta without a licence.
    ``eyes``: leftEye/rightEye bones under the head, as VRoid's; ``between``: a humanoid bone
    name whose parent link gets a non-humanoid node with its own rest rotation in between
    (a twist or helper node, as rigs from Blender or Maya have)."""
    import pygltflib as G
    from core.formats.gltf.reader import matrix_to_quat
    av = read_avatar(path)
    g = G.GLTF2().load_binary(str(path))
    hips = av.humanoid["hips"]
    Rh = av.world[hips, :3, :3]
    left_x = np.sign(av.world[av.humanoid["leftUpperArm"], 0, 3] - av.world[hips, 0, 3])
    q_inv = [float(x) for x in matrix_to_quat(Rh.T)]
    bones = {}
    for side, sx in (("left", left_x), ("right", -left_x)):
        up = len(g.nodes)
        off = Rh.T @ np.array([0.09 * sx, -0.06, 0.0])
        g.nodes.append(G.Node(name=f"{side}UpperLeg", translation=[float(x) for x in off],
                              rotation=q_inv, children=[up + 1]))
        g.nodes.append(G.Node(name=f"{side}LowerLeg", translation=[0.0, -0.42, 0.0], children=[up + 2]))
        g.nodes.append(G.Node(name=f"{side}Foot", translation=[0.0, -0.4, 0.0]))
        g.nodes[hips].children = list(g.nodes[hips].children or []) + [up]
        bones.update({f"{side}UpperLeg": up, f"{side}LowerLeg": up + 1, f"{side}Foot": up + 2})
    if eyes:
        head = av.humanoid["head"]
        Rw = av.world[head, :3, :3]
        fwd = 1.0 if variant == "vrm1" else -1.0
        for side, sx in (("left", left_x), ("right", -left_x)):
            off = Rw.T @ np.array([0.032 * sx, 0.06, 0.08 * fwd])
            g.nodes.append(G.Node(name=f"{side}Eye", translation=[float(x) for x in off],
                                  rotation=[float(x) for x in matrix_to_quat(Rw.T)]))
            g.nodes[head].children = list(g.nodes[head].children or []) + [len(g.nodes) - 1]
            bones[f"{side}Eye"] = len(g.nodes) - 1
    if between:
        child = av.humanoid[between]
        par = int(av.parent[child])
        Lc = av.local[child]
        Lx = np.eye(4)
        a = np.radians(35.0)
        Lx[:3, :3] = [[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]]
        Lx[:3, 3] = 0.5 * Lc[:3, 3]
        Ln = np.linalg.inv(Lx) @ Lc
        x = len(g.nodes)
        g.nodes.append(G.Node(name=f"{between}Helper", translation=[float(v) for v in Lx[:3, 3]],
                              rotation=[float(v) for v in matrix_to_quat(Lx[:3, :3])], children=[child]))
        g.nodes[par].children = [x if c == child else c for c in g.nodes[par].children]
        g.nodes[child].translation = [float(v) for v in Ln[:3, 3]]
        g.nodes[child].rotation = [float(v) for v in matrix_to_quat(Ln[:3, :3])]
    if variant == "vrm1":
        hb = g.extensions["VRMC_vrm"]["humanoid"]["humanBones"]
        hb.update({b: {"node": n} for b, n in bones.items()})
        g.extensions["VRMC_vrm"]["meta"].update({"authors": ["SignRetarget tests"],
                                                 "licenseUrl": "https://vrm.dev/licenses/1.0/"})
    else:
        g.extensions["VRM"]["humanoid"]["humanBones"] += [{"bone": b, "node": n} for b, n in bones.items()]
    g.save_binary(str(path))
    return path


@pytest.mark.parametrize("variant", ["vrm1", "vrm0"])
def test_vrma_holds_the_humanoid_facing_plus_z_without_the_eyes(tmp_path, variant):
    """VRMC_vrm_animation: the humanoid's rest pose is the VRM T-pose, facing +Z (the model's
    left hand at +X), whatever the avatar's VRM version (players turn it back for a VRM 0.x
    model: three-vrm negates x and z); the eyes are not humanoid bones of the animation; each
    bone's rotation is read under its humanoid parent's rest (three-vrm), so the file holds
    the humanoid bones only, a helper node of the avatar between two of them folded in.
    Played as a plain node hierarchy, the file is the engine's motion (turned for VRM 0.x)."""
    from avatar_readback import _q, animated_world
    p = _with_legs(make_avatar(tmp_path / f"r_{variant}.vrm", "Joe", variant), variant,
                   eyes=True, between="rightHand")
    target, res = _retarget_onto(p)
    out = tmp_path / "w.vrma"
    formats.save_motion(out, res.clip, target, rig=str(p))
    names, W = animated_world(out)
    av = read_avatar(p)
    assert "leftEye" in av.humanoid and "rightHandHelper" in av.names
    rig = build_rig(av)
    sk = import_rig(rig)
    want = engine_file_positions(res, target, sk, rig)
    turn = np.diag([-1.0, 1.0, -1.0]) if variant == "vrm0" else np.eye(3)
    err = max(float(np.abs(W[:, names.index(av.names[nd]), :3, 3] - x @ turn.T).max())
              for nd, x in want.items())
    assert err < 1e-4
    import pygltflib as G
    g = G.GLTF2().load_binary(str(out))
    hb = g.extensions["VRMC_vrm_animation"]["humanoid"]["humanBones"]
    assert not {"leftEye", "rightEye"} & set(hb)
    assert sorted(v["node"] for v in hb.values()) == list(range(len(g.nodes)))
    assert {c.target.path for c in g.animations[0].channels
            if c.target.node != hb["hips"]["node"]} == {"rotation"}
    # the rest pose (no animation): the left hand on +X of the hips
    parent = {c: i for i, nd in enumerate(g.nodes) for c in (nd.children or [])}

    def world_t(i):
        M = np.eye(4)
        while i is not None:
            L = np.eye(4)
            L[:3, :3] = _q(g.nodes[i].rotation)
            L[:3, 3] = g.nodes[i].translation
            M = L @ M
            i = parent.get(i)
        return M[:3, 3]

    hips, left = world_t(hb["hips"]["node"]), world_t(hb["leftHand"]["node"])
    assert left[0] - hips[0] > 0.1


@pytest.mark.slow
def test_the_command_lines_glb_and_vrma_play_in_threejs(page, tmp_path, capsys):
    """``signretarget retarget WORD --target AVATAR -o out.glb`` / ``-o out.vrma``, as a user
    runs it, played in three.js and three-vrm: the engine's positions for the same word."""
    from core.cli import main
    from test_avatars import WORD
    p = _with_legs(make_avatar(tmp_path / "cli.vrm", "Joe", "vrm1"), "vrm1", eyes=True)
    for out in (tmp_path / "cli_word.glb", tmp_path / "cli_word.vrma"):
        assert main(["retarget", str(WORD), "--target", str(p), "-o", str(out)]) == 0, capsys.readouterr().err
    target, res = _retarget_onto(p, with_root=False)
    worst, hand, verr, tip_err, _ = _glb_in_threejs(page, "CLI", p, res, target, tmp_path / "cli_word.glb")
    assert worst < TOL_GLB and max(hand.values()) < TOL_GLB and verr < TOL_GLB and tip_err < TOL_GLB
    r, verr, tip_err, _ = _vrma_in_three_vrm(page, "CLI", p, res, target, tmp_path / "cli_word.vrma")
    assert max(r["raw"][0], r["normalized"][0]) < TOL_VRMA and verr < TOL_VRMA and tip_err < TOL_VRMA
