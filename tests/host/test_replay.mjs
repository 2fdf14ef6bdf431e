// GIVEN replay.html of a wbc_sim run WHEN Debian's headless chromium opens it offline THEN
// (1) it loads with no console error, no page error and no network request; (2) its scene holds
// one robot link per URDF link with a visual box; (3) moving the slider to t1 then t2 puts the
// pelvis where the run's CSV log (its true base pose columns) says, and t1 -> t2 moves it;
// (4) a screenshot at t_shot is written and shows the robot (orange link pixels).
// Usage: node test_replay.mjs REPLAY_HTML RUN_CSV URDF SCREENSHOT_PNG   (exit 0 pass, 1 fail)
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const [html, csvPath, urdfPath, shotPath] = process.argv.slice(2);
const require = createRequire(import.meta.url);
const modules = process.env.WBC_REPLAY_NODE_MODULES;
let chromium;
try {
  ({ chromium } = require(path.join(modules, 'playwright-core')));
} catch (e) {
  console.log(`FAIL: playwright-core is not installed in ${modules} (run scripts/install-deps.sh: npm ci in host-sim/replay): ${e.message}`);
  process.exit(1);
}
let failures = 0;
const fail = (m) => { console.log('FAIL ' + m); failures++; };
const pass = (m) => console.log('ok   ' + m);

// The log: the true pelvis pose, linearly interpolated at a time.
const lines = fs.readFileSync(csvPath, 'utf8').trim().split('\n');
const header = lines[0].split(',');
const col = (name) => { const i = header.indexOf(name); if (i < 0) throw new Error(`${csvPath}: no column ${name}`); return i; };
const rows = lines.slice(1).map((l) => l.split(',').map(Number));
const it = col('t'), ibx = col('base_x'), iby = col('base_y'), ibz = col('base_z');
function loggedBase(t) {
  let k = rows.findIndex((r) => r[it] >= t);
  if (k <= 0) k = Math.max(1, k < 0 ? rows.length - 1 : 1);
  const a = rows[k - 1], b = rows[k], w = Math.min(1, Math.max(0, (t - a[it]) / (b[it] - a[it])));
  return [ibx, iby, ibz].map((i) => a[i] + w * (b[i] - a[i]));
}
// The URDF's links with a visual box (what the replay draws).
const urdf = fs.readFileSync(urdfPath, 'utf8');
const linkBlocks = urdf.match(/<link\b[^>]*?(\/>|>[\s\S]*?<\/link>)/g) || [];
const expectedLinks = linkBlocks.filter((b) => /<visual>[\s\S]*?<box\b/.test(b)).length;

// Playwright gives chromium a fresh temporary --user-data-dir of its own (and removes it).
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
         '--disable-component-update', '--disable-sync',
         '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
  const errors = [], requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push('console: ' + m.text()); });
  page.on('pageerror', (e) => errors.push('page error: ' + e.message));
  await page.route('**/*', (route) => {
    const url = route.request().url();
    if (url.startsWith('file:')) return route.continue();
    requests.push(url);
    return route.abort();
  });
  await page.goto(pathToFileURL(path.resolve(html)).href, { waitUntil: 'load' });
  try {
    await page.waitForFunction(() => window.wbcReplay !== undefined, null, { timeout: 20000 });
  } catch (e) {
    fail('the page did not start (window.wbcReplay never appeared): ' + errors.join('; '));
  }
  await page.waitForTimeout(300);
  if (errors.length === 0 && requests.length === 0) pass('loaded offline with no console error, no page error, no network request');
  else fail(`load: ${errors.length} error(s) ${errors.slice(0, 5).join(' | ')}; ${requests.length} network request(s) ${requests.slice(0, 3).join(' ')}`);

  const links = await page.evaluate(() => {
    let n = 0;
    window.wbcReplay.scene.traverse((o) => { if (o.userData.isLink) n++; });
    return n;
  });
  if (expectedLinks > 0 && links === expectedLinks) pass(`${links} robot links in the scene (the URDF's links with a visual box)`);
  else fail(`the scene holds ${links} robot links, the URDF has ${expectedLinks} links with a visual box`);

  // The slider at two times; the pelvis's rendered pose against the log.
  const at = async (t) => page.evaluate((s) => {
    const slider = document.getElementById('slider');
    slider.value = String(s);
    slider.dispatchEvent(new Event('input', { bubbles: true }));
    const r = window.wbcReplay;
    const run = r.data.runs[0];
    const pelvis = r.scene.getObjectByName('pelvis');
    const p = new r.THREE.Vector3();
    pelvis.getWorldPosition(p);
    let k = 0;
    while (k + 1 < run.t.length && run.t[k + 1] <= r.time() + 1e-9) k++;
    return { shown_t: run.t[k], p: [p.x, p.y, p.z] };
  }, t);
  const t1 = Number(process.env.WBC_REPLAY_T1 || 1.0), t2 = Number(process.env.WBC_REPLAY_T2 || 5.0);
  const a = await at(t1), b = await at(t2);
  const la = loggedBase(a.shown_t), lb = loggedBase(b.shown_t);
  const dist = (u, v) => Math.hypot(u[0] - v[0], u[1] - v[1], u[2] - v[2]);
  const fmt = (v) => '(' + v.map((x) => x.toFixed(4)).join(', ') + ')';
  for (const [name, s, l] of [['t1', a, la], ['t2', b, lb]]) {
    if (dist(s.p, l) <= 1e-3) pass(`${name}: slider at ${s.shown_t.toFixed(3)} s: pelvis ${fmt(s.p)}, the log says ${fmt(l)}`);
    else fail(`${name}: slider at ${s.shown_t.toFixed(3)} s: pelvis ${fmt(s.p)}, the log says ${fmt(l)} (${(1e3 * dist(s.p, l)).toFixed(2)} mm off)`);
  }
  const moved = dist(a.p, b.p), logged = dist(la, lb);
  if (logged > 5e-3 && Math.abs(moved - logged) <= 1e-3) pass(`t1 -> t2: the pelvis moved ${(1e3 * moved).toFixed(1)} mm, the log ${(1e3 * logged).toFixed(1)} mm`);
  else fail(`t1 -> t2: the pelvis moved ${(1e3 * moved).toFixed(1)} mm, the log ${(1e3 * logged).toFixed(1)} mm (need > 5 mm, equal within 1 mm)`);

  // A screenshot at t_shot, and the robot in the rendered picture.
  const tShot = Number(process.env.WBC_REPLAY_TSHOT || 3.0);
  await at(tShot);
  await page.screenshot({ path: shotPath });
  const orange = await page.evaluate(() => {
    const src = document.querySelector('#view canvas');
    const c = document.createElement('canvas');
    c.width = src.width; c.height = src.height;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 120 && d[i] > d[i + 1] + 40 && d[i + 1] > d[i + 2] + 30) n++;
    return n;
  });
  const size = fs.existsSync(shotPath) ? fs.statSync(shotPath).size : 0;
  if (size > 10000 && orange > 2000) pass(`screenshot at ${tShot} s: ${shotPath} (${size} bytes), ${orange} robot-coloured pixels`);
  else fail(`screenshot at ${tShot} s: ${size} bytes, ${orange} robot-coloured pixels (need > 10 kB and > 2000)`);
} finally {
  await browser.close();
}
console.log(failures === 0 ? 'PASS' : `FAIL: ${failures} check(s)`);
process.exit(failures === 0 ? 0 : 1);
