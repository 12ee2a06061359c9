// Latency run (not a test; docs/api.md records its figures): serves an existing index
// and measures, in headless Chromium at 1280x800:
// - live frame to screen: from a frame's arrival at the server (its host time) to the
//   page's next drawn frame, first for the virtual puppet moving (or, with --device,
//   the puppet's own frames), then for the frames of the takes played below;
// - results on screen after the end of a performance: takes made from behaviours spread
//   over the index are uploaded (the page plays them into the live view and records
//   them), and the time from the end of each recording to its cards being drawn.
// Usage: node latency.mjs --cli PUPPETSEARCH --make-take PS_MAKE_TAKE --db INDEX [--runs N]
//   [--live-s S] [--web DIR] [--device PORT --calib FILE] [--out FILE.json]
// --web (or PUPPETSEARCH_WEB) serves that page folder instead of the one beside the program.
import { spawn, spawnSync } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import os from 'node:os';
import path from 'node:path';

const arg = (name, d) => { const i = process.argv.indexOf(name); return i > 0 ? process.argv[i + 1] : d; };
const cli = arg('--cli'), makeTake = arg('--make-take'), db = arg('--db'), runs = Number(arg('--runs', '6'));
const liveS = Number(arg('--live-s', '5')), web = arg('--web', process.env.PUPPETSEARCH_WEB);
const device = arg('--device'), calib = arg('--calib'), outFile = arg('--out');
if (!cli || !makeTake || !db) { console.error('usage: latency.mjs --cli PUPPETSEARCH --make-take PS_MAKE_TAKE --db INDEX [--runs N]'); process.exit(2); }
const require = createRequire(path.join(path.dirname(new URL(import.meta.url).pathname), '..', 'package.json'));
const { chromium } = require('playwright-core');
const tmp = mkdtempSync(path.join(os.tmpdir(), 'ps-latency-'));
const serveArgs = ['serve', '--db', db, '--port', '0', ...(web ? ['--web', web] : []),
  ...(device ? ['--device', device, '--calib', calib] : [])];
const server = spawn(cli, serveArgs, { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve, reject) => {
  let text = '';
  server.stdout.on('data', (c) => { text += c; const m = text.match(/http:\/\/\S+/); if (m) resolve(m[0]); });
  server.on('exit', (code) => reject(new Error(`serve exited with ${code}`)));
});
const browser = await chromium.launchPersistentContext(path.join(tmp, 'profile'), {
  executablePath: process.env.PUPPETSEARCH_CHROMIUM || '/usr/bin/chromium', headless: true,
  viewport: { width: 1280, height: 800 },
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[s.length >> 1]; };
const pct = (xs, p) => { const s = [...xs].sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(s.length * p))]; };
const summary = (xs) => ({ median: median(xs), p95: pct(xs, 0.95), max: Math.max(...xs), samples: xs.length });
const pageErrors = [];
try {
  const page = browser.pages()[0] ?? await browser.newPage();
  page.on('pageerror', (e) => pageErrors.push(e.message));
  await page.goto(url);
  // The page polls (its CSP forbids waitForFunction's string evaluation).
  const poll = async (fn, a, timeout = 60000) => {
    const end = Date.now() + timeout;
    while (!(await page.evaluate(fn, a))) {
      if (Date.now() > end) throw new Error(`timed out waiting for ${fn}`);
      await page.waitForTimeout(20);
    }
  };
  await poll(() => window.ps?.stats && document.getElementById('status').textContent.includes('behaviours'));
  await poll(() => window.ps.stats.frames > 5);
  const behaviors = await page.evaluate(() => fetch('/api/behaviors').then((r) => r.json()));
  // Frame latencies collected in the page's window.ps.stats (the last 600) every 0.5 s.
  const collect = async (seconds) => {
    const got = [];
    await page.evaluate(() => { window.ps.stats.frameLatencyMs.length = 0; });
    for (let t = 0; t < seconds; t += 0.5) {
      await page.waitForTimeout(500);
      got.push(...await page.evaluate(() => window.ps.stats.frameLatencyMs.splice(0)));
    }
    return got;
  };

  // 1. The live source moving: the device's frames, or the virtual puppet's arms
  // swinging (its pose streamed at 30 Hz as the page does for a puppet at rest too).
  const attached = await page.evaluate(() => window.ps.stats.device?.attached === true);
  if (!attached) {
    await page.evaluate(() => {
      if (!document.getElementById('virtual-on').checked) document.getElementById('virtual-on').click();
      const p = window.ps.puppet, t0 = performance.now();
      window.latencySwing = setInterval(() => {
        const a = Math.sin((performance.now() - t0) / 300);
        p.angles[0] = -75 + 40 * a; p.angles[4] = -75 - 40 * a;
      }, 16);
    });
  }
  const live = await collect(liveS);
  if (!attached) await page.evaluate(() => { clearInterval(window.latencySwing); window.ps.puppet.reset(); });

  // 2. Performances: takes of at most 4 s made from behaviours spread over the index.
  const takeFrames = [];
  const shown = [];
  for (let k = 0; k < runs; k++) {
    const b = behaviors[Math.floor((k + 0.5) * behaviors.length / runs)];
    const take = path.join(tmp, `take${k}.take.csv`);
    const end = Math.min(b.end_frame, b.start_frame + Math.round(4 * b.fps));
    const made = spawnSync(makeTake, [b.clip, String(b.start_frame), String(end), take], { encoding: 'utf8' });
    if (made.status !== 0) throw new Error(`${makeTake} ${b.clip}: ${made.stderr}`);
    const before = await page.evaluate(() => ({ n: window.ps.stats.resultsShownMs.length }));
    await page.evaluate(() => { window.ps.stats.frameLatencyMs.length = 0; });
    await page.setInputFiles('#upload', take);
    await poll((n) => window.ps.stats.resultsShownMs.length > n, before.n);
    const state = await page.evaluate(() => ({ frames: window.ps.stats.frameLatencyMs.splice(0), errors: window.ps.stats.errors.slice(),
      cards: window.ps.cards().length, ms: window.ps.stats.resultsShownMs.at(-1), query: window.ps.stats.lastQueryMs,
      // "last query N ms (server M ms)": the final query's round trip and the server's part of it
      server: Number(document.querySelector('#debug-lines [data-key="query"]')?.textContent.match(/server ([\d.]+) ms/)?.[1]) }));
    if (state.errors.length) throw new Error(`the page reported errors: ${state.errors.join('; ')}`);
    if (!state.cards) throw new Error(`no results for a take of ${b.clip}`);
    takeFrames.push(...state.frames);
    shown.push({ clip: path.basename(b.clip), ms: Math.round(state.ms), query_ms: Math.round(state.query),
      server_ms: Number.isFinite(state.server) ? state.server : null, cards: state.cards });
    await page.waitForTimeout(1500);  // the previews load before the next take
  }
  const s = await page.evaluate(() => window.ps.stats);
  const report = {
    behaviors: behaviors.length, runs,
    results_shown_after_end_ms: { runs: shown, ...summary(shown.map((r) => r.ms)) },
    [attached ? 'device_frame_to_screen_ms' : 'virtual_frame_to_screen_ms']: summary(live),
    take_frame_to_screen_ms: summary(takeFrames),
    // Frame latencies are within ± half the clock sync's round trip.
    clock_sync_rtt_ms: s.clockRttMs, load_average: os.loadavg()[0], page_errors: pageErrors,
  };
  console.log(JSON.stringify(report, null, 2));
  if (outFile) writeFileSync(outFile, JSON.stringify(report, null, 2) + '\n');
} finally {
  await browser.close();
  server.kill('SIGTERM');
  rmSync(tmp, { recursive: true, force: true });
}
