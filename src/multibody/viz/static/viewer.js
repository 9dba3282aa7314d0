// multibody viewer: plays back transforms computed in Python. No physics, no network.
//
// The page's JSON (#mb-data) holds the output times, one shape spec per object
// and, per time and object, the 12 numbers of its local-to-world transform
// [R | p] in column-major order (float32, base64). The pose shown at time t is
// the one of the last output time at or before t.
//
// three.js (with OrbitControls) is the global THREE, defined by the inline
// script before this one (static/three-bundle.min.js).
//
// It renders on demand, not on every animation frame: while playing, while the
// camera moves (a drag, a zoom, or the damping after one), on a resize and on
// setTime(); an idle page draws nothing.
const THREE = globalThis.THREE;
const { OrbitControls } = THREE;

const $ = (id) => document.getElementById(id);

function decode(text, Type) {
  const bytes = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
  return new Type(bytes.buffer);
}

function showError(error) {
  const box = $('mb-error');
  box.textContent = 'viewer error: ' + (error && error.message ? error.message : error);
  box.style.display = 'block';
  console.error(error);
}

// The geometries built from spec.args (multibody.viz.shapes); named one by one so that
// the vendored bundle needs only these (scripts/vendor_threejs.sh).
const GEOMETRIES = {
  BoxGeometry: THREE.BoxGeometry, CylinderGeometry: THREE.CylinderGeometry,
  ConeGeometry: THREE.ConeGeometry, SphereGeometry: THREE.SphereGeometry,
  CircleGeometry: THREE.CircleGeometry, PlaneGeometry: THREE.PlaneGeometry,
  TetrahedronGeometry: THREE.TetrahedronGeometry, OctahedronGeometry: THREE.OctahedronGeometry,
  IcosahedronGeometry: THREE.IcosahedronGeometry, TorusGeometry: THREE.TorusGeometry,
  TorusKnotGeometry: THREE.TorusKnotGeometry,
};

function buildGeometry(spec) {
  switch (spec.geometry) {
    case 'TubeGeometry': {
      const [radius, tubular, radial] = spec.args;
      const curve = new THREE.CatmullRomCurve3(spec.points.map((p) => new THREE.Vector3(...p)));
      return new THREE.TubeGeometry(curve, tubular, radius, radial, false);
    }
    case 'BufferGeometry': {
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position',
        new THREE.BufferAttribute(decode(spec.positions, Float32Array), 3));
      geometry.computeVertexNormals();
      return geometry;
    }
    default: {
      const Geometry = GEOMETRIES[spec.geometry];
      if (!Geometry) throw new Error('unknown geometry ' + spec.geometry);
      return new Geometry(...spec.args);
    }
  }
}

function buildMesh(spec) {
  const material = new THREE.MeshStandardMaterial({
    color: spec.color, roughness: 0.55, metalness: 0.05,
    transparent: spec.opacity < 1, opacity: spec.opacity,
    side: spec.doubleSided ? THREE.DoubleSide : THREE.FrontSide,
  });
  const mesh = new THREE.Mesh(buildGeometry(spec), material);
  mesh.name = spec.name;
  mesh.matrixAutoUpdate = false;       // the matrix comes from Python
  return mesh;
}

function makePlot(canvas, data, times, onSeek) {
  const series = data.plot.map((s) => ({ ...s, values: decode(s.values, Float32Array) }));
  if (!series.length) { canvas.style.display = 'none'; return () => {}; }
  let low = Infinity, high = -Infinity;
  for (const s of series) for (const v of s.values) { low = Math.min(low, v); high = Math.max(high, v); }
  if (!(high > low)) { low -= 1; high += 1; }
  const t0 = times[0], t1 = times[times.length - 1];
  const pad = { left: 46, right: 10, top: 8, bottom: 18 };
  let background = null;

  function size() {
    const ratio = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * ratio));
    const h = Math.max(1, Math.round(canvas.clientHeight * ratio));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; background = null; }
    return ratio;
  }
  const x = (t, w, r) => (pad.left + (t - t0) / (t1 - t0 || 1) * (w / r - pad.left - pad.right)) * r;
  const y = (v, h, r) => (pad.top + (high - v) / (high - low) * (h / r - pad.top - pad.bottom)) * r;

  function drawBackground(ctx, r) {
    const { width: w, height: h } = canvas;
    ctx.clearRect(0, 0, w, h);
    ctx.font = `${11 * r}px system-ui, sans-serif`;
    ctx.fillStyle = '#9aa3af'; ctx.strokeStyle = '#3a404b'; ctx.lineWidth = r;
    for (const v of [low, (low + high) / 2, high]) {
      ctx.beginPath(); ctx.moveTo(x(t0, w, r), y(v, h, r)); ctx.lineTo(x(t1, w, r), y(v, h, r)); ctx.stroke();
      ctx.fillText(v.toPrecision(3), 4 * r, y(v, h, r) + 4 * r);
    }
    ctx.fillText(`${t0.toFixed(1)} s`, x(t0, w, r), h - 4 * r);
    ctx.fillText(`${t1.toFixed(1)} s`, x(t1, w, r) - 34 * r, h - 4 * r);
    let legend = x(t0, w, r) + 50 * r;
    for (const s of series) {
      ctx.strokeStyle = s.color; ctx.lineWidth = 1.5 * r; ctx.beginPath();
      for (let i = 0; i < times.length; i++) {
        const px = x(times[i], w, r), py = y(s.values[i], h, r);
        if (i) ctx.lineTo(px, py); else ctx.moveTo(px, py);
      }
      ctx.stroke();
      ctx.fillStyle = s.color; ctx.fillText(s.name, legend, h - 4 * r);
      legend += (ctx.measureText(s.name).width + 14 * r);
    }
    background = ctx.getImageData(0, 0, w, h);
  }

  function draw(t) {
    const r = size();
    const ctx = canvas.getContext('2d');
    if (!background) drawBackground(ctx, r); else ctx.putImageData(background, 0, 0);
    const { width: w, height: h } = canvas;
    ctx.strokeStyle = '#ffffff'; ctx.lineWidth = r;
    ctx.beginPath(); ctx.moveTo(x(t, w, r), pad.top * r); ctx.lineTo(x(t, w, r), h - pad.bottom * r); ctx.stroke();
  }

  let dragging = false;
  const seek = (event) => {
    const box = canvas.getBoundingClientRect();
    const f = (event.clientX - box.left - pad.left) / (box.width - pad.left - pad.right);
    onSeek(t0 + Math.min(1, Math.max(0, f)) * (t1 - t0));
  };
  canvas.addEventListener('pointerdown', (e) => { dragging = true; seek(e); });
  window.addEventListener('pointermove', (e) => { if (dragging) seek(e); });
  window.addEventListener('pointerup', () => { dragging = false; });
  return draw;
}

function main() {
  const data = JSON.parse($('mb-data').textContent);
  const times = decode(data.times, Float64Array);
  const n = times.length, k = data.objects.length;
  const transforms = decode(data.transforms, Float32Array);   // n * k * 12
  const t0 = times[0], t1 = times[n - 1];

  const canvas = $('mb-canvas');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color('#2b3038');
  const view = data.camera;
  const camera = new THREE.PerspectiveCamera(view.fov, 1, 0.01, 1000);   // home() sets near, far
  scene.add(camera);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x50586a, 1.4));
  const lamp = new THREE.DirectionalLight(0xffffff, 2.2);
  lamp.position.set(1, 2, 3);
  camera.add(lamp);                          // lit from the viewer's side, whatever the view

  const meshes = data.objects.map(buildMesh);
  meshes.forEach((mesh) => scene.add(mesh));

  if (data.axes) {
    const L = data.axes, origin = new THREE.Vector3();
    [[1, 0, 0, 0xe5534b], [0, 1, 0, 0x57ab5a], [0, 0, 1, 0x539bf5]].forEach(([a, b, c, color]) =>
      scene.add(new THREE.ArrowHelper(new THREE.Vector3(a, b, c), origin, L, color, 0.2 * L, 0.1 * L)));
  }

  const trails = data.trails.map((trail) => {        // a point's own path, or an object's
    let points = trail.positions ? decode(trail.positions, Float32Array) : null;
    if (!points) {
      points = new Float32Array(3 * n);
      for (let i = 0; i < n; i++) {
        const base = (i * k + trail.object) * 12 + 9;
        points.set(transforms.subarray(base, base + 3), 3 * i);
      }
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(points, 3));
    const line = new THREE.Line(geometry, new THREE.LineBasicMaterial({ color: trail.color }));
    line.frustumCulled = false;
    scene.add(line);
    return geometry;
  });

  const controls = new OrbitControls(camera, canvas);
  controls.enableDamping = true;
  // The initial view frames the whole motion (Python measured it) for the canvas's
  // actual aspect ratio, and follows resizes until the user moves the camera.
  let userMoved = false;
  controls.addEventListener('start', () => { userMoved = true; });
  controls.addEventListener('change', () => requestRender());
  function home() {
    controls.enableDamping = false;
    controls.update();                 // drop what is left of a damped drag
    // The only place the camera's distance is worked out (Python gives the extents).
    const fit = view.fit, aspect = camera.aspect;
    const tangent = Math.tan(view.fov * Math.PI / 360);
    const distance = fit.margin * Math.max(fit.halfAlong / tangent,
      fit.halfAcross / (tangent * aspect), 1e-3) + fit.front;
    camera.near = distance / 100;
    camera.far = distance * 100;
    camera.updateProjectionMatrix();
    controls.target.fromArray(view.target);
    camera.position.fromArray(fit.direction).multiplyScalar(distance).add(controls.target);
    camera.up.fromArray(view.up);
    controls.update();
    controls.enableDamping = true;
    userMoved = false;
  }

  // -- time --------------------------------------------------------------------------
  let time = t0, index = 0, playing = false, last = null;
  const slider = $('mb-slider'), label = $('mb-time'), playButton = $('mb-play');
  slider.min = t0; slider.max = t1; slider.value = t0;
  const speed = $('mb-speed'), loop = $('mb-loop');

  function indexAt(t) {            // the last output time at or before t
    let lo = 0, hi = n - 1;
    if (t >= times[hi]) return hi;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  function pose(i) {
    for (let j = 0; j < k; j++) {
      const src = (i * k + j) * 12, e = meshes[j].matrix.elements;
      for (let c = 0; c < 4; c++) {
        e[4 * c] = transforms[src + 3 * c];
        e[4 * c + 1] = transforms[src + 3 * c + 1];
        e[4 * c + 2] = transforms[src + 3 * c + 2];
        e[4 * c + 3] = c === 3 ? 1 : 0;
      }
      meshes[j].matrixWorldNeedsUpdate = true;
    }
    trails.forEach((geometry) => geometry.setDrawRange(0, i + 1));
  }

  let drawPlot = () => {};
  function moveTo(t) {             // everything but the 3D view, which render() draws
    time = Math.min(t1, Math.max(t0, t));
    index = indexAt(time);
    pose(index);
    slider.value = time;
    label.textContent = `t = ${time.toFixed(3)} s / ${t1.toFixed(3)} s`;
    drawPlot(time);
  }
  function setTime(t) {
    if (typeof t !== 'number' || Number.isNaN(t)) {
      throw new TypeError(`setTime needs a time in seconds (a number), not ${String(t)}`);
    }
    moveTo(t);
    render();                      // at once: a caller may read the canvas next
  }
  drawPlot = makePlot($('mb-plot'), data, times, (t) => setTime(t));

  function setPlaying(on) {
    playing = on; last = null;
    if (on && time >= t1) setTime(t0);
    playButton.innerHTML = on ? '&#10074;&#10074; Pause' : '&#9654; Play';
    if (on) requestRender();
  }
  playButton.addEventListener('click', () => setPlaying(!playing));
  slider.addEventListener('input', () => setTime(parseFloat(slider.value)));
  $('mb-home').addEventListener('click', home);
  window.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
    if (e.code === 'Space') { e.preventDefault(); setPlaying(!playing); }
    if (e.code === 'ArrowRight' || e.code === 'ArrowLeft') {   // one output time on or back
      e.preventDefault();
      setPlaying(false);
      setTime(times[Math.min(n - 1, Math.max(0, index + (e.code === 'ArrowRight' ? 1 : -1)))]);
    }
  });

  function resize() {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (!w || !h) return;
    const size = renderer.getSize(new THREE.Vector2());
    if (size.x !== w || size.y !== h) {
      renderer.setSize(w, h, false);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
      if (!userMoved) home();
    }
  }
  function render() { resize(); renderer.render(scene, camera); }
  new ResizeObserver(() => { render(); drawPlot(time); }).observe($('mb-stage'));

  let scheduled = false;
  function requestRender() {       // one render at the next animation frame
    if (!scheduled) { scheduled = true; requestAnimationFrame(tick); }
  }
  function tick(now) {
    scheduled = false;
    let changed = false;
    if (playing) {
      if (last !== null) {
        let t = time + (now - last) / 1000 * parseFloat(speed.value);
        if (t > t1) {
          if (loop.checked && t1 > t0) t = t0 + (t - t0) % (t1 - t0);
          else { t = t1; setPlaying(false); }
        }
        moveTo(t);
        changed = true;
      }
      last = now;
    }
    if (controls.update()) changed = true;     // true while the camera still moves (damping)
    if (changed) render();
    if (playing || changed) requestRender();
  }

  window.multibodyViewer = {
    duration: t1 - t0,
    start: t0,
    times: Array.from(times),
    names: meshes.map((m) => m.name),
    setTime,
    time: () => time,
    index: () => index,
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    playing: () => playing,
    matrix(name) {
      const mesh = meshes.find((m) => m.name === name);
      if (!mesh) throw new Error(`no object named ${name}`);
      mesh.updateMatrixWorld(true);
      return Array.from(mesh.matrixWorld.elements);
    },
    render,
    THREE, renderer, scene, camera, controls,
  };
  resize();
  home();
  setTime(t0);
  if (data.autoplay) setPlaying(true);
}

try { main(); } catch (error) { showError(error); }
