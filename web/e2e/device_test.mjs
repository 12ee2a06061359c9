// The page with a puppet attached, in headless Chromium: `puppetsearch emulate` plays a
// take fitted to CMU motion on a pty, `serve --device` reads it, and the page's live
// view follows it (the drawn pose changes between two looks), its device badge says
// connected, then notices when the puppet goes away. Screenshots and the device
// frame to screen latency go to --out. The harness skips (exit 77) only when Chromium or
// playwright-core is missing, and stops every program it started, also on failure.
import { writeFileSync } from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';
import { makeTake, data, out, run, cli, start, serve, launch, attach, main } from './harness.mjs';

const began = Date.now();
const step = (what) => console.log(`${((Date.now() - began) / 1000).toFixed(1)} s: ${what}`);
await main(async (failures) => {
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
  const url = await serve(db, ['--device', link, '--calib', calibPath]);
  step(`emulator and server up: ${url}`);

  const context = await launch({ width: 1280, height: 900 });
  const page = context.pages()[0] ?? await context.newPage();
  const { waitFor, shot } = attach(page, failures);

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
});
