// The page with a puppet attached, in headless Chromium: `puppetsearch emulate` plays a
// take fitted to CMU motion on a pty, `serve --device` reads it, and the page's live
// view follows it (the drawn pose changes between two looks), its device badge says
// connected, then notices when the puppet goes away. Screenshots and the device
// frame to screen latency go to --out. Exit 77 (ctest: skipped) only when Chromium or
// playwright-core is missing. Every program it starts is stopped, also on failure.
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import assert from 'node:assert/strict';

const arg = (name) => { const i = process.argv.indexOf(name); return i > 0 ? process.argv[i + 1] : undefined; };
const cli = arg('--cli'), makeTake = arg('--make-take'), data = arg('--data'), out = arg('--out');
const chromiumPath = process.env.PUPPETSEARCH_CHROMIUM || '/usr/bin/chromium';
if (!existsSync(chromiumPath)) { console.log(`SKIP: no Chromium at ${chromiumPath}`); process.exit(77); }
let chromium;
try {
  const require = createRequire(path.join(path.dirname(new URL(import.meta.url).pathname), '..', 'package.json'));
  ({ chromium } = require('playwright-core'));
} catch { console.log('SKIP: playwright-core is not installed (run scripts/setup.sh)'); process.exit(77); }

rmSync(out, { recursive: true, force: true });
mkdirSync(out, { recursive: true });
const run = (cmd, args) => {
  const r = spawnSync(cmd, args, { encoding: 'utf8' });
  assert.equal(r.status, 0, `${cmd} ${args.join(' ')}: ${r.stderr}`);
  return r.stdout;
};
const children = [];
const stopAll = () => { for (const c of children) if (c.exitCode === null && c.signalCode === null) c.kill('SIGKILL'); };
process.on('exit', stopAll);
// Starts a program and waits for a line of its stdout to match `pattern`.
const start = (args, pattern) => {
  const child = spawn(cli, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  children.push(child);
  let text = '';
  child.stderr.on('data', (chunk) => { text += chunk; });
  return new Promise((resolve, reject) => {
    child.stdout.on('data', (chunk) => { text += chunk; const m = text.match(pattern); if (m) resolve({ child, match: m }); });
    child.on('exit', (code) => reject(new Error(`${args[0]} exited with ${code}: ${text}`)));
    setTimeout(() => reject(new Error(`${args[0]} said nothing matching ${pattern} in 30 s: ${text}`)), 30000).unref();
  });
};

const began = Date.now();
const step = (what) => console.log(`${((Date.now() - began) / 1000).toFixed(1)} s: ${what}`);
const failures = [];
let browser = null;
try {
  // One clip for the index (the page needs its skeleton), and 2 s of it as the take.
  const clip = path.join(data, 'cmu/asf-amc/14/14_06.amc');
  const db = path.join(out, 'index.db');
  run(cli, ['import', '--db', db, '-q', clip]);
  const takePath = path.join(out, 'device.take.csv');
  run(makeTake, [clip, '0', '240', takePath]);
  // A calibration that is not the nominal one: both sides use it.
  const names = ['l_shoulder_abd', 'l_shoulder_flex', 'l_shoulder_twist', 'l_elbow_flex', 'r_shoulder_abd',
    'r_shoulder_flex', 'r_shoulder_twist', 'r_elbow_flex', 'l_hip_flex', 'l_hip_abd', 'l_knee_flex',
    'r_hip_flex', 'r_hip_abd', 'r_knee_flex'];
  const calibPath = path.join(out, 'device.calib.json');
  writeFileSync(calibPath, JSON.stringify({
    format: 'puppetsearch-calibration', version: 1, device: { name: 'e2e puppet', id: 3 },
    pots: names.map((name, i) => ({ name, offset_raw: 7600 + 60 * i, gain_deg_per_count: 0.02, sign: i % 2 ? -1 : 1 })),
    orientation_offset: { w: 1, x: 0, y: 0, z: 0 },
  }));
  step('index and take made');
  const link = path.join(out, 'puppet');
  const emulator = await start(['emulate', '--take', takePath, '--calib', calibPath, '--link', link, '--loop'],
    new RegExp(`${link}\\n`));
  const served = await start(['serve', '--db', db, '--port', '0', '--device', link, '--calib', calibPath],
    /http:\/\/\S+\//);
  const url = served.match[0];
  step(`emulator and server up: ${url}`);

  browser = await chromium.launchPersistentContext(path.join(out, 'profile'), {
    executablePath: chromiumPath,
    headless: true,
    viewport: { width: 1280, height: 900 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  const page = browser.pages()[0] ?? await browser.newPage();
  page.on('pageerror', (e) => failures.push(`page error: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') failures.push(`console: ${m.text()}`); });
  // Polls from here: the page's CSP forbids the string evaluation waitForFunction uses.
  const waitFor = async (fn, a, { timeout = 20000 } = {}) => {
    const end = Date.now() + timeout;
    for (;;) {
      if (await page.evaluate(fn, a)) return;
      if (Date.now() > end) throw new Error(`timed out waiting for ${fn}`);
      await page.waitForTimeout(50);
    }
  };
  const shot = (name) => page.screenshot({ path: path.join(out, `${name}.png`) });

  step('browser up');
  await page.goto(url);
  // The badge says connected, with the emulator's HELLO; the virtual puppet is off.
  await waitFor(() => document.getElementById('device').className.includes('connected') &&
    document.getElementById('device').textContent.includes('emulated puppet'));
  assert.equal(await page.evaluate(() => document.getElementById('virtual-on').checked), false, 'virtual puppet off');
  await waitFor(() => window.ps.lastFrame()?.source === 'device' && window.ps.stats.frames > 30);
  step('page shows the device connected and its frames');

  // The live view follows the device: the drawn pose differs between two looks.
  const look = () => page.evaluate(() => ({ joints: window.ps.live().slice(), frames: window.ps.stats.frames }));
  // Several looks, not two: two looks a loop's period apart can catch the same pose.
  const first = await look();
  await shot('device-1');
  let second = first;
  let moved = 0;
  for (let k = 0; k < 4; ++k) {
    await page.waitForTimeout(175);
    second = await look();
    moved = Math.max(moved, ...first.joints.map((v, j) => Math.abs(v - second.joints[j])));
  }
  await shot('device-2');
  assert.ok(moved > 0.05, `the live view moves with the device (largest joint change ${moved} m)`);
  assert.ok(second.frames - first.frames > 25, `device frames keep coming (${second.frames - first.frames} in 0.7 s)`);
  const frames = await page.evaluate(() => window.ps.stats.frameLatencyMs.slice());

  // The puppet goes away: the badge says so.
  emulator.child.kill('SIGTERM');
  await waitFor(() => !/\bconnected\b/.test(document.getElementById('device').className), null, { timeout: 10000 });
  await shot('device-3-lost');
  step('page shows the device lost');

  const sorted = [...frames].sort((a, b) => a - b);
  const figures = {
    device_frame_to_screen_ms: { median: sorted[sorted.length >> 1], p95: sorted[Math.floor(sorted.length * 0.95)], samples: sorted.length },
    clock_sync_rtt_ms: (await page.evaluate(() => window.ps.stats.clockRttMs)),
  };
  writeFileSync(path.join(out, 'device-latency.json'), JSON.stringify(figures, null, 2));
  console.log('latency', JSON.stringify(figures));
  const errors = await page.evaluate(() => window.ps.stats.errors);
  assert.deepEqual(errors, [], 'no request failed');
} catch (e) {
  failures.push(e.stack || String(e));
} finally {
  if (browser) await browser.close().catch(() => {});
  for (const c of children) c.kill('SIGTERM');
  setTimeout(stopAll, 3000).unref();
}
if (failures.length) { console.error(failures.join('\n')); process.exit(1); }
console.log(`ok: screenshots in ${out}`);
