// The page of `pickplan view`: one GLB (object, hand ghosts, robot, scene) drawn with
// three.js. The GLB's scene extras (`pickplan`) carry what the panel prints; see docs/viewer.md.
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const BACKGROUND = 0xf0f0f0;
const view = document.getElementById('view');
const $ = (id) => document.getElementById(id);

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setClearColor(BACKGROUND);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(BACKGROUND);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a8a, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(1, -2, 3);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(40, 1, 0.001, 100);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
controls.addEventListener('change', () => { state.dirty = true; });
const raycaster = new THREE.Raycaster();

const state = { meta: null, groups: {}, ghosts: [], contacts: [], mixer: null, action: null,
                playing: true, dirty: true, opacity: 0.25, selected: -1, clock: new THREE.Clock() };

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, true);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}

// Looks at the bounds from the front right, above, from the distance at which all 8 corners
// fit the view.
function frame(bounds) {
  const min = new THREE.Vector3(...bounds.min), max = new THREE.Vector3(...bounds.max);
  const center = min.clone().add(max).multiplyScalar(0.5);
  const dir = new THREE.Vector3(1, -1.4, 0.9).normalize();
  const right = new THREE.Vector3(0, 0, 1).cross(dir).normalize().negate();
  const up = dir.clone().cross(right).negate();
  const tv = Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2), th = tv * camera.aspect;
  let dist = 1e-3;
  for (let k = 0; k < 8; ++k) {
    const p = new THREE.Vector3(k & 1 ? max.x : min.x, k & 2 ? max.y : min.y, k & 4 ? max.z : min.z).sub(center);
    const toward = p.dot(dir);
    dist = Math.max(dist, Math.abs(p.dot(right)) / th + toward, Math.abs(p.dot(up)) / tv + toward);
  }
  dist *= 1.05;
  camera.position.copy(center).addScaledVector(dir, dist);
  camera.near = dist / 100;
  camera.far = dist * 10;
  camera.updateProjectionMatrix();
  controls.target.copy(center);
  controls.update();
}

function fmt(x) {
  if (x === null || x === undefined) return 'null';
  if (typeof x === 'number') return Number.isInteger(x) ? String(x) : x.toPrecision(6);
  if (typeof x === 'object') return JSON.stringify(x);
  return String(x);
}

function row(k, v) {
  const tr = document.createElement('tr');
  const a = document.createElement('td'), b = document.createElement('td');
  a.textContent = k;
  b.textContent = fmt(v);
  tr.append(a, b);
  return tr;
}

function select(i) {
  const grasps = state.meta.grasps || [];
  state.selected = i;
  state.contacts.forEach((c, k) => { c.visible = k === i; });
  setGhostOpacity(state.opacity);
  const box = $('selection');
  box.replaceChildren();
  box.className = '';
  if (i < 0 || i >= grasps.length) {
    box.className = 'muted';
    box.textContent = 'click a hand ghost';
    render();
    return;
  }
  const g = grasps[i];
  const head = document.createElement('div');
  head.id = 'selected-epsilon';
  head.textContent = `grasp ${g.index}: ε = ${g.epsilon === null ? 'null (not computed)' : g.epsilon}`;
  const t = document.createElement('table');
  t.append(row('force closure', g.force_closure), row('width (m)', g.width_m),
           row('contacts', g.contacts.length), row('colour', g.color));
  for (const [k, v] of Object.entries(g.numbers || {})) t.append(row(k, v));
  t.append(row('TCP position (m)', g.position), row('TCP orientation', g.orientation),
           row('hand q', g.q));
  g.contacts.forEach((c, k) => t.append(row(`contact ${k}`, { point_m: c.point_m, normal: c.normal })));
  box.append(head, t);
  render();
}

function graspOf(object) {
  for (let o = object; o; o = o.parent) if (o.userData && o.userData.grasp !== undefined) return o.userData.grasp;
  return -1;
}

function visibleMeshes() {
  const out = [];
  scene.traverseVisible((o) => { if (o.isMesh) out.push(o); });
  return out;
}

function ndcOf(event) {
  const r = renderer.domElement.getBoundingClientRect();
  return new THREE.Vector2(((event.clientX - r.left) / r.width) * 2 - 1,
                           -((event.clientY - r.top) / r.height) * 2 + 1);
}

function pick(ndc) {
  raycaster.setFromCamera(ndc, camera);
  const ghosts = state.groups.grasps.visible ? state.ghosts : [];
  const hit = raycaster.intersectObjects(ghosts, false)[0];
  return hit ? graspOf(hit.object) : -1;
}

// Where grasp i can be clicked: CSS pixels (relative to the canvas) of a triangle centre of
// its ghost that is the first thing a ray from the camera hits there; null when none is.
function graspScreenPoint(i) {
  const meshes = visibleMeshes();
  const r = renderer.domElement.getBoundingClientRect();
  const a = new THREE.Vector3(), b = new THREE.Vector3(), c = new THREE.Vector3();
  for (const m of state.ghosts.filter((g) => graspOf(g) === i)) {
    const pos = m.geometry.attributes.position, idx = m.geometry.index;
    const tris = idx.count / 3, step = Math.max(1, Math.floor(tris / 200));
    for (let t = 0; t < tris; t += step) {
      a.fromBufferAttribute(pos, idx.getX(3 * t));
      b.fromBufferAttribute(pos, idx.getX(3 * t + 1));
      c.fromBufferAttribute(pos, idx.getX(3 * t + 2));
      const p = a.add(b).add(c).multiplyScalar(1 / 3).applyMatrix4(m.matrixWorld);
      const ndc = p.clone().project(camera);
      if (Math.abs(ndc.x) > 0.98 || Math.abs(ndc.y) > 0.98 || ndc.z > 1) continue;
      raycaster.setFromCamera(new THREE.Vector2(ndc.x, ndc.y), camera);
      const hit = raycaster.intersectObjects(meshes, false)[0];
      if (hit && hit.object === m)
        return { x: (ndc.x + 1) / 2 * r.width, y: (1 - ndc.y) / 2 * r.height };
    }
  }
  return null;
}

function setGhostOpacity(a) {
  state.opacity = a;
  for (const m of state.ghosts) {
    // A selected grasp stands out: itself nearly opaque, the others fainter.
    const own = state.selected < 0 ? a : graspOf(m) === state.selected ? Math.max(a, 0.85) : 0.3 * a;
    m.material.opacity = own;
    m.material.transparent = own < 1;
    m.material.depthWrite = own >= 1;
    m.material.needsUpdate = true;
  }
  $('opacity').value = a;
  render();
}

function addToggle(name, label, group) {
  const l = document.createElement('label');
  const box = document.createElement('input');
  box.type = 'checkbox';
  box.checked = true;
  box.id = `show-${name}`;
  box.addEventListener('change', () => { group.visible = box.checked; render(); });
  l.append(box, ` ${label}`);
  $('toggles').append(l);
}

function show(name, on) {
  const g = state.groups[name];
  if (!g) return;
  g.visible = on;
  const box = $(`show-${name}`);
  if (box) box.checked = on;
  render();
}

function setup(gltf) {
  const meta = gltf.scene.userData.pickplan;
  if (!meta || meta.format !== 'pickplan-view') throw new Error('the GLB carries no pickplan view data');
  state.meta = meta;
  scene.add(gltf.scene);
  const byName = (n) => gltf.scene.getObjectByName(n);
  const grasps = meta.grasps || [];
  // The grasps and their contacts, grouped so that each can be toggled.
  const ghostGroup = new THREE.Group();
  ghostGroup.name = 'grasps';
  const object = byName('object');
  object.add(ghostGroup);
  grasps.forEach((g, i) => {
    const node = byName(`grasp-${g.index}`);
    ghostGroup.add(node);
    node.traverse((o) => { if (o.isMesh) { o.userData.grasp = i; state.ghosts.push(o); } });
    const c = byName(`contacts-${g.index}`);
    c.visible = false;
    // Contacts and cones sit inside the hand: drawn over everything.
    c.traverse((o) => { if (o.isMesh) { o.material.depthTest = false; o.renderOrder = 10; } });
    state.contacts.push(c);
  });
  state.groups.grasps = ghostGroup;
  const objectMesh = byName('object-mesh');
  if (objectMesh) state.groups.object = objectMesh;
  if (byName('robot')) state.groups.robot = byName('robot');
  if (byName('scene')) state.groups.scene = byName('scene');
  const base = (p) => String(p).split('/').pop();
  const labels = { object: `object ${meta.object ? base(meta.object.name) : ''}`,
                   grasps: `${grasps.length} grasps (${meta.hand ? meta.hand.name : ''})`,
                   robot: `robot ${meta.robot ? meta.robot.name : ''}`,
                   scene: `scene (${meta.scene ? meta.scene.objects.length : 0} obstacles)` };
  for (const k of ['object', 'grasps', 'robot', 'scene'])
    if (state.groups[k] && (k !== 'grasps' || grasps.length)) addToggle(k, labels[k], state.groups[k]);
  $('selection-section').hidden = grasps.length === 0;
  if (grasps.length) {
    $('ghost-controls').hidden = false;
    $('eps-max').textContent = fmt(meta.epsilon_max);
    $('opacity').addEventListener('input', (e) => setGhostOpacity(Number(e.target.value)));
    setGhostOpacity(0.25);
  }
  if (gltf.animations.length) {
    state.mixer = new THREE.AnimationMixer(gltf.scene);
    state.action = state.mixer.clipAction(gltf.animations[0]);
    state.action.play();
    $('anim-controls').hidden = false;
    $('duration').textContent = meta.trajectory.duration_s.toFixed(2);
    $('play').addEventListener('click', () => {
      state.playing = !state.playing;
      $('play').textContent = state.playing ? 'pause' : 'play';
    });
  }
  document.title = meta.title || document.title;
  $('title').textContent = meta.title;
  const parts = [];
  if (meta.object) parts.push(`${base(meta.object.name)}: ${meta.object.triangles} triangles`);
  if (grasps.length) parts.push(`${grasps.length} grasps, best ε ${fmt(meta.epsilon_max)}`);
  if (meta.robot) parts.push(`${meta.robot.name} at q = ${fmt(meta.robot.q.map((x) => +x.toFixed(3)))}`);
  if (meta.trajectory) parts.push(`trajectory ${meta.trajectory.duration_s.toFixed(2)} s`);
  if (meta.scene) parts.push(`${meta.scene.objects.length} obstacles`);
  $('summary').textContent = parts.join('; ');
  $('summary').className = '';
  resize();
  frame(meta.bounds);
}

function render() { renderer.render(scene, camera); }

// Draws when the view changed or the trajectory plays, not every frame.
function loop() {
  requestAnimationFrame(loop);
  const dt = state.clock.getDelta();
  if (state.mixer && state.playing) {
    state.mixer.update(dt);
    $('time').textContent = state.action.time.toFixed(2);
    state.dirty = true;
  }
  if (state.dirty) render();
  state.dirty = false;
}

function setAnimationTime(t) {
  if (!state.mixer) return;
  state.playing = false;
  $('play').textContent = 'play';
  state.action.time = t;
  state.mixer.update(0);
  $('time').textContent = state.action.time.toFixed(2);
  render();
}

function glbBytes() {
  const embedded = document.getElementById('pickplan-glb');
  if (embedded) {
    const text = atob(embedded.textContent.trim());
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
    return Promise.resolve(bytes.buffer);
  }
  return fetch('scene.glb').then((r) => {
    if (!r.ok) throw new Error(`scene.glb: HTTP ${r.status}`);
    return r.arrayBuffer();
  });
}

window.pickplanView = {
  ready: false, error: null, camera, renderer, scene, state,
  render, select, show, setGhostOpacity, graspScreenPoint, setAnimationTime,
  // A world point in CSS pixels of the canvas.
  project(p) {
    const v = new THREE.Vector3(...p).project(camera);
    const r = renderer.domElement.getBoundingClientRect();
    return { x: (v.x + 1) / 2 * r.width, y: (1 - v.y) / 2 * r.height, z: v.z };
  },
};

renderer.domElement.addEventListener('click', (e) => select(pick(ndcOf(e))));
window.addEventListener('resize', () => { resize(); render(); });

glbBytes()
  .then((buf) => new Promise((ok, fail) => new GLTFLoader().parse(buf, '', ok, fail)))
  .then((gltf) => {
    setup(gltf);
    render();
    window.pickplanView.ready = true;
    document.body.dataset.ready = '1';
    loop();
  })
  .catch((err) => {
    window.pickplanView.error = String(err && err.message ? err.message : err);
    $('error').textContent = `cannot show the scene: ${window.pickplanView.error}`;
    console.error(err);
  });
