// lipvol view: the page. Every frame is rendered by the server (the volume never leaves
// it); this module turns input into frame requests and draws the JPEGs that come back.
//
// Frames: at most one request of ours is in flight. While the user interacts, previews
// come at a reduced size chosen to keep the round trip near 30 fps; 150 ms after the last
// input a full-resolution frame of the same view replaces the preview. A newer request
// may overtake an in-flight full frame (the server cancels it), never a preview.
//
// The view (threshold, camera, method, options) lives in the URL hash.

const SETTLE_MS = 150;
const PREVIEW_BUDGET_MS = 30;

// Render options the page offers: [hash key, default from /api/info, parse, format].
// New server-side options go here and into request.rs's RenderOptions.
const OPTIONS = {
  method: ['method', (s) => s, (v) => v],
  step: ['step', Number, String],
  work_image: ['work', (s) => s === '1', (v) => (v ? '1' : '0')],
  background: ['bg', hexToRgb, rgbToHex],
  color: ['fg', hexToRgb, rgbToHex],
  shadows: ['shadows', (s) => s === '1', (v) => (v ? '1' : '0')],
  ao: ['ao', Number, String],
};

const $ = (id) => document.getElementById(id);
const view = $('view');
const ctx = view.getContext('2d');

let info = null;
let hist = null;
let socket = null;
const state = { iso: 0, camera: null, options: null };

// Frame bookkeeping.
let version = 0; // bumped by every change of the view
let lastInput = 0; // time of the newest change
let inputAt = new Map(); // version -> time of the input that made it
let sent = null; // {seq, version, full, at}
let sentVersion = -1;
let sentFullVersion = -1;
let seq = 0;
let shownSeq = -1;
let previewScale = 0.5;
const latencies = []; // {full, input_ms, request_ms, render_ms, width, height}
window.lipvolView = { latencies, frames: 0, lastHeader: null, errors: [] };

function hexToRgb(s) {
  const m = /^#?([0-9a-f]{6})$/i.exec(s || '');
  if (!m) return null;
  const n = parseInt(m[1], 16);
  return [(n >> 16) & 255, (n >> 8) & 255, n & 255];
}
function rgbToHex(c) {
  return '#' + c.map((v) => v.toString(16).padStart(2, '0')).join('');
}

function defaultCamera() {
  const d = info.defaults;
  return { azimuth: d.azimuth, elevation: d.elevation, zoom: 1, target: null, fov: d.fov, ortho: false };
}

// ---- URL hash -------------------------------------------------------------------------

function readHash() {
  const h = new URLSearchParams(location.hash.slice(1));
  const num = (k, dflt) => {
    const v = Number(h.get(k));
    return h.has(k) && Number.isFinite(v) ? v : dflt;
  };
  state.iso = num('iso', info.defaults.iso);
  const c = defaultCamera();
  c.azimuth = num('az', c.azimuth);
  c.elevation = num('el', c.elevation);
  c.zoom = num('zoom', c.zoom);
  c.fov = num('fov', c.fov);
  c.ortho = h.get('ortho') === '1';
  const t = (h.get('target') || '').split(',').map(Number);
  c.target = t.length === 3 && t.every(Number.isFinite) ? t : null;
  state.camera = c;
  const o = structuredClone(info.defaults.options);
  for (const [name, [key, parse]] of Object.entries(OPTIONS)) {
    if (h.has(key)) {
      const v = parse(h.get(key));
      if (v !== null && !(typeof v === 'number' && !Number.isFinite(v))) o[name] = v;
    }
  }
  if (!info.methods.some((m) => m.name === o.method)) o.method = info.defaults.method;
  state.options = o;
}

function hashOf() {
  const c = state.camera;
  const r = (v, k = 4) => String(Number(v.toFixed(k)));
  const h = new URLSearchParams();
  h.set('iso', r(state.iso, 6));
  h.set('az', r(c.azimuth, 2));
  h.set('el', r(c.elevation, 2));
  h.set('zoom', r(c.zoom, 4));
  if (c.fov !== info.defaults.fov) h.set('fov', r(c.fov, 2));
  if (c.ortho) h.set('ortho', '1');
  if (c.target) h.set('target', c.target.map((v) => r(v, 3)).join(','));
  for (const [name, [key, , format]] of Object.entries(OPTIONS)) {
    h.set(key, format(state.options[name]));
  }
  return '#' + h.toString();
}

let hashTimer = 0;
function saveHash() {
  clearTimeout(hashTimer);
  hashTimer = setTimeout(() => {
    const h = hashOf();
    if (h !== location.hash) history.replaceState(null, '', h);
  }, 300);
}

// ---- requests and frames ----------------------------------------------------------------

function fullSize() {
  const dpr = window.devicePixelRatio || 1;
  const max = info.limits.max_frame_side;
  let w = Math.max(1, Math.round(view.clientWidth * dpr));
  let h = Math.max(1, Math.round(view.clientHeight * dpr));
  const s = Math.min(1, max / Math.max(w, h));
  return [Math.max(1, Math.round(w * s)), Math.max(1, Math.round(h * s))];
}

function request(size, reqSeq) {
  return { seq: reqSeq, iso: state.iso, size, camera: state.camera, options: state.options };
}

function changed() {
  version += 1;
  lastInput = performance.now();
  inputAt.set(version, lastInput);
  if (inputAt.size > 64) inputAt.delete(inputAt.keys().next().value);
  syncControls();
  saveHash();
}

function send(full) {
  const [fw, fh] = fullSize();
  const s = full ? 1 : previewScale;
  const size = [Math.max(1, Math.round(fw * s)), Math.max(1, Math.round(fh * s))];
  seq += 1;
  sent = { seq, version, full, at: performance.now() };
  sentVersion = version;
  if (full) sentFullVersion = version;
  socket.send(JSON.stringify(request(size, seq)));
}

function tick() {
  requestAnimationFrame(tick);
  if (!socket || socket.readyState !== WebSocket.OPEN) return;
  if (sent && !sent.full) return; // a preview is on its way: never preempt it
  const idle = performance.now() - lastInput >= SETTLE_MS;
  if (!idle) {
    if (sentVersion !== version) send(false);
  } else if (sentFullVersion !== version && (!sent || sent.version !== version)) {
    send(true);
  }
}

async function onFrame(buf) {
  const dv = new DataView(buf);
  const n = dv.getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const jpeg = new Blob([new Uint8Array(buf, 4 + n)], { type: 'image/jpeg' });
  const mine = sent && sent.seq === header.seq ? sent : null;
  if (mine) sent = null;
  if (header.seq < shownSeq) return;
  const bmp = await createImageBitmap(jpeg);
  if (header.seq < shownSeq) return;
  shownSeq = header.seq;
  const [fw, fh] = fullSize();
  if (view.width !== fw || view.height !== fh) {
    view.width = fw;
    view.height = fh;
  }
  ctx.imageSmoothingEnabled = true;
  ctx.imageSmoothingQuality = 'high';
  ctx.drawImage(bmp, 0, 0, view.width, view.height);
  bmp.close();
  const shown = performance.now();
  window.lipvolView.frames += 1;
  window.lipvolView.lastHeader = header;
  if (mine) {
    const roundTrip = shown - mine.at;
    if (!mine.full) adaptPreview(roundTrip);
    const input = inputAt.get(mine.version);
    latencies.push({
      full: mine.full,
      input_ms: input !== undefined ? shown - input : null,
      request_ms: roundTrip,
      render_ms: header.render_ms,
      width: header.width,
      height: header.height,
    });
    if (latencies.length > 2000) latencies.shift();
    showStats(header, roundTrip, mine.full);
  }
  showLegend(header);
}

// Keep previews near the frame budget: the cost grows with the pixel count, so the linear
// scale follows the square root of the time ratio (damped, bounded).
function adaptPreview(ms) {
  const ratio = Math.sqrt(PREVIEW_BUDGET_MS / Math.max(ms, 1));
  previewScale = Math.min(1, Math.max(0.12, previewScale * Math.min(1.25, Math.max(0.6, ratio))));
}

function onMessage(ev) {
  if (typeof ev.data !== 'string') {
    onFrame(ev.data);
    return;
  }
  const m = JSON.parse(ev.data);
  if (sent && m.seq === sent.seq) sent = null;
  if (m.error) {
    window.lipvolView.errors.push(m.error);
    toast(m.error);
  }
}

function connect() {
  const url = new URL('ws', location.href);
  url.protocol = location.protocol === 'https:' ? 'wss:' : 'ws:';
  url.hash = '';
  socket = new WebSocket(url);
  socket.binaryType = 'arraybuffer';
  socket.onmessage = onMessage;
  socket.onopen = () => {
    sent = null;
    sentVersion = -1;
    sentFullVersion = -1;
    changed();
  };
  socket.onclose = () => {
    toast('Disconnected from the lipvol server (it was stopped?). Reload when it runs again.', true);
  };
}

// ---- panel --------------------------------------------------------------------------------

let toastTimer = 0;
function toast(text, sticky = false) {
  const t = $('toast');
  t.textContent = text;
  t.hidden = false;
  clearTimeout(toastTimer);
  if (!sticky) toastTimer = setTimeout(() => (t.hidden = true), 5000);
}

function fmt(v, digits = 1) {
  return Number.isFinite(v) ? v.toFixed(digits) : '–';
}

function showStats(h, roundTrip, full) {
  $('st-frame').textContent = `${fmt(roundTrip)} ms`;
  $('st-render').textContent = `${fmt(h.render_ms)} ms` + (h.prepare_ms > 0.5 ? ` + ${fmt(h.prepare_ms)} prep` : '');
  $('st-samples').textContent = `${fmt(h.stats.samples_per_ray_hit)} hit · ${fmt(h.stats.samples_per_ray_miss)} miss`;
  $('st-size').textContent = `${h.width} × ${h.height}${full ? '' : ' preview'}`;
}

function showLegend(h) {
  const lg = $('legend');
  lg.hidden = !h.work_range;
  if (h.work_range) {
    $('legend-min').textContent = h.work_range[0];
    $('legend-max').textContent = h.work_range[1];
  }
}

function isoStep() {
  const [lo, hi] = info.value_range;
  const integer = !['float32', 'float64'].includes(info.dtype);
  return integer && hi - lo <= 2000 ? 1 : (hi - lo) / 1000 || 1;
}

function syncControls() {
  const o = state.options;
  $('iso').value = String(Number(state.iso.toFixed(6)));
  $('iso-slider').value = String(state.iso);
  $('method').value = o.method;
  $('step').value = String(o.step);
  $('step-row').hidden = !['march', 'macrocell'].includes(o.method);
  $('work').checked = o.work_image;
  $('shadows').checked = o.shadows;
  $('ao').value = String(o.ao);
  $('color').value = rgbToHex(o.color);
  $('background').value = rgbToHex(o.background);
  $('ortho').checked = state.camera.ortho;
  document.body.style.background = rgbToHex(o.background);
  drawHistogram();
}

function setIso(v) {
  const [lo, hi] = info.value_range;
  if (!Number.isFinite(v)) return;
  state.iso = Math.min(hi, Math.max(lo, v));
  changed();
}

function drawHistogram() {
  const c = $('hist');
  const dpr = window.devicePixelRatio || 1;
  const w = Math.round(c.clientWidth * dpr);
  const h = Math.round(c.clientHeight * dpr);
  if (!hist || w === 0 || h === 0) return;
  if (c.width !== w || c.height !== h) {
    c.width = w;
    c.height = h;
  }
  const g = c.getContext('2d');
  g.clearRect(0, 0, w, h);
  const logs = hist.counts.map((n) => Math.log1p(n));
  const top = Math.max(...logs) || 1;
  const bw = w / logs.length;
  g.fillStyle = 'rgba(160, 175, 190, 0.55)';
  logs.forEach((v, i) => {
    const bh = (v / top) * (h - 4);
    g.fillRect(i * bw, h - bh, Math.max(1, bw - 0.5), bh);
  });
  const span = hist.hi - hist.lo || 1;
  const x = ((state.iso - hist.lo) / span) * w;
  g.fillStyle = 'rgba(227, 184, 104, 0.18)';
  g.fillRect(x, 0, w - x, h);
  g.fillStyle = '#e3b868';
  g.fillRect(Math.round(x) - dpr, 0, 2 * dpr, h);
}

function wirePanel() {
  const [lo, hi] = info.value_range;
  const step = isoStep();
  $('name').textContent = info.name;
  $('meta').textContent = `${info.dims.join(' × ')} ${info.dtype} · spacing ${info.spacing.join(', ')}`;
  $('range').textContent = `${lo} – ${hi}`;
  document.title = `lipvol view · ${info.name}`;
  const slider = $('iso-slider');
  Object.assign(slider, { min: lo, max: hi, step: 'any' });
  slider.addEventListener('input', () => setIso(Number(slider.value)));
  slider.addEventListener('keydown', (e) => {
    if (e.key === 'ArrowLeft' || e.key === 'ArrowRight' || e.key === 'ArrowUp' || e.key === 'ArrowDown') {
      e.preventDefault();
      const dir = e.key === 'ArrowLeft' || e.key === 'ArrowDown' ? -1 : 1;
      setIso(state.iso + dir * step * (e.shiftKey ? 10 : 1));
    }
  });
  const iso = $('iso');
  iso.step = String(step);
  iso.min = String(lo);
  iso.max = String(hi);
  iso.addEventListener('change', () => setIso(Number(iso.value)));
  const hc = $('hist');
  const fromHist = (e) => {
    const r = hc.getBoundingClientRect();
    setIso(lo + ((e.clientX - r.left) / r.width) * (hi - lo));
  };
  hc.addEventListener('pointerdown', (e) => {
    hc.setPointerCapture(e.pointerId);
    fromHist(e);
  });
  hc.addEventListener('pointermove', (e) => {
    if (hc.hasPointerCapture(e.pointerId)) fromHist(e);
  });
  const method = $('method');
  for (const m of info.methods) {
    const opt = document.createElement('option');
    opt.value = m.name;
    opt.textContent = m.name + (m.name === info.defaults.method ? ' (default)' : '') + (m.exact ? '' : ' — inexact');
    method.append(opt);
  }
  method.addEventListener('change', () => {
    state.options.method = method.value;
    changed();
  });
  $('step').addEventListener('change', () => {
    const v = Number($('step').value);
    if (Number.isFinite(v) && v > 0) state.options.step = v;
    changed();
  });
  $('work').addEventListener('change', () => {
    state.options.work_image = $('work').checked;
    changed();
  });
  $('shadows').addEventListener('change', () => {
    state.options.shadows = $('shadows').checked;
    changed();
  });
  $('ao').addEventListener('change', () => {
    const v = Math.round(Number($('ao').value));
    if (Number.isFinite(v) && v >= 0 && v <= 64) state.options.ao = v;
    changed();
  });
  for (const id of ['color', 'background']) {
    $(id).addEventListener('input', () => {
      state.options[id] = hexToRgb($(id).value);
      changed();
    });
  }
  $('ortho').addEventListener('change', () => {
    state.camera.ortho = $('ortho').checked;
    changed();
  });
  $('reset').addEventListener('click', resetView);
  $('shot').addEventListener('click', screenshot);
  $('link').addEventListener('click', async () => {
    history.replaceState(null, '', hashOf());
    try {
      await navigator.clipboard.writeText(location.href);
      toast('Link copied: it reproduces this view (it contains the access token).');
    } catch {
      toast('Copy the address bar: it reproduces this view.');
    }
  });
}

function resetView() {
  state.camera = defaultCamera();
  changed();
}

function screenshot() {
  const q = JSON.stringify(request(fullSize(), 0));
  const a = document.createElement('a');
  a.href = 'api/screenshot?q=' + encodeURIComponent(q);
  a.download = '';
  document.body.append(a);
  a.click();
  a.remove();
}

// ---- camera input -------------------------------------------------------------------------

// The camera frame of an orbit at (azimuth, elevation), as the core builds it.
function cameraAxes(c) {
  const az = (c.azimuth * Math.PI) / 180;
  const el = (c.elevation * Math.PI) / 180;
  const dir = [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)];
  const fwd = dir.map((v) => -v);
  const up0 = Math.abs(Math.cos(el)) < 1e-9 ? [0, 1, 0] : [0, 0, 1];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  let right = cross(fwd, up0);
  const n = Math.hypot(...right);
  right = right.map((v) => v / n);
  return { right, up: cross(right, fwd) };
}

function pan(dx, dy) {
  const c = state.camera;
  const height = c.ortho
    ? c.zoom * info.framing_height
    : 2 * c.zoom * info.default_distance * Math.tan((c.fov * Math.PI) / 360);
  const perPixel = height / Math.max(1, view.clientHeight);
  const { right, up } = cameraAxes(c);
  const t = c.target ? [...c.target] : [...info.centre];
  for (let a = 0; a < 3; a++) t[a] += (-dx * right[a] + dy * up[a]) * perPixel;
  c.target = t;
  changed();
}

function zoomBy(f) {
  const [lo, hi] = info.limits.zoom;
  const c = state.camera;
  c.zoom = Math.min(hi, Math.max(lo, c.zoom * f));
  changed();
}

function wireCamera() {
  const pointers = new Map();
  let pinch = 0;
  view.addEventListener('contextmenu', (e) => e.preventDefault());
  view.addEventListener('pointerdown', (e) => {
    view.setPointerCapture(e.pointerId);
    view.focus();
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 });
    view.classList.add('dragging');
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      pinch = Math.hypot(a.x - b.x, a.y - b.y);
    }
  });
  view.addEventListener('pointermove', (e) => {
    const p = pointers.get(e.pointerId);
    if (!p) return;
    const dx = e.clientX - p.x;
    const dy = e.clientY - p.y;
    p.x = e.clientX;
    p.y = e.clientY;
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      const d = Math.hypot(a.x - b.x, a.y - b.y);
      if (pinch > 0 && d > 0) zoomBy(pinch / d);
      pinch = d;
      return;
    }
    if (p.pan || e.shiftKey) {
      pan(dx, dy);
    } else {
      const c = state.camera;
      c.azimuth = ((((c.azimuth - dx * 0.4) % 360) + 540) % 360) - 180;
      c.elevation = Math.min(89.5, Math.max(-89.5, c.elevation + dy * 0.4));
      changed();
    }
  });
  const up = (e) => {
    pointers.delete(e.pointerId);
    if (pointers.size === 0) view.classList.remove('dragging');
    pinch = 0;
  };
  view.addEventListener('pointerup', up);
  view.addEventListener('pointercancel', up);
  view.addEventListener('wheel', (e) => {
    e.preventDefault();
    const px = e.deltaMode === 1 ? e.deltaY * 16 : e.deltaY;
    zoomBy(Math.exp(px * 0.0015));
  }, { passive: false });
  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
    if (e.key === 'ArrowLeft' || e.key === 'ArrowRight') {
      e.preventDefault();
      const dir = e.key === 'ArrowLeft' ? -1 : 1;
      setIso(state.iso + dir * isoStep() * (e.shiftKey ? 10 : 1));
    } else if (e.key === 'r' || e.key === 'R') {
      resetView();
    } else if (e.key === 's' || e.key === 'S') {
      screenshot();
    }
  });
  window.addEventListener('resize', () => {
    drawHistogram();
    changed();
  });
  window.addEventListener('hashchange', () => {
    if (location.hash === hashOf()) return;
    readHash();
    changed();
  });
}

async function main() {
  const get = async (path) => {
    const r = await fetch(path);
    if (!r.ok) throw new Error(`${path}: ${r.status} ${await r.text()}`);
    return r.json();
  };
  try {
    [info, hist] = await Promise.all([get('api/info'), get('api/histogram')]);
  } catch (e) {
    toast(`Cannot reach the lipvol server: ${e.message}`, true);
    return;
  }
  Object.assign(window.lipvolView, { info, state });
  readHash();
  wirePanel();
  wireCamera();
  syncControls();
  connect();
  requestAnimationFrame(tick);
}

main();
