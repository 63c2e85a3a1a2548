// Writes testdata/gltf/draco_mesh.gltf: a box whose mesh is compressed with
// KHR_draco_mesh_compression (as Sketchfab and gltf-pipeline export them), under a node whose
// rotation and translation are animated, with a child box that is not compressed. keyfit must
// pass the Draco mesh through untouched and refit the animation.
//   cd SOMEWHERE && npm install draco3dgltf@1.5.7 && node make_draco.mjs OUT.gltf
// (the package is the Draco encoder as glTF tools use it; tests/clients/node has it too.)
import fs from 'fs';
import { createRequire } from 'module';

const require = createRequire(process.cwd() + '/');
const draco3d = require('draco3dgltf');
const out = process.argv[2] || 'draco_mesh.gltf';

const encoder = await draco3d.createEncoderModule({});
const positions = [];
for (let k = 0; k < 8; k++) positions.push(k & 1 ? 0.5 : -0.5, k & 2 ? 0.5 : -0.5, k & 4 ? 0.5 : -0.5);
const faces = [0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
               2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5];
const builder = new encoder.MeshBuilder();
const mesh = new encoder.Mesh();
builder.AddFacesToMesh(mesh, faces.length / 3, new Uint32Array(faces));
const position = builder.AddFloatAttributeToMesh(mesh, encoder.POSITION, 8, 3, new Float32Array(positions));
const enc = new encoder.Encoder();
enc.SetEncodingMethod(encoder.MESH_EDGEBREAKER_ENCODING);
const data = new encoder.DracoInt8Array();
const size = enc.EncodeMeshToDracoBuffer(mesh, data);
const drc = Buffer.alloc(size);
for (let i = 0; i < size; i++) drc[i] = data.GetValue(i) & 0xff;
const points = mesh.num_points();
encoder.destroy(data); encoder.destroy(enc); encoder.destroy(mesh); encoder.destroy(builder);

// The buffer: the Draco bytes, then a plain box, then the animation.
const chunks = [];
let length = 0;
const views = [];
function view(bytes, target) {
  while (length % 4) { chunks.push(Buffer.alloc(1)); length++; }
  const v = { buffer: 0, byteOffset: length, byteLength: bytes.length };
  if (target) v.target = target;
  views.push(v);
  chunks.push(bytes);
  length += bytes.length;
  return views.length - 1;
}
const f32 = (a) => Buffer.from(new Float32Array(a).buffer);
const accessors = [];
function accessor(a) { accessors.push(a); return accessors.length - 1; }
const dracoView = view(drc);
const dracoPositions = accessor({ componentType: 5126, count: points, type: 'VEC3', min: [-0.5, -0.5, -0.5], max: [0.5, 0.5, 0.5] });
const dracoIndices = accessor({ componentType: 5123, count: faces.length, type: 'SCALAR' });
const plainPositions = accessor({ bufferView: view(f32(positions.map((x) => x * 0.4)), 34962), componentType: 5126, count: 8, type: 'VEC3', min: [-0.2, -0.2, -0.2], max: [0.2, 0.2, 0.2] });
const plainIndices = accessor({ bufferView: view(Buffer.from(new Uint16Array(faces).buffer), 34963), componentType: 5123, count: faces.length, type: 'SCALAR' });
const times = [], rotations = [], translations = [];
for (let k = 0; k <= 48; k++) {
  const t = k / 24, half = (Math.PI / 180) * 40 * Math.sin(2 * Math.PI * 0.5 * t) / 2;
  times.push(t);
  rotations.push(0, Math.sin(half), 0, Math.cos(half));
  translations.push(0.5 * Math.sin(Math.PI * t), 0, 0);
}
const input = accessor({ bufferView: view(f32(times)), componentType: 5126, count: times.length, type: 'SCALAR', min: [0], max: [2] });
const rotation = accessor({ bufferView: view(f32(rotations)), componentType: 5126, count: times.length, type: 'VEC4' });
const translation = accessor({ bufferView: view(f32(translations)), componentType: 5126, count: times.length, type: 'VEC3' });
while (length % 4) { chunks.push(Buffer.alloc(1)); length++; }
const bin = Buffer.concat(chunks);
const doc = {
  asset: { version: '2.0', generator: 'keyfit testdata/gltf/make_draco.mjs' },
  extensionsUsed: ['KHR_draco_mesh_compression'],
  extensionsRequired: ['KHR_draco_mesh_compression'],
  scene: 0,
  scenes: [{ nodes: [0] }],
  nodes: [
    { name: 'Turntable', mesh: 0, children: [1] },
    { name: 'Satellite', translation: [1.5, 0, 0], mesh: 1 },
  ],
  meshes: [
    { name: 'DracoBox', primitives: [{ attributes: { POSITION: dracoPositions }, indices: dracoIndices, extensions: { KHR_draco_mesh_compression: { bufferView: dracoView, attributes: { POSITION: position } } } }] },
    { name: 'PlainBox', primitives: [{ attributes: { POSITION: plainPositions }, indices: plainIndices }] },
  ],
  accessors,
  bufferViews: views,
  buffers: [{ byteLength: bin.length, uri: 'data:application/octet-stream;base64,' + bin.toString('base64') }],
  animations: [{ name: 'Spin', samplers: [{ input, output: rotation }, { input, output: translation }],
    channels: [{ sampler: 0, target: { node: 0, path: 'rotation' } }, { sampler: 1, target: { node: 0, path: 'translation' } }] }],
};
fs.writeFileSync(out, JSON.stringify(doc, null, 1) + '\n');
console.log(`${out}: a Draco mesh of ${points} points in ${size} bytes, an animation of ${times.length} keys`);
