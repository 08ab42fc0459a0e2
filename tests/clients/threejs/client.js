// Plays an exported animation the way a three.js application does and reads back, per
// requested time, the world positions of nodes / humanoid bones and of skinned vertices.
//   window.measureGlb({url, times, nodes, vertexTimes})            -> a .glb with its animation
//   window.measureVrma({vrm, vrma, times, bones, vertexTimes})     -> a .vrm avatar + a .vrma
// Positions are in the scene's (the file's) axes, metres.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';
import { VRMAnimationLoaderPlugin, createVRMAnimationClip } from '@pixiv/three-vrm-animation';

const v = new THREE.Vector3();

function xyz(obj) {
  obj.getWorldPosition(v);
  return [v.x, v.y, v.z];
}

// every mesh primitive, skinned or rigid, keyed "NODE/PRIMITIVE" (glTF indices)
function meshPrimitives(gltf) {
  const out = [];
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    const a = gltf.parser.associations.get(o) || {};
    let node = a.nodes;
    if (node === undefined && o.parent) node = (gltf.parser.associations.get(o.parent) || {}).nodes;
    if (node === undefined || a.primitives === undefined) return;
    out.push({ o, key: `${node}/${a.primitives}` });
  });
  return out;
}

function vertices(prims) {
  const rows = {};
  for (const { o, key } of prims) {
    const n = o.geometry.attributes.position.count;
    const r = [];
    for (let i = 0; i < n; i++) {
      o.getVertexPosition(i, v);        // morphs and skinning (bones' matrixWorld), mesh space
      v.applyMatrix4(o.matrixWorld);
      r.push([v.x, v.y, v.z]);
    }
    rows[key] = r;
  }
  return rows;
}

function play(mixer, clip) {
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;       // the last key is the last frame, not frame 0
  return (t) => {
    action.reset().play();
    mixer.setTime(t);
  };
}

function load(loader, url) {
  return new Promise((resolve, reject) => loader.load(url, resolve, undefined, reject));
}

window.measureGlb = async ({ url, times, nodes, vertexTimes = [] }) => {
  const gltf = await load(new GLTFLoader(), url);
  const byIndex = new Map();
  gltf.scene.traverse((o) => {
    const a = gltf.parser.associations.get(o);
    if (a && a.nodes !== undefined && !byIndex.has(a.nodes)) byIndex.set(a.nodes, o);
  });
  const clip = gltf.animations[0];
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const at = play(mixer, clip);
  const meshes = meshPrimitives(gltf);
  const frames = [];
  const verts = [];
  for (const t of times) {
    at(t);
    gltf.scene.updateMatrixWorld(true);
    frames.push(nodes.map((i) => (byIndex.has(i) ? xyz(byIndex.get(i)) : null)));
    if (vertexTimes.includes(t)) verts.push(vertices(meshes));
  }
  return { clip: clip.name, duration: clip.duration, tracks: clip.tracks.length,
           frames, vertices: verts, revision: THREE.REVISION };
};

window.measureVrma = async ({ vrm: vrmUrl, vrma, times, bones, vertexTimes = [] }) => {
  const loader = new GLTFLoader();
  loader.register((parser) => new VRMLoaderPlugin(parser));
  loader.register((parser) => new VRMAnimationLoaderPlugin(parser));
  const gltf = await load(loader, vrmUrl);
  const vrm = gltf.userData.vrm;
  const anim = (await load(loader, vrma)).userData.vrmAnimations[0];
  const clip = createVRMAnimationClip(anim, vrm);
  const mixer = new THREE.AnimationMixer(vrm.scene);
  const at = play(mixer, clip);
  const meshes = meshPrimitives(gltf);
  const raw = [];
  const normalized = [];
  const verts = [];
  for (const t of times) {
    at(t);
    vrm.update(0);                       // the normalized humanoid copied onto the raw bones
    vrm.scene.updateMatrixWorld(true);
    raw.push(bones.map((b) => { const n = vrm.humanoid.getRawBoneNode(b); return n ? xyz(n) : null; }));
    normalized.push(bones.map((b) => { const n = vrm.humanoid.getNormalizedBoneNode(b); return n ? xyz(n) : null; }));
    if (vertexTimes.includes(t)) verts.push(vertices(meshes));
  }
  return { metaVersion: vrm.meta.metaVersion, duration: clip.duration, tracks: clip.tracks.length,
           raw, normalized, vertices: verts, revision: THREE.REVISION };
};

window.clientReady = true;
document.getElementById('status').textContent = `three.js r${THREE.REVISION} ready`;
