// dexspace viewer, collision part (only on pages with collision data; viewer.js calls it
// from its hook lines): the robot's link shapes on their frames, moving with
// the arm, and the scene's obstacles with their margins as faint shells. World frame,
// metres, z up. See src/view/collision.rs for the data layout.
function dexspaceCollision(THREE, ctx) {
  'use strict';
  const c = ctx.data.collision;
  const bytes = (b64) => Uint8Array.from(atob(b64), (ch) => ch.charCodeAt(0));
  const floats = (b64) => new Float32Array(bytes(b64).buffer);
  const uints = (b64) => new Uint32Array(bytes(b64).buffer);
  const DOUBLE_SIDE = 2; // THREE.DoubleSide (constants are not in the bundled subset)
  const material = (colour, opacity) => new THREE.MeshLambertMaterial({
    color: colour, transparent: opacity < 1, opacity, depthWrite: opacity >= 0.5, side: DOUBLE_SIDE });
  const linkMaterial = material('#5b7fa6', 1);
  const obstacleMaterial = material('#c8782e', 0.6);
  const floorMaterial = material('#8d6e4f', 0.25);
  const marginMaterial = material('#c8782e', 0.15);
  // A half-space is drawn as a square of this many view radii around the view's centre.
  const PLANE_RADII = 2;

  // One shape (grown by `grow` m on every side) as a group at its pose in its parent.
  function shapeObject(s, mat, grow, role) {
    const group = new THREE.Group();
    group.position.set(s.xyz[0], s.xyz[1], s.xyz[2]);
    group.quaternion.set(s.quaternion[0], s.quaternion[1], s.quaternion[2], s.quaternion[3]);
    const add = (geometry, alongZ) => {
      const m = new THREE.Mesh(geometry, mat);
      if (alongZ) m.rotation.x = Math.PI / 2; // three's cylinders run along y
      m.userData.collision = role;
      group.add(m);
      return m;
    };
    const r = (s.radius || 0) + grow;
    if (s.kind === 'sphere') add(new THREE.SphereGeometry(r, 24, 16));
    else if (s.kind === 'capsule') {
      add(new THREE.CylinderGeometry(r, r, s.length, 24, 1, true), true);
      for (const z of [-s.length / 2, s.length / 2]) add(new THREE.SphereGeometry(r, 24, 16)).position.z = z;
    } else if (s.kind === 'cylinder') add(new THREE.CylinderGeometry(r, r, s.length + 2 * grow, 32), true);
    else if (s.kind === 'box') add(new THREE.BoxGeometry(...s.size.map((v) => v + 2 * grow)));
    else if (s.kind === 'convex') add(hullGeometry(s, grow));
    else if (s.kind === 'half-space') add(planeGeometry(group, grow));
    return group;
  }
  // A hull's triangles; grown by moving each vertex `grow` away from the centroid (a shell
  // that approximates the margin).
  function hullGeometry(s, grow) {
    const v = floats(s.vertices);
    const t = uints(s.triangles);
    const n = v.length / 3;
    const mid = [0, 1, 2].map((k) => { let sum = 0; for (let i = 0; i < n; i++) sum += v[3 * i + k]; return sum / Math.max(n, 1); });
    const at = (i) => {
      const p = [0, 1, 2].map((k) => v[3 * i + k]);
      const d = Math.hypot(p[0] - mid[0], p[1] - mid[1], p[2] - mid[2]);
      return d > 0 ? p.map((x, k) => x + ((x - mid[k]) / d) * grow) : p;
    };
    const pos = [];
    for (let f = 0; f < t.length; f++) pos.push(...at(t[f]));
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
    g.computeVertexNormals();
    return g;
  }
  // The boundary z = grow of the half-space's frame, clipped to a square around the view.
  function planeGeometry(group, grow) {
    group.updateMatrix();
    const local = ctx.centre.clone().applyMatrix4(group.matrix.clone().invert());
    const h = PLANE_RADII * ctx.radius;
    const [x0, x1, y0, y1] = [local.x - h, local.x + h, local.y - h, local.y + h];
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(
      [x0, y0, grow, x1, y0, grow, x1, y1, grow, x0, y0, grow, x1, y1, grow, x0, y1, grow], 3));
    g.computeVertexNormals();
    return g;
  }

  const roots = { link: new THREE.Group(), obstacle: new THREE.Group(), margin: new THREE.Group() };
  Object.values(roots).forEach((g) => ctx.scene.add(g));
  c.obstacles.forEach((o) => {
    const flat = o.kind === 'half-space';
    roots.obstacle.add(shapeObject(o, flat ? floorMaterial : obstacleMaterial, 0, 'obstacle'));
    if (o.margin > 0) roots.margin.add(shapeObject(o, marginMaterial, o.margin, 'margin'));
  });
  const links = c.links.map((l) => {
    const group = new THREE.Group();
    l.bodies.forEach((b) => group.add(shapeObject(b, linkMaterial, 0, 'link')));
    roots.link.add(group);
    return { group, frame: l.frame };
  });
  const poses = c.count ? floats(c.poses) : new Float32Array(0);
  function pose(k) {
    const i = Math.min(Math.max(k, 0), c.count - 1);
    links.forEach(({ group, frame }) => {
      const o = (i * c.frames + frame) * 7;
      group.position.set(poses[o], poses[o + 1], poses[o + 2]);
      group.quaternion.set(poses[o + 3], poses[o + 4], poses[o + 5], poses[o + 6]);
    });
    ctx.requestRender();
  }

  // Toggles and the legend.
  const box = document.createElement('div');
  box.id = 'collision-controls';
  box.style.marginTop = '6px';
  const toggles = [['link', 'link shapes', c.links.length], ['obstacle', 'obstacles', c.obstacles.length],
    ['margin', 'obstacle margins', c.obstacles.filter((o) => o.margin > 0).length]];
  toggles.filter(([, , n]) => n > 0).forEach(([role, text]) => {
    const label = document.createElement('label');
    const input = document.createElement('input');
    input.type = 'checkbox';
    input.checked = true;
    input.id = 'show-' + role;
    input.addEventListener('change', () => { roots[role].visible = input.checked; count(); ctx.requestRender(); });
    label.append(input, ' ' + text);
    box.appendChild(label);
  });
  ctx.panel.insertBefore(box, ctx.legend);
  // Obstacles listed in the legend (names from files as text, never as HTML).
  const LISTED = 12;
  c.obstacles.slice(0, LISTED).forEach((o) => {
    const row = document.createElement('div');
    row.innerHTML = `<i style="background:${o.kind === 'half-space' ? '#8d6e4f' : '#c8782e'}"></i><span></span>`;
    row.lastChild.textContent = `${o.name}: ${o.kind}${o.margin > 0 ? `, margin ${o.margin} m (faint shell)` : ''}`;
    ctx.legend.appendChild(row);
  });
  if (c.obstacles.length > LISTED) {
    const row = document.createElement('div');
    row.textContent = `… and ${c.obstacles.length - LISTED} more obstacles`;
    ctx.legend.appendChild(row);
  }
  if (links.length) {
    const row = document.createElement('div');
    row.innerHTML = '<i style="background:#5b7fa6"></i><span></span>';
    row.lastChild.textContent = `${links.length} links' collision shapes` +
      (c.posed_at === 'default' ? ' (default configuration)' : ' (moving with the arm)');
    ctx.legend.appendChild(row);
  }
  // The drawn meshes per kind, for tests: <body data-collision="links L obstacles O margins M">.
  function count() {
    const n = { link: 0, obstacle: 0, margin: 0 };
    Object.entries(roots).forEach(([role, root]) => {
      if (root.visible) root.traverse((o) => { if (o.isMesh && o.userData.collision === role) n[role]++; });
    });
    document.body.dataset.collision = `links ${n.link} obstacles ${n.obstacle} margins ${n.margin}`;
  }
  count();
  return { pose };
}
