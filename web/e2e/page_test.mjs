// The web page end to end in headless Chromium (playwright-core, Debian's chromium):
// the page loads, the virtual puppet answers a slider and a drag, an uploaded take
// plays into the live view, results appear and refresh, the sample take of examples/
// plays and ranks, a result is chosen, played,
// paused and scrubbed, and its BVH export parses with `puppetsearch info`.
// Screenshots and the latency figures go to --out. The harness skips (exit 77) only
// when Chromium or playwright-core is missing, and stops every program it started.
import { writeFileSync } from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';
import { makeTake, out, repo, run, cli, importIndex, serve, launch, attach, main } from './harness.mjs';

await main(async (failures) => {
  const db = importIndex('index.db', ['cmu/asf-amc/14']);
  const url = await serve(db);
  const context = await launch({ width: 1280, height: 900 });
  const page = context.pages()[0] ?? await context.newPage();
  const { waitFor, shot } = attach(page, failures);
  const stats = () => page.evaluate(() => window.ps.stats);
  const t0 = Date.now();
  const phase = (name) => console.log(`${((Date.now() - t0) / 1000).toFixed(1)} s: ${name}`);

  // Loads, and the virtual puppet streams into the live view.
  await page.goto(url);
  await waitFor(() => document.getElementById('status').textContent.includes('behaviours'));
  await waitFor(() => window.ps.stats.frames > 10);
  await shot('1-loaded');
  phase('loaded');

  // The command line's defaults (DTW fused with MSM, Jvh, automatic limbs), and only the methods this
  // index can answer (it has no GP-LVM models).
  const controls = await page.evaluate(() => ({
    method: document.getElementById('method').value,
    methods: [...document.getElementById('method').options].map((o) => o.value),
    jvh: document.getElementById('jvh').checked,
    auto: document.getElementById('limbs-auto').checked,
  }));
  assert.deepEqual(controls, { method: 'fuse-dtw-msm', methods: ['dtw', 'sm-pca', 'msm', 'dspm-pca', 'fuse-dtw-msm', 'fuse-dspm-msm'], jvh: true, auto: true });

  // A slider moves the live figure: the left hand rises above the left shoulder.
  const handAboveShoulder = () => page.evaluate(() => { const j = window.ps.live(); return j[5 * 3 + 1] - j[1 * 3 + 1]; });
  assert.ok(await handAboveShoulder() < 0, 'arms start down');
  await page.locator('#dof-l_shoulder_abd').fill('80');
  await waitFor(() => { const j = window.ps.live(); return j[16] - j[4] > 0.3; });
  await shot('2-slider');

  // Dragging the right hand up moves the right arm's angles (IK) and the figure.
  const before = await page.evaluate(() => window.ps.puppet.angles.slice(4, 8));
  const hand = await page.evaluate(() => window.ps.screenOf(6));
  await page.mouse.move(hand.x, hand.y);
  await page.mouse.down();
  for (let k = 1; k <= 10; k++) await page.mouse.move(hand.x - 4 * k, hand.y - 12 * k);
  await page.mouse.up();
  const after = await page.evaluate(() => window.ps.puppet.angles.slice(4, 8));
  assert.ok(Math.abs(after[0] - before[0]) + Math.abs(after[1] - before[1]) > 10, `drag moved the arm: ${before} -> ${after}`);
  await waitFor(() => { const j = window.ps.live(); return j[6 * 3 + 1] - j[2 * 3 + 1] > 0.1; });
  await shot('3-drag');
  phase('slider and drag');

  // Upload a take made from one behaviour: it plays into the live view.
  const behaviors = await page.evaluate(() => fetch('/api/behaviors').then((r) => r.json()));
  // Long enough (4 to 6 s) for the results to refresh while it plays.
  const target = behaviors.find((b) => b.duration_s >= 4 && b.duration_s <= 6);
  const takePath = path.join(out, 'performance.take.csv');
  run(makeTake, [target.clip, String(target.start_frame), String(target.end_frame), takePath]);
  await page.setInputFiles('#upload', takePath);
  await waitFor(() => window.ps.lastFrame()?.source === 'take');
  const pose1 = await page.evaluate(() => window.ps.live().slice());
  // Polled rather than slept: the take's first motion can come at once or a second later.
  await waitFor((p1) => window.ps.live().some((v, k) => Math.abs(v - p1[k]) > 0.05), pose1, { timeout: 5000 })
    .catch(() => {});
  const pose2 = await page.evaluate(() => window.ps.live().slice());
  assert.ok(pose1.some((v, k) => Math.abs(v - pose2[k]) > 0.05), 'the live view moves with the take');
  // Results appear while the take still plays (the last seconds, every second).
  await waitFor(() => document.querySelectorAll('#results li').length === 10 &&
    window.ps.stats.partialQueries > 0 && window.ps.stats.resultsShownMs.length === 0);
  await shot('4-playing');
  // And the final results when it ends.
  await waitFor(() => window.ps.stats.resultsShownMs.length > 0, null, { timeout: 30000 });
  // No wait for the previews (results_test checks them; here they cost ~8 s of preview
  // requests to a debug server): the look may show some still loading.
  const ids = await page.evaluate(() => [...document.querySelectorAll('#results li')].map((li) => Number(li.dataset.id)));
  assert.equal(ids.length, 10);
  assert.ok(ids.slice(0, 3).includes(target.id), `behaviour ${target.id} in the top 3 of ${ids}`);
  await shot('5-results');
  phase('uploaded take and its results');

  // The sample take of examples/ (recorded from the emulated puppet doing CMU 14_06's
  // jumping jacks, frames 40 to 448) uploads and plays, and "query whole file" ranks
  // a behaviour of those frames among the ten shown.
  const sampleTake = path.join(repo, 'examples', 'jumping-jacks.take.csv');
  const shownBeforeSample = (await stats()).resultsShownMs.length;
  await page.setInputFiles('#upload', sampleTake);
  await waitFor(() => document.getElementById('status').textContent.includes('jumping-jacks.take.csv'));
  await waitFor((n) => window.ps.stats.resultsShownMs.length > n, shownBeforeSample, { timeout: 30000 });
  const shownAfterSample = (await stats()).resultsShownMs.length;
  await page.locator('#query-file').click();
  await waitFor((n) => window.ps.stats.resultsShownMs.length > n, shownAfterSample, { timeout: 30000 });
  const sampleIds = await page.evaluate(() => [...document.querySelectorAll('#results li')].map((li) => Number(li.dataset.id)));
  assert.equal(sampleIds.length, 10);
  const ofSource = behaviors.filter((b) => b.clip.endsWith('14_06.amc') && b.start_frame < 448 && b.end_frame > 40).map((b) => b.id);
  assert.ok(sampleIds.some((id) => ofSource.includes(id)), `a behaviour of 14_06 40:448 (${ofSource}) among ${sampleIds}`);
  await shot('5b-sample-take');
  phase('sample take, whole file');

  // Choose the first result: it plays beside the performance; pause and scrub.
  await page.locator('#results li').first().click();
  await waitFor(() => window.ps.stats.chosen !== null && window.ps.player().frame > 5);
  await page.locator('#play-pause').click();
  const paused = await page.evaluate(() => window.ps.player().frame);
  await page.waitForTimeout(300);
  assert.equal(await page.evaluate(() => window.ps.player().frame), paused, 'pause holds the frame');
  await page.locator('#scrub').fill('20');
  assert.equal(Math.floor(await page.evaluate(() => window.ps.player().frame)), 20);
  await shot('6-chosen');
  phase('chosen, paused, scrubbed');

  // Change the metric: the results are ranked again.
  const finalBefore = (await stats()).finalResults;
  await page.locator('#method').selectOption('msm');
  await waitFor((n) => window.ps.stats.finalResults > n, finalBefore);

  // Auto recording with the virtual puppet: waving an arm starts it, holding still
  // ends it, and the results of that performance are shown.
  const shownBeforeAuto = (await stats()).resultsShownMs.length;
  await page.locator('#virtual-on').check();
  await page.locator('#auto-record').check();
  for (let k = 0; k < 16; k++) {
    await page.locator('#dof-r_shoulder_abd').fill(String(k % 2 ? 80 : -40));
    await page.locator('#dof-r_elbow_flex').fill(String(k % 2 ? 90 : 0));
    await page.waitForTimeout(120);
  }
  await waitFor((n) => window.ps.stats.resultsShownMs.length > n, shownBeforeAuto, { timeout: 20000 });
  await page.locator('#auto-record').uncheck();
  await shot('7-auto-recorded');
  phase('metric changed, auto recording');

  // Export BVH: it parses with the project's reader.
  const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#export').click()]);
  const bvh = path.join(out, 'export.bvh');
  await download.saveAs(bvh);
  const infoOut = run(cli, ['info', bvh]);
  assert.match(infoOut, /frames/i);
  phase('export');

  const s = await stats();
  const sorted = [...s.frameLatencyMs].sort((a, b) => a - b);
  const figures = {
    frame_to_screen_ms: { median: sorted[sorted.length >> 1], p95: sorted[Math.floor(sorted.length * 0.95)], samples: sorted.length },
    results_shown_after_end_ms: s.resultsShownMs,
    clock_sync_rtt_ms: s.clockRttMs,
  };
  writeFileSync(path.join(out, 'latency.json'), JSON.stringify(figures, null, 2));
  console.log('latency', JSON.stringify(figures));
  assert.deepEqual(s.errors.filter((e) => !e.includes('live frame')), [], 'no request failed');
});
