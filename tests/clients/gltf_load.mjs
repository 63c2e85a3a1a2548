// Loading a glTF into three.js in node (no DOM, no fetch): shared by the client checks.
import fs from 'fs';
import path from 'path';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { FBXLoader } from 'three/examples/jsm/loaders/FBXLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';
import draco3d from 'draco3dgltf';

globalThis.ProgressEvent ??= class extends Event {
  constructor(type, init = {}) { super(type); Object.assign(this, init); }
};

// External buffers inlined (the loader then needs no fetch); images left out (no DOM here: the
// animation is what is compared).
export function loadable(file) {
  const data = fs.readFileSync(file);
  let json, bin = null;
  if (data.readUInt32LE(0) === 0x46546c67) {
    const length = data.readUInt32LE(12);
    json = JSON.parse(data.subarray(20, 20 + length).toString('utf8'));
    if (data.length > 20 + length + 8) bin = data.subarray(28 + length, 28 + length + data.readUInt32LE(20 + length));
  } else {
    json = JSON.parse(data.toString('utf8'));
  }
  (json.buffers || []).forEach((b, i) => {
    const bytes = b.uri === undefined ? bin
      : b.uri.startsWith('data:') ? null
      : fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(b.uri)));
    if (bytes) b.uri = 'data:application/octet-stream;base64,' + Buffer.from(bytes).toString('base64');
  });
  delete json.images; delete json.textures; delete json.samplers;
  for (const m of json.materials || []) for (const k of Object.keys(m)) if (k !== 'name') delete m[k];
  return JSON.stringify(json);
}

// KHR_draco_mesh_compression decoded by the Draco decoder glTF tools use (npm draco3dgltf), in
// place of three.js's DRACOLoader, which needs a browser's workers.
const decoder = await draco3d.createDecoderModule({});
const nodeDraco = {
  preload() {},
  decodeDracoFile(buffer, onLoad, attributeIDs, attributeTypes, colorSpace, onError) {
    const d = decoder, dec = new d.Decoder(), buf = new d.DecoderBuffer(), mesh = new d.Mesh();
    try {
      buf.Init(new Int8Array(buffer), buffer.byteLength);
      const status = dec.DecodeBufferToMesh(buf, mesh);
      if (!status.ok()) throw new Error('Draco: ' + status.error_msg());
      const geometry = new THREE.BufferGeometry();
      const faces = mesh.num_faces(), index = new Uint32Array(faces * 3), face = new d.DracoInt32Array();
      for (let f = 0; f < faces; f++) {
        dec.GetFaceFromMesh(mesh, f, face);
        for (let k = 0; k < 3; k++) index[f * 3 + k] = face.GetValue(k);
      }
      d.destroy(face);
      geometry.setIndex(new THREE.BufferAttribute(index, 1));
      for (const name in attributeIDs) {
        const attribute = dec.GetAttributeByUniqueId(mesh, attributeIDs[name]);
        const n = attribute.num_components(), count = mesh.num_points(), values = new d.DracoFloat32Array();
        dec.GetAttributeFloatForAllPoints(mesh, attribute, values);
        const array = new Float32Array(count * n);
        for (let i = 0; i < array.length; i++) array[i] = values.GetValue(i);
        d.destroy(values);
        geometry.setAttribute(name, new THREE.BufferAttribute(array, n));
      }
      onLoad(geometry);
    } catch (e) {
      onError(e);
    } finally {
      d.destroy(mesh); d.destroy(buf); d.destroy(dec);
    }
    return Promise.resolve();
  },
};

// A .fbx through three.js's FBXLoader, as { scene, animations } like a glTF's: keyfit writes FBX in
// centimetres (UnitScaleFactor 1), which FBXLoader leaves as they are, so the scene is scaled to
// metres.
function loadFbx(file) {
  const data = fs.readFileSync(file);
  const group = new FBXLoader().parse(data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength), '');
  group.scale.setScalar(0.01);
  return Promise.resolve({ scene: group, animations: group.animations });
}

export function load(file) {
  if (file.toLowerCase().endsWith('.fbx')) return loadFbx(file);
  const loader = new GLTFLoader();
  loader.setDRACOLoader(nodeDraco);
  // EXT_meshopt_compression: three.js's own decoder (meshoptimizer's, as WebAssembly).
  loader.setMeshoptDecoder(MeshoptDecoder);
  return new Promise((resolve, reject) => loader.parse(loadable(file), '', resolve, reject));
}

