// MotionDB viewer: motion list, skeleton player, query panel. Talks only to
// the server that served it (/api/..., server/http_gateway.h).
// URL parameters (also used by tests/viewer_test.py): ?motion=NAME loads a
// motion, &weights=part:w,... then types those weights, &hit=I opens hit I,
// &generate=tempo:T,seconds:S,then:NAME presses Generate with those
// settings (each optional), &extend=S presses Extend by S seconds,
// &phase=X pauses at X in [0, 1]; #token=T sends T as the bearer token.
// document.body.dataset.state becomes "ready" once all of that is shown.
'use strict';

const params = new URLSearchParams(location.search);
const hashParams = new URLSearchParams(location.hash.slice(1));
let token = hashParams.get('token') || sessionStorage.getItem('motiondb-token') || '';
if (token) sessionStorage.setItem('motiondb-token', token);

const $ = (id) => document.getElementById(id);
const COLORS = { recorded: 0xe8e8e8, reconstructed: 0xff9f40, hit: 0x5ec8ff, generated: 0x7ddc6f };
// The reconstruction is drawn over its recording, whose larger joints
// stay visible around it.
const STYLES = {
  recorded: { color: COLORS.recorded, size: 7, layer: 1 },
  reconstructed: { color: COLORS.reconstructed, size: 4, layer: 2 },
  hit: { color: COLORS.hit, size: 4, layer: 1 },
  generated: { color: COLORS.generated, size: 4, layer: 1 },
};

function reportError(text) {
  const li = document.createElement('li');
  li.textContent = text;
  $('errors').appendChild(li);
}
window.addEventListener('error', (e) => reportError('error: ' + e.message));
window.addEventListener('unhandledrejection', (e) => reportError('rejected: ' + e.reason));
const consoleError = console.error.bind(console);
console.error = (...args) => { reportError(args.join(' ')); consoleError(...args); };

async function api(path, body) {
  const options = { headers: {} };
  if (token) options.headers.Authorization = 'Bearer ' + token;
  if (body !== undefined) {
    options.method = 'POST';
    options.body = JSON.stringify(body);
    options.headers['Content-Type'] = 'application/json';
  }
  const res = await fetch(path, options);
  const json = await res.json();
  if (!res.ok) {
    const err = new Error(json.error ? json.error.code + ': ' + json.error.message : res.status);
    err.status = res.status;
    throw err;
  }
  return json;
}

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

// --- three.js scene --------------------------------------------------------

const canvas = $('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x15171b);
const camera = new THREE.PerspectiveCamera(40, 1, 10, 1e6);
let grid = null;
const view = { target: new THREE.Vector3(), distance: 3000, azimuth: 0, elevation: 0.25, up: 1 };

function placeCamera() {
  const t = view.target, d = view.distance;
  const h = Math.cos(view.elevation) * d, v = Math.sin(view.elevation) * d;
  if (view.up === 2) {
    camera.up.set(0, 0, 1);
    camera.position.set(t.x + h * Math.sin(view.azimuth), t.y - h * Math.cos(view.azimuth), t.z + v);
  } else {
    camera.up.set(0, 1, 0);
    camera.position.set(t.x + h * Math.sin(view.azimuth), t.y + v, t.z + h * Math.cos(view.azimuth));
  }
  camera.lookAt(t);
}

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== w || canvas.height !== h) {
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
  }
}

let dragging = null;
canvas.addEventListener('mousedown', (e) => { dragging = [e.clientX, e.clientY]; });
window.addEventListener('mouseup', () => { dragging = null; });
window.addEventListener('mousemove', (e) => {
  if (!dragging) return;
  view.azimuth -= (e.clientX - dragging[0]) * 0.01;
  view.elevation = Math.max(-1.4, Math.min(1.4, view.elevation + (e.clientY - dragging[1]) * 0.01));
  dragging = [e.clientX, e.clientY];
});
canvas.addEventListener('wheel', (e) => {
  view.distance *= Math.exp(e.deltaY * 0.001);
  e.preventDefault();
}, { passive: false });

// Frames the camera on a take played in place (rootAnchor): its up axis
// is the tallest one of frame 0, its size that frame's extent.
function frameOn(take, extraWidth) {
  const first = takeBounds({ ...take, frames: 1 });
  const ext = first.hi ? [0, 1, 2].map((c) => first.hi[c] - first.lo[c]) : [0, 1000, 0];
  view.up = ext[2] > ext[1] ? 2 : 1;
  const root = rootAnchor(take, take.first_frame, view.up);
  const center = [0, 1, 2].map((c) => (view.up === c ? first.center[c] : first.center[c] - root[c]));
  const size = Math.max(ext[0], ext[1], ext[2], 1);
  view.target.set(center[0] + extraWidth / 2, center[1], center[2]);
  view.distance = 1.8 * (size + extraWidth);
  if (grid) scene.remove(grid);
  grid = new THREE.GridHelper(4 * (size + extraWidth), 20, 0x555555, 0x333333);
  grid.position.copy(view.target);
  if (view.up === 2) {
    grid.rotation.x = Math.PI / 2;
    grid.position.z = first.lo ? first.lo[2] : 0;
  } else {
    grid.position.y = first.lo ? first.lo[1] : 0;
  }
  scene.add(grid);
  return size;
}

// --- playback --------------------------------------------------------------

// `side` is the figure played beside the query: a hit ({kind: 'hit', hit})
// or a generated take ({kind: 'generated', take, label}).
const player = { phase: 0, playing: true, speed: 1, last: null, query: null, side: null };

// Seconds one turn of the phase clock spans: the query's duration, or a
// generated take's when that is longer (the query then loops beside it).
function clockSeconds() {
  const q = player.query, s = player.side;
  const own = q.info.frames / q.info.fps;
  if (!s || s.kind !== 'generated') return own;
  return Math.max(own, s.take.frames / s.take.fps);
}

function showPhase() {
  const q = player.query;
  if (!q) return;
  // Figures play in place (their root held still), side by side. A hit's
  // span follows the query's phase; a generated take plays in real time.
  const s = player.side;
  let frame = player.phase * (q.info.frames - 1);
  let seconds = frame / q.info.fps;
  let sideFrame = null;
  if (s && s.kind === 'generated') {
    seconds = player.phase * clockSeconds();
    frame = Math.floor(seconds * q.info.fps) % q.info.frames;
    sideFrame = s.take.first_frame + Math.min(s.take.frames - 1, Math.round(seconds * s.take.fps));
  } else if (s) {
    sideFrame = s.hit.start + player.phase * Math.max(1, s.hit.end - s.hit.start - 1);
  }
  const anchor = rootAnchor(q.base, frame, view.up);
  for (const d of q.drawings) d.show(frame, anchor);
  if (s) {
    const sideAnchor = rootAnchor(s.base, sideFrame, view.up);
    for (const d of s.drawings) d.show(sideFrame, sideAnchor);
  }
  $('scrub').value = String(Math.round(player.phase * 1000));
  $('clock').textContent = seconds.toFixed(2) + ' s';
}

function tick(now) {
  const q = player.query;
  if (q && player.playing && player.last !== null) {
    const duration = Math.max(0.1, clockSeconds());
    player.phase = (player.phase + ((now - player.last) / 1000) * player.speed / duration) % 1;
  }
  player.last = now;
  showPhase();
  resize();
  placeCamera();
  renderer.render(scene, camera);
  requestAnimationFrame(tick);
}

function setPlaying(playing) {
  player.playing = playing;
  $('play').textContent = playing ? 'Pause' : 'Play';
}
$('play').addEventListener('click', () => setPlaying(!player.playing));
$('scrub').addEventListener('input', () => {
  setPlaying(false);
  player.phase = Number($('scrub').value) / 1000;
});
$('speed').addEventListener('change', () => { player.speed = Number($('speed').value); });
function applyVisibility() {
  const q = player.query;
  if (!q) return;
  if (q.recorded) q.recorded.setVisible($('show-recorded').checked);
  if (q.reconstructed) q.reconstructed.setVisible($('show-reconstructed').checked);
}
$('show-recorded').addEventListener('change', applyVisibility);
$('show-reconstructed').addEventListener('change', applyVisibility);

// Loads a motion's takes: the recording when kept, and the reconstruction.
async function loadTakes(name, wantReconstruction) {
  const path = '/api/motions/' + encodeURIComponent(name);
  const info = await api(path);
  const [recorded, reconstructed] = await Promise.all([
    info.has_source ? api(path + '/recording') : null,
    wantReconstruction || !info.has_source ? api(path + '/frames') : null]);
  return { info, recorded, reconstructed };
}

function clearFigure(figure) {
  if (figure) for (const d of figure.drawings) d.dispose(scene);
}

function updateCaption() {
  const q = player.query, s = player.side;
  let text = '';
  if (q) {
    text = q.info.name + ' (' + q.info.frames + ' frames, ' + q.info.fps + ' Hz): ' +
      '<span class="legend-recorded">recorded</span> / ' +
      '<span class="legend-reconstructed">reconstructed</span>';
  }
  if (s && s.kind === 'hit') {
    text += ' | <span class="legend-hit"></span> frames ' +
      s.hit.start + '-' + s.hit.end + ' (' + s.hit.start_s.toFixed(2) + '-' +
      s.hit.end_s.toFixed(2) + ' s)';
  } else if (s) {
    text += ' | <span class="legend-generated"></span> (' + s.take.frames + ' frames, ' +
      (s.take.frames / s.take.fps).toFixed(2) + ' s)';
  }
  $('now-playing').innerHTML = text;
  const legend = $('now-playing').querySelector('.legend-hit, .legend-generated');
  if (legend) legend.textContent = s.kind === 'hit' ? s.hit.motion : s.label;
}

async function selectMotion(name) {
  document.body.dataset.state = 'loading';
  const takes = await loadTakes(name, true);
  clearFigure(player.query);
  clearFigure(player.side);
  player.side = null;
  // One bone set for every figure of the motion.
  const base = takes.recorded || takes.reconstructed;
  const { bones, source } = motionBones(takes.info, base);
  const figure = { info: takes.info, drawings: [], bones, base };
  for (const kind of ['recorded', 'reconstructed']) {
    if (!takes[kind]) continue;
    figure[kind] = new TakeDrawing(scene, takes[kind],
                                   bonesForTake(bones, base.point_names, takes[kind]), STYLES[kind]);
    figure.drawings.push(figure[kind]);
  }
  document.body.dataset.bones = source;
  player.query = figure;
  player.phase = 0;
  frameOn(base, 0);
  applyVisibility();
  updateCaption();
  for (const li of $('motions').children) li.classList.toggle('selected', li.dataset.name === name);
  document.body.dataset.motion = name;
  await runQuery();
}

// Shows `side` (player.side's shape, with `base` its take and `drawings`)
// beside the query, replacing the one shown before.
function showBeside(side) {
  clearFigure(player.side);
  const size = frameOn(player.query.base, 0);
  const shift = 1.1 * size;
  for (const d of side.drawings) d.offset = [shift, 0, 0];
  player.side = side;
  frameOn(player.query.base, shift);
  updateCaption();
}

// Plays hit `index` beside the query, its matched span in step with it.
async function selectHit(index) {
  const hit = query.hits[index];
  if (!hit || !player.query) return;
  const takes = await loadTakes(hit.motion, false);
  const take = takes.recorded || takes.reconstructed;
  const drawing = new TakeDrawing(scene, take, motionBones(takes.info, take).bones, STYLES.hit);
  showBeside({ kind: 'hit', hit, info: takes.info, drawings: [drawing], base: take });
  [...$('hits').children].forEach((li, i) => li.classList.toggle('selected', i === index));
  document.body.dataset.hit = hit.motion;
}

// Plays a generated or extended take of the query beside it, with the
// query's bones; `label` names it in the caption.
function playGenerated(take, label) {
  const q = player.query;
  const drawing = new TakeDrawing(scene, take, bonesForTake(q.bones, q.base.point_names, take),
                                  STYLES.generated);
  showBeside({ kind: 'generated', take, label, drawings: [drawing], base: take });
  [...$('hits').children].forEach((li) => li.classList.remove('selected'));
  setPlaying(true);
  player.phase = 0;
}

// --- query panel -------------------------------------------------------------

const query = { seq: 0, timer: null, inFlight: 0, hits: [] };

// Weight slider positions: 0 is weight 0, p > 0 is 10^((p - 120) / 40)
// to three digits, so 120 is 1, 200 is 100 and one step is 6 %. The box
// beside a slider takes any number >= 0 (the API's range) and always
// shows the weight the next query sends.
const WEIGHT_STEPS = 200;
const weights = {};

function sliderToWeight(p) {
  return p <= 0 ? 0 : Number(Math.pow(10, (p - 120) / 40).toPrecision(3));
}

function weightToSlider(w) {
  if (w <= 0) return 0;
  return Math.max(1, Math.min(WEIGHT_STEPS, Math.round(120 + 40 * Math.log10(w))));
}

function buildWeightSliders() {
  for (const part of PARTS) {
    weights[part] = 1;
    const row = document.createElement('label');
    row.className = 'weight';
    row.innerHTML = '<span>' + part + '</span><input type="range" min="0" max="' + WEIGHT_STEPS +
      '" step="1" value="120" id="w-' + part + '"><input type="number" min="0" step="any"' +
      ' value="1" id="wv-' + part + '" title="weight of ' + part + ' (any number >= 0)">';
    $('weights').appendChild(row);
    const slider = $('w-' + part), box = $('wv-' + part);
    slider.addEventListener('input', () => {
      weights[part] = sliderToWeight(Number(slider.value));
      box.value = String(weights[part]);
      box.classList.remove('invalid');
      scheduleQuery();
    });
    box.addEventListener('input', () => {
      const w = box.value.trim() === '' ? NaN : Number(box.value);
      const ok = Number.isFinite(w) && w >= 0;
      box.classList.toggle('invalid', !ok);
      if (!ok) return;  // the last valid weight stays in use
      weights[part] = w;
      slider.value = String(weightToSlider(w));
      scheduleQuery();
    });
  }
}

function scheduleQuery() {
  clearTimeout(query.timer);
  query.timer = setTimeout(() => { query.timer = null; runQuery(); }, 120);
}

function currentWeights() {
  return { ...weights };
}

async function runQuery() {
  if (!player.query) return;
  const seq = ++query.seq;
  query.inFlight++;
  try {
    $('query-status').textContent = 'querying...';
    const reply = await api('/api/query',
      { motion: player.query.info.name, k: 10, weights: currentWeights() });
    if (seq !== query.seq) return;  // a newer query is on its way
    query.hits = reply.hits;
    renderHits(reply.hits);
    $('query-status').textContent = reply.hits.length + ' hits';
  } catch (err) {
    if (seq === query.seq) $('query-status').textContent = String(err.message);
  } finally {
    query.inFlight--;
  }
}

function renderHits(hits) {
  const list = $('hits');
  list.textContent = '';
  let maxPart = 0;
  for (const h of hits) for (const p of PARTS) maxPart = Math.max(maxPart, h.part_distances[p] || 0);
  hits.forEach((h, i) => {
    const li = document.createElement('li');
    li.dataset.motion = h.motion;
    li.dataset.segment = h.segment;
    li.dataset.start = h.start;
    li.dataset.end = h.end;
    li.dataset.distance = h.distance;
    const head = document.createElement('div');
    head.className = 'hit-head';
    head.innerHTML = '<span></span><span>' + h.distance.toFixed(2) + '</span>';
    head.firstChild.textContent = (i + 1) + '. ' + h.motion + ' [' + h.start_s.toFixed(1) +
      '-' + h.end_s.toFixed(1) + ' s]';
    const bars = document.createElement('div');
    bars.className = 'bars';
    for (const p of PARTS) {
      const d = h.part_distances[p] || 0;
      const bar = document.createElement('div');
      bar.className = 'bar';
      // Square-root scale: small part distances stay visible beside large ones.
      bar.style.height = (maxPart > 0 ? Math.max(1, 14 * Math.sqrt(d / maxPart)) : 1) + 'px';
      bar.title = p + ': ' + d.toFixed(3);
      bars.appendChild(bar);
    }
    li.append(head, bars);
    li.addEventListener('click', () => selectHit(i).catch((e) => reportError(String(e))));
    list.appendChild(li);
  });
}

// --- motion list -------------------------------------------------------------

let motions = [];

async function loadList() {
  const label = $('label').value;
  const all = [];
  let pageToken = '';
  for (let page = 0; page < 20; ++page) {  // at most 20000 motions in the list
    const q = new URLSearchParams({ label, page_token: pageToken });
    const reply = await api('/api/motions?' + q.toString());
    all.push(...reply.motions);
    pageToken = reply.next_page_token;
    if (!pageToken) break;
  }
  motions = all;
  renderList();
  fillThenChoices(motions.map((m) => m.name));
}

function renderList() {
  const needle = $('search').value.toLowerCase();
  const list = $('motions');
  list.textContent = '';
  const shown = motions.filter((m) => m.name.toLowerCase().includes(needle) ||
                                      m.label.toLowerCase().includes(needle));
  for (const m of shown) {
    const li = document.createElement('li');
    li.dataset.name = m.name;
    li.textContent = m.name;
    if (m.label) {
      const span = document.createElement('span');
      span.className = 'label';
      span.textContent = m.label;
      li.appendChild(span);
    }
    li.classList.toggle('selected', player.query && player.query.info.name === m.name);
    li.addEventListener('click', () => selectMotion(m.name).catch((e) => reportError(String(e))));
    list.appendChild(li);
  }
  $('list-count').textContent = shown.length + ' of ' + motions.length + ' motions';
}

$('search').addEventListener('input', renderList);
let labelTimer = null;
$('label').addEventListener('input', () => {
  clearTimeout(labelTimer);
  labelTimer = setTimeout(() => loadList().catch((e) => reportError(String(e))), 200);
});

// --- start -------------------------------------------------------------------

async function whenQueryIdle() {
  while (query.timer !== null || query.inFlight > 0) await sleep(20);
}

// Applies the URL parameters as a user would: typed weights fire their
// boxes' input events and the buttons' own handlers run, so these paths are
// the interactive ones.
async function applyUrlParameters() {
  const motion = params.get('motion');
  if (!motion) return;
  await selectMotion(motion);
  if (params.get('weights')) {
    for (const pair of params.get('weights').split(',')) {
      const [part, value] = pair.split(':');
      const box = $('wv-' + part);
      if (!box) throw new Error('weights: unknown part ' + part);
      box.value = value;
      box.dispatchEvent(new Event('input'));
    }
    await whenQueryIdle();
  }
  if (params.get('hit') !== null) await selectHit(Number(params.get('hit')));
  if (params.get('generate') !== null) await generateFromUrl(params.get('generate'));
  if (params.get('extend') !== null) await extendFromUrl(params.get('extend'));
  if (params.get('phase') !== null) {
    setPlaying(false);
    player.phase = Number(params.get('phase'));
  }
}

async function main() {
  buildWeightSliders();
  setupGenerate();
  requestAnimationFrame(tick);
  try {
    await loadList();
    await applyUrlParameters();
  } catch (err) {
    reportError(String(err.message || err));
    if (err.status === 401) reportError('this server needs a token: open the page as .../#token=TOKEN');
  }
  // Let a frame render before declaring the state (or half a second pass:
  // a headless browser under load may hold animation frames back).
  await new Promise((resolve) => {
    requestAnimationFrame(() => requestAnimationFrame(resolve));
    setTimeout(resolve, 500);
  });
  document.body.dataset.state = 'ready';
}

main();
