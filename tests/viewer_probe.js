// Test probe of tests/viewer_test.py, not part of the viewer: the test
// serves a copy of the page with this script loaded before the viewer's
// own. It records the query requests and the generated takes the page
// fetches and, while the page is ready, writes into body[data-probe]
// (JSON) what the figures draw, projected to page pixels with the page's
// camera, the rendered pixels around the query's figures (read from the
// canvas itself: the screenshot may stretch it), and the weights shown.
'use strict';

(() => {
  const log = { queries: [], takes: [] };
  const realFetch = window.fetch.bind(window);
  window.fetch = async (path, options) => {
    const url = String(path);
    if (url.startsWith('/api/query') && options && options.body) {
      log.queries.push(JSON.parse(options.body));
    }
    const res = await realFetch(path, options);
    if (/\/(generate|extend)\?/.test(url)) {
      const body = await res.clone().json();
      log.takes.push({ url, status: res.status, frames: body.frames || 0 });
    }
    return res;
  };

  // Page pixel [x, y] of world point (x, y, z) through the page's camera.
  function toPage(x, y, z) {
    const canvas = document.getElementById('view');
    const rect = canvas.getBoundingClientRect();
    const v = new THREE.Vector3(x, y, z).project(camera);
    return [rect.left + (v.x + 1) / 2 * rect.width, rect.top + (1 - v.y) / 2 * rect.height];
  }

  // The same point in the canvas's drawing buffer.
  function toBuffer(x, y, z) {
    const canvas = document.getElementById('view');
    const v = new THREE.Vector3(x, y, z).project(camera);
    return [(v.x + 1) / 2 * canvas.width, (1 - v.y) / 2 * canvas.height];
  }

  // A reader of the last rendered frame: the RGB values of the square of
  // side 2 * r + 1 around buffer pixel (x, y).
  function pixelReader() {
    const gl = document.getElementById('view');
    const copy = document.createElement('canvas');
    copy.width = gl.width;
    copy.height = gl.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(gl, 0, 0);
    const data = ctx.getImageData(0, 0, copy.width, copy.height).data;
    return (x, y, r) => {
      const out = [];
      for (let dy = -r; dy <= r; ++dy) {
        for (let dx = -r; dx <= r; ++dx) {
          const px = Math.round(x) + dx, py = Math.round(y) + dy;
          if (px < 0 || py < 0 || px >= copy.width || py >= copy.height) continue;
          const i = 4 * (py * copy.width + px);
          out.push([data[i], data[i + 1], data[i + 2]]);
        }
      }
      return out;
    };
  }

  // Rendered pixels at five points along each bone of `over` at least 12
  // px long (3 x 3 around each), and around each joint of `under` (7 x 7).
  function pixels(over, under) {
    const read = pixelReader();
    const lines = over.lines.geometry.attributes.position;
    const bones = [];
    over.bones.forEach((_, k) => {
      const a = [lines.getX(2 * k), lines.getY(2 * k), lines.getZ(2 * k)];
      const b = [lines.getX(2 * k + 1), lines.getY(2 * k + 1), lines.getZ(2 * k + 1)];
      if (a.concat(b).every((c) => c === 0)) return;
      const [x0, y0] = toBuffer(...a), [x1, y1] = toBuffer(...b);
      if (Math.hypot(x1 - x0, y1 - y0) < 12) return;
      for (const t of [0.25, 0.375, 0.5, 0.625, 0.75]) {
        bones.push(read(x0 + t * (x1 - x0), y0 + t * (y1 - y0), 1));
      }
    });
    const pts = under.points.geometry.attributes.position;
    const joints = [];
    for (let i = 0; i < pts.count; ++i) {
      if (!Number.isFinite(pts.getX(i))) continue;
      joints.push(read(...toBuffer(pts.getX(i), pts.getY(i), pts.getZ(i)), 3));
    }
    return { bones, joints };
  }

  // A figure: its bones by point name with their drawn end points (null
  // when an end is missing in this frame), and its drawn joints.
  function figure(drawing) {
    const names = drawing.take.point_names;
    const lines = drawing.lines.geometry.attributes.position;
    const end = (k) => [lines.getX(k), lines.getY(k), lines.getZ(k)];
    const bones = drawing.bones.map(([a, b], k) => {
      const from = end(2 * k), to = end(2 * k + 1);
      const missing = from.concat(to).every((c) => c === 0);
      return { a: names[a], b: names[b], from: missing ? null : toPage(...from),
               to: missing ? null : toPage(...to) };
    });
    const pts = drawing.points.geometry.attributes.position;
    const points = [];
    for (let i = 0; i < pts.count; ++i) {
      if (Number.isFinite(pts.getX(i))) points.push(toPage(pts.getX(i), pts.getY(i), pts.getZ(i)));
    }
    return { bones, points, visible: drawing.lines.visible };
  }

  function report() {
    const out = { queries: log.queries, takes: log.takes, weights: {}, figures: {} };
    for (const part of PARTS) {
      const el = document.getElementById('wv-' + part);
      if (el) out.weights[part] = el.tagName === 'INPUT' ? el.value : el.textContent;
    }
    const q = player.query;
    if (q) {
      out.motion = q.info.name;
      out.point_names = q.info.point_names;
      out.point_parents = q.info.point_parents || null;
      for (const kind of ['recorded', 'reconstructed']) {
        if (q[kind]) out.figures[kind] = figure(q[kind]);
      }
      if (q.recorded && q.reconstructed) out.pixels = pixels(q.reconstructed, q.recorded);
    }
    const side = player.side || player.hit;
    if (side) {
      out.side_kind = side.kind || 'hit';
      out.figures.side = figure(side.drawings[0]);
    }
    const rect = document.getElementById('view').getBoundingClientRect();
    out.canvas = [rect.left, rect.top, rect.right, rect.bottom];
    out.viewport = [window.innerWidth, window.innerHeight];
    document.body.dataset.probe = JSON.stringify(out);
  }

  setInterval(() => { if (document.body.dataset.state === 'ready') report(); }, 100);
})();
