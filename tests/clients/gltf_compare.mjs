// node gltf_compare.mjs INPUT.glb|.gltf OUTPUT.glb|.gltf REPORT.json
// three.js (GLTFLoader + AnimationMixer) plays every animation of a glTF keyfit refitted and of
// its input, at 120 fps from each animation's start to its end, and compares, node by node (the
// loader's own node association), the world position of every node, the world positions of the
// corners of every rigid mesh's bounds, every morph weight, and the local rotation of every node
// keyfit bounds by angle. Each must agree within what keyfit's report (--report) promised for
// that animation, plus float32 noise (1e-6 of the scene's size); three.js's worst distance must
// also not exceed keyfit's reported worst (keyfit measures at every 1/120 s and more). Prints one
// "three:" line per animation; exit 1 on any difference. RATE=N plays at N fps instead (by hand:
// at 480, five of make test-clients' refits of testdata fail; docs/testing.md).
import fs from 'fs';
import * as THREE from 'three';
import { load, loadable } from './gltf_load.mjs';

const [inPath, outPath, reportPath] = process.argv.slice(2);
const rate = Number(process.env.RATE || 120);
const report = JSON.parse(fs.readFileSync(reportPath, 'utf8'));

function nodesOf(gltf) {  // node index -> Object3D
  const map = new Map();
  gltf.scene.traverse((o) => {
    const a = gltf.parser.associations.get(o);
    if (a && a.nodes !== undefined && !map.has(a.nodes)) map.set(a.nodes, o);
  });
  return map;
}

// The corners of every rigid (not skinned) mesh's bounds, per node, in the node's space: the
// POSITION accessors' min and max, as the file states them (three.js's own bounding boxes also
// take in morph targets).
function cornersOf(gltf) {
  const json = gltf.parser.json, out = new Map();
  (json.nodes || []).forEach((node, index) => {
    if (node.mesh === undefined || node.skin !== undefined) return;
    const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
    for (const p of json.meshes[node.mesh].primitives) {
      const a = json.accessors[p.attributes.POSITION];
      if (!a || !a.min || !a.max) continue;
      for (let k = 0; k < 3; k++) { min[k] = Math.min(min[k], a.min[k]); max[k] = Math.max(max[k], a.max[k]); }
    }
    if (!(min[0] <= max[0])) return;
    const pts = [];
    for (let k = 0; k < 8; k++)
      pts.push(new THREE.Vector3(k & 1 ? max[0] : min[0], k & 2 ? max[1] : min[1], k & 4 ? max[2] : min[2]));
    out.set(index, pts);
  });
  return out;
}

function weightsOf(o) {
  const w = [];
  o.traverse((m) => { if (m.morphTargetInfluences) w.push(...m.morphTargetInfluences); });
  return w;
}

let [a, b] = await Promise.all([load(inPath), load(outPath)]);
if (a.animations.length !== b.animations.length) {
  console.error(`three: ${inPath} has ${a.animations.length} animations, ${outPath} ${b.animations.length}`);
  process.exit(1);
}
let size = 0;
{
  a.scene.updateMatrixWorld(true);
  const box = new THREE.Box3().setFromObject(a.scene);
  // A scene of nodes alone (no mesh): the box of their positions.
  if (box.isEmpty()) a.scene.traverse((o) => box.expandByPoint(o.getWorldPosition(new THREE.Vector3())));
  size = Math.max(box.getSize(new THREE.Vector3()).length(), 1e-9);
}
// float32 noise: 1e-6 of the scene's size; with int16 rotations (--quantize) 1e-5, as their
// quaternions are unit to about 1e-6 and three.js neither normalizes after slerp nor before
// making a matrix of them.
const written = JSON.parse(loadable(outPath));
const quantized = (written.animations || []).some((an) =>
  an.samplers.some((sm) => written.accessors[sm.output].componentType !== 5126));
const noise = (quantized ? 1e-5 : 1e-6) * size + 1e-9;
let ok = true;
for (let i = 0; i < a.animations.length; i++) {
  // Each animation on scenes loaded afresh: nothing another animation left is mixed in.
  if (i > 0) [a, b] = await Promise.all([load(inPath), load(outPath)]);
  const na = nodesOf(a), nb = nodesOf(b), corners = cornersOf(a);
  const clip = a.animations[i], other = b.animations[i];
  const file = (report.files || []).find((f) => f.animation === clip.name);
  const world = file ? file.bounds.world_distance : 0;  // not refitted: passed through, exact
  const weightTolerance = file
    ? Math.max(0, ...file.channels.filter((c) => c.name.includes('.weights[')).map((c) => c.tolerance))
    : 0;
  const angleOf = new Map();  // node -> the angle keyfit bounds it by, degrees
  for (const j of (file ? file.joints : [])) if (j.node !== undefined && j.angle_tolerance_deg) angleOf.set(j.node, j.angle_tolerance_deg);
  const ma = new THREE.AnimationMixer(a.scene), mb = new THREE.AnimationMixer(b.scene);
  for (const [m, c] of [[ma, clip], [mb, other]]) {
    const action = m.clipAction(c);
    action.setLoop(THREE.LoopOnce);
    action.clampWhenFinished = true;
    action.play();
  }
  let worst = 0, where = '', worstWeight = 0, worstAngle = 0, angleWhere = '', angleBeyond = false, samples = 0;
  const start = Math.min(...clip.tracks.map((t) => t.times[0]));
  const times = [];
  for (let f = Math.ceil(start * rate - 1e-9); f / rate <= clip.duration + 1e-9; f++) times.push(f / rate);
  if (times[times.length - 1] < clip.duration) times.push(clip.duration);
  const pa = new THREE.Vector3(), pb = new THREE.Vector3(), qa = new THREE.Quaternion(), qb = new THREE.Quaternion();
  for (const t of times) {
    ma.setTime(t); mb.setTime(t);
    a.scene.updateMatrixWorld(true); b.scene.updateMatrixWorld(true);
    for (const [index, oa] of na) {
      const ob = nb.get(index);
      if (!ob) { console.error(`three: node ${index} missing in ${outPath}`); process.exit(1); }
      oa.getWorldPosition(pa); ob.getWorldPosition(pb);
      let d = pa.distanceTo(pb);
      for (const c of corners.get(index) || [])
        d = Math.max(d, c.clone().applyMatrix4(oa.matrixWorld).distanceTo(c.clone().applyMatrix4(ob.matrixWorld)));
      samples++;
      if (d > worst) { worst = d; where = `node ${index} '${oa.name}' at ${t.toFixed(4)} s`; }
      const wa = weightsOf(oa), wb = weightsOf(ob);
      for (let k = 0; k < wa.length; k++) worstWeight = Math.max(worstWeight, Math.abs(wa[k] - wb[k]));
      if (angleOf.has(index)) {
        // The angle between the rotations: of the quaternions normalized. An int16 quaternion
        // three.js poses as it is (not unit to about 1e-5) is a rotation scaled about its axis;
        // the scale is in the world distances above, and 1e-5 off unit would read as 0.01 degrees
        // more near 0.5 degrees in acos of the raw dot product.
        qa.copy(oa.quaternion).normalize(); qb.copy(ob.quaternion).normalize();
        const ang = 2 * Math.acos(Math.min(1, Math.abs(qa.dot(qb)))) * 180 / Math.PI;
        if (ang / angleOf.get(index) > worstAngle) {
          worstAngle = ang / angleOf.get(index);
          angleWhere = `node ${index} at ${t.toFixed(4)} s: ${ang.toFixed(5)} deg of ${angleOf.get(index)}`;
        }
        if (ang > angleOf.get(index) * (1 + 1e-4) + 1e-4) angleBeyond = true;
      }
    }
  }
  const reported = file ? Math.max(0, ...file.joints.map((j) => j.max_distance)) : 0;
  const passes = worst <= world * (1 + 1e-4) + noise && worst <= reported + noise &&
                 worstWeight <= weightTolerance * (1 + 1e-4) + 1e-6 && !angleBeyond;
  console.log(`three: '${clip.name}' ${times.length} times x ${na.size} nodes: worst ${(worst * 1000).toFixed(4)} mm (${where}) of ${(world * 1000).toFixed(4)} mm, keyfit reported ${(reported * 1000).toFixed(4)} mm; weights ${worstWeight.toExponential(3)} of ${weightTolerance}${angleWhere ? '; angle ' + angleWhere : ''}${passes ? '' : '  DIFFERS'}`);
  ok = ok && passes;
}
process.exit(ok ? 0 : 1);
