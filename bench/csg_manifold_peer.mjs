// bench/csg_manifold_peer.mjs — optional side-by-side peer for csg_bench: times Manifold
// (npm package manifold-3d, WebAssembly) on the same inputs. Never a dependency of svam:
// csg_bench runs it only when node and the package (in $MANIFOLD_DIR, default /tmp/m3d)
// are present. Usage: node csg_manifold_peer.mjs A.bin B.bin OP NAME
// .bin = uint64 nv, uint64 nt, nv*3 float64, nt*3 uint32 (little endian).
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';

const dir = process.env.MANIFOLD_DIR || '/tmp/m3d';
const Module = (await import(pathToFileURL(dir + '/node_modules/manifold-3d/manifold.js').href)).default;
const wasm = await Module();
wasm.setup();
const { Manifold, Mesh } = wasm;

function load(path) {
  const buf = readFileSync(path);
  const nv = Number(buf.readBigUInt64LE(0)), nt = Number(buf.readBigUInt64LE(8));
  const V = new Float64Array(buf.buffer.slice(buf.byteOffset + 16, buf.byteOffset + 16 + nv * 24));
  const T = new Uint32Array(buf.buffer.slice(buf.byteOffset + 16 + nv * 24, buf.byteOffset + 16 + nv * 24 + nt * 12));
  const mesh = new Mesh({ numProp: 3, vertProperties: Float32Array.from(V), triVerts: T });
  mesh.merge();
  return new Manifold(mesh);
}

const [, , fa, fb, op, name] = process.argv;
const a = load(fa), b = load(fb);
function run() {
  const t0 = process.hrtime.bigint(), c0 = process.cpuUsage();
  const r = op === 'union' ? a.add(b) : op === 'intersection' ? a.intersect(b) : a.subtract(b);
  const n = r.numTri(); // forces evaluation
  const t = Number(process.hrtime.bigint() - t0) * 1e-9;
  const c = process.cpuUsage(c0);
  r.delete();
  return [t, n, (c.user + c.system) * 1e-6];
}
run(); // warm up (JIT, allocator)
let best = 1e30, bestcpu = 1e30, ntri = 0;
for (let i = 0; i < 3; i++) {
  const [t, n, c] = run();
  if (t < best) best = t;
  if (c < bestcpu) bestcpu = c;
  ntri = n;
}
console.log(JSON.stringify({ bench: `manifold3d_${name}_${op}`, size: a.numTri() + b.numTri(),
  seconds: Number(best.toFixed(4)), cpu_seconds: Number(bestcpu.toFixed(4)), throughput: Math.round((a.numTri() + b.numTri()) / best),
  out_triangles: ntri, peak_rss_mb: Number((process.memoryUsage().rss / 1048576).toFixed(1)) }));
