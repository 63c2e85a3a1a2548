// node fbx_reference.mjs REFERENCE.glb KEYFIT.glb BOUND_FRACTION [BOUND_M]
// The FBX SDK's evaluation of an FBX (FBX2glTF's glTF: a key on every frame) against keyfit's
// glTF of the same file, both played by three.js (GLTFLoader + AnimationMixer) at every key time
// of the reference: the world position of every node both files name alike must agree within
// BOUND_FRACTION of the reference's extent (the diagonal of the box of every compared node's
// position at every frame), or BOUND_M metres where larger (plus float32 noise, 1e-6 of the
// extent). FBX2glTF starts its animation at 0 on the take's first frame, keyfit
// at the take's own time: keyfit's clip is played from its first key. Of several animations in
// KEYFIT.glb, the one named as the reference's take is played. Prints one "fbx:" line;
// exit 1 on any difference, an animated node keyfit lacks, or nothing compared.
import * as THREE from 'three';
import { load } from './gltf_load.mjs';

const [refPath, keyfitPath, fractionText, metresText] = process.argv.slice(2);
const fraction = Number(fractionText);
const metres = metresText === undefined ? 0 : Number(metresText);

const [ref, kf] = await Promise.all([load(refPath), load(keyfitPath)]);
if (ref.animations.length === 0) {
  console.error(`fbx: ${refPath} has no animation`);
  process.exit(1);
}
const byName = (gltf) => {
  const m = new Map();
  gltf.scene.traverse((o) => { if (o.name && !m.has(o.name)) m.set(o.name, o); });
  return m;
};
// three.js makes names unique and strips characters ("mixamorig:Hips" stays; spaces become _):
// the same sanitizing applies to both files, so names compare as three.js has them.
const nr = byName(ref), nk = byName(kf);
const clip = ref.animations[0];
const animated = new Set(clip.tracks.map((t) => THREE.PropertyBinding.parseTrackName(t.name).nodeName));
const pairs = [];
for (const [name, o] of nr) {
  if (name === 'RootNode') continue;  // FBX2glTF's node for the scene's root
  const other = nk.get(name);
  if (!other) {
    if (animated.has(name)) {
      console.error(`fbx: node '${name}' is animated in ${refPath} and missing from ${keyfitPath}`);
      process.exit(1);
    }
    continue;
  }
  pairs.push([name, o, other]);
}
const times = [...new Set(clip.tracks.flatMap((t) => Array.from(t.times)))]
  .sort((x, y) => x - y);
if (pairs.length === 0 || times.length === 0) {
  console.error(`fbx: nothing to compare (${pairs.length} nodes, ${times.length} times)`);
  process.exit(1);
}
const start = (c) => Math.min(...c.tracks.map((t) => t.times[0]));
// keyfit's clip: the one of the reference's name (a glTF of several animations against the FBX of
// one), else its first.
const kclip = kf.animations.find((a) => a.name === clip.name) || kf.animations[0];
const shift = kclip ? start(kclip) - start(clip) : 0;
const mr = new THREE.AnimationMixer(ref.scene), mk = new THREE.AnimationMixer(kf.scene);
for (const [m, c] of [[mr, clip], [mk, kclip]]) {
  if (!c) continue;
  const action = m.clipAction(c);
  action.setLoop(THREE.LoopOnce);
  action.clampWhenFinished = true;
  action.play();
}
const pa = new THREE.Vector3(), pb = new THREE.Vector3();
// One pass forward (a finished LoopOnce action stays clamped): the distances and the box.
const box = new THREE.Box3();
let worst = 0, where = '';
for (const t of times) {
  mr.setTime(t);
  mk.setTime(t + shift);
  ref.scene.updateMatrixWorld(true);
  kf.scene.updateMatrixWorld(true);
  for (const [name, o, other] of pairs) {
    o.getWorldPosition(pa);
    other.getWorldPosition(pb);
    box.expandByPoint(pa);
    const d = pa.distanceTo(pb);
    if (d > worst) { worst = d; where = `'${name}' at ${t.toFixed(4)} s`; }
  }
}
const extent = box.getSize(new THREE.Vector3()).length();
const bound = Math.max(fraction * extent, metres) + (metres > 0 ? 1e-6 * extent : 0);
const ok = worst <= bound;
console.log(`fbx: '${clip.name}' ${times.length} frames x ${pairs.length} nodes: worst ${worst.toExponential(3)} (${where || 'none'}) of ${bound.toExponential(3)} (${metres > 0 ? metres + ' m' : fraction + ' of the extent ' + extent.toFixed(4)})${ok ? '' : '  DIFFERS'}`);
process.exit(ok ? 0 : 1);
