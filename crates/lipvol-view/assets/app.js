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

// Render options the page offers: [hash key, parse, format, sparse]; the defaults come
// from /api/info. A sparse option is left out of the hash while it has its default value
// (a parse that returns null keeps the default). New server-side options go here and into
// request.rs's RenderOptions (look.rs for surfaces, clip and colour).
const OPTIONS = {
  method: ['method', (s) => s, (v) => v],
  step: ['step', Number, String],
  work_image: ['work', (s) => s === '1', (v) => (v ? '1' : '0')],
  background: ['bg', hexToRgb, rgbToHex],
  color: ['fg', hexToRgb, rgbToHex],
  shadows: ['shadows', (s) => s === '1', (v) => (v ? '1' : '0')],
  ao: ['ao', Number, String],
  opacity: ['op', Number, num, true],
  surfaces: ['surf', parseSurfaces, formatSurfaces, true],
  clip_planes: ['clip', (s) => listOf(s, (p) => numbers(p, 4)), (v) => v.map((p) => p.map(num).join(',')).join(';'), true],
  clip_box: ['box', (s) => numbers(s, 6), (v) => (v ? v.map(num).join(',') : ''), true],
  caps: ['caps', (s) => (s === 'above' || s === 'below' ? s : null), (v) => v || '', true],
  color_by: ['cby', (s) => (s === 'value' || s === 'gradient' ? s : null), (v) => v || '', true],
  colormap: ['cmap', (s) => s, (v) => v, true],
  color_range: ['crange', (s) => numbers(s, 2), (v) => (v ? v.map(num).join(',') : ''), true],
  colorbar: ['cbar', (s) => s === '1', (v) => (v ? '1' : '0'), true],
};

// Colours for added surfaces, in turn.
const PALETTE = ['#5fa8d3', '#e07a5f', '#81b29a', '#f2cc8f', '#b388eb', '#f28482', '#84a59d'];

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
let shownVersion = -1; // the view version of the frame on screen, and whether it is full
let shownFull = false;
const latencies = []; // {full, input_ms, request_ms, render_ms, width, height}
window.lipvolView = {
  latencies,
  frames: 0,
  lastHeader: null,
  errors: [],
  // Whether the frame on screen is the full frame of the current view (for tests).
  settled: () => shownFull && shownVersion === version,
};

function hexToRgb(s) {
  const m = /^#?([0-9a-f]{6})$/i.exec(s || '');
  if (!m) return null;
  const n = parseInt(m[1], 16);
  return [(n >> 16) & 255, (n >> 8) & 255, n & 255];
}
function rgbToHex(c) {
  return '#' + c.map((v) => v.toString(16).padStart(2, '0')).join('');
}
// A number as the hash writes it: ten significant digits, no trailing zeros.
function num(v) {
  return String(Number(Number(v).toPrecision(10)));
}
// `n` comma-separated finite numbers, or null.
function numbers(s, n) {
  const v = (s || '').split(',').map((x) => (x.trim() === '' ? NaN : Number(x)));
  return v.length === n && v.every(Number.isFinite) ? v : null;
}
// `;`-separated items, each parsed by `one` (null if any is bad); '' is the empty list.
function listOf(s, one) {
  if (!s) return [];
  const v = s.split(';').map(one);
  return v.every((x) => x !== null) ? v : null;
}
// Added surfaces in the hash: ISO:RRGGBB:OPACITY;... (the CLI's --surface, colour in hex).
function parseSurfaces(s) {
  return listOf(s, (item) => {
    const [iso, color, opacity] = item.split(':');
    const v = { iso: Number(iso), color: hexToRgb(color), opacity: opacity === undefined ? 1 : Number(opacity) };
    return iso !== '' && Number.isFinite(v.iso) && v.color && Number.isFinite(v.opacity) ? v : null;
  });
}
function formatSurfaces(v) {
  return v.map((x) => `${num(x.iso)}:${rgbToHex(x.color).slice(1)}:${num(x.opacity)}`).join(';');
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
  for (const [name, [key, , format, sparse]] of Object.entries(OPTIONS)) {
    const v = format(state.options[name]);
    if (!sparse || v !== format(info.defaults.options[name])) h.set(key, v);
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
    shownVersion = mine.version;
    shownFull = mine.full;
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
  const scale = h.color_scale;
  lg.hidden = !h.work_range && !scale;
  if (h.work_range) {
    $('legend-min').textContent = h.work_range[0];
    $('legend-max').textContent = h.work_range[1];
    $('legend-title').textContent = 'field samples per pixel';
    $('legend-bar').style.background = '';
  } else if (scale) {
    const map = info.colormaps.find((m) => m.name === scale.colormap);
    $('legend-min').textContent = fmtValue(scale.range[0]);
    $('legend-max').textContent = fmtValue(scale.range[1]);
    const what = state.options.color_by || 'value';
    $('legend-title').textContent = `${what === 'gradient' ? 'gradient magnitude' : 'value'} (${scale.colormap})`;
    if (map) $('legend-bar').style.background = `linear-gradient(to right, ${map.stops.map(rgbToHex).join(', ')})`;
  }
}

function fmtValue(v) {
  return Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-2) ? v.toExponential(2) : String(Number(v.toPrecision(4)));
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
  $('opacity').value = String(o.opacity);
  syncSurfaces();
  syncClip();
  $('caps').value = o.caps || '';
  $('color-by').value = o.color_by || '';
  $('colormap').value = o.colormap;
  $('range-lo').value = o.color_range ? num(o.color_range[0]) : '';
  $('range-hi').value = o.color_range ? num(o.color_range[1]) : '';
  $('colorbar').checked = o.colorbar;
  drawHistogram();
}

// ---- surfaces, clip, colour ----------------------------------------------------------------
//
// The lists are rebuilt when an item is added or removed (or a link is opened); otherwise
// only their values are set, so an input being edited keeps its focus.

function item(parts) {
  const li = document.createElement('li');
  li.append(...parts);
  return li;
}

function input(type, attrs, on, handler) {
  const e = document.createElement('input');
  e.type = type;
  Object.assign(e, attrs);
  e.addEventListener(on, () => handler(e));
  return e;
}

function removeButton(label, handler) {
  const b = document.createElement('button');
  b.type = 'button';
  b.className = 'remove';
  b.textContent = '×';
  b.title = label;
  b.setAttribute('aria-label', label);
  b.addEventListener('click', handler);
  return b;
}

function syncSurfaces() {
  const list = $('surfaces');
  const s = state.options.surfaces;
  if (list.children.length !== s.length) {
    list.replaceChildren(
      ...s.map((x, i) =>
        item([
          input('number', { step: String(isoStep()), title: 'iso-value (data units)', className: 'surface-iso' }, 'change', (e) => {
            const v = Number(e.value);
            if (e.value !== '' && Number.isFinite(v)) state.options.surfaces[i].iso = v;
            changed();
          }),
          input('color', { title: 'colour', className: 'surface-color' }, 'input', (e) => {
            state.options.surfaces[i].color = hexToRgb(e.value);
            changed();
          }),
          input('number', { min: '0.01', max: '1', step: '0.05', title: 'opacity (0.01 to 1)', className: 'surface-opacity' }, 'change', (e) => {
            const v = Number(e.value);
            if (e.value !== '' && Number.isFinite(v)) state.options.surfaces[i].opacity = v;
            changed();
          }),
          removeButton(`remove surface ${i + 2}`, () => {
            state.options.surfaces.splice(i, 1);
            changed();
          }),
        ]),
      ),
    );
  }
  s.forEach((x, i) => {
    const [iso, color, opacity] = list.children[i].querySelectorAll('input');
    iso.value = num(x.iso);
    color.value = rgbToHex(x.color);
    opacity.value = num(x.opacity);
  });
  $('add-surface').disabled = s.length + 1 >= info.limits.max_surfaces;
}

function addSurface() {
  const [lo, hi] = info.value_range;
  const used = [state.iso, ...state.options.surfaces.map((x) => x.iso)];
  // Half-way from the highest surface to the top of the range (inner, denser shells of
  // a density), else half-way down from the lowest; rounded to the slider's step.
  const top = Math.max(...used);
  const step = isoStep();
  let iso = top + (hi - top) / 2;
  if (!(hi - top > 2 * step)) iso = Math.min(...used) - (Math.min(...used) - lo) / 2;
  iso = Math.round(iso / step) * step;
  if (used.includes(iso)) iso += step;
  const n = state.options.surfaces.length;
  state.options.surfaces.push({ iso, color: hexToRgb(PALETTE[n % PALETTE.length]), opacity: 0.5 });
  changed();
}

// A plane's axis: 0..2 for +x/+y/+z (keeps coordinate <= position), 3..5 for -x/-y/-z
// (keeps coordinate >= position); -1 for another normal (from a link).
function planeAxis(p) {
  const nz = [0, 1, 2].filter((a) => p[a] !== 0);
  if (nz.length !== 1) return -1;
  return nz[0] + (p[nz[0]] > 0 ? 0 : 3);
}
// The position along the axis that the plane sits at (world units).
function planePosition(p, axis) {
  const a = axis % 3;
  return p[3] / p[a];
}
function planeOf(axis, pos) {
  const n = [0, 0, 0];
  n[axis % 3] = axis < 3 ? 1 : -1;
  return [...n, axis < 3 ? pos : -pos];
}

function syncClip() {
  const list = $('clip-planes');
  const planes = state.options.clip_planes;
  const [blo, bhi] = info.world_bounds;
  if (list.children.length !== planes.length) {
    list.replaceChildren(
      ...planes.map((p, i) => {
        const axis = planeAxis(p);
        const parts = [];
        if (axis < 0) {
          const label = document.createElement('span');
          label.className = 'unit';
          label.textContent = `n = ${p.slice(0, 3).map(num).join(', ')}, keeps n·x ≤`;
          parts.push(
            label,
            input('number', { step: 'any', className: 'plane-pos', title: 'd' }, 'change', (e) => {
              const v = Number(e.value);
              if (e.value !== '' && Number.isFinite(v)) state.options.clip_planes[i][3] = v;
              changed();
            }),
          );
        } else {
          const sel = document.createElement('select');
          sel.className = 'plane-axis';
          sel.title = 'the side kept';
          ['x ≤', 'y ≤', 'z ≤', 'x ≥', 'y ≥', 'z ≥'].forEach((t, k) => sel.append(new Option(t, String(k))));
          sel.addEventListener('change', () => {
            const old = state.options.clip_planes[i];
            const a = Number(sel.value);
            // Keep the position when only the side changes, else the middle of the box.
            const pos = a % 3 === planeAxis(old) % 3 ? planePosition(old, planeAxis(old)) : (blo[a % 3] + bhi[a % 3]) / 2;
            state.options.clip_planes[i] = planeOf(a, pos);
            syncClip();
            changed();
          });
          const setPos = (e) => {
            const v = Number(e.value);
            const p = state.options.clip_planes[i];
            if (e.value !== '' && Number.isFinite(v)) state.options.clip_planes[i] = planeOf(planeAxis(p), v);
            changed();
          };
          parts.push(
            sel,
            input('range', { step: 'any', className: 'plane-slider', title: 'position (world units)' }, 'input', setPos),
            input('number', { step: 'any', className: 'plane-pos', title: 'position (world units)' }, 'change', setPos),
          );
        }
        parts.push(
          removeButton(`remove clip plane ${i + 1}`, () => {
            state.options.clip_planes.splice(i, 1);
            changed();
          }),
        );
        return item(parts);
      }),
    );
  }
  planes.forEach((p, i) => {
    const li = list.children[i];
    const axis = planeAxis(p);
    if (axis < 0) {
      li.querySelector('.plane-pos').value = num(p[3]);
      return;
    }
    const a = axis % 3;
    const pos = planePosition(p, axis);
    li.querySelector('.plane-axis').value = String(axis);
    const slider = li.querySelector('.plane-slider');
    slider.min = String(blo[a]);
    slider.max = String(bhi[a]);
    slider.value = String(pos);
    li.querySelector('.plane-pos').value = num(pos);
  });
  $('add-plane').disabled = planes.length >= info.limits.max_clip_planes;
  const box = state.options.clip_box;
  $('clip-box-on').checked = !!box;
  $('clip-box').hidden = !box;
  if (box) BOX_IDS.forEach((id, k) => ($(id).value = num(box[k])));
}

const BOX_IDS = ['box-x0', 'box-y0', 'box-z0', 'box-x1', 'box-y1', 'box-z1'];

function addPlane() {
  const [blo, bhi] = info.world_bounds;
  // A cut through the middle, keeping the side towards -x: the next axis each time.
  const axis = state.options.clip_planes.length % 3;
  state.options.clip_planes.push(planeOf(axis, (blo[axis] + bhi[axis]) / 2));
  changed();
}

function wireLook() {
  $('opacity').addEventListener('change', () => {
    const v = Number($('opacity').value);
    if ($('opacity').value !== '' && Number.isFinite(v)) state.options.opacity = v;
    changed();
  });
  $('add-surface').addEventListener('click', addSurface);
  $('add-plane').addEventListener('click', addPlane);
  $('clip-box-on').addEventListener('change', () => {
    const [lo, hi] = info.world_bounds;
    state.options.clip_box = $('clip-box-on').checked ? [...lo, ...hi] : null;
    changed();
  });
  BOX_IDS.forEach((id, k) =>
    $(id).addEventListener('change', () => {
      const v = Number($(id).value);
      if ($(id).value !== '' && Number.isFinite(v) && state.options.clip_box) state.options.clip_box[k] = v;
      changed();
    }),
  );
  $('caps').addEventListener('change', () => {
    state.options.caps = $('caps').value || null;
    changed();
  });
  $('color-by').addEventListener('change', () => {
    state.options.color_by = $('color-by').value || null;
    changed();
  });
  const cm = $('colormap');
  for (const m of info.colormaps) cm.append(new Option(m.name, m.name));
  cm.addEventListener('change', () => {
    state.options.colormap = cm.value;
    changed();
  });
  // Both ends or neither (auto: the field's own range).
  for (const id of ['range-lo', 'range-hi']) {
    $(id).addEventListener('change', () => {
      const [a, b] = [$('range-lo').value, $('range-hi').value];
      const r = [Number(a), Number(b)];
      if (a === '' && b === '') state.options.color_range = null;
      else if (a !== '' && b !== '' && r.every(Number.isFinite)) state.options.color_range = r;
      else return;
      changed();
    });
  }
  $('colorbar').addEventListener('change', () => {
    state.options.colorbar = $('colorbar').checked;
    changed();
  });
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
  wireLook();
  wireCamera();
  syncControls();
  connect();
  requestAnimationFrame(tick);
}

main();
