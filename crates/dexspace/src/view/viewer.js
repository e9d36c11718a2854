// dexspace viewer: draws the data object of the `dexspace-data` JSON script with three.js.
// World frame, metres, z up; angles in degrees. See src/view/mod.rs for the data layout.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('dexspace-data').textContent);
  const $ = (id) => document.getElementById(id);

  function bytes(b64) {
    const text = atob(b64);
    const out = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) out[i] = text.charCodeAt(i);
    return out;
  }
  const floats = (b64) => new Float32Array(bytes(b64).buffer);

  const N = data.cubes.count;
  const A = data.attitudes.count;
  const BPC = data.cubes.bytes_per_cube;
  const centres = floats(data.cubes.centres);
  const dex = floats(data.cubes.dexterity);
  const reached = bytes(data.cubes.reached);
  const euler = floats(data.attitudes.euler_deg);
  const toolZ = floats(data.attitudes.tool_z);
  const voxel = data.voxel;
  const isReached = (cube, a) => (reached[cube * BPC + (a >> 3)] >> (a & 7)) & 1;
  // Colour by the map's quality when the page carries one (NaN: no solution, low end).
  const quality = data.cubes.quality;
  const qv = quality ? floats(quality.values) : null;
  const shade = (i) => (qv ? (isNaN(qv[i]) ? 0 : (qv[i] - quality.low) / (quality.high - quality.low)) : dex[i]);

  // Viridis: the page's stops (sRGB), interpolated in sRGB like the CSS colour bar.
  const stops = data.colormap.map((h) => [1, 3, 5].map((k) => parseInt(h.substr(k, 2), 16) / 255));
  function viridis(t, color) {
    const x = Math.min(Math.max(t, 0), 1) * (stops.length - 1);
    const i = Math.min(Math.floor(x), stops.length - 2);
    const f = x - i;
    const c = [0, 1, 2].map((k) => stops[i][k] + (stops[i + 1][k] - stops[i][k]) * f);
    return color.setRGB(c[0], c[1], c[2], 'srgb');
  }
  $('colorbar').style.background = 'linear-gradient(to top, ' + data.colormap.join(', ') + ')';
  $('title').textContent = data.title;
  if (quality) {
    $('colorbar-title').textContent = quality.symbol;
    const spans = $('colorbar-labels').children;
    for (let k = 0; k < spans.length; k++) {
      spans[k].textContent = (quality.high - (k / (spans.length - 1)) * (quality.high - quality.low)).toPrecision(3);
    }
  }
  $('subtitle').textContent =
    `${N} cubes of ${voxel} m · ${A} attitudes (${data.attitudes.spec}) · mean D ${data.mean_dexterity.toFixed(3)}` +
    (quality ? ` · coloured by the best ${quality.label}` : '');

  // Scene, camera (z up) and controls.
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio);
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.setClearColor(0xf4f5f7);
  $('scene').appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const lo = new THREE.Vector3(...data.bounds[0]).subScalar(voxel / 2);
  const hi = new THREE.Vector3(...data.bounds[1]).addScalar(voxel / 2);
  const centre = lo.clone().add(hi).multiplyScalar(0.5);
  const radius = Math.max(hi.clone().sub(lo).length() / 2, voxel);
  const camera = new THREE.PerspectiveCamera(35, window.innerWidth / window.innerHeight, radius / 100, radius * 20);
  camera.up.set(0, 0, 1);
  // The cube set's bounding box is mostly corners; 0.8 of its circumscribed sphere fills the view.
  const distance = (0.8 * radius) / Math.sin((35 / 2) * Math.PI / 180);
  camera.position.copy(centre).add(new THREE.Vector3(1.25, -1.9, 0.95).normalize().multiplyScalar(distance));
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.copy(centre);
  controls.update();
  scene.add(new THREE.AmbientLight(0xffffff, 1.1));
  const sun = new THREE.DirectionalLight(0xffffff, 1.9);
  sun.position.set(0.4, -0.6, 1.0);
  camera.add(sun);
  scene.add(camera);

  let renderPending = false;
  function requestRender() {
    if (renderPending) return;
    renderPending = true;
    requestAnimationFrame(() => {
      renderPending = false;
      renderer.render(scene, camera);
      if (document.body.dataset.status === 'loading') document.body.dataset.status = 'ready';
    });
  }
  controls.addEventListener('change', requestRender);
  window.addEventListener('resize', () => {
    camera.aspect = window.innerWidth / window.innerHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(window.innerWidth, window.innerHeight);
    requestRender();
  });

  // Axes at the origin: x red, y green, z blue, one cube long.
  {
    const g = new THREE.BufferGeometry();
    const L = Math.max(voxel * 2, radius / 8);
    g.setAttribute('position', new THREE.Float32BufferAttribute([0, 0, 0, L, 0, 0, 0, 0, 0, 0, L, 0, 0, 0, 0, 0, 0, L], 3));
    g.setAttribute('color', new THREE.Float32BufferAttribute([1, 0, 0, 1, 0, 0, 0, 0.6, 0, 0, 0.6, 0, 0, 0, 1, 0, 0, 1], 3));
    scene.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true })));
  }

  // The cubes: one instanced box per visible cube.
  const cubeMaterial = new THREE.MeshLambertMaterial({ color: 0xffffff });
  const cubes = new THREE.InstancedMesh(new THREE.BoxGeometry(voxel * 0.9, voxel * 0.9, voxel * 0.9), cubeMaterial, Math.max(N, 1));
  const visible = new Int32Array(Math.max(N, 1));
  const matrix = new THREE.Matrix4();
  const color = new THREE.Color();
  for (let i = 0; i < N; i++) cubes.setColorAt(i, viridis(shade(i), color));
  scene.add(cubes);
  const collision = dexspaceCollision(THREE, { scene, data, requestRender, centre, radius, panel: $('controls'), legend: $('legend') }); // @collision

  const state = { dmin: 0, cut: [null, null, null], pinned: -1 };
  const axes = ['x', 'y', 'z'];
  const eps = voxel * 1e-3;
  function shown(i) {
    if (dex[i] < state.dmin - 1e-6) return false;
    for (let k = 0; k < 3; k++) {
      const c = state.cut[k];
      if (c && (c.side > 0 ? centres[3 * i + k] > c.value + eps : centres[3 * i + k] < c.value - eps)) return false;
    }
    return true;
  }
  function updateCubes() {
    let n = 0;
    for (let i = 0; i < N; i++) {
      if (!shown(i)) continue;
      matrix.makeTranslation(centres[3 * i], centres[3 * i + 1], centres[3 * i + 2]);
      cubes.setMatrixAt(n, matrix);
      cubes.setColorAt(n, viridis(shade(i), color));
      visible[n++] = i;
    }
    cubes.count = n;
    cubes.instanceMatrix.needsUpdate = true;
    if (cubes.instanceColor) cubes.instanceColor.needsUpdate = true;
    cubes.computeBoundingSphere();
    $('cube-count').textContent = `${n} of ${N} cubes shown`;
    requestRender();
  }

  // Controls: D threshold, cuts, opacity.
  const hash = new URLSearchParams(window.location.hash.slice(1));
  const num = (key) => (hash.has(key) && isFinite(parseFloat(hash.get(key))) ? parseFloat(hash.get(key)) : null);
  function setThreshold(v) {
    state.dmin = v;
    $('dmin').value = v;
    $('dmin-value').textContent = v.toFixed(2);
    $('threshold-mark').style.top = 80 + 240 * (1 - v) + 'px';
  }
  $('dmin').addEventListener('input', (e) => { setThreshold(parseFloat(e.target.value)); updateCubes(); });
  setThreshold(num('dmin') ?? 0);
  axes.forEach((name, k) => {
    const slider = $(name);
    const side = $(name + '-side');
    slider.min = data.bounds[0][k];
    slider.max = data.bounds[1][k];
    slider.step = voxel;
    let sign = 1;
    function apply() {
      const v = parseFloat(slider.value);
      const inactive = sign > 0 ? v >= data.bounds[1][k] - eps : v <= data.bounds[0][k] + eps;
      state.cut[k] = inactive ? null : { value: v, side: sign };
      side.textContent = sign > 0 ? '≤' : '≥';
      $(name + '-value').textContent = inactive ? '(none)' : `${sign > 0 ? '≤' : '≥'} ${v.toFixed(2)} m`;
    }
    slider.addEventListener('input', () => { apply(); updateCubes(); });
    side.addEventListener('click', () => {
      sign = -sign;
      slider.value = sign > 0 ? data.bounds[1][k] : data.bounds[0][k];
      apply();
      updateCubes();
    });
    if (num(name + 'min') !== null) { sign = -1; slider.value = num(name + 'min'); }
    else if (num(name + 'max') !== null) slider.value = num(name + 'max');
    else slider.value = data.bounds[1][k];
    apply();
  });
  function setOpacity(v) {
    cubeMaterial.opacity = v;
    cubeMaterial.transparent = v < 1;
    cubeMaterial.depthWrite = v >= 1;
    cubeMaterial.needsUpdate = true;
    $('opacity-value').textContent = v.toFixed(2);
    requestRender();
  }
  $('opacity').addEventListener('input', (e) => setOpacity(parseFloat(e.target.value)));
  setOpacity(1);

  // Segments as instanced unit cylinders (axis y) placed between two points.
  const unitY = new THREE.Vector3(0, 1, 0);
  const qRot = new THREE.Quaternion();
  const vA = new THREE.Vector3();
  const vB = new THREE.Vector3();
  const vScale = new THREE.Vector3();
  function placeSegment(mesh, i, a, b, r) {
    vA.set(a[0], a[1], a[2]);
    vB.set(b[0], b[1], b[2]);
    const d = vB.clone().sub(vA);
    const len = d.length();
    qRot.setFromUnitVectors(unitY, len > 0 ? d.divideScalar(len) : unitY);
    vScale.set(len > 0 ? r : 0, len, len > 0 ? r : 0);
    matrix.compose(vA.add(vB).multiplyScalar(0.5), qRot, vScale);
    mesh.setMatrixAt(i, matrix);
  }
  function placeBall(mesh, i, p, r) {
    qRot.identity();
    vScale.set(r, r, r);
    matrix.compose(vA.set(p[0], p[1], p[2]), qRot, vScale);
    mesh.setMatrixAt(i, matrix);
  }
  const tube = new THREE.CylinderGeometry(1, 1, 1, 12);
  const ball = new THREE.SphereGeometry(1, 16, 12);
  const size = Math.min(voxel, radius / 20);
  // Paths and the arm are drawn over the cubes so they stay visible inside the shell.
  const onTop = (mesh) => { mesh.renderOrder = 2; mesh.material.depthTest = false; return mesh; };
  const flat = (c) => new THREE.MeshBasicMaterial({ color: c });

  // Plans.
  const palette = ['#d62728', '#1f77b4', '#ff7f0e', '#9467bd', '#8c564b', '#e377c2', '#17becf'];
  data.plans.forEach((plan, p) => {
    const c = palette[p % palette.length];
    const pts = plan.points;
    const segs = Math.max(pts.length - 1, 1);
    const tubes = onTop(new THREE.InstancedMesh(tube, flat(c), segs));
    for (let i = 0; i < segs; i++) placeSegment(tubes, i, pts[i], pts[Math.min(i + 1, pts.length - 1)], size * 0.1);
    scene.add(tubes);
    const dots = onTop(new THREE.InstancedMesh(ball, flat(c), pts.length));
    pts.forEach((q, i) => placeBall(dots, i, q, size * 0.16));
    scene.add(dots);
    const ends = [[pts[0], '#2ca02c'], [pts[pts.length - 1], '#d62728']];
    ends.forEach(([q, col]) => {
      const m = onTop(new THREE.InstancedMesh(ball, flat(col), 1));
      placeBall(m, 0, q, size * 0.36);
      scene.add(m);
    });
    const row = document.createElement('div');
    row.innerHTML = `<i style="background:${c}"></i><span></span>`;
    row.lastChild.textContent = `${plan.name}: ${pts.length} waypoints, ${plan.length.toFixed(2)} m`;
    $('legend').appendChild(row);
  });
  if (data.plans.length) {
    const row = document.createElement('div');
    row.textContent = 'start ● green · goal ● red';
    $('legend').appendChild(row);
  }

  // The trajectory: the arm at one sample, and the tool path.
  const traj = data.trajectory;
  if (traj) {
    const P = traj.points_per_sample;
    const pts = floats(traj.points);
    const s = floats(traj.s);
    const q = floats(traj.q_display);
    const J = traj.joint_labels.length;
    const point = (k, j) => [pts[(k * P + j) * 3], pts[(k * P + j) * 3 + 1], pts[(k * P + j) * 3 + 2]];
    const links = onTop(new THREE.InstancedMesh(tube, flat('#2b2f3a'), P - 1));
    const joints = onTop(new THREE.InstancedMesh(ball, flat('#ffffff'), P));
    for (let j = 0; j < P; j++) {
      const locked = j >= 1 && j <= J && traj.locked.includes(j - 1);
      const col = j === 0 ? '#000000' : j === P - 1 ? '#ff7f0e' : locked ? '#d62728' : '#4a5060';
      joints.setColorAt(j, color.set(col));
    }
    scene.add(links, joints);
    const path = new THREE.BufferGeometry();
    const toolPath = [];
    for (let k = 0; k < traj.samples; k++) toolPath.push(...point(k, P - 1));
    path.setAttribute('position', new THREE.Float32BufferAttribute(toolPath, 3));
    const pathLine = new THREE.Line(path, new THREE.LineBasicMaterial({ color: '#ff7f0e', depthTest: false }));
    pathLine.renderOrder = 2;
    scene.add(pathLine);
    const slider = $('sample');
    slider.max = traj.samples - 1;
    function showSample(k) {
      for (let j = 0; j + 1 < P; j++) placeSegment(links, j, point(k, j), point(k, j + 1), size * 0.16);
      for (let j = 0; j < P; j++) placeBall(joints, j, point(k, j), size * (j === 0 || j === P - 1 ? 0.3 : 0.26));
      links.instanceMatrix.needsUpdate = true;
      joints.instanceMatrix.needsUpdate = true;
      links.computeBoundingSphere();
      joints.computeBoundingSphere();
      const tool = point(k, P - 1);
      $('sample-value').textContent = `${k + 1} of ${traj.samples}`;
      const qs = traj.joint_labels.map((label, j) => {
        const v = q[k * J + j];
        const unit = traj.revolute[j] ? '°' : ' m';
        return `${label} ${v.toFixed(1)}${unit}${traj.locked.includes(j) ? ' (locked)' : ''}`;
      });
      $('sample-info').textContent =
        `s = ${s[k].toFixed(3)} m · tool (${tool.map((v) => v.toFixed(2)).join(', ')}) m\n` + qs.join(', ');
      $('sample-info').style.whiteSpace = 'pre-line';
      collision.pose(k); // @collision
      requestRender();
    }
    slider.addEventListener('input', () => showSample(parseInt(slider.value, 10)));
    let playing = false;
    const stride = Math.max(1, Math.round(traj.samples / 600));
    function step() {
      if (!playing) return;
      const next = parseInt(slider.value, 10) + stride;
      slider.value = next >= traj.samples ? 0 : next;
      showSample(parseInt(slider.value, 10));
      requestAnimationFrame(step);
    }
    $('play').addEventListener('click', () => {
      playing = !playing;
      $('play').textContent = playing ? '❚❚' : '▶';
      if (playing) requestAnimationFrame(step);
    });
    $('trajectory-controls').style.display = '';
    const first = num('sample');
    slider.value = first === null ? 0 : Math.min(Math.max(Math.round(first), 0), traj.samples - 1);
    showSample(parseInt(slider.value, 10));
    const row = document.createElement('div');
    row.innerHTML = '<i style="background:#2b2f3a"></i><span></span>';
    row.lastChild.textContent = `arm along ${traj.name} (locked joints red, tool path orange)`;
    $('legend').appendChild(row);
  }
  if (!traj) collision.pose(0); // @collision

  // Hover and click: a cube's centre, D and reached attitudes; a click pins it and
  // draws the reached attitudes' tool z-axes.
  const outline = new THREE.LineSegments(
    new THREE.EdgesGeometry(new THREE.BoxGeometry(voxel, voxel, voxel)),
    new THREE.LineBasicMaterial({ color: '#d62728', depthTest: false }));
  outline.renderOrder = 3;
  outline.visible = false;
  scene.add(outline);
  const arrows = new THREE.LineSegments(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: '#111111', depthTest: false }));
  arrows.renderOrder = 3;
  scene.add(arrows);
  function showInfo(cube) {
    const info = $('info');
    if (cube < 0) { info.style.display = 'none'; outline.visible = false; requestRender(); return; }
    const c = [0, 1, 2].map((k) => centres[3 * cube + k]);
    const list = [];
    for (let a = 0; a < A; a++) if (isReached(cube, a)) list.push(a);
    const rows = list.map((a) => `<tr><td>${a}</td><td>${euler[3 * a].toFixed(1)}</td><td>${euler[3 * a + 1].toFixed(1)}</td><td>${euler[3 * a + 2].toFixed(1)}</td></tr>`);
    info.innerHTML =
      `<b>cube ${cube}${state.pinned === cube ? ' (pinned: click elsewhere to release)' : ''}</b><br>` +
      `centre (${c.map((v) => v.toFixed(3)).join(', ')}) m<br>` +
      `D = ${dex[cube].toFixed(3)}: ${list.length} of ${A} attitudes reached<br>` +
      (qv ? `best ${quality.label} = ${isNaN(qv[cube]) ? 'none' : qv[cube].toPrecision(4)}<br>` : '') +
      (list.length ? '<div class="att"><table><tr><td>#</td><td>α°</td><td>β°</td><td>γ°</td></tr>' + rows.join('') + '</table></div>' +
        '<div class="sub">Z-Y-X Euler angles: R = Rz(α)·Ry(β)·Rx(γ)</div>' : '');
    info.style.display = 'block';
    outline.position.set(c[0], c[1], c[2]);
    outline.visible = true;
    requestRender();
  }
  function pin(cube) {
    state.pinned = cube;
    const seg = [];
    if (cube >= 0) {
      const c = [0, 1, 2].map((k) => centres[3 * cube + k]);
      for (let a = 0; a < A; a++) {
        if (!isReached(cube, a)) continue;
        seg.push(...c, ...[0, 1, 2].map((k) => c[k] + toolZ[3 * a + k] * voxel * 1.2));
      }
    }
    arrows.geometry.dispose();
    arrows.geometry = new THREE.BufferGeometry();
    arrows.geometry.setAttribute('position', new THREE.Float32BufferAttribute(seg, 3));
    showInfo(cube);
  }
  const raycaster = new THREE.Raycaster();
  const pointer = new THREE.Vector2();
  function cubeAt(event) {
    const r = renderer.domElement.getBoundingClientRect();
    pointer.set(((event.clientX - r.left) / r.width) * 2 - 1, -((event.clientY - r.top) / r.height) * 2 + 1);
    raycaster.setFromCamera(pointer, camera);
    const hit = raycaster.intersectObject(cubes, false)[0];
    return hit && hit.instanceId !== undefined ? visible[hit.instanceId] : -1;
  }
  let hoverPending = null;
  renderer.domElement.addEventListener('pointermove', (event) => {
    if (event.buttons) return;
    if (hoverPending === null) {
      requestAnimationFrame(() => {
        const cube = cubeAt(hoverPending);
        hoverPending = null;
        showInfo(cube >= 0 ? cube : state.pinned);
      });
    }
    hoverPending = event;
  });
  let down = null;
  renderer.domElement.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
  renderer.domElement.addEventListener('pointerup', (e) => {
    if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) < 4) pin(cubeAt(e));
    down = null;
  });

  updateCubes();
  const picked = num('pick');
  if (picked !== null && picked >= 0 && picked < N) pin(Math.round(picked));
  // `click=X,Y` (CSS px) clicks there once drawn, as a user would (tests use it).
  const click = (hash.get('click') || '').split(',').map(parseFloat);
  if (click.length === 2 && click.every(isFinite)) {
    requestAnimationFrame(() => pin(cubeAt({ clientX: click[0], clientY: click[1] })));
  }
})();
