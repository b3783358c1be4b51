// Reads the GLB `pickplan view` writes (independently of the page and of three.js): the
// scene extras and the world-frame vertices of a named node's mesh.
export function parseGlb(buf) {
  if (buf.toString('ascii', 0, 4) !== 'glTF' || buf.readUInt32LE(4) !== 2) throw new Error('not a GLB 2');
  if (buf.readUInt32LE(8) !== buf.length) throw new Error('GLB length mismatch');
  const jsonLen = buf.readUInt32LE(12);
  const gltf = JSON.parse(buf.toString('utf8', 20, 20 + jsonLen));
  const binAt = 20 + jsonLen;
  const bin = buf.subarray(binAt + 8, binAt + 8 + buf.readUInt32LE(binAt));
  return { gltf, bin };
}

function quatRotate([x, y, z, w], [vx, vy, vz]) {
  const tx = 2 * (y * vz - z * vy), ty = 2 * (z * vx - x * vz), tz = 2 * (x * vy - y * vx);
  return [vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx)];
}

// Node index → parent index.
function parents(gltf) {
  const p = new Map();
  gltf.nodes.forEach((n, i) => (n.children || []).forEach((c) => p.set(c, i)));
  return p;
}

// The point p of node i's frame in the world (the chain of TRS up to the root).
function toWorld(gltf, par, i, p) {
  for (let n = i; n !== undefined; n = par.get(n)) {
    const node = gltf.nodes[n];
    p = quatRotate(node.rotation || [0, 0, 0, 1], p);
    const t = node.translation || [0, 0, 0];
    p = [p[0] + t[0], p[1] + t[1], p[2] + t[2]];
  }
  return p;
}

// World-frame triangle centres (points) and vertices (corners) of every node whose name
// passes `match`.
export function centroids({ gltf, bin }, match) {
  const par = parents(gltf), out = [], corners = [];
  gltf.nodes.forEach((node, i) => {
    if (node.mesh === undefined || !match(node.name)) return;
    const prim = gltf.meshes[node.mesh].primitives[0];
    const read = (a, width) => {
      const acc = gltf.accessors[a], view = gltf.bufferViews[acc.bufferView];
      const Arr = acc.componentType === 5126 ? Float32Array : Uint32Array;
      return { data: new Arr(bin.buffer, bin.byteOffset + (view.byteOffset || 0), acc.count * width), count: acc.count };
    };
    const pos = read(prim.attributes.POSITION, 3).data, idx = read(prim.indices, 1).data;
    for (let v = 0; v < pos.length; v += 3) corners.push(toWorld(gltf, par, i, [pos[v], pos[v + 1], pos[v + 2]]));
    for (let t = 0; t < idx.length; t += 3) {
      const c = [0, 0, 0];
      for (let k = 0; k < 3; ++k) for (let d = 0; d < 3; ++d) c[d] += pos[3 * idx[t + k] + d] / 3;
      out.push(toWorld(gltf, par, i, c));
    }
  });
  return { points: out, corners };
}
