// multibody viewer: draws a simulated motion at any time, and (live pages) re-simulates it.
//
// The page's JSON (#mb-data) holds the kept output times and the states there
// (float64, base64), one shape spec per object, the cameras, lights, trails and
// plot. The script before this one defines, generated from the model:
//   multibodyModel.poses(t, x, p, out)   every object's [R | p] (12 numbers, column-major),
//                                        cameras' too, lights' and trail points' positions
//   multibodyModel.dynamics              (live pages) the equations of motion
//   multibodyRuntime                     the linear solve, the Dormand-Prince 5(4)
//                                        integrator with dense output, a cubic spline;
//                                        (live pages) DOP853, the runs in a Worker
//   multibodyLive                        (live pages) the sliders and re-simulations
//                                        (static/live.js)
// The state at time t comes from a not-a-knot cubic spline through the Python
// result, or from the integrator's dense output after a re-simulation, and the
// poses are computed from it: the pose at t is the physics' at t, not the last
// output time's.
//
// three.js (with OrbitControls) is the global THREE (static/three-bundle.min.js).
// It renders on demand: while playing, while the camera moves, on a resize, on
// setTime(); an idle page draws nothing.
const THREE = globalThis.THREE;
const { OrbitControls } = THREE;
const runtime = globalThis.multibodyRuntime;
const code = globalThis.multibodyModel;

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

function buildGeometry(spec, args) {
  const geometry = buildShapeGeometry(spec, args);
  // a Plane given another normal than its local z: turned once, in its own coordinates
  if (spec.geometryMatrix) geometry.applyMatrix4(new THREE.Matrix4().fromArray(spec.geometryMatrix));
  return geometry;
}

function buildShapeGeometry(spec, args) {
  switch (spec.geometry) {
    case 'TubeGeometry': {
      const [radius, tubular, radial] = args;
      let points = spec.points;
      if (args.length > 3) {                   // a live page: the points recomputed too
        points = [];
        for (let i = 3; i < args.length; i += 3) points.push(args.slice(i, i + 3));
      }
      const curve = new THREE.CatmullRomCurve3(points.map((p) => new THREE.Vector3(...p)));
      return new THREE.TubeGeometry(curve, tubular, radius, radial, false);
    }
    case 'BufferGeometry': {
      const geometry = new THREE.BufferGeometry();
      const positions = decode(spec.positions, Float32Array);
      if (args.length) {                       // a live page: [scale], the positions at spec.scale
        const factor = args[0] / spec.scale;
        for (let i = 0; i < positions.length; i++) positions[i] *= factor;
      }
      geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
      geometry.computeVertexNormals();
      return geometry;
    }
    default: {
      const Geometry = GEOMETRIES[spec.geometry];
      if (!Geometry) throw new Error('unknown geometry ' + spec.geometry);
      return new Geometry(...args);
    }
  }
}

// PyDy's materials (multibody.viz.shapes.MATERIALS), drawn over the shape's colour: the
// MeshStandardMaterial settings of each, and for most a pattern made in its shader (no
// image: the page loads nothing). `pattern` indexes PATTERNS below.
const MATERIALS = {
  default: { roughness: 0.55, metalness: 0.05 },
  metal: { roughness: 0.3, metalness: 0.6, pattern: 1 },         // brushed, along local y
  foil: { roughness: 0.25, metalness: 0.7, pattern: 2 },         // crinkled
  water: { roughness: 0.04, metalness: 0.0, opacity: 0.65, pattern: 3 },     // glossy ripples
  dirt: { roughness: 1.0, metalness: 0.0, pattern: 4 },          // matte, mottled
  grass: { roughness: 0.85, metalness: 0.0, pattern: 5 },        // matte, in blades
  checkerboard: { roughness: 0.6, metalness: 0.0, pattern: 6 },  // the colour and a contrast
};

// Value noise in [0, 1] of a point (the usual hash of the lattice's corners, smoothed).
const NOISE_GLSL = `
varying vec3 mbLocal;
uniform float mbCell;
float mbHash(vec3 p) {
  p = fract(p * 0.3183099 + 0.1) * 17.0;
  return fract(p.x * p.y * p.z * (p.x + p.y + p.z));
}
float mbNoise(vec3 x) {
  vec3 i = floor(x), f = fract(x);
  f = f * f * (3.0 - 2.0 * f);
  return mix(mix(mix(mbHash(i), mbHash(i + vec3(1, 0, 0)), f.x),
                 mix(mbHash(i + vec3(0, 1, 0)), mbHash(i + vec3(1, 1, 0)), f.x), f.y),
             mix(mix(mbHash(i + vec3(0, 0, 1)), mbHash(i + vec3(1, 0, 1)), f.x),
                 mix(mbHash(i + vec3(0, 1, 1)), mbHash(i + vec3(1, 1, 1)), f.x), f.y), f.z);
}
`;
// Per pattern: GLSL run after the colour is known (p: the local position in cells), after
// the roughness is, and after the normal is (view space); `mbShade` carries a value on.
const PATTERNS = {
  1: ['mbShade = mbNoise(vec3(p.x * 2.0, p.y * 60.0, p.z * 2.0));'
      + 'diffuseColor.rgb *= 0.8 + 0.35 * mbShade;',
      'roughnessFactor *= 0.75 + 0.5 * mbShade;'],
  2: ['mbShade = mbNoise(p * 3.0);'
      + 'diffuseColor.rgb *= 0.85 + 0.3 * mbShade;',
      'roughnessFactor = clamp(0.1 + 0.3 * mbShade, 0.0, 1.0);',
      'normal = normalize(normal + 0.45 * (vec3(mbNoise(mbLocal / mbCell * 2.5),'
      + ' mbNoise(mbLocal / mbCell * 2.5 + 17.0), mbNoise(mbLocal / mbCell * 2.5 + 31.0)) - 0.5));'],
  3: ['mbShade = 0.6 * mbNoise(p * 2.0) + 0.4 * mbNoise(p * 6.0);'
      + 'diffuseColor.rgb = mix(diffuseColor.rgb, vec3(1.0), 0.15 * mbShade);',
      '',
      'normal = normalize(normal + 0.12 * (vec3(mbNoise(mbLocal / mbCell * 1.5),'
      + ' mbNoise(mbLocal / mbCell * 1.5 + 17.0), 0.5) - 0.5));'],
  4: ['mbShade = 0.5 * mbNoise(p * 1.5) + 0.3 * mbNoise(p * 4.0) + 0.2 * mbNoise(p * 11.0);'
      + 'diffuseColor.rgb *= 0.35 + 0.9 * mbShade;',
      ''],
  5: ['mbShade = mbNoise(vec3(p.x * 14.0, p.y * 1.5, p.z * 14.0));'
      + 'diffuseColor.rgb *= 0.5 + 0.7 * mbShade;',
      'roughnessFactor = clamp(roughnessFactor + 0.15 * (0.5 - mbShade), 0.0, 1.0);'],
  6: ['mbShade = mod(floor(p.x + 0.25) + floor(p.y + 0.25) + floor(p.z + 0.25), 2.0);'
      + '{ vec3 c = diffuseColor.rgb;'
      + '  vec3 other = dot(c, vec3(0.2126, 0.7152, 0.0722)) > 0.4 ? c * 0.2 : mix(c, vec3(1.0), 0.7);'
      + '  diffuseColor.rgb = mix(c, other, mbShade); }',
      ''],
};

function buildMaterial(spec, radius) {
  const kind = MATERIALS[spec.material] ? spec.material : 'default';
  const look = MATERIALS[kind];
  const opacity = Math.min(spec.opacity, look.opacity === undefined ? 1 : look.opacity);
  const material = new THREE.MeshStandardMaterial({
    color: spec.color, roughness: look.roughness, metalness: look.metalness,
    flatShading: !!look.flatShading, transparent: opacity < 1, opacity,
    side: spec.doubleSided ? THREE.DoubleSide : THREE.FrontSide,
  });
  material.userData.material = kind;
  const pattern = PATTERNS[look.pattern];
  if (pattern) {
    // A pattern in the shape's own coordinates, about eight cells across it.
    const cell = Math.max(radius, 1e-9) / 4;
    material.onBeforeCompile = (shader) => {
      shader.uniforms.mbCell = { value: cell };
      shader.vertexShader = shader.vertexShader
        .replace('#include <common>', '#include <common>\nvarying vec3 mbLocal;')
        .replace('#include <begin_vertex>', '#include <begin_vertex>\nmbLocal = position;');
      shader.fragmentShader = shader.fragmentShader
        .replace('#include <common>', '#include <common>\n' + NOISE_GLSL)
        .replace('#include <color_fragment>',
          '#include <color_fragment>\nfloat mbShade = 0.0;\n{ vec3 p = mbLocal / mbCell; '
          + pattern[0] + ' }')
        .replace('#include <roughnessmap_fragment>',
          '#include <roughnessmap_fragment>\n' + pattern[1])
        .replace('#include <normal_fragment_maps>',
          '#include <normal_fragment_maps>\n' + (pattern[2] || ''));
    };
    material.customProgramCacheKey = () => 'multibody-' + kind;
  }
  return material;
}

function buildMesh(spec, radius) {
  const mesh = new THREE.Mesh(buildGeometry(spec, spec.args), buildMaterial(spec, radius));
  mesh.name = spec.name;
  mesh.matrixAutoUpdate = false;       // the matrix comes from the poses
  return mesh;
}

// A 3x4 pose (12 numbers, column-major) into a Matrix4's elements.
function setPose(elements, pose, offset) {
  for (let c = 0; c < 4; c++) {
    elements[4 * c] = pose[offset + 3 * c];
    elements[4 * c + 1] = pose[offset + 3 * c + 1];
    elements[4 * c + 2] = pose[offset + 3 * c + 2];
    elements[4 * c + 3] = c === 3 ? 1 : 0;
  }
}

// The plot below the animation: one band per unit (metres, degrees, ...: each series' unit
// and scale come from Python, angles in degrees as their boxes show them), sharing the time
// axis and the cursor.
function makePlot(canvas, data, onSeek) {
  const empty = { draw() {}, update() {}, bands: () => [] };
  if (!data.plot.length) { canvas.style.display = 'none'; return empty; }
  const bands = [];
  data.plot.forEach((s, j) => {
    const unit = s.unit || '';
    let band = bands.find((b) => b.unit === unit);
    if (!band) { band = { unit, series: [], low: -1, high: 1 }; bands.push(band); }
    band.series.push(j);
  });
  if (bands.length > 2) canvas.style.height = `${75 * bands.length}px`;
  let times = new Float64Array([0, 1]), values = [], t0 = 0, t1 = 1;
  const pad = { left: 52, right: 10, top: 8, bottom: 18, gap: 10 };
  let background = null;

  function size() {
    const ratio = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * ratio));
    const h = Math.max(1, Math.round(canvas.clientHeight * ratio));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; background = null; }
    return ratio;
  }
  const x = (t, w, r) => (pad.left + (t - t0) / (t1 - t0 || 1) * (w / r - pad.left - pad.right)) * r;
  function bandBox(i, h, r) {                  // the band's top and bottom, in canvas pixels
    const inner = h / r - pad.top - pad.bottom, each = (inner - pad.gap * (bands.length - 1)) / bands.length;
    const top = pad.top + i * (each + pad.gap);
    return [top * r, (top + each) * r];
  }
  const y = (band, i, v, h, r) => {
    const [top, bottom] = bandBox(i, h, r);
    return top + (band.high - v) / (band.high - band.low) * (bottom - top);
  };

  function drawBackground(ctx, r) {
    const { width: w, height: h } = canvas;
    ctx.clearRect(0, 0, w, h);
    ctx.font = `${11 * r}px system-ui, sans-serif`;
    bands.forEach((band, b) => {
      ctx.fillStyle = '#9aa3af'; ctx.strokeStyle = '#3a404b'; ctx.lineWidth = r;
      // the axis: its range inside the band, and its unit (else its middle value) between
      const mid = (band.low + band.high) / 2;
      [[band.high, 10], [mid, 4], [band.low, -2]].forEach(([v, shift]) => {
        const py = y(band, b, v, h, r);
        ctx.beginPath(); ctx.moveTo(x(t0, w, r), py); ctx.lineTo(x(t1, w, r), py); ctx.stroke();
        const text = v === mid && band.unit ? band.unit : v.toPrecision(3);
        ctx.fillStyle = v === mid && band.unit ? '#e6e8eb' : '#9aa3af';
        ctx.fillText(text, 4 * r, py + shift * r);
      });
      band.series.forEach((j) => {
        const s = data.plot[j], v = values[j];
        ctx.strokeStyle = s.color; ctx.lineWidth = 1.5 * r; ctx.beginPath();
        for (let i = 0; i < times.length; i++) {
          const px = x(times[i], w, r), py = y(band, b, v[i], h, r);
          if (i) ctx.lineTo(px, py); else ctx.moveTo(px, py);
        }
        ctx.stroke();
      });
    });
    ctx.fillStyle = '#9aa3af';
    ctx.fillText(`${t0.toFixed(1)} s`, x(t0, w, r), h - 4 * r);
    ctx.fillText(`${t1.toFixed(1)} s`, x(t1, w, r) - 34 * r, h - 4 * r);
    let legend = x(t0, w, r) + 50 * r;
    data.plot.forEach((s) => {
      const text = s.unit ? `${s.name} [${s.unit}]` : s.name;
      ctx.fillStyle = s.color; ctx.fillText(text, legend, h - 4 * r);
      legend += (ctx.measureText(text).width + 14 * r);
    });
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

  // New samples: times, and states row-major (times.length x nStates).
  function update(sampleTimes, states, nStates) {
    times = sampleTimes; t0 = times[0]; t1 = times[times.length - 1];
    values = data.plot.map((s) => {
      const v = new Float64Array(times.length), scale = s.scale || 1;
      for (let i = 0; i < times.length; i++) v[i] = scale * states[i * nStates + s.column];
      return v;
    });
    for (const band of bands) {
      let low = Infinity, high = -Infinity;
      for (const j of band.series) for (const u of values[j]) { if (u < low) low = u; if (u > high) high = u; }
      if (!(high > low)) { low -= 1; high += 1; }
      band.low = low; band.high = high;
    }
    background = null;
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
  // what each band shows: its unit, the series in it and the range of its axis
  const described = () => bands.map((b) => ({ unit: b.unit, names: b.series.map((j) => data.plot[j].name),
    low: b.low, high: b.high }));
  return { draw, update, bands: described };
}

// How to frame a motion: every object's centre (in the page's coordinates, y up) at every
// sample time, with its size. Looks along the axis the motion spans least, a little from
// above and the right; the extents across, along and towards that view.
function frameMotion(centres, radii, extra) {
  const k = radii.length, m = centres.length / 3;
  const pts = [], sizes = [];
  for (let i = 0; i < m; i++) { pts.push([centres[3 * i], centres[3 * i + 1], centres[3 * i + 2]]); sizes.push(radii[i % k]); }
  for (const [point, size] of extra) { pts.push(point); sizes.push(size); }
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  pts.forEach((p, i) => { for (let a = 0; a < 3; a++) { lo[a] = Math.min(lo[a], p[a] - sizes[i]); hi[a] = Math.max(hi[a], p[a] + sizes[i]); } });
  const extent = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
  const direction = new THREE.Vector3(...(extent[2] <= extent[0] ? [0.3, 0.25, 1] : [1, 0.25, 0.3])).normalize();
  const right = new THREE.Vector3(0, 1, 0).cross(direction).normalize();
  const up = direction.clone().cross(right);
  const range = (axis) => {
    let a = Infinity, b = -Infinity;
    const proj = pts.map((p) => p[0] * axis.x + p[1] * axis.y + p[2] * axis.z);
    proj.forEach((v, i) => { a = Math.min(a, v - sizes[i]); b = Math.max(b, v + sizes[i]); });
    return { proj, mid: (a + b) / 2 };
  };
  const A = range(right), B = range(up), D = range(direction);
  let halfAcross = 0, halfAlong = 0, front = -Infinity;
  pts.forEach((_, i) => {
    halfAcross = Math.max(halfAcross, Math.abs(A.proj[i] - A.mid) + sizes[i]);
    halfAlong = Math.max(halfAlong, Math.abs(B.proj[i] - B.mid) + sizes[i]);
    front = Math.max(front, D.proj[i] - D.mid + sizes[i]);
  });
  const target = right.clone().multiplyScalar(A.mid).addScaledVector(up, B.mid).addScaledVector(direction, D.mid);
  return { target, direction, halfAcross, halfAlong, front, margin: 1.08, extent, low: lo };
}

function main() {
  const data = JSON.parse($('mb-data').textContent);
  const pyTimes = decode(data.times, Float64Array);
  const nx = data.nStates;
  const pyStates = decode(data.states, Float64Array);
  const k = data.objects.length;
  const t0 = pyTimes[0], t1 = pyTimes[pyTimes.length - 1];
  const python = new runtime.SplineTrajectory(pyTimes, pyStates, nx);
  const pDefault = Float64Array.from(data.p);
  const p = Float64Array.from(data.p);           // the parameters of the motion shown
  const poseOut = new Float64Array(Math.max(code.nPoses, 1));
  const xNow = new Float64Array(Math.max(nx, 1));
  let trajectory = python, source = 'python';

  const canvas = $('mb-canvas');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color('#2b3038');
  // The scene's frame, turned so that its `up` is the page's +y.
  const world = new THREE.Group();
  world.matrixAutoUpdate = false;
  world.matrix.fromArray(data.up);
  scene.add(world);
  const upMatrix = new THREE.Matrix4().fromArray(data.up);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);   // home() sets near, far
  scene.add(camera);
  const lamp = new THREE.DirectionalLight(0xffffff, 2.2);
  lamp.position.set(1, 2, 3);
  let lights = [];
  if (data.lights.length) {
    scene.add(new THREE.HemisphereLight(0xffffff, 0x50586a, 0.6));
    lights = data.lights.map((spec) => {
      const light = new THREE.PointLight(spec.color, 2.5, 0, 0);   // no fall-off
      light.name = spec.name;
      world.add(light);
      return light;
    });
  } else {
    scene.add(new THREE.HemisphereLight(0xffffff, 0x50586a, 1.4));
    camera.add(lamp);                          // lit from the viewer's side, whatever the view
  }

  const meshes = data.objects.map((spec, j) => buildMesh(spec, data.radii[j]));
  meshes.forEach((mesh) => world.add(mesh));
  const arrows = data.arrows ? multibodyArrows.makeArrows(data.arrows, world)   // static/arrows.js
    : { update() {}, rescale() {}, state: () => [] };
  python.events = data.arrows && data.arrows.rows;
  const shapeArgs = new Float64Array(Math.max(1, ...data.objects.map(
    (spec) => spec.liveArgs ? spec.liveArgs[0] + spec.liveArgs[1] : 0)));
  let sizedFor = Float64Array.from(p);
  function resize_shapes() {                     // shapes sized by constants (live pages)
    if (p.every((v, i) => v === sizedFor[i])) return;
    sizedFor = Float64Array.from(p);
    code.shapeArgs(p, shapeArgs);
    data.objects.forEach((spec, j) => {
      if (!spec.liveArgs) return;
      const [offset, count] = spec.liveArgs;
      const args = Array.from(shapeArgs.subarray(offset, offset + count));
      meshes[j].geometry.dispose();
      meshes[j].geometry = buildGeometry(spec, args);
    });
  }

  if (data.axes) {
    const L = data.axes, origin = new THREE.Vector3();
    [[1, 0, 0, 0xe5534b], [0, 1, 0, 0x57ab5a], [0, 0, 1, 0x539bf5]].forEach(([a, b, c, color]) =>
      world.add(new THREE.ArrowHelper(new THREE.Vector3(a, b, c), origin, L, color, 0.2 * L, 0.1 * L)));
  }

  const userCameras = data.cameras.map((spec) => {
    const cam = spec.type === 'orthographic'
      ? new THREE.OrthographicCamera(-1, 1, 1, -1, spec.near, spec.far)
      : new THREE.PerspectiveCamera(spec.fov, 1, spec.near, spec.far);
    cam.name = spec.name;
    cam.matrixAutoUpdate = false;            // rides on its frame and point
    world.add(cam);
    return cam;
  });

  // -- samples of the motion: for trails, the plot and framing -------------------------
  let drawTimes = pyTimes, sampled = null;
  const trailLines = data.trails.map((trail) => {
    const geometry = new THREE.BufferGeometry();
    const line = new THREE.Line(geometry, new THREE.LineBasicMaterial({ color: trail.color }));
    line.frustumCulled = false;
    line.name = trail.name;
    world.add(line);
    return geometry;
  });
  function posesAt(t) {
    trajectory.stateAt(t, xNow);
    code.poses(t, xNow, p, poseOut);
    return poseOut;
  }
  function toPage(x, y, z) {                 // scene coordinates -> the page's (y up)
    const e = upMatrix.elements;
    return [e[0] * x + e[4] * y + e[8] * z, e[1] * x + e[5] * y + e[9] * z, e[2] * x + e[6] * y + e[10] * z];
  }
  // The trails, from the interpolated motion: between two samples, halved (at least once)
  // until the midpoint is within 1/2000 of the size seen (the motion's, or a followed
  // mechanism's) of the chord, so that a fast motion's trail is a curve, not the polygon of
  // its output times; at most 256 pieces between two samples, and about 2e5 points in all.
  // Each buffer has one vertex more, where drawTrails() puts the point at the time shown.
  let trailTimes = new Float64Array(0), trailVertices = [], trailHead = [];
  function sampleTrails(size) {
    const nt = data.trails.length;
    if (!nt) return;
    const tol = 5e-4 * Math.max(size, 1e-12);
    const maxDepth = Math.max(1, Math.min(8, Math.floor(Math.log2(2e5 / drawTimes.length))));
    const at = (t) => {
      const pose = posesAt(t), v = new Float64Array(3 * nt);
      data.trails.forEach((trail, j) => v.set(pose.subarray(trail.offset, trail.offset + 3), 3 * j));
      return v;
    };
    const times = [], points = [];
    const refine = (ta, pa, tb, pb, depth) => {
      if (depth >= maxDepth) return;
      const tm = 0.5 * (ta + tb), pm = at(tm);
      let off = 0;
      for (let c = 0; c < 3 * nt; c++) off = Math.max(off, Math.abs(pm[c] - 0.5 * (pa[c] + pb[c])));
      if (depth > 0 && off <= tol) return;
      refine(ta, pa, tm, pm, depth + 1);
      times.push(tm); points.push(pm);
      refine(tm, pm, tb, pb, depth + 1);
    };
    let a = at(drawTimes[0]);
    times.push(drawTimes[0]); points.push(a);
    for (let i = 0; i + 1 < drawTimes.length; i++) {
      const b = at(drawTimes[i + 1]);
      if (drawTimes[i + 1] > drawTimes[i]) refine(drawTimes[i], a, drawTimes[i + 1], b, 0);
      times.push(drawTimes[i + 1]); points.push(b);
      a = b;
    }
    const m = times.length;
    trailTimes = Float64Array.from(times);
    trailVertices = data.trails.map((_, j) => {
      const vertices = new Float32Array(3 * m);
      points.forEach((v, i) => vertices.set(v.subarray(3 * j, 3 * j + 3), 3 * i));
      const buffer = new Float32Array(3 * (m + 1));
      buffer.set(vertices);
      trailLines[j].setAttribute('position', new THREE.BufferAttribute(buffer, 3));
      return vertices;
    });
    trailHead = data.trails.map(() => -1);
  }
  function drawTrails(pose, t) {               // up to the time shown, ending where it is
    if (!trailTimes.length) return;
    const drawn = t < trailTimes[0] ? 0 : indexAt(trailTimes, t) + 1;
    data.trails.forEach((trail, j) => {
      const attribute = trailLines[j].attributes.position, buffer = attribute.array;
      attribute.clearUpdateRanges();
      const before = trailHead[j];
      if (before >= 0 && before !== drawn && before < trailTimes.length) {
        buffer.set(trailVertices[j].subarray(3 * before, 3 * before + 3), 3 * before);   // its own again
        attribute.addUpdateRange(3 * before, 3);
      }
      buffer.set(pose.subarray(trail.offset, trail.offset + 3), 3 * drawn);
      attribute.addUpdateRange(3 * drawn, 3);
      attribute.needsUpdate = true;
      trailHead[j] = drawn;
      trailLines[j].setDrawRange(0, drawn + 1);
    });
  }
  function sample() {
    const n = drawTimes.length;
    const states = new Float64Array(n * nx), centres = new Float64Array(n * k * 3);
    for (let i = 0; i < n; i++) {
      const pose = posesAt(drawTimes[i]);
      states.set(xNow.subarray(0, nx), i * nx);
      for (let j = 0; j < k; j++) {
        const c = toPage(pose[12 * j + 9], pose[12 * j + 10], pose[12 * j + 11]);
        centres.set(c, 3 * (i * k + j));
      }
    }
    const extra = [];
    if (data.axes) {
      extra.push([[0, 0, 0], 0.1 * data.axes]);
      for (const v of [[1, 0, 0], [0, 1, 0], [0, 0, 1]]) extra.push([toPage(...v.map((a) => a * data.axes)), 0.1 * data.axes]);
    }
    // Following the mechanism: its centre at each time and how far it reaches from it.
    let reach = 0;
    const centroid = new Float64Array(n * 3);
    for (let i = 0; i < n; i++) {
      for (let j = 0; j < k; j++) for (let a = 0; a < 3; a++) centroid[3 * i + a] += centres[3 * (i * k + j) + a] / k;
      for (let j = 0; j < k; j++) {
        const d = Math.hypot(centres[3 * (i * k + j)] - centroid[3 * i], centres[3 * (i * k + j) + 1] - centroid[3 * i + 1],
          centres[3 * (i * k + j) + 2] - centroid[3 * i + 2]);
        reach = Math.max(reach, d + data.radii[j]);
      }
    }
    sampled = { states, centres, centroid, reach, fit: frameMotion(centres, data.radii, extra) };
    arrows.rescale(trajectory.events, drawTimes, posesAt, Math.max(...sampled.fit.extent), t0, t1);
    sampleTrails(Math.min(Math.max(...sampled.fit.extent), 10 * reach));
    plot.update(drawTimes, states, nx);
  }

  // -- views ---------------------------------------------------------------------------
  const controls = new OrbitControls(camera, canvas);
  controls.enableDamping = true;
  let userMoved = false, view = 'fit', activeCamera = camera;
  controls.addEventListener('start', () => { userMoved = true; });
  controls.addEventListener('change', () => requestRender());
  const grid = new THREE.GridHelper(1, 10, 0x59606d, 0x3a404b);
  grid.visible = false;
  scene.add(grid);

  const viewSelect = $('mb-view');
  const views = [['fit', 'whole motion'], ['follow', 'follow the mechanism'],
    ...data.objects.map((o) => [`follow:${o.name}`, `follow ${o.name}`]),
    ...data.cameras.map((c) => [c.name, `camera ${c.name}`])];
  for (const [value, label] of views) {
    const option = document.createElement('option');
    option.value = value; option.textContent = label;
    viewSelect.appendChild(option);
  }
  function followPoint(t, out) {              // where a follow view looks at time t
    const pose = posesAt(t);
    if (view === 'follow') {
      out.set(0, 0, 0);
      for (let j = 0; j < k; j++) out.add(new THREE.Vector3(...toPage(pose[12 * j + 9], pose[12 * j + 10], pose[12 * j + 11])));
      return out.multiplyScalar(1 / k);
    }
    const j = data.objects.findIndex((o) => `follow:${o.name}` === view);
    return out.set(...toPage(pose[12 * j + 9], pose[12 * j + 10], pose[12 * j + 11]));
  }
  const following = () => view.startsWith('follow');
  function home() {
    controls.enableDamping = false;
    controls.update();                 // drop what is left of a damped drag
    const fit = sampled.fit, aspect = camera.aspect;
    const tangent = Math.tan(camera.fov * Math.PI / 360);
    let distance;
    if (following()) {
      const reach = view === 'follow' ? sampled.reach : (() => {
        // the whole mechanism, seen from the followed object
        const j = data.objects.findIndex((o) => `follow:${o.name}` === view);
        let r = 0;
        const c = sampled.centres;
        for (let i = 0; i < drawTimes.length; i++) {
          for (let q = 0; q < k; q++) {
            r = Math.max(r, Math.hypot(c[3 * (i * k + q)] - c[3 * (i * k + j)], c[3 * (i * k + q) + 1] - c[3 * (i * k + j) + 1],
              c[3 * (i * k + q) + 2] - c[3 * (i * k + j) + 2]) + data.radii[q]);
          }
        }
        return r;
      })();
      distance = fit.margin * Math.max(reach / tangent, reach / (tangent * aspect), 1e-3) + reach;
      followPoint(time, controls.target);
      // a floor under the motion, so that travel shows
      const size = Math.max(fit.extent[0], fit.extent[2]) + 8 * reach;
      grid.scale.setScalar(size);
      grid.position.set(fit.target.x, fit.low[1], fit.target.z);
      grid.visible = true;
    } else {
      distance = fit.margin * Math.max(fit.halfAlong / tangent,
        fit.halfAcross / (tangent * aspect), 1e-3) + fit.front;
      controls.target.copy(fit.target);
      grid.visible = false;
    }
    camera.near = distance / 100;
    camera.far = distance * 100 + fit.extent.reduce((a, b) => a + b, 0);
    camera.updateProjectionMatrix();
    camera.position.copy(fit.direction).multiplyScalar(distance).add(controls.target);
    camera.up.set(0, 1, 0);
    controls.update();
    controls.enableDamping = true;
    userMoved = false;
  }
  function setView(name) {
    if (!views.some(([value]) => value === name)) {
      throw new Error(`no view named ${name} (the views are: ${views.map(([v]) => v).join(', ')})`);
    }
    view = name;
    viewSelect.value = name;
    const j = data.cameras.findIndex((c) => c.name === name);
    activeCamera = j >= 0 ? userCameras[j] : camera;
    controls.enabled = j < 0;
    if (!data.lights.length) activeCamera.add(lamp);
    aspectChanged();
    if (j < 0) home(); else grid.visible = false;
    moveTo(time);
    render();
  }
  function aspectChanged() {
    const aspect = camera.aspect;
    userCameras.forEach((cam) => {
      if (cam.isOrthographicCamera) {
        const fit = sampled.fit;
        const half = fit.margin * Math.max(fit.halfAlong, fit.halfAcross / aspect);
        cam.top = half; cam.bottom = -half; cam.left = -half * aspect; cam.right = half * aspect;
      } else {
        cam.aspect = aspect;
      }
      cam.updateProjectionMatrix();
    });
  }

  // -- time --------------------------------------------------------------------------
  let time = t0, index = 0, playing = false, last = null;
  const slider = $('mb-slider'), label = $('mb-time'), playButton = $('mb-play');
  slider.min = t0; slider.max = t1; slider.value = t0;
  const speed = $('mb-speed'), loop = $('mb-loop');

  function indexAt(times, t) {            // the last sample time at or before t
    let lo = 0, hi = times.length - 1;
    if (t >= times[hi]) return hi;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }
  const followed = new THREE.Vector3();
  function pose(t) {
    const out = posesAt(t);
    for (let j = 0; j < k; j++) {
      setPose(meshes[j].matrix.elements, out, 12 * j);
      meshes[j].matrixWorldNeedsUpdate = true;
    }
    data.cameras.forEach((spec, j) => {
      setPose(userCameras[j].matrix.elements, out, spec.offset);
      userCameras[j].matrixWorldNeedsUpdate = true;
    });
    data.lights.forEach((spec, j) => lights[j].position.fromArray(out, spec.offset));
    arrows.update(out, t);
    drawTrails(out, t);
    if (following() && activeCamera === camera) {
      followPoint(t, followed).sub(controls.target);
      controls.target.add(followed);
      camera.position.add(followed);
    }
  }

  const plot = makePlot($('mb-plot'), data, (t) => setTime(t));
  function moveTo(t) {             // everything but the 3D view, which render() draws
    time = Math.min(t1, Math.max(t0, t));
    index = indexAt(pyTimes, time);
    pose(time);
    slider.value = time;
    label.textContent = `t = ${time.toFixed(3)} s / ${t1.toFixed(3)} s`;
    plot.draw(time);
  }
  function setTime(t) {
    if (typeof t !== 'number' || Number.isNaN(t)) {
      throw new TypeError(`setTime needs a time in seconds (a number), not ${String(t)}`);
    }
    moveTo(t);
    render();                      // at once: a caller may read the canvas next
  }

  function setPlaying(on) {
    playing = on; last = null;
    if (on && time >= t1) setTime(t0);
    playButton.innerHTML = on ? '&#10074;&#10074; Pause' : '&#9654; Play';
    if (on) requestRender();
  }
  playButton.addEventListener('click', () => setPlaying(!playing));
  slider.addEventListener('input', () => setTime(parseFloat(slider.value)));
  $('mb-home').addEventListener('click', () => { if (activeCamera === camera) home(); render(); });
  viewSelect.addEventListener('change', () => setView(viewSelect.value));
  window.addEventListener('keydown', (e) => {
    if (['INPUT', 'SELECT', 'TEXTAREA'].includes(e.target.tagName)) return;
    if (e.code === 'Space') { e.preventDefault(); setPlaying(!playing); }
    if (e.code === 'ArrowRight' || e.code === 'ArrowLeft') {   // one output time on or back
      e.preventDefault();
      setPlaying(false);
      setTime(pyTimes[Math.min(pyTimes.length - 1, Math.max(0, index + (e.code === 'ArrowRight' ? 1 : -1)))]);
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
      aspectChanged();
      if (!userMoved && activeCamera === camera) { home(); pose(time); }
    }
  }
  function render() { resize(); renderer.render(scene, activeCamera); }
  new ResizeObserver(() => { render(); plot.draw(time); }).observe($('mb-stage'));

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
    if (controls.enabled && controls.update()) changed = true;   // true while damping
    if (changed) render();
    if (playing || changed) requestRender();
  }

  // A motion to show: the Python result, or the browser's.
  function useTrajectory(next, kind) {
    trajectory = next; source = kind;
    drawTimes = kind === 'python' ? pyTimes : (() => {
      const n = Math.max(200, pyTimes.length);
      const out = new Float64Array(n);
      for (let i = 0; i < n; i++) out[i] = t0 + (t1 - t0) * i / (n - 1);
      out[n - 1] = t1;
      return out;
    })();
    resize_shapes();
    sample();
    if (activeCamera !== camera) aspectChanged();
    moveTo(time);
    render();
  }

  if (data.thinned) {
    const note = $('mb-note');
    note.textContent = `drawing ${data.thinned.shown} of ${data.thinned.total} output times, ` +
      'interpolated (max_frames)';
    note.style.display = 'block';
  }

  const live = makeLive(data, {
    p, pDefault, t0, t1, python,
    show: (next, kind, pValues) => { p.set(pValues); useTrajectory(next, kind); },
    warm: (dense) => {                        // the poses along a motion, not shown
      const x = new Float64Array(nx), out = new Float64Array(poseOut.length);
      for (let i = 0; i < 2 * pyTimes.length; i++) {
        const t = t0 + (t1 - t0) * i / (2 * pyTimes.length - 1);
        dense.stateAt(t, x);
        code.poses(t, x, p, out);
      }
    },
  });

  const api = {
    duration: t1 - t0,
    start: t0,
    times: Array.from(pyTimes),
    names: meshes.map((m) => m.name),
    views: views.map(([value]) => value),
    setTime,
    time: () => time,
    index: () => index,
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    playing: () => playing,
    // An object's pose in the scene's frame (column-major 4x4), at the time shown.
    matrix(name) {
      const mesh = meshes.find((m) => m.name === name);
      if (!mesh) throw new Error(`no object named ${name}`);
      return Array.from(mesh.matrix.elements);
    },
    // The same in the page's coordinates (after turning the scene's up to +y).
    worldMatrix(name) {
      const mesh = meshes.find((m) => m.name === name);
      if (!mesh) throw new Error(`no object named ${name}`);
      scene.updateMatrixWorld(true);
      return Array.from(mesh.matrixWorld.elements);
    },
    stateAt(t) { return Array.from(trajectory.stateAt(t, new Float64Array(nx))); },
    arrows: () => arrows.state(),
    plotAxes: () => plot.bands(),
    source: () => source,
    setView,
    view: () => view,
    // Draw the motion at t now, deterministically (what save_video records).
    renderAt(t) {
      setPlaying(false);
      controls.enableDamping = false;
      setTime(t);
    },
    videoMode(on) {
      document.body.classList.toggle('mb-video', !!on);
      render();
    },
    render,
    THREE, renderer, scene, world, camera, controls, activeCamera: () => activeCamera,
  };
  Object.defineProperties(api, Object.getOwnPropertyDescriptors(live.api));   // getters stay live
  window.multibodyViewer = api;
  useTrajectory(python, 'python');
  resize();
  setView(data.view || (sampled.fit && Math.max(...sampled.fit.extent) > 12 * sampled.reach ? 'follow' : 'fit'));
  setTime(t0);
  if (data.autoplay) setPlaying(true);
}

// -- the live part: sliders, re-simulation in the browser ---------------------------------
function makeLive(data, view) {
  const panel = $('mb-panel'), badge = $('mb-badge'), message = $('mb-live-message');
  const none = {
    api: {
      live: { available: false, reason: data.live ? data.live.reason : 'not a live page' },
      parameters: [],
      lastSimulationMs: null,
      setParameter() { return Promise.reject(new Error('this page cannot re-simulate: ' + (data.live ? data.live.reason : 'it was written without live=True'))); },
    },
  };
  if (!data.live) return none;
  panel.style.display = 'block';
  if (!data.live.available) {
    badge.textContent = 'Python result';
    message.textContent = data.live.reason;
    $('mb-live-buttons').style.display = 'none';
    return none;
  }
  return multibodyLive.make(data, view, panel, badge, message);   // static/live.js
}

try { main(); } catch (error) { showError(error); }
