// node gltf_export_three.mjs INPUT.bvh|.glb|.gltf OUTPUT.glb|.gltf [SCALE]
// A glTF as three.js's GLTFExporter writes it, for keyfit to read: a BVH as BVHLoader loads it
// (its skeleton under a group, scaled by SCALE and turned a quarter turn about X when SCALE is
// given, as a user brings a centimetre Z-up take into metres: the group is a scaled node above
// the skeleton), or a glTF as GLTFLoader loads it (meshes, skins, morph targets, every animation)
// written out again. OUTPUT's extension picks binary (.glb) or JSON with its buffers embedded as
// data URIs (.gltf).
import fs from 'fs';
import * as THREE from 'three';
import { BVHLoader } from 'three/examples/jsm/loaders/BVHLoader.js';
import { GLTFExporter } from 'three/examples/jsm/exporters/GLTFExporter.js';
import { load } from './gltf_load.mjs';

// GLTFExporter reads its Blobs through FileReader, which node lacks.
globalThis.FileReader ??= class {
  readAsArrayBuffer(blob) {
    blob.arrayBuffer().then((b) => { this.result = b; this.onloadend?.(); });
  }
  readAsDataURL(blob) {
    blob.arrayBuffer().then((b) => {
      this.result = `data:${blob.type || 'application/octet-stream'};base64,` +
        Buffer.from(b).toString('base64');
      this.onloadend?.();
    });
  }
};

const [input, output, scale] = process.argv.slice(2);
let root, animations;
if (input.endsWith('.bvh')) {
  const bvh = new BVHLoader().parse(fs.readFileSync(input, 'utf8'));
  root = new THREE.Group();
  root.name = 'take';
  root.add(bvh.skeleton.bones[0]);
  if (scale) {
    root.scale.setScalar(Number(scale));
    root.rotation.x = -Math.PI / 2;
  }
  animations = [bvh.clip];
} else {
  const gltf = await load(input);
  root = gltf.scene;
  animations = gltf.animations;
}
const binary = output.endsWith('.glb');
const out = await new GLTFExporter().parseAsync(root, { binary, animations });
fs.writeFileSync(output, binary ? Buffer.from(out) : JSON.stringify(out));
const keys = animations.reduce((n, a) => n + a.tracks.reduce((m, t) => m + t.times.length, 0), 0);
console.log(`three: exported ${input} as ${output}: ${animations.length} animations, ${keys} keys`);
