// Latency run (not a test; docs/api.md records its figures): serves an existing
// index, plays takes made from several of its behaviours into the page in headless
// Chromium, and reports the time from the end of each performance to its results on
// screen, and from a frame's arrival at the server to the page's next drawn frame.
// Usage: node latency.mjs --cli PUPPETSEARCH --make-take PS_WEB_MAKE_TAKE --db INDEX [--runs N]
import { spawn, spawnSync } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import os from 'node:os';
import path from 'node:path';

const arg = (name, d) => { const i = process.argv.indexOf(name); return i > 0 ? process.argv[i + 1] : d; };
const cli = arg('--cli'), makeTake = arg('--make-take'), db = arg('--db'), runs = Number(arg('--runs', '6'));
const require = createRequire(path.join(path.dirname(new URL(import.meta.url).pathname), '..', 'package.json'));
const { chromium } = require('playwright-core');
const tmp = mkdtempSync(path.join(os.tmpdir(), 'ps-latency-'));
const server = spawn(cli, ['serve', '--db', db, '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve) => {
  let text = '';
  server.stdout.on('data', (c) => { text += c; const m = text.match(/http:\/\/\S+/); if (m) resolve(m[0]); });
});
const browser = await chromium.launchPersistentContext(path.join(tmp, 'profile'), {
  executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1280, height: 900 },
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[s.length >> 1]; };
const pct = (xs, p) => { const s = [...xs].sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(s.length * p))]; };
try {
  const page = browser.pages()[0];
  await page.goto(url);
  const poll = async (fn, arg) => { while (!(await page.evaluate(fn, arg))) await page.waitForTimeout(20); };
  await poll(() => window.ps && window.ps.stats.frames > 5);
  const behaviors = await page.evaluate(() => fetch('/api/behaviors').then((r) => r.json()));
  const frameLatency = [];
  for (let k = 0; k < runs; k++) {
    const b = behaviors[Math.floor((k + 0.5) * behaviors.length / runs)];
    const take = path.join(tmp, `take${k}.take.csv`);
    const end = Math.min(b.end_frame, b.start_frame + Math.round(4 * b.fps));  // at most 4 s
    spawnSync(makeTake, [b.clip, String(b.start_frame), String(end), take]);
    const before = await page.evaluate(() => window.ps.stats.resultsShownMs.length);
    await page.evaluate(() => { window.ps.stats.frameLatencyMs.length = 0; });
    await page.setInputFiles('#upload', take);
    await poll((n) => window.ps.stats.resultsShownMs.length > n, before);
    frameLatency.push(...await page.evaluate(() => window.ps.stats.frameLatencyMs));
    await page.waitForTimeout(1500);  // previews load before the next take
  }
  const s = await page.evaluate(() => window.ps.stats);
  console.log(JSON.stringify({
    behaviors: behaviors.length,
    results_shown_after_end_ms: { runs: s.resultsShownMs.map((x) => Math.round(x)), median: median(s.resultsShownMs), max: Math.max(...s.resultsShownMs) },
    frame_to_screen_ms: { median: median(frameLatency), p95: pct(frameLatency, 0.95), samples: frameLatency.length },
    clock_sync_rtt_ms: s.clockRttMs, load_average: os.loadavg()[0],
  }, null, 2));
} finally {
  await browser.close();
  server.kill('SIGTERM');
  rmSync(tmp, { recursive: true, force: true });
}
