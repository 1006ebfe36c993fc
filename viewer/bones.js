// One bone set per motion, drawn by every figure of it (recorded,
// reconstructed, generated). Bones are [a, b] index pairs into the
// motion's point_names. In order of preference:
//   1. the rig's hierarchy the server sends (info.point_parents: BVH, ASF/AMC);
//   2. MARKER_CHAINS, a link table for Vicon Plug-in Gait and the CMU/HDM05
//      marker set, when enough of its markers are present; markers it does
//      not name hang from their nearest neighbour;
//   3. a guess: a spanning tree over the motion's best-sampled frame.
'use strict';

// Each chain links its present slots in order, skipping absent ones; a slot
// 'A|B' is the first of A, B present. Names are matched without the subject
// prefix ('Male:LFHD' -> 'LFHD') and without case.
const MARKER_CHAINS = [
  ['LFHD', 'RFHD', 'RBHD', 'LBHD', 'LFHD'],
  ['LBHD', 'C7', 'RBHD'],
  ['LSHO', 'C7', 'RSHO'],
  ['LSHO', 'CLAV', 'RSHO'],
  ['C7', 'CLAV', 'STRN'],
  ['C7', 'T10', 'RBAK|RBAC'],
  ['LASI|LFWT', 'RASI|RFWT', 'RPSI|RBWT|SACR', 'LPSI|LBWT|SACR', 'LASI|LFWT'],
  ['LASI|LFWT', 'STRN', 'RASI|RFWT'],
  ['LPSI|LBWT|SACR', 'T10', 'RPSI|RBWT|SACR'],
  ['LSHO', 'LUPA', 'LELB', 'LFRM|LFRA', 'LWRA|LWRI', 'LFIN'],
  ['LFRM|LFRA', 'LWRB', 'LFIN'],
  ['LWRA', 'LWRB'],
  ['RSHO', 'RUPA', 'RELB', 'RFRM|RFRA', 'RWRA|RWRI', 'RFIN'],
  ['RFRM|RFRA', 'RWRB', 'RFIN'],
  ['RWRA', 'RWRB'],
  ['LASI|LFWT', 'LTHI', 'LKNE', 'LTIB|LSHN', 'LANK', 'LHEE', 'LMT5', 'LTOE'],
  ['LPSI|LBWT', 'LTHI'],
  ['LANK', 'LTOE'],
  ['RASI|RFWT', 'RTHI', 'RKNE', 'RTIB|RSHN', 'RANK', 'RHEE', 'RMT5', 'RTOE'],
  ['RPSI|RBWT', 'RTHI'],
  ['RANK', 'RTOE'],
];
// Fewer table markers than this in a subject and the table is not used.
const MIN_TABLE_MARKERS = 8;

function markerKey(name) {
  const colon = name.lastIndexOf(':');
  return { subject: name.slice(0, colon + 1), base: name.slice(colon + 1).toUpperCase() };
}

// Frames of `take` worth comparing: up to 200, evenly spread.
function sampleFrames(take) {
  const step = Math.max(1, Math.floor(take.frames / 200));
  const frames = [];
  for (let f = 0; f < take.frames; f += step) frames.push(f);
  return frames;
}

// Per point, its position in the best-sampled frame among those where it
// is present (so the positions of points present together come from one
// frame), and that frame; null for a point never present.
function bestSamples(take) {
  const n = take.point_names.length;
  const frames = sampleFrames(take);
  const present = frames.map((f) => {
    let count = 0;
    for (let p = 0; p < n; ++p) if (framePoint(take, f, p)) ++count;
    return count;
  });
  const order = frames.map((f, i) => i).sort((a, b) => present[b] - present[a] || a - b);
  const out = new Array(n).fill(null);
  for (let p = 0; p < n; ++p) {
    for (const i of order) {
      const q = framePoint(take, frames[i], p);
      if (q) { out[p] = { q, frame: frames[i] }; break; }
    }
  }
  return out;
}

function distance(a, b) { return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

// The distance between points i and j in the frame where i was sampled
// (Infinity when j is missing there).
function sampledDistance(take, samples, i, j) {
  if (!samples[i] || !samples[j]) return Infinity;
  const qj = framePoint(take, samples[i].frame, j);
  return qj ? distance(samples[i].q, qj) : Infinity;
}

// Bones from the link table, or null when too few of its markers are there.
function tableBones(names) {
  const bySubject = {};
  names.forEach((name, i) => {
    const k = markerKey(name);
    const subject = (bySubject[k.subject] = bySubject[k.subject] || {});
    if (!(k.base in subject)) subject[k.base] = i;
  });
  const tableNames = new Set(MARKER_CHAINS.flat().flatMap((slot) => slot.split('|')));
  const bones = [];
  for (const subject of Object.values(bySubject)) {
    const known = Object.keys(subject).filter((b) => tableNames.has(b));
    if (known.length < MIN_TABLE_MARKERS) continue;
    for (const chain of MARKER_CHAINS) {
      const points = chain.map((slot) => slot.split('|').find((b) => b in subject))
        .filter((b) => b !== undefined).map((b) => subject[b]);
      for (let k = 1; k < points.length; ++k) {
        if (points[k - 1] !== points[k]) bones.push([points[k - 1], points[k]]);
      }
    }
  }
  return bones.length > 0 ? bones : null;
}

// Adds bones so every point with a sample joins the tree holding the points
// of `connected` (Prim's algorithm on sampled distances; a link between
// two limbs costs three times its length, so limbs join through the trunk).
function spanningBones(take, info, samples, connected, bones) {
  const partOf = {};
  for (const part of Object.keys(info.body_parts || {})) {
    for (const n of info.body_parts[part]) partOf[n] = part;
  }
  const names = take.point_names;
  const cost = (i, j) => {
    const a = partOf[names[i]], b = partOf[names[j]];
    const limbs = a && b && a !== b && a !== 'trunk' && b !== 'trunk';
    return sampledDistance(take, samples, i, j) * (limbs ? 3 : 1);
  };
  const inTree = names.map((_, i) => connected.has(i));
  if (connected.size === 0) {
    const first = samples.findIndex((s) => s);
    if (first < 0) return bones;
    inTree[first] = true;
  }
  for (;;) {
    let best = null;
    for (let i = 0; i < names.length; ++i) {
      if (inTree[i] || !samples[i]) continue;
      for (let j = 0; j < names.length; ++j) {
        if (!inTree[j]) continue;
        const c = cost(i, j);
        if (c < Infinity && (!best || c < best.c)) best = { i, j, c };
      }
    }
    if (!best) return bones;
    inTree[best.i] = true;
    bones.push([best.j, best.i]);
  }
}

// The bone set of a motion: `info` from /api/motions/NAME, `take` its
// recording (or its reconstruction when no recording is kept). Returns
// { bones, source } with source 'rig', 'markers' or 'guess'.
function motionBones(info, take) {
  const names = take.point_names;
  const parents = info.point_parents;
  if (parents && parents.length === names.length) {
    const bones = [];
    parents.forEach((parent, i) => { if (parent >= 0) bones.push([parent, i]); });
    return { bones, source: 'rig' };
  }
  const samples = bestSamples(take);
  const table = tableBones(names);
  if (table) {
    const connected = new Set(table.flat());
    return { bones: spanningBones(take, info, samples, connected, table), source: 'markers' };
  }
  return { bones: spanningBones(take, info, samples, new Set(), []), source: 'guess' };
}

// `bones` (pairs into `names`) for a take whose points may be fewer or in
// another order (a generated sequence keeps the points all its parts share).
function bonesForTake(bones, names, take) {
  const same = take.point_names.length === names.length &&
    take.point_names.every((n, i) => n === names[i]);
  if (same) return bones;
  const index = {};
  take.point_names.forEach((n, i) => { if (!(n in index)) index[n] = i; });
  return bones.filter(([a, b]) => names[a] in index && names[b] in index)
    .map(([a, b]) => [index[names[a]], index[names[b]]]);
}
