// node gltf_world.mjs SOURCE.bvh FILE.glb|FILE.gltf METRES_PER_UNIT BOUND_M [REPORT.json]
// (FILE: keyfit's glTF, or FBX2glTF's of keyfit's FBX)
// node gltf_world.mjs SOURCE.bvh FILE.glb|FILE.gltf METRES_PER_UNIT measure
//   (measure: print one JSON line with the worst distance, keys and animation bytes of any glTF,
//   joints the file lacks left out and counted; for comparing glTF tools)
// three.js (GLTFLoader + AnimationMixer) plays keyfit's glTF at every frame of its source BVH and
// compares the world position of every joint and End Site with the source's forward kinematics,
// computed here from the BVH text (an evaluator of the test's own, not keyfit's). Fails when any
// distance exceeds BOUND_M metres, or (with REPORT, keyfit's --report JSON) when the worst
// distance three.js sees differs from keyfit's reported worst by more than float32 noise.
// ANGLE_DEG=A: also each joint's local rotation as three.js poses it against the source's (the
// angle between them, at every frame): fails beyond A degrees (a joint-angle bound's fit), or
// (with REPORT) where the worst angle differs from keyfit's reported worst by more than 1e-4.
// BETWEEN=N: also N - 1 times inside each frame span (not with AT_KEYS), against the source as
// three.js's BVHLoader plays a BVH (each local rotation slerped between its frames, each
// translation straight): held to the same bounds, and to keyfit's report (keyfit measures a BVH's
// glTF at 3 points inside each frame span of a clip of 30 fps or more: BETWEEN=4).
// AT_KEYS=1: only the times FILE has keys at (FBX2glTF's glTF of an FBX: the FBX SDK's samples,
// joined linearly between), each at a frame against the frame, each inside a frame span against
// the source as BETWEEN compares there.
// WITHIN_KEYS=1: only the times up to the file's last key (FBX2glTF samples a take at 60 fps up
// to its last whole 60th of a second, so the glTF of an FBX of 7.0667 s ends at 7.05 s).
import fs from 'fs';
import path from 'path';
import * as THREE from 'three';
import { load } from './gltf_load.mjs';

globalThis.ProgressEvent ??= class extends Event {
  constructor(type, init = {}) { super(type); Object.assign(this, init); }
};

const [bvhPath, gltfPath, scaleArg, boundArg, reportPath] = process.argv.slice(2);
const scale = Number(scaleArg), bound = Number(boundArg);
const measure = boundArg === 'measure';
const virtual = Number(process.env.VIRTUAL_M || 0);
const angleBound = Number(process.env.ANGLE_DEG || 0);

// --- the source: BVH parsed and posed here ---
function parseBvh(text) {
  const tokens = text.split(/\s+/).filter((t) => t.length);
  let i = 0;
  const joints = [];  // {name, parent, offset, channels}
  const stack = [];
  while (tokens[i] !== 'MOTION') {
    const t = tokens[i++];
    if (t === 'ROOT' || t === 'JOINT') {
      joints.push({ name: tokens[i++], parent: stack.length ? stack[stack.length - 1] : -1, offset: [0, 0, 0], channels: [] });
    } else if (t === 'End') {
      i++;  // Site
      const parent = stack[stack.length - 1];
      joints.push({ name: joints[parent].name + '/End Site', parent, offset: [0, 0, 0], channels: [], end: true });
    } else if (t === '{') {
      stack.push(joints.length - 1);
    } else if (t === '}') {
      stack.pop();
    } else if (t === 'OFFSET') {
      joints[joints.length - 1].offset = [0, 1, 2].map(() => Number(tokens[i++]));
    } else if (t === 'CHANNELS') {
      const n = Number(tokens[i++]);
      for (let k = 0; k < n; k++) joints[joints.length - 1].channels.push(tokens[i++]);
    }
  }
  i++;  // MOTION
  i++; const frames = Number(tokens[i++]);  // Frames: N
  i += 2; const frameTime = Number(tokens[i++]);  // Frame Time: T
  const perFrame = joints.reduce((n, j) => n + j.channels.length, 0);
  const values = tokens.slice(i, i + frames * perFrame).map(Number);
  return { joints, frames, frameTime, perFrame, values };
}

function sourcePositions(bvh, f) {
  const locals = [], translations = [];
  let c = f * bvh.perFrame;
  const axes = { X: new THREE.Vector3(1, 0, 0), Y: new THREE.Vector3(0, 1, 0), Z: new THREE.Vector3(0, 0, 1) };
  for (const j of bvh.joints) {
    const t = new THREE.Vector3(...j.offset);
    const q = new THREE.Quaternion();
    for (const ch of j.channels) {
      const v = bvh.values[c++];
      const axis = ch[0];
      if (ch.endsWith('position')) t.setComponent('XYZ'.indexOf(axis), v);
      else q.multiply(new THREE.Quaternion().setFromAxisAngle(axes[axis], (v * Math.PI) / 180));
    }
    locals.push(q);
    translations.push(t);
  }
  return posed(bvh, locals, translations);
}

// Forward kinematics of each joint's local rotation and translation (BVH units): world positions
// (metres), with .worlds (each joint's world matrix, BVH units), .locals and .translations.
function posed(bvh, locals, translations) {
  const out = [], world = [];
  bvh.joints.forEach((j, k) => {
    const local = new THREE.Matrix4().compose(translations[k], locals[k], new THREE.Vector3(1, 1, 1));
    const w = j.parent < 0 ? local : world[j.parent].clone().multiply(local);
    world.push(w);
    out.push(new THREE.Vector3().setFromMatrixPosition(w).multiplyScalar(scale));
  });
  out.worlds = world;
  out.locals = locals;
  out.translations = translations;
  return out;
}

// The source at a fraction u of the way from pose a to pose b, as three.js's BVHLoader plays a
// BVH: each local rotation slerped, each translation straight.
function between(bvh, a, b, u) {
  return posed(bvh, a.locals.map((q, k) => q.clone().slerp(b.locals[k], u)),
               a.translations.map((t, k) => t.clone().lerp(b.translations[k], u)));
}

// Keys (input elements of every channel's sampler) and bytes of the animation's accessors (of a
// view compressed with EXT_meshopt_compression, its compressed bytes, once).
function animationStats(json) {
  const size = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
  const n = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 };
  const seen = new Set(), views = new Set();
  let keys = 0, bytes = 0;
  for (const a of json.animations || [])
    for (const c of a.channels) {
      const s = a.samplers[c.sampler];
      keys += json.accessors[s.input].count;
      for (const i of [s.input, s.output])
        if (!seen.has(i)) {
          seen.add(i);
          const acc = json.accessors[i];
          const view = json.bufferViews?.[acc.bufferView];
          const meshopt = view?.extensions?.EXT_meshopt_compression;
          if (!meshopt) bytes += acc.count * n[acc.type] * size[acc.componentType];
          else if (!views.has(acc.bufferView)) views.add(acc.bufferView), bytes += meshopt.byteLength;
        }
    }
  return { keys, animation_bytes: bytes };
}
function glbJson(buffer) {
  const length = buffer.readUInt32LE(12);
  return JSON.parse(buffer.subarray(20, 20 + length).toString('utf8'));
}

// --- the client: three.js ---
const bvh = parseBvh(fs.readFileSync(bvhPath, 'utf8'));
load(gltfPath).then((gltf) => {
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(gltf.animations[0]);
  action.setLoop(THREE.LoopOnce);
  action.clampWhenFinished = true;
  action.play();
  const byName = new Map();
  gltf.scene.traverse((o) => { if (o.userData.name || o.name) byName.set(o.userData.name || o.name, o); });
  // An End Site is 'PARENT/End Site' in keyfit's glTF, 'PARENT_End' in its FBX (as FBX2glTF
  // converts it).
  const nodes = bvh.joints.map((j) => {
    const o = byName.get(j.name) || (j.end ? byName.get(bvh.joints[j.parent].name + '_End') : undefined);
    if (!o && !measure) { console.error(`three: no node '${j.name}' in ${gltfPath}`); process.exit(1); }
    return o;
  });
  let worst = 0, where = '', compared = 0, worstAngle = 0, whereAngle = '';
  const v = new THREE.Vector3();
  // AT_KEYS=1: only the times the file has keys at (FBX2glTF's glTF of an FBX: the FBX SDK's
  // samples, joined linearly between): at a frame, against the frame; inside a frame span, against
  // the frames as BETWEEN compares there.
  const keyTimes = process.env.AT_KEYS
    ? [...new Set(gltf.animations[0].tracks.flatMap((t) => Array.from(t.times)))].sort((a, b) => a - b)
    : null;
  const steps = Math.max(1, Math.floor(Number(process.env.BETWEEN || 1)));
  const lastKey = process.env.WITHIN_KEYS
    ? Math.max(...gltf.animations[0].tracks.map((t) => t.times[t.times.length - 1])) : Infinity;
  let inside = 0, insideOver = 0, worstInside = 0, whereInside = '', timesInside = 0;
  // Each time compared, with the source's pose then.
  function* sources() {
    let k = 0;  // the first key time not yet passed (AT_KEYS)
    for (let f = 0; f < bvh.frames; f++) {
      const t0 = f * bvh.frameTime, t1 = t0 + bvh.frameTime;
      if (t0 > lastKey + 5e-5) continue;
      let fractions = [];
      let atFrame = true;
      if (keyTimes) {
        while (k < keyTimes.length && keyTimes[k] < t0 - 5e-5) k++;
        atFrame = k < keyTimes.length && Math.abs(keyTimes[k] - t0) < 5e-5;
        for (let j = k; j < keyTimes.length && keyTimes[j] < t1 - 5e-5; j++)
          if (keyTimes[j] > t0 + 5e-5) fractions.push((keyTimes[j] - t0) / bvh.frameTime);
      } else {
        for (let s = 1; s < steps; s++) fractions.push(s / steps);
      }
      if (f + 1 >= bvh.frames) fractions = [];
      if (!atFrame && fractions.length === 0) continue;
      const at = sourcePositions(bvh, f);
      if (atFrame) {
        compared++;
        yield { time: t0, src: at, where: `at frame ${f}` };
      }
      if (fractions.length === 0) continue;
      const next = sourcePositions(bvh, f + 1);
      for (const u of fractions) {
        if (t0 + u * bvh.frameTime > lastKey + 5e-5) continue;
        timesInside++;
        yield { time: t0 + u * bvh.frameTime, src: between(bvh, at, next, u),
                where: `after frame ${f}`, from: at, to: next };
      }
    }
  }
  for (const { time, src, where: when, from, to } of sources()) {
    mixer.setTime(time);
    gltf.scene.updateMatrixWorld(true);
    nodes.forEach((o, k) => {
      if (!o) return;
      o.getWorldPosition(v);
      let d = v.distanceTo(src[k]);
      // VIRTUAL_M=0.03: also three virtual vertices that far from each joint along its local
      // axes (ACL's error metric), in both.
      if (virtual > 0 && !bvh.joints[k].end)
        for (const axis of [0, 1, 2]) {
          const p = new THREE.Vector3().setComponent(axis, virtual);
          const mine = p.clone().applyMatrix4(o.matrixWorld);
          const theirs = p.clone().divideScalar(scale).applyMatrix4(src.worlds[k]).multiplyScalar(scale);
          d = Math.max(d, mine.distanceTo(theirs));
        }
      if (d > worst) { worst = d; where = `${bvh.joints[k].name} ${when}`; }
      if (angleBound > 0 && !bvh.joints[k].end) {
        const dot = Math.min(1, Math.abs(o.quaternion.clone().normalize().dot(src.locals[k])));
        const a = (2 * Math.acos(dot) * 180) / Math.PI;
        if (a > worstAngle) { worstAngle = a; whereAngle = `${bvh.joints[k].name} ${when}`; }
        if (!from) return;
        inside++;
        if (a > angleBound) insideOver++;
        if (a > worstInside) {
          const step = (2 * Math.acos(Math.min(1, Math.abs(from.locals[k].dot(to.locals[k])))) * 180) / Math.PI;
          worstInside = a;
          whereInside = `${bvh.joints[k].name} ${when}, the source turning ${step.toFixed(2)} deg in that frame`;
        }
      }
    });
  }
  if (measure) {
    const json = gltfPath.endsWith('.glb') ? null : JSON.parse(fs.readFileSync(gltfPath, 'utf8'));
    console.log(JSON.stringify({ file: gltfPath, worst_m: worst, where, missing: nodes.filter((o) => !o).length,
                                 ...animationStats(json || glbJson(fs.readFileSync(gltfPath))) }));
    process.exit(0);
  }
  if (compared === 0) { console.error('three: no frame compared'); process.exit(1); }
  const insideText = keyTimes ? (timesInside ? ` and ${timesInside} times inside them` : '')
    : (steps > 1 ? ` and ${steps - 1} times inside each` : '');
  console.log(`three: ${nodes.length} joints and End Sites, ${compared} of ${bvh.frames} frames${insideText}: worst ${(worst * 1000).toFixed(4)} mm (${where}), bound ${(bound * 1000).toFixed(4)} mm`);
  let ok = worst <= bound * (1 + 1e-4) + 1e-6;
  if (angleBound > 0) {
    console.log(`three: worst joint angle ${worstAngle.toFixed(5)} deg (${whereAngle}), bound ${angleBound} deg`);
    if (inside > 0)
      console.log(`three: between frames (${keyTimes ? 'at the file\'s keys' : `${steps - 1} times a frame`}, the source slerped): worst ${worstInside.toFixed(3)} deg (${whereInside}); ${insideOver} of ${inside} joint-times over ${angleBound} deg`);
    // float32 noise: a component's rounding (6e-8) turns a rotation by about 1e-5 degrees.
    if (!(worstAngle <= angleBound + 1e-4)) { console.error('three: a joint angle exceeds its bound'); ok = false; }
  }
  if (reportPath) {
    const report = JSON.parse(fs.readFileSync(reportPath, 'utf8'));
    const joints = report.files[0].joints || [];
    // In metres: max_distance_mm, or (a source of unknown unit, --scale given) max_distance in
    // its units.
    const reported = Math.max(...joints.map((j) => (j.max_distance_mm != null ? j.max_distance_mm / 1000 : j.max_distance * scale)));
    if (!Number.isFinite(reported)) { console.error('three: no distance in keyfit\'s report'); ok = false; }
    console.log(`three: keyfit reported ${(reported * 1000).toFixed(4)} mm`);
    // float32 noise: 20 um, plus 1e-6 of the skeleton's size (int16 keys are unit to ~1e-6,
    // and three.js does not normalize after slerp).
    const first = sourcePositions(bvh, 0);
    let size = 0;
    for (const p of first) for (const q of first) size = Math.max(size, p.distanceTo(q));
    if (Math.abs(reported - worst) > 2e-5 + 1e-6 * size) { console.error('three: differs from keyfit\'s report'); ok = false; }
    if (angleBound > 0) {
      const angle = Math.max(...joints.map((j) => j.max_angle_deg || 0));
      console.log(`three: keyfit reported a joint angle of ${angle.toFixed(5)} deg`);
      if (Math.abs(angle - worstAngle) > 1e-4) { console.error('three: the angle differs from keyfit\'s report'); ok = false; }
    }
  }
  process.exit(ok ? 0 : 1);
}, (e) => { console.error('three: cannot load', gltfPath, e); process.exit(2); });
