// pathreel's replay: every run in 3D, on the map and in the plots, from one slider.
// Plain JavaScript and WebGL2, no library: the scene is the page's embedded glTF binary (the
// file `pathreel export --gltf` writes), each run's figures are Float32 arrays on its time base.
'use strict';
(function () {
  const data = JSON.parse(document.getElementById('replay-data').textContent);

  // ---- Data ----------------------------------------------------------------------------------
  function bytesOf(b64) {
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  function floatsOf(b64) {
    const b = bytesOf(b64);
    return new Float32Array(b.buffer, b.byteOffset, b.byteLength / 4);
  }
  const keys = data.keys;
  const fps = data.fps;
  const duration = data.duration_s;
  const runs = data.runs.map((r, i) => {
    const run = Object.assign({}, r, { index: i });
    for (const k of ['x', 'y', 'yaw', 'distance', 'heading', 'speed', 'contact', 'localisation']) {
      if (r[k] !== undefined) run[k] = floatsOf(r[k]);
    }
    run.rgb = [1, 3, 5].map((o) => parseInt(r.colour.substr(o, 2), 16) / 255);
    return run;
  });

  // The key before `t` and how far towards the next one `t` is.
  function keyAt(t) {
    const f = Math.min(Math.max(t * fps, 0), keys - 1);
    const k = Math.min(Math.floor(f), keys - 1);
    return [k, Math.min(k + 1, keys - 1), f - k];
  }
  function valueAt(array, t) {
    const [a, b, f] = keyAt(t);
    return array[a] + (array[b] - array[a]) * f;
  }
  function yawAt(run, t) {
    const [a, b, f] = keyAt(t);
    let d = run.yaw[b] - run.yaw[a];
    d = Math.atan2(Math.sin(d), Math.cos(d));
    const y = run.yaw[a] + d * f;
    return Math.atan2(Math.sin(y), Math.cos(y));
  }
  // Each run's end time: the slider's time stops there for it.
  function runTime(run, t) { return Math.min(t, run.end_s); }

  // ---- State and the URL's hash ------------------------------------------------------------
  const state = {
    t: 0, playing: false, speed: 5, loop: false,
    visible: runs.map(() => true),
    view: 'orbit', follow: 0,
    cam: { yaw: -2.2, pitch: 0.75, dist: 0, target: [0, 0, 0] },
  };
  // The map's whole rectangle (where its image lies), and the part the views frame.
  const [bx0, by0, bx1, by1] = data.map.bounds;
  const [mx0, my0, mx1, my1] = data.map.region || data.map.bounds;
  state.cam.target = [(mx0 + mx1) / 2, (my0 + my1) / 2, 0];
  state.cam.dist = Math.max(mx1 - mx0, my1 - my0) * 1.1;

  function readHash() {
    const params = new URLSearchParams(location.hash.replace(/^#/, ''));
    if (params.has('t')) state.t = clampTime(parseFloat(params.get('t')) || 0);
    if (params.has('runs')) {
      const shown = params.get('runs').split(',').filter((s) => s !== '');
      state.visible = runs.map((r, i) => shown.includes(String(i)) || shown.includes(r.label));
    }
    const view = params.get('view');
    if (view === 'top' || view === 'orbit') state.view = view;
    if (view === 'follow') { state.view = 'follow'; }
    if (params.has('follow')) {
      const f = params.get('follow');
      const i = runs.findIndex((r, j) => r.label === f || String(j) === f);
      if (i >= 0) { state.follow = i; state.view = 'follow'; }
    }
    if (params.has('cam')) {
      const c = params.get('cam').split(',').map(parseFloat);
      if (c.length === 6 && c.every(Number.isFinite)) {
        state.cam = { yaw: c[0], pitch: c[1], dist: c[2], target: [c[3], c[4], c[5]] };
      }
    }
  }
  let hashTimer = 0;
  function writeHash() {
    clearTimeout(hashTimer);
    hashTimer = setTimeout(() => {
      const parts = ['t=' + state.t.toFixed(2)];
      if (!state.visible.every((v) => v)) {
        parts.push('runs=' + runs.filter((r, i) => state.visible[i]).map((r) => r.index).join(','));
      }
      if (state.view === 'follow') parts.push('follow=' + state.follow);
      else if (state.view === 'top') parts.push('view=top');
      const c = state.cam;
      parts.push('cam=' + [c.yaw, c.pitch, c.dist, ...c.target].map((v) => +v.toFixed(3)).join(','));
      // A page inlined in another (an iframe's srcdoc, as the self-contained report has it)
      // has no URL of its own to keep the state in.
      if (location.protocol === 'about:') return;
      try {
        history.replaceState(null, '', '#' + parts.join('&'));
      } catch (e) {
        // A browser that refuses (some file:// settings): the state stays the page's own.
      }
    }, 150);
  }
  function clampTime(t) { return Math.min(Math.max(t, 0), duration); }

  // ---- Controls --------------------------------------------------------------------------------
  const slider = document.getElementById('time');
  const clock = document.getElementById('clock');
  const playButton = document.getElementById('play');
  slider.max = duration;
  slider.step = 1 / fps;
  function seek(t) {
    state.t = clampTime(t);
    syncVideo(true);
    changed();
  }
  slider.addEventListener('input', () => { seek(parseFloat(slider.value)); });
  playButton.addEventListener('click', () => setPlaying(!state.playing));
  document.getElementById('step-back').addEventListener('click', () => step(-1));
  document.getElementById('step-forward').addEventListener('click', () => step(1));
  const speedSelect = document.getElementById('speed');
  speedSelect.addEventListener('change', () => { state.speed = parseFloat(speedSelect.value); syncVideo(true); });
  const loopBox = document.getElementById('loop');
  loopBox.addEventListener('change', () => { state.loop = loopBox.checked; });
  function step(n) { setPlaying(false); seek(Math.round(state.t * fps + n) / fps); }
  function setPlaying(on) {
    if (on && state.t >= duration) state.t = 0;
    state.playing = on;
    playButton.textContent = on ? 'Pause' : 'Play';
    syncVideo(true);
  }
  document.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' && e.target.type !== 'range') return;
    if (e.target.tagName === 'SELECT') return;
    if (e.key === ' ') { e.preventDefault(); setPlaying(!state.playing); }
    else if (e.key === 'ArrowLeft') { e.preventDefault(); step(e.shiftKey ? -10 : -1); }
    else if (e.key === 'ArrowRight') { e.preventDefault(); step(e.shiftKey ? 10 : 1); }
  });
  window.addEventListener('hashchange', () => { readHash(); applyState(); syncVideo(true); changed(); });

  // ---- The readout: one row per run, its toggle and solo -------------------------------------
  const tbody = document.querySelector('#readout tbody');
  const rows = runs.map((run, i) => {
    const tr = document.createElement('tr');
    tr.dataset.run = run.label;
    tr.innerHTML = '<td><input type="checkbox" checked></td><td></td><td><button type="button">solo</button></td>' +
      '<td class="t"></td><td class="xy"></td><td class="d"></td><td class="v"></td><td class="c"></td><td class="m"></td>';
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = run.colour;
    tr.cells[1].append(swatch, document.createTextNode(run.label));
    tr.cells[1].title = run.robot + ', ' + run.mode + ', ' + run.follower + (run.sensing ? ', ' + run.sensing : '');
    const box = tr.cells[0].firstChild;
    box.addEventListener('change', () => { state.visible[i] = box.checked; changed(); });
    tr.cells[2].firstChild.addEventListener('click', () => {
      const solo = state.visible.every((v, j) => v === (j === i));
      state.visible = runs.map((r, j) => solo || j === i);
      changed();
    });
    tbody.append(tr);
    return tr;
  });
  const follow = document.getElementById('follow');
  runs.forEach((run) => follow.append(new Option(run.label, String(run.index))));
  follow.addEventListener('change', () => { state.follow = +follow.value; setView('follow'); });
  document.querySelectorAll('.viewbar button').forEach((b) => {
    b.addEventListener('click', () => setView(b.dataset.view));
  });
  function setView(view) { state.view = view; applyState(); changed(); }
  function applyState() {
    document.querySelectorAll('.viewbar button').forEach((b) => b.classList.toggle('on', b.dataset.view === state.view));
    follow.value = String(state.follow);
    rows.forEach((tr, i) => { tr.cells[0].firstChild.checked = state.visible[i]; });
  }
  function updateReadout() {
    runs.forEach((run, i) => {
      const tr = rows[i];
      const t = runTime(run, state.t);
      const x = valueAt(run.x, t), y = valueAt(run.y, t), yaw = yawAt(run, t);
      tr.dataset.t = t.toFixed(3);
      tr.dataset.x = x.toFixed(4);
      tr.dataset.y = y.toFixed(4);
      tr.dataset.yaw = yaw.toFixed(4);
      tr.classList.toggle('hidden-run', !state.visible[i]);
      tr.cells[3].textContent = t.toFixed(2);
      tr.cells[4].textContent = x.toFixed(2) + ', ' + y.toFixed(2);
      tr.cells[5].textContent = valueAt(run.distance, t).toFixed(3);
      tr.cells[6].textContent = valueAt(run.speed, t).toFixed(2);
      tr.cells[7].textContent = valueAt(run.contact, t).toFixed(2);
      const more = [];
      const recoveries = run.recoveries.filter((r) => r[0] <= t);
      if (run.recoveries.length) more.push(recoveries.length + ' recoveries' + (recoveries.length ? ' (last ' + recoveries[recoveries.length - 1][1] + ')' : ''));
      if (run.localisation) more.push('localisation error ' + valueAt(run.localisation, t).toFixed(3) + ' m');
      if (t >= run.end_s) more.push(run.reached ? 'reached' : 'stopped');
      tr.cells[8].textContent = more.join('; ');
    });
  }

  // ---- The map ---------------------------------------------------------------------------------
  const mapCanvas = document.getElementById('map');
  const mapImage = new Image();
  mapImage.src = 'data:image/png;base64,' + data.map.png;
  mapImage.onload = () => changed();
  // The map's pixels from metres: fitted into the canvas, north up.
  function mapTransform() {
    const w = mapCanvas.width, h = mapCanvas.height;
    const margin = 8 * (window.devicePixelRatio || 1);
    const s = Math.min((w - 2 * margin) / (mx1 - mx0), (h - 2 * margin) / (my1 - my0));
    const ox = (w - s * (mx1 - mx0)) / 2, oy = (h - s * (my1 - my0)) / 2;
    return { s, toPx: (x, y) => [ox + (x - mx0) * s, h - oy - (y - my0) * s], toM: (px, py) => [mx0 + (px - ox) / s, my0 + (h - oy - py) / s] };
  }
  function drawMap() {
    fit(mapCanvas);
    const ctx = mapCanvas.getContext('2d');
    const { s, toPx } = mapTransform();
    const dpr = window.devicePixelRatio || 1;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, mapCanvas.width, mapCanvas.height);
    if (mapImage.complete && mapImage.naturalWidth) {
      const [ax, ay] = toPx(bx0, by1);
      ctx.imageSmoothingEnabled = false;
      ctx.save();
      const [rx, ry] = toPx(mx0, my1);
      ctx.beginPath(); ctx.rect(rx, ry, (mx1 - mx0) * s, (my1 - my0) * s); ctx.clip();
      ctx.drawImage(mapImage, ax, ay, (bx1 - bx0) * s, (by1 - by0) * s);
      ctx.restore();
    }
    const line = (points, colour, width) => {
      ctx.beginPath();
      points.forEach(([x, y], i) => { const [px, py] = toPx(x, y); if (i) ctx.lineTo(px, py); else ctx.moveTo(px, py); });
      ctx.strokeStyle = colour; ctx.lineWidth = width * dpr; ctx.lineJoin = 'round'; ctx.lineCap = 'round';
      ctx.stroke();
    };
    const drawnPaths = new Set();
    runs.forEach((run) => {
      const key = JSON.stringify(run.path);
      if (!drawnPaths.has(key)) { drawnPaths.add(key); line(run.path, '#6a8caf', 2); }
    });
    const mark = ([x, y], colour, r) => {
      const [px, py] = toPx(x, y);
      ctx.fillStyle = colour; ctx.fillRect(px - r * dpr, py - r * dpr, 2 * r * dpr, 2 * r * dpr);
    };
    if (data.map.start) mark(data.map.start, '#3a3', 4);
    mark(data.map.goal, '#d33', 5);
    const trace = (run, upTo) => {
      ctx.beginPath();
      const last = Math.min(upTo, keys - 1);
      for (let k = 0; k <= last; k++) {
        const [px, py] = toPx(run.x[k], run.y[k]);
        if (k) ctx.lineTo(px, py); else ctx.moveTo(px, py);
      }
      return last;
    };
    runs.forEach((run, i) => {
      if (!state.visible[i]) return;
      ctx.globalAlpha = 0.25; trace(run, keys - 1); ctx.strokeStyle = run.colour; ctx.lineWidth = 2 * dpr; ctx.stroke();
      ctx.globalAlpha = 1;
      const t = runTime(run, state.t);
      trace(run, Math.floor(t * fps));
      const [px, py] = toPx(valueAt(run.x, t), valueAt(run.y, t));
      ctx.lineTo(px, py);
      ctx.strokeStyle = run.colour; ctx.lineWidth = 3 * dpr; ctx.stroke();
    });
    runs.forEach((run, i) => {
      if (!state.visible[i]) return;
      const t = runTime(run, state.t);
      const [px, py] = toPx(valueAt(run.x, t), valueAt(run.y, t));
      const yaw = yawAt(run, t);
      const r = 6 * dpr;
      ctx.beginPath(); ctx.arc(px, py, r, 0, 2 * Math.PI);
      ctx.fillStyle = run.colour; ctx.fill();
      ctx.lineWidth = 1.5 * dpr; ctx.strokeStyle = '#fff'; ctx.stroke();
      ctx.beginPath(); ctx.moveTo(px, py); ctx.lineTo(px + Math.cos(yaw) * r * 1.8, py - Math.sin(yaw) * r * 1.8);
      ctx.strokeStyle = '#222'; ctx.lineWidth = 2 * dpr; ctx.stroke();
    });
    mapCanvas.dataset.transform = JSON.stringify(mapTransformNumbers());
  }
  // For scripts: metres → CSS pixels of the map canvas, as [scale, x offset, y offset, height].
  function mapTransformNumbers() {
    const dpr = window.devicePixelRatio || 1;
    const { toPx } = mapTransform();
    const [ax, ay] = toPx(mx0, my0), [bx, by] = toPx(mx1, my1);
    return { x0: mx0, y0: my0, x1: mx1, y1: my1, px0: ax / dpr, py0: ay / dpr, px1: bx / dpr, py1: by / dpr };
  }
  mapCanvas.addEventListener('click', (e) => {
    const dpr = window.devicePixelRatio || 1;
    const rect = mapCanvas.getBoundingClientRect();
    const [x, y] = mapTransform().toM((e.clientX - rect.left) * dpr, (e.clientY - rect.top) * dpr);
    let best = null;
    runs.forEach((run, i) => {
      if (!state.visible[i]) return;
      for (let k = 0; k < keys; k++) {
        const d = Math.hypot(run.x[k] - x, run.y[k] - y);
        if (!best || d < best.d) best = { d, k };
      }
    });
    if (best) { setPlaying(false); seek(best.k / fps); }
  });

  // ---- The plots --------------------------------------------------------------------------------
  const plotKinds = [
    { key: 'distance', title: 'Distance to the path (m)', digits: 3 },
    { key: 'heading', title: 'Heading error against the path (°)', digits: 1 },
    { key: 'speed', title: 'Speed (m/s)', digits: 2 },
  ];
  if (runs.some((r) => r.localisation)) plotKinds.push({ key: 'localisation', title: 'Localisation error (m)', digits: 3 });
  const plots = plotKinds.map((kind) => {
    const canvas = document.createElement('canvas');
    canvas.dataset.plot = kind.key;
    canvas.setAttribute('aria-label', kind.title);
    document.getElementById('plots').append(canvas);
    const plot = { kind, canvas, hover: null };
    canvas.addEventListener('mousemove', (e) => { plot.hover = e.clientX - canvas.getBoundingClientRect().left; changed(); });
    canvas.addEventListener('mouseleave', () => { plot.hover = null; changed(); });
    canvas.addEventListener('click', (e) => {
      const { left, plotW } = plotFrame(canvas);
      const x = (e.clientX - canvas.getBoundingClientRect().left) * (window.devicePixelRatio || 1);
      setPlaying(false);
      seek(((x - left) / plotW) * duration);
    });
    return plot;
  });
  function plotFrame(canvas) {
    const dpr = window.devicePixelRatio || 1;
    const left = 44 * dpr, right = 8 * dpr, top = 20 * dpr, bottom = 18 * dpr;
    return { dpr, left, top, plotW: canvas.width - left - right, plotH: canvas.height - top - bottom };
  }
  function drawPlot(plot) {
    const canvas = plot.canvas;
    fit(canvas);
    const ctx = canvas.getContext('2d');
    const { dpr, left, top, plotW, plotH } = plotFrame(canvas);
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#fff'; ctx.fillRect(0, 0, canvas.width, canvas.height);
    const shown = runs.filter((r, i) => state.visible[i] && r[plot.kind.key]);
    let high = 0;
    shown.forEach((r) => { for (const v of r[plot.kind.key]) high = Math.max(high, v); });
    high = high > 0 ? high * 1.1 : 1;
    const px = (t) => left + (t / Math.max(duration, 1e-6)) * plotW;
    const py = (v) => top + plotH - (v / high) * plotH;
    ctx.font = 11 * dpr + 'px system-ui, sans-serif';
    ctx.fillStyle = '#333'; ctx.fillText(plot.kind.title, left, 13 * dpr);
    ctx.strokeStyle = '#ccc'; ctx.lineWidth = dpr; ctx.strokeRect(left, top, plotW, plotH);
    ctx.fillStyle = '#666';
    ctx.fillText(high >= 10 ? high.toFixed(0) : high.toPrecision(2), 4 * dpr, top + 9 * dpr);
    ctx.fillText('0', 4 * dpr, top + plotH);
    ctx.fillText(duration.toFixed(0) + ' s', left + plotW - 30 * dpr, top + plotH + 14 * dpr);
    shown.forEach((run) => {
      const values = run[plot.kind.key];
      const last = Math.min(keys - 1, Math.ceil(run.end_s * fps));
      ctx.beginPath();
      for (let k = 0; k <= last; k++) { const x = px(k / fps), y = py(values[k]); if (k) ctx.lineTo(x, y); else ctx.moveTo(x, y); }
      ctx.strokeStyle = run.colour; ctx.lineWidth = 1.5 * dpr; ctx.stroke();
    });
    const cx = px(state.t);
    ctx.strokeStyle = '#222'; ctx.lineWidth = dpr;
    ctx.beginPath(); ctx.moveTo(cx, top); ctx.lineTo(cx, top + plotH); ctx.stroke();
    if (plot.hover !== null) {
      const t = clampTime(((plot.hover * dpr - left) / plotW) * duration);
      const hx = px(t);
      ctx.strokeStyle = '#999'; ctx.setLineDash([3 * dpr, 3 * dpr]);
      ctx.beginPath(); ctx.moveTo(hx, top); ctx.lineTo(hx, top + plotH); ctx.stroke(); ctx.setLineDash([]);
      const text = t.toFixed(2) + ' s: ' + shown.map((r) => r.label + ' ' + valueAt(r[plot.kind.key], runTime(r, t)).toFixed(plot.kind.digits)).join(', ');
      ctx.fillStyle = '#000';
      const w = ctx.measureText(text).width;
      ctx.fillText(text, Math.min(Math.max(hx + 6 * dpr, left), left + plotW - w), top + 12 * dpr);
      canvas.title = text;
    }
  }

  // ---- The 3D view ---------------------------------------------------------------------------------
  const sceneCanvas = document.getElementById('scene');
  // Multisampling where a GPU draws; a software renderer (SwiftShader, llvmpipe) draws about
  // twice as fast without it.
  function software() {
    const probe = document.createElement('canvas').getContext('webgl2');
    if (!probe) return true;
    const info = probe.getExtension('WEBGL_debug_renderer_info');
    const renderer = String(probe.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : probe.RENDERER));
    const lose = probe.getExtension('WEBGL_lose_context');
    if (lose) lose.loseContext();
    return /swiftshader|llvmpipe|softpipe|software/i.test(renderer);
  }
  const antialias = !software();
  const gl = sceneCanvas.getContext('webgl2', { antialias, stencil: true });
  sceneCanvas.dataset.antialias = String(antialias);
  let scene3d = null;
  if (!gl) {
    document.getElementById('no-webgl').hidden = false;
    sceneCanvas.dataset.webgl2 = 'false';
  } else {
    try {
      scene3d = buildScene(gl, parseGlb(bytesOf(data.glb)));
      sceneCanvas.dataset.webgl2 = 'true';
    } catch (e) {
      console.error('the 3D view could not be built: ' + e);
    }
  }

  // The GLB's JSON and binary chunk, and its accessors as typed arrays.
  function parseGlb(bytes) {
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    if (view.getUint32(0, true) !== 0x46546c67) throw new Error('not a glTF binary');
    const jsonLength = view.getUint32(12, true);
    const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength)));
    const binStart = 20 + jsonLength + 8;
    const bin = bytes.subarray(binStart, binStart + view.getUint32(20 + jsonLength, true));
    const componentSize = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
    const arrays = { 5120: Int8Array, 5121: Uint8Array, 5122: Int16Array, 5123: Uint16Array, 5125: Uint32Array, 5126: Float32Array };
    const width = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 };
    const accessor = (i) => {
      const a = json.accessors[i];
      const v = json.bufferViews[a.bufferView];
      const offset = bin.byteOffset + (v.byteOffset || 0) + (a.byteOffset || 0);
      const n = a.count * width[a.type];
      const raw = new arrays[a.componentType](bin.buffer.slice(offset, offset + n * componentSize[a.componentType]));
      if (a.componentType === 5126 || !a.normalized) return { values: raw, width: width[a.type] };
      const scale = { 5120: 127, 5121: 255, 5122: 32767, 5123: 65535 }[a.componentType];
      return { values: Float32Array.from(raw, (x) => Math.max(x / scale, -1)), width: width[a.type] };
    };
    return { json, accessor };
  }

  // Buffers for every mesh, the node tree, and the animation's samplers by node.
  function buildScene(gl, glb) {
    const { json, accessor } = glb;
    const program = makeProgram(gl);
    const meshes = json.meshes.map((mesh) => {
      const p = mesh.primitives[0];
      const position = accessor(p.attributes.POSITION).values;
      const normal = accessor(p.attributes.NORMAL).values;
      const colourAccessor = accessor(p.attributes.COLOR_0);
      const n = position.length / 3;
      const interleaved = new Float32Array(n * 9);
      for (let i = 0; i < n; i++) {
        interleaved.set(position.subarray(3 * i, 3 * i + 3), 9 * i);
        interleaved.set(normal.subarray(3 * i, 3 * i + 3), 9 * i + 3);
        const cw = colourAccessor.width;
        interleaved.set(colourAccessor.values.subarray(cw * i, cw * i + 3), 9 * i + 6);
      }
      const vao = gl.createVertexArray();
      gl.bindVertexArray(vao);
      const buffer = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
      gl.bufferData(gl.ARRAY_BUFFER, interleaved, gl.STATIC_DRAW);
      [0, 1, 2].forEach((loc) => {
        gl.enableVertexAttribArray(loc);
        gl.vertexAttribPointer(loc, 3, gl.FLOAT, false, 36, loc * 12);
      });
      gl.bindVertexArray(null);
      return { vao, count: n, name: mesh.name };
    });
    const nodes = json.nodes.map((n) => ({
      name: n.name || '', mesh: n.mesh, children: n.children || [],
      trace: Boolean(n.extras && n.extras.kind === 'trace'),
      translation: n.translation || [0, 0, 0], rotation: n.rotation || [0, 0, 0, 1],
      channels: {},
    }));
    const animation = json.animations && json.animations[0];
    if (animation) {
      for (const c of animation.channels) {
        const s = animation.samplers[c.sampler];
        nodes[c.target.node].channels[c.target.path] = accessor(s.output);
      }
    }
    const top = nodes[json.scenes[json.scene || 0].nodes[0]];
    // The runs' subtrees, in run order after the world.
    const world = nodes[top.children[0]];
    const runNodes = top.children.slice(1).map((i) => nodes[i]);
    // Growing traces: a ribbon per run from its samples on the time base, drawn up to now.
    const traces = runs.map((run) => ribbon(gl, run));
    return { program, meshes, nodes, world, runNodes, traces };
  }

  function ribbon(gl, run) {
    const width = 0.12 * (run.scale || 1);
    const z = 0.02 + 0.004 * run.index;
    const out = new Float32Array(keys * 6 * 9);
    const [r, g, b] = run.rgb.map((c) => Math.pow(c, 2.2));
    let n = 0;
    const put = (x, y) => { out.set([x, y, z, 0, 0, 1, r, g, b], 9 * n); n++; };
    for (let k = 1; k < keys; k++) {
      const ax = run.x[k - 1], ay = run.y[k - 1], bx = run.x[k], by = run.y[k];
      const len = Math.hypot(bx - ax, by - ay);
      const [nx, ny] = len > 1e-9 ? [-(by - ay) / len * width / 2, (bx - ax) / len * width / 2] : [0, 0];
      put(ax + nx, ay + ny); put(ax - nx, ay - ny); put(bx + nx, by + ny);
      put(bx + nx, by + ny); put(ax - nx, ay - ny); put(bx - nx, by - ny);
    }
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const buffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, out, gl.STATIC_DRAW);
    [0, 1, 2].forEach((loc) => { gl.enableVertexAttribArray(loc); gl.vertexAttribPointer(loc, 3, gl.FLOAT, false, 36, loc * 12); });
    gl.bindVertexArray(null);
    return { vao };
  }

  function makeProgram(gl) {
    const vs = `#version 300 es
      layout(location = 0) in vec3 position;
      layout(location = 1) in vec3 normal;
      layout(location = 2) in vec3 colour;
      uniform mat4 viewProj;
      uniform mat4 model;
      uniform mat4 flatten;
      uniform bool shadowPass;
      out vec3 vNormal;
      out vec3 vColour;
      out float vOnGround;
      void main() {
        vNormal = mat3(model) * normal;
        vColour = colour;
        vec4 world = model * vec4(position, 1.0);
        // The shadow pass lays what stands above the ground flat along the sun's rays; what
        // lies on the ground (the ground itself, mud, paths) casts nothing.
        vOnGround = world.z < 0.05 ? 1.0 : 0.0;
        if (shadowPass) world = flatten * world;
        gl_Position = viewProj * world;
      }`;
    const fs = `#version 300 es
      precision mediump float;
      in vec3 vNormal;
      in vec3 vColour;
      in float vOnGround;
      uniform vec3 sun;
      uniform bool shadowPass;
      out vec4 outColour;
      void main() {
        if (shadowPass) {
          if (vOnGround > 0.99) discard;
          outColour = vec4(0.0, 0.0, 0.0, 0.35);
          return;
        }
        vec3 n = normalize(vNormal);
        float light = 0.45 + 0.55 * abs(dot(n, sun));
        vec3 linear = vColour * light;
        outColour = vec4(pow(linear, vec3(1.0 / 2.2)), 1.0);
      }`;
    const compile = (type, source) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, source);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, compile(gl.VERTEX_SHADER, vs));
    gl.attachShader(p, compile(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    return {
      p,
      viewProj: gl.getUniformLocation(p, 'viewProj'),
      model: gl.getUniformLocation(p, 'model'),
      sun: gl.getUniformLocation(p, 'sun'),
      flatten: gl.getUniformLocation(p, 'flatten'),
      shadowPass: gl.getUniformLocation(p, 'shadowPass'),
    };
  }

  // Column-major 4 × 4 matrices.
  function multiply(a, b) {
    const o = new Float32Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
      o[c * 4 + r] = s;
    }
    return o;
  }
  function fromPose(t, q) {
    const [x, y, z, w] = q;
    return new Float32Array([
      1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w), 0,
      2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w), 0,
      2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y), 0,
      t[0], t[1], t[2], 1]);
  }
  const IDENTITY = fromPose([0, 0, 0], [0, 0, 0, 1]);
  function perspective(fovy, aspect, near, far) {
    const f = 1 / Math.tan(fovy / 2);
    return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) / (near - far), -1, 0, 0, 2 * far * near / (near - far), 0]);
  }
  function ortho(halfW, halfH, near, far) {
    return new Float32Array([1 / halfW, 0, 0, 0, 0, 1 / halfH, 0, 0, 0, 0, -2 / (far - near), 0, 0, 0, -(far + near) / (far - near), 1]);
  }
  function lookAt(eye, target, up) {
    const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    const norm = (a) => { const l = Math.hypot(...a) || 1; return a.map((v) => v / l); };
    const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const f = norm(sub(target, eye));
    const s = norm(cross(f, up));
    const u = cross(s, f);
    return new Float32Array([s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, -dot(s, eye), -dot(u, eye), dot(f, eye), 1]);
  }
  // A sampled property of a node at key `a` towards `b` by `f` (rotations normalised).
  function sampled(channel, a, b, f) {
    const w = channel.width, v = channel.values;
    const out = [];
    for (let i = 0; i < w; i++) out.push(v[a * w + i] + (v[b * w + i] - v[a * w + i]) * f);
    if (w === 4) { const l = Math.hypot(...out) || 1; return out.map((x) => x / l); }
    return out;
  }
  // Each mesh under `node` with its world matrix at key `a` towards `b` by `f`, into `out`.
  function posed(node, parent, a, b, f, out) {
    const t = node.channels.translation ? sampled(node.channels.translation, a, b, f) : node.translation;
    const q = node.channels.rotation ? sampled(node.channels.rotation, a, b, f) : node.rotation;
    const m = multiply(parent, fromPose(t, q));
    // The glTF's whole trace is not drawn: the page grows its own up to now.
    if (node.mesh !== undefined && !node.trace) out.push([scene3d.meshes[node.mesh], m]);
    for (const c of node.children) posed(scene3d.nodes[c], m, a, b, f, out);
    return out;
  }
  function drawMeshes(list) {
    for (const [mesh, m] of list) {
      gl.uniformMatrix4fv(scene3d.program.model, false, m);
      gl.bindVertexArray(mesh.vao);
      gl.drawArrays(gl.TRIANGLES, 0, mesh.count);
    }
  }
  // The sun's direction (towards it) and the plane its shadows fall on, just above the traces.
  // The clip's sun (src/render/shadow.rs).
  const SUN = (() => { const v = [-0.5, 0.35, 0.62]; const l = Math.hypot(...v); return v.map((x) => x / l); })();
  const SHADOW_Z = 0.03;
  const FLATTEN = new Float32Array([
    1, 0, 0, 0,
    0, 1, 0, 0,
    -SUN[0] / SUN[2], -SUN[1] / SUN[2], 0, 0,
    SUN[0] / SUN[2] * SHADOW_Z, SUN[1] / SUN[2] * SHADOW_Z, SHADOW_Z, 1]);
  // The camera: orbiting its target, from straight above, or behind a run's robot.
  function viewProjection(aspect) {
    if (state.view === 'top') {
      const halfH = Math.max((mx1 - mx0) / aspect, my1 - my0) / 2 * 1.05;
      const cx = (mx0 + mx1) / 2, cy = (my0 + my1) / 2;
      return multiply(ortho(halfH * aspect, halfH, 1, 200), lookAt([cx, cy, 100], [cx, cy, 0], [0, 1, 0]));
    }
    if (state.view === 'follow') {
      const run = runs[state.follow];
      const t = runTime(run, state.t);
      const x = valueAt(run.x, t), y = valueAt(run.y, t), yaw = yawAt(run, t);
      const s = run.scale || 1;
      const eye = [x - Math.cos(yaw) * 3.2 * s, y - Math.sin(yaw) * 3.2 * s, 1.8 * s];
      return multiply(perspective(0.9, aspect, 0.05 * s, 400), lookAt(eye, [x + Math.cos(yaw) * 1.5 * s, y + Math.sin(yaw) * 1.5 * s, 0.2 * s], [0, 0, 1]));
    }
    const c = state.cam;
    const eye = [
      c.target[0] + c.dist * Math.cos(c.pitch) * Math.cos(c.yaw),
      c.target[1] + c.dist * Math.cos(c.pitch) * Math.sin(c.yaw),
      c.target[2] + c.dist * Math.sin(c.pitch)];
    return multiply(perspective(0.8, aspect, Math.max(c.dist * 0.005, 0.01), c.dist * 10 + 100), lookAt(eye, c.target, [0, 0, 1]));
  }
  function draw3d() {
    if (!scene3d) return;
    fit(sceneCanvas);
    gl.viewport(0, 0, sceneCanvas.width, sceneCanvas.height);
    gl.clearColor(214 / 255, 226 / 255, 238 / 255, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT | gl.STENCIL_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    const p = scene3d.program;
    gl.useProgram(p.p);
    gl.uniformMatrix4fv(p.viewProj, false, viewProjection(sceneCanvas.width / Math.max(sceneCanvas.height, 1)));
    gl.uniform3fv(p.sun, SUN);
    gl.uniformMatrix4fv(p.flatten, false, FLATTEN);
    gl.uniform1i(p.shadowPass, 0);
    const world = posed(scene3d.world, IDENTITY, 0, 0, 0, []);
    const robots = [];
    drawMeshes(world);
    runs.forEach((run, i) => {
      if (!state.visible[i]) return;
      const [a, b, f] = keyAt(runTime(run, state.t));
      posed(scene3d.runNodes[i], IDENTITY, a, b, f, robots);
      gl.uniformMatrix4fv(p.model, false, IDENTITY);
      gl.bindVertexArray(scene3d.traces[i].vao);
      gl.drawArrays(gl.TRIANGLES, 0, 6 * a);
    });
    drawMeshes(robots);
    // Shadows of the walls and robots: the same meshes laid flat, each pixel darkened once
    // (the stencil), behind whatever stands in front of them.
    gl.uniform1i(p.shadowPass, 1);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    gl.depthMask(false);
    gl.enable(gl.STENCIL_TEST);
    gl.stencilFunc(gl.EQUAL, 0, 0xff);
    gl.stencilOp(gl.KEEP, gl.KEEP, gl.INCR);
    drawMeshes(world);
    drawMeshes(robots);
    gl.disable(gl.STENCIL_TEST);
    gl.depthMask(true);
    gl.disable(gl.BLEND);
    gl.bindVertexArray(null);
  }
  // Orbit (drag), pan (right-drag, shift-drag, two fingers), zoom (wheel, pinch).
  const pointers = new Map();
  let pinch = null;
  sceneCanvas.addEventListener('contextmenu', (e) => e.preventDefault());
  sceneCanvas.addEventListener('pointerdown', (e) => {
    sceneCanvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey });
    if (state.view !== 'orbit') setView('orbit');
  });
  sceneCanvas.addEventListener('pointerup', (e) => { pointers.delete(e.pointerId); pinch = null; });
  sceneCanvas.addEventListener('pointercancel', (e) => { pointers.delete(e.pointerId); pinch = null; });
  sceneCanvas.addEventListener('pointermove', (e) => {
    const p = pointers.get(e.pointerId);
    if (!p) return;
    const dx = e.clientX - p.x, dy = e.clientY - p.y;
    p.x = e.clientX; p.y = e.clientY;
    const c = state.cam;
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      const d = Math.hypot(a.x - b.x, a.y - b.y);
      if (pinch) c.dist = Math.min(Math.max(c.dist * pinch / Math.max(d, 1), 0.2), 2000);
      pinch = d;
      pan(dx / 2, dy / 2);
    } else if (p.pan) {
      pan(dx, dy);
    } else {
      c.yaw -= dx * 0.008;
      c.pitch = Math.min(Math.max(c.pitch + dy * 0.008, 0.05), 1.55);
    }
    changed();
  });
  function pan(dx, dy) {
    const c = state.cam;
    const k = c.dist * 0.0015;
    const [sx, sy] = [-Math.sin(c.yaw), Math.cos(c.yaw)];
    const [fx, fy] = [-Math.cos(c.yaw), -Math.sin(c.yaw)];
    c.target[0] += (-dx * sx + dy * fx) * k;
    c.target[1] += (-dx * sy + dy * fy) * k;
  }
  sceneCanvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    if (state.view !== 'orbit') setView('orbit');
    state.cam.dist = Math.min(Math.max(state.cam.dist * Math.exp(e.deltaY * 0.001), 0.2), 2000);
    changed();
  }, { passive: false });

  // ---- The clip's MP4, kept in step ---------------------------------------------------------------
  const video = document.getElementById('clip');
  if (data.video) {
    document.getElementById('view-video').hidden = false;
    document.querySelector('.views').classList.add('with-video');
    video.addEventListener('loadedmetadata', () => syncVideo(true));
    video.src = URL.createObjectURL(new Blob([bytesOf(data.video.mp4)], { type: 'video/mp4' }));
  }
  function syncVideo(force) {
    if (!data.video) return;
    const target = state.t / data.video.sim_s_per_s;
    if (state.playing) {
      video.playbackRate = state.speed / data.video.sim_s_per_s;
      if (video.paused) video.play().catch(() => {});
    } else if (!video.paused) {
      video.pause();
    }
    if (force || Math.abs(video.currentTime - target) > 0.25) video.currentTime = target;
  }

  // ---- The download ------------------------------------------------------------------------
  document.getElementById('download-gltf').addEventListener('click', () => {
    const a = document.createElement('a');
    a.href = URL.createObjectURL(new Blob([bytesOf(data.glb)], { type: 'model/gltf-binary' }));
    a.download = 'pathreel.glb';
    a.click();
  });

  // ---- The frame loop ---------------------------------------------------------------------------
  function fit(canvas) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  }
  let dirty = true;
  function changed() { dirty = true; }
  let last = null, frames = 0, since = performance.now(), first = true;
  function frame(now) {
    if (state.playing && last !== null) {
      let t = state.t + ((now - last) / 1000) * state.speed;
      if (t >= duration) {
        if (state.loop) { t = 0; syncVideo(true); } else { t = duration; setPlaying(false); }
      }
      state.t = t;
      syncVideo(false);
      dirty = true;
    }
    last = now;
    // The 3D view draws every frame (its measured rate is the page's to state); the rest when
    // something changed.
    draw3d();
    if (scene3d && first) {
      gl.finish();
      sceneCanvas.dataset.firstFrameMs = performance.now().toFixed(0);
      first = false;
    }
    frames++;
    if (now - since >= 1000) {
      sceneCanvas.dataset.fps = (frames * 1000 / (now - since)).toFixed(1);
      frames = 0; since = now;
    }
    if (dirty) {
      dirty = false;
      slider.value = state.t;
      clock.textContent = state.t.toFixed(2) + ' s';
      updateReadout();
      drawMap();
      plots.forEach(drawPlot);
      writeHash();
      document.body.dataset.t = state.t.toFixed(3);
    }
    requestAnimationFrame(frame);
  }
  readHash();
  applyState();
  window.addEventListener('resize', changed);
  requestAnimationFrame(frame);
})();
