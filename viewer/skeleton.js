// Skeleton figures drawn with three.js: one line set per take (recorded,
// reconstructed, hit, generated), its bones from bones.js.
'use strict';

const PARTS = ['head', 'trunk', 'left_arm', 'right_arm', 'left_leg', 'right_leg'];

// Frames as the API sends them: flat x, y, z per point, null = missing.
function framePoint(take, frame, point) {
  const i = (frame * take.point_names.length + point) * 3;
  const p = take.positions;
  if (p[i] === null || p[i + 1] === null || p[i + 2] === null) return null;
  return [p[i], p[i + 1], p[i + 2]];
}

// One take drawn as line segments (bones) and points (joints) of
// `style.color`, `style.size` px points. Figures are drawn without depth
// test, in `style.layer` order (higher on top): a reconstruction within a
// millimetre of its recording must not split into pieces of either colour
// as their depths interleave.
class TakeDrawing {
  constructor(scene, take, bones, style) {
    this.take = take;
    this.bones = bones;
    const color = style.color;
    this.offset = [0, 0, 0];
    const lineGeo = new THREE.BufferGeometry();
    lineGeo.setAttribute('position',
      new THREE.BufferAttribute(new Float32Array(bones.length * 6), 3));
    const flat = { color, depthTest: false, depthWrite: false };
    this.lines = new THREE.LineSegments(lineGeo, new THREE.LineBasicMaterial(flat));
    const pointGeo = new THREE.BufferGeometry();
    pointGeo.setAttribute('position',
      new THREE.BufferAttribute(new Float32Array(take.point_names.length * 3), 3));
    this.points = new THREE.Points(pointGeo,
      new THREE.PointsMaterial({ ...flat, size: style.size || 4, sizeAttenuation: false }));
    this.lines.renderOrder = this.points.renderOrder = style.layer || 1;
    this.lines.frustumCulled = false;
    this.points.frustumCulled = false;
    scene.add(this.lines);
    scene.add(this.points);
  }

  setVisible(visible) { this.lines.visible = visible; this.points.visible = visible; }

  // Shows frame `frame` (clamped to the take) of the take, moved by
  // this.offset minus `anchor` (a point to keep in place, or null).
  show(frame, anchor) {
    const take = this.take;
    const f = Math.max(0, Math.min(take.frames - 1, Math.round(frame) - take.first_frame));
    const a = anchor || [0, 0, 0];
    const o = [0, 1, 2].map((c) => this.offset[c] - a[c]);
    const pts = this.points.geometry.attributes.position;
    const cache = [];
    for (let p = 0; p < take.point_names.length; ++p) {
      const q = framePoint(take, f, p);
      cache.push(q);
      if (q) pts.setXYZ(p, q[0] + o[0], q[1] + o[1], q[2] + o[2]);
      else pts.setXYZ(p, NaN, NaN, NaN);
    }
    pts.needsUpdate = true;
    const lines = this.lines.geometry.attributes.position;
    this.bones.forEach(([a, b], k) => {
      const qa = cache[a], qb = cache[b];
      if (qa && qb) {
        lines.setXYZ(2 * k, qa[0] + o[0], qa[1] + o[1], qa[2] + o[2]);
        lines.setXYZ(2 * k + 1, qb[0] + o[0], qb[1] + o[1], qb[2] + o[2]);
      } else {
        lines.setXYZ(2 * k, 0, 0, 0);
        lines.setXYZ(2 * k + 1, 0, 0, 0);
      }
    });
    lines.needsUpdate = true;
  }

  dispose(scene) {
    scene.remove(this.lines);
    scene.remove(this.points);
    for (const o of [this.lines, this.points]) {
      o.geometry.dispose();
      o.material.dispose();
    }
  }
}

// Centre and size of a take's first frames (x, y, z in mm).
function takeBounds(take) {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const step = Math.max(1, Math.floor(take.frames / 20));
  for (let f = 0; f < take.frames; f += step) {
    for (let p = 0; p < take.point_names.length; ++p) {
      const q = framePoint(take, f, p);
      if (!q) continue;
      for (let c = 0; c < 3; ++c) { lo[c] = Math.min(lo[c], q[c]); hi[c] = Math.max(hi[c], q[c]); }
    }
  }
  if (lo[0] === Infinity) return { center: [0, 0, 0], size: 1000 };
  const center = [0, 1, 2].map((c) => (lo[c] + hi[c]) / 2);
  const size = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1);
  return { center, size, lo, hi };
}

// The horizontal position of a take's root (point 0) at `frame`, with the
// vertical axis `up` zeroed: subtracting it plays the take in place.
function rootAnchor(take, frame, up) {
  const f = Math.max(0, Math.min(take.frames - 1, Math.round(frame) - take.first_frame));
  let q = framePoint(take, f, 0);
  if (!q) q = take.lastAnchor || [0, 0, 0];
  take.lastAnchor = q;
  const a = q.slice();
  a[up] = 0;
  return a;
}
