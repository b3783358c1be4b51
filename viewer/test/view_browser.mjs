// Browser tests of `pickplan view` (ctest View*): Chromium headless through playwright-core
// loads the served or exported page and checks what it draws against the GLB the CLI wrote
// and the camera the page set. Usage: node view_browser.mjs CASE (plan-grasps, grasps,
// export, robot-table, robot-mbm); environment: PICKPLAN_CLI, PICKPLAN_SOURCE_DIR,
// PICKPLAN_SHARED_DATA, VIEW_TEST_DIR (scratch), VIEW_SCREENSHOTS (PNGs for docs/img),
// CHROMIUM (default /usr/bin/chromium). Exit 0 pass, 1 fail, 77 skipped.
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';
import { decodePng, pixel } from './png.mjs';
import { parseGlb, centroids } from './glb.mjs';

const env = process.env;
const CLI = env.PICKPLAN_CLI, SRC = env.PICKPLAN_SOURCE_DIR, SHARED = env.PICKPLAN_SHARED_DATA;
const WORK = env.VIEW_TEST_DIR, SHOTS = env.VIEW_SCREENSHOTS || path.join(WORK, 'img');
const BACKGROUND = [240, 240, 240];
const GRASPS = path.join(WORK, 'grasps.json');
const failures = [];
const started = Date.now();

function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what} [${((Date.now() - started) / 1000).toFixed(1)} s]`);
  if (!ok) failures.push(what);
}
function near(a, b, tol) { return a && b && a.every((v, i) => Math.abs(v - b[i]) <= tol); }
const isBackground = (p) => near(p, BACKGROUND, 2);

function cli(args, what) {
  const r = spawnSync(CLI, args, { encoding: 'utf8', maxBuffer: 256 << 20 });
  if (r.status !== 0) throw new Error(`${what}: pickplan ${args.join(' ')} exited ${r.status}\n${r.stderr}`);
  return r.stdout;
}

// `pickplan view ARGS` served on a free port: resolves to { url, proc } once it prints its URL.
function serveView(args) {
  return new Promise((resolve, reject) => {
    const proc = spawn(CLI, ['view', ...args, '--port', '0', '--serve-for', '50'], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '', err = '';
    proc.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/(http:\/\/127\.0\.0\.1:\d+\/)/);
      if (m) resolve({ url: m[1], proc });
    });
    proc.stderr.on('data', (d) => { err += d; });
    proc.on('exit', (code) => reject(new Error(`pickplan view exited ${code} before serving: ${err}`)));
  });
}

async function openPage(browser, url) {
  const page = await browser.newPage({ viewport: { width: 1100, height: 700 } });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.pickplanView && (window.pickplanView.ready || window.pickplanView.error), null, { timeout: 20000 });
  const error = await page.evaluate(() => window.pickplanView.error);
  if (error) throw new Error(`the page could not show the scene: ${error}`);
  return { page, errors };
}

// The canvas as pixels, and the camera the page set (to project world points ourselves).
async function capture(page, file) {
  await page.evaluate(() => window.pickplanView.render());
  const canvas = page.locator('canvas');
  const png = await canvas.screenshot();
  if (file) { fs.mkdirSync(SHOTS, { recursive: true }); await page.screenshot({ path: path.join(SHOTS, file) }); }
  const cam = await page.evaluate(() => {
    const v = window.pickplanView, c = v.camera, r = v.renderer.domElement.getBoundingClientRect();
    c.updateMatrixWorld();
    return { view: c.matrixWorldInverse.elements, proj: c.projectionMatrix.elements,
             left: r.left, top: r.top, width: r.width, height: r.height };
  });
  return { img: decodePng(png), cam };
}

function project(cam, p) {
  const m = (e, v) => [0, 1, 2, 3].map((r) => e[r] * v[0] + e[4 + r] * v[1] + e[8 + r] * v[2] + e[12 + r] * v[3]);
  const c = m(cam.proj, m(cam.view, [p[0], p[1], p[2], 1]));
  return { x: (c[0] / c[3] + 1) / 2 * cam.width, y: (1 - c[1] / c[3]) / 2 * cam.height, z: c[2] / c[3] };
}

// The object where the camera puts it: its triangles' centres project onto object-coloured
// pixels, and everything outside its projected bounds is background.
function checkSilhouette({ img, cam }, { points, corners }, isColour, what) {
  let hits = 0, inside = 0;
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (const p of corners) {
    const s = project(cam, p);
    x0 = Math.min(x0, s.x); y0 = Math.min(y0, s.y); x1 = Math.max(x1, s.x); y1 = Math.max(y1, s.y);
  }
  for (const p of points) {
    const s = project(cam, p);
    if (s.x < 1 || s.y < 1 || s.x > img.width - 2 || s.y > img.height - 2) continue;
    ++inside;
    if (isColour(pixel(img, s.x, s.y))) ++hits;
  }
  check(inside > 0.9 * points.length, `${what}: ${inside}/${points.length} triangle centres project into the view`);
  check(hits >= 0.95 * inside, `${what}: ${hits}/${inside} projected triangle centres are on ${what}-coloured pixels`);
  let outside = 0, background = 0, coloured = 0;
  const margin = 6;
  for (let y = 0; y < img.height; y += 3)
    for (let x = 0; x < img.width; x += 3) {
      const p = pixel(img, x, y);
      if (isColour(p)) ++coloured;
      if (x > x0 - margin && x < x1 + margin && y > y0 - margin && y < y1 + margin) continue;
      ++outside;
      if (isBackground(p)) ++background;
    }
  check(background === outside, `${what}: ${background}/${outside} sampled pixels outside its projected bounds are background`);
  const boxArea = (x1 - x0) * (y1 - y0) / 9;
  check(coloured > 0.15 * boxArea, `${what}: ${coloured} ${what}-coloured samples fill its projected bounds (${Math.round(boxArea)})`);
}

const objectColour = (p) => p && !isBackground(p) && p[2] > p[0] + 25;

async function withBrowser(body) {
  const browser = await chromium.launch({
    executablePath: env.CHROMIUM || '/usr/bin/chromium',
    args: ['--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--ignore-gpu-blocklist'],
  });
  try { await body(browser); } finally { await browser.close(); }
}

function planGrasps() {
  const out = cli(['grasps', 'plan', path.join(SRC, 'data/objects/bracket.stl'), '--hand', 'franka_hand',
                   '--planner', 'antipodal', '--n', '100', '--seed', '3', '--budget', '30', '--json'], 'planning grasps');
  const j = JSON.parse(out);
  check(j.grasps.length === 100, `planned ${j.grasps.length} grasps on the bracket (100 asked)`);
  fs.mkdirSync(WORK, { recursive: true });
  fs.writeFileSync(GRASPS, out);
}

function objectPoints(glb) { return centroids(glb, (n) => n === 'object-mesh'); }

async function testGrasps(browser) {
  const planned = JSON.parse(fs.readFileSync(GRASPS, 'utf8'));
  const { url, proc } = await serveView(['--grasps', GRASPS]);
  try {
    const glb = parseGlb(Buffer.from(await (await fetch(url + 'scene.glb')).arrayBuffer()));
    const { page, errors } = await openPage(browser, url);
    const meta = await page.evaluate(() => window.pickplanView.state.meta);
    check(meta.grasps.length === 100, `the page holds ${meta.grasps.length} grasps`);
    // The object alone: its silhouette where the camera puts it.
    await page.evaluate(() => window.pickplanView.show('grasps', false));
    checkSilhouette(await capture(page), objectPoints(glb), objectColour, 'object');
    // The grasps opaque: each visible ghost shows its ε colour.
    await page.evaluate(() => { window.pickplanView.show('grasps', true); window.pickplanView.setGhostOpacity(1); });
    const shot = await capture(page);
    const points = await page.evaluate((n) => [...Array(n).keys()].map((i) => window.pickplanView.graspScreenPoint(i)), meta.grasps.length);
    let visible = 0, matching = 0;
    const colours = new Set();
    points.forEach((p, i) => {
      if (!p) return;
      ++visible;
      const want = meta.grasps[i].color.match(/\w\w/g).map((h) => parseInt(h, 16));
      if (near(pixel(shot.img, p.x, p.y), want, 6)) { ++matching; colours.add(meta.grasps[i].color); }
    });
    check(visible >= 20, `${visible} grasps have a visible point`);
    check(matching >= 0.9 * visible, `${matching}/${visible} visible grasps show their ε colour`);
    check(colours.size >= 5, `${colours.size} distinct grasp colours on screen`);
    for (const g of meta.grasps) {
      const want = planned.grasps[g.index];
      if (!(g.epsilon === want.epsilon)) { check(false, `grasp ${g.index}: ε ${g.epsilon} in the GLB, ${want.epsilon} in the JSON`); break; }
    }
    // Click a grasp: the page prints its ε, which is the JSON's.
    await page.evaluate(() => window.pickplanView.setGhostOpacity(0.2));
    const target = points.findIndex((p) => p);
    const p = points[target];
    await page.mouse.click(shot.cam.left + p.x, shot.cam.top + p.y);
    const text = await page.locator('#selection').innerText();
    const m = text.match(/grasp (\d+): ε = ([-+0-9.eE]+)/);
    check(m && Number(m[1]) === meta.grasps[target].index, `clicking grasp ${meta.grasps[target].index} selects it (${text.split('\n')[0]})`);
    const want = planned.grasps[meta.grasps[target].index].epsilon;
    check(m && Math.abs(Number(m[2]) - want) <= 1e-12 * Math.abs(want), `the page shows ε ${m && m[2]}; the JSON says ${want}`);
    check(await page.locator('#selection').innerText().then((t) => t.includes('contact 0')), 'the selection lists its contacts');
    await capture(page, 'viewer-grasps.png');
    check(errors.length === 0, `no console errors (${errors.join(' | ')})`);
  } finally { proc.kill('SIGTERM'); }
}

async function testExport(browser) {
  const dir = path.join(WORK, 'export');
  fs.rmSync(dir, { recursive: true, force: true });
  cli(['view', '--grasps', GRASPS, '--export', dir], 'exporting');
  const glbBytes = fs.readFileSync(path.join(dir, 'scene.glb'));
  const html = fs.readFileSync(path.join(dir, 'index.html'), 'utf8');
  const scripts = html.match(/<script[^>]*>/g) || [];
  check(scripts.length === 2 && scripts.every((t) => !/\ssrc=/.test(t)),
        `the exported page's ${scripts.length} script elements are inline (${scripts.join(' ')})`);
  const glb = parseGlb(glbBytes);
  const { page, errors } = await openPage(browser, pathToFileURL(path.join(dir, 'index.html')).href);
  const n = await page.evaluate(() => window.pickplanView.state.meta.grasps.length);
  check(n === 100, `the file:// page holds ${n} grasps`);
  await page.evaluate(() => window.pickplanView.show('grasps', false));
  checkSilhouette(await capture(page), objectPoints(glb), objectColour, 'object');
  check(errors.length === 0, `no console errors from file:// (${errors.join(' | ')})`);
}

// The Panda moving along a planned trajectory through a scene: its links and the obstacles
// where the camera puts them, and the animation moves it.
async function testRobot(browser, { urdf, srdf, scene, request }, shotName) {
  const plan = path.join(WORK, `${shotName}.plan.json`);
  fs.writeFileSync(plan, cli(['plan', '--robot', urdf, '--srdf', srdf, '--scene', scene, '--request', request,
    '--seed', '1', '--budget', '20', '--json'], 'planning the motion'));
  const { url, proc } = await serveView(['--robot', urdf, '--scene', scene, '--trajectory', plan]);
  try {
    const glb = parseGlb(Buffer.from(await (await fetch(url + 'scene.glb')).arrayBuffer()));
    check((glb.gltf.animations || []).length === 1, 'the GLB animates the trajectory');
    const { page, errors } = await openPage(browser, url);
    await page.evaluate(() => window.pickplanView.setAnimationTime(0));
    // The robot alone, at the start: the GLB's node poses are the start pose.
    await page.evaluate(() => window.pickplanView.show('scene', false));
    const robotColour = (p) => p && !isBackground(p) && Math.max(...p) - Math.min(...p) < 25;
    checkSilhouette(await capture(page), centroids(glb, (n) => n.startsWith('robot-')), robotColour, 'robot');
    await page.evaluate(() => { window.pickplanView.show('robot', false); window.pickplanView.show('scene', true); });
    const obstacleColour = (p) => p && !isBackground(p) && p[0] > p[2] + 30;
    checkSilhouette(await capture(page), centroids(glb, (n) => n.startsWith('scene-')), obstacleColour, 'obstacle');
    await page.evaluate(() => window.pickplanView.show('robot', true));
    const start = await capture(page, `${shotName}.png`);
    const duration = await page.evaluate(() => window.pickplanView.state.meta.trajectory.duration_s);
    await page.evaluate((t) => window.pickplanView.setAnimationTime(t), duration);
    const end = await capture(page);
    let changed = 0;
    for (let i = 0; i < start.img.rgba.length; i += 4) if (start.img.rgba[i] !== end.img.rgba[i]) ++changed;
    check(changed > 500, `the robot moves along the trajectory (${changed} pixels change from start to end)`);
    check(errors.length === 0, `no console errors (${errors.join(' | ')})`);
  } finally { proc.kill('SIGTERM'); }
}

function mbmProblem() {
  const tarball = path.join(SHARED, 'motion/mbm/panda_problems.tar.bz2');
  if (!fs.existsSync(tarball)) {
    if (env.CI === 'true') throw new Error(`CI=true but the shared data is missing at ${tarball}`);
    console.log(`skipped: no shared data at ${tarball}`);
    process.exit(77);
  }
  const dir = path.join(WORK, 'mbm');
  fs.mkdirSync(dir, { recursive: true });
  const files = ['problems/bookshelf_small_panda/scene0001.yaml', 'problems/bookshelf_small_panda/request0001.yaml'];
  const r = spawnSync('tar', ['-xjf', tarball, '-C', dir, ...files]);
  if (r.status !== 0) throw new Error(`tar: ${r.stderr}`);
  const [scene, request] = files.map((f) => path.join(dir, f));
  // The MotionBenchMaker problems name the upstream Panda's groups and meshes.
  const robot = path.join(SHARED, 'robots/panda');
  return { urdf: path.join(robot, 'panda.urdf'), srdf: path.join(robot, 'panda.srdf'), scene, request };
}

const cases = {
  'plan-grasps': async () => planGrasps(),
  grasps: () => withBrowser(testGrasps),
  export: () => withBrowser(testExport),
  'robot-table': () => withBrowser((b) => testRobot(b, {
    urdf: path.join(SRC, 'data/robots/panda/panda.urdf'), srdf: path.join(SRC, 'data/robots/panda/panda.srdf'),
    scene: path.join(SRC, 'data/scenes/panda_table.yaml'), request: path.join(SRC, 'data/scenes/panda_table_request.yaml'),
  }, 'viewer-robot-table')),
  'robot-mbm': () => { const problem = mbmProblem(); return withBrowser((b) => testRobot(b, problem, 'viewer-robot-scene')); },
};

const name = process.argv[2];
if (!cases[name]) { console.error(`usage: node view_browser.mjs ${Object.keys(cases).join('|')}`); process.exit(2); }
cases[name]().then(() => {
  console.log(`${name}: ${failures.length ? `${failures.length} check(s) failed` : 'passed'} in ${((Date.now() - started) / 1000).toFixed(1)} s`);
  process.exit(failures.length ? 1 : 0);
}, (e) => { console.error(`${name}: ${e.stack || e}`); process.exit(1); });
