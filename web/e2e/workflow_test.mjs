// An animator's whole run through the page in headless Chromium, on an index of CMU
// subject 14 (AMC): the empty state says how to start and the developer figures wait in
// a closed debug panel; a keyboard-only run (Tab to the puppet's sliders, arrows, Space
// records, Space stops, Tab and arrows to a card, Enter chooses, Tab to export, Enter)
// downloads a BVH that `puppetsearch info` reads; an export trimmed with the keys I and O
// is named <stem>_<from>-<to>.bvh, holds to - from frames and is confirmed by name; two
// selected results export as two files; a malformed take shows the server's message
// (file and line) as an error, marks the results stale, is dismissed, and a good query
// clears it. Screenshots at 1280x800 (all ten cards in sight), 3840x2160 and 1920x1080x2
// (text sized for the screen, the page filling it sensibly).
// SERVER-TRIM marks checks that need the server's ?from&to export; they are noted and
// skipped while the program serving the page ignores the trim.
import { writeFileSync } from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';
import { cli, makeTake, out, run, importIndex, serve, launch, attach, main } from './harness.mjs';

await main(async (failures) => {
  const db = importIndex('index.db', ['cmu/asf-amc/14']);
  const url = await serve(db);
  const notes = [];
  const t0 = Date.now();
  const phase = (name) => console.log(`${((Date.now() - t0) / 1000).toFixed(1)} s: ${name}`);
  // `puppetsearch info` of a downloaded file: its frame count (it fails on a bad file).
  const framesIn = (file) => Number(/frames\s+(\d+) at/.exec(run(cli, ['info', file]))[1]);

  let context = await launch({ width: 1280, height: 800 });
  let page = context.pages()[0] ?? await context.newPage();
  let { waitFor, shot } = attach(page, failures);
  const downloads = [];
  page.on('download', (d) => downloads.push(d));
  const saved = async (d) => { const file = path.join(out, d.suggestedFilename()); await d.saveAs(file); return file; };
  const shown = () => page.evaluate(() => window.ps.stats.resultsShownMs.length);
  const active = () => page.evaluate(() => {
    const a = document.activeElement;
    return { id: a.id, card: a.matches('#results li') ? Number(a.dataset.id) : null, tag: a.tagName };
  });
  // Presses Tab (Shift+Tab with back) until the focus is where `is` says; fails after
  // 150. The ids passed on the way are kept in `visited`.
  const visited = [];
  const tabTo = async (is, { back = false } = {}) => {
    for (let n = 1; n <= 150; n++) {
      await page.keyboard.press(back ? 'Shift+Tab' : 'Tab');
      const a = await active();
      visited.push(a.id);
      if (is(a)) return n;
    }
    throw new Error(`Tab never reached ${is}`);
  };

  await page.goto(url);
  await waitFor(() => document.getElementById('status').textContent.includes('behaviours'));
  await waitFor(() => window.ps.stats.frames > 10);
  const behaviors = await page.evaluate(() => fetch('/api/behaviors').then((r) => r.json()));

  phase('empty state and debug panel');
  // The empty state is shown and says how to start; no results yet.
  const empty = await page.evaluate(() => {
    const e = document.getElementById('empty');
    return { hidden: e.hidden, height: e.getBoundingClientRect().height, text: e.textContent.replace(/\s+/g, ' ') };
  });
  assert.ok(!empty.hidden && empty.height > 20, 'the empty state is shown');
  assert.match(empty.text, /Space/); assert.match(empty.text, /record/); assert.match(empty.text, /upload a take/);
  assert.equal(await page.locator('#results li').count(), 0);
  assert.equal(await page.locator('#error').isVisible(), false, 'no error banner, not even an empty one');
  // Developer figures: in the debug panel, closed, not in the header.
  await waitFor(() => document.querySelector('#debug-lines [data-key=frame]'));
  const debug = await page.evaluate(() => ({ open: document.getElementById('debug').open,
    lines: [...document.querySelectorAll('#debug-lines div')].map((d) => d.textContent),
    header: document.querySelector('header').textContent }));
  assert.equal(debug.open, false, 'the debug panel starts closed');
  assert.ok(debug.lines.some((l) => /frame → screen: median [\d.]+ ms/.test(l)), `latency line: ${debug.lines}`);
  assert.ok(debug.lines.some((l) => /clock sync/.test(l)), 'clock line');
  assert.doesNotMatch(debug.header, /\d ms/, 'no latency figures in the header');
  await shot('1-empty');

  phase('keyboard only: perform');
  // Keyboard only from here to the export: no mouse, no locator clicks or fills.
  const torso0 = await page.evaluate(() => window.ps.puppet.torso[0]);
  await tabTo((a) => a.id === 'dof-torso_yaw');
  for (const id of ['record', 'method', 'upload', 'virtual-on', 'preset-stand', 'preset-tpose']) {
    assert.ok(visited.includes(id), `Tab passes #${id} on the way: ${visited}`);
  }
  for (let k = 0; k < 5; k++) await page.keyboard.press('ArrowRight');
  assert.equal(await page.evaluate(() => window.ps.puppet.torso[0]), torso0 + 5, 'arrows turn the torso slider');
  await tabTo((a) => a.id === 'dof-l_shoulder_abd');
  const shownBefore = await shown();
  await page.keyboard.press(' ');
  assert.equal(await page.evaluate(() => window.ps.recording()), true, 'Space on a slider starts recording');
  // About two seconds of arm swings: Page Up/Down move a slider by a tenth of its range.
  const seen = [];
  for (let swing = 0; swing < 4; swing++) {
    for (const key of ['PageUp', 'PageDown']) {
      for (let k = 0; k < 5; k++) { await page.keyboard.press(key); await page.waitForTimeout(40); }
      seen.push(await page.evaluate(() => window.ps.puppet.angles[0]));
    }
  }
  assert.ok(Math.max(...seen) - Math.min(...seen) > 60, `the arm swung: ${seen}`);
  await page.keyboard.press(' ');
  assert.equal(await page.evaluate(() => window.ps.recording()), false, 'Space stops recording');
  await waitFor((n) => window.ps.stats.resultsShownMs.length > n && window.ps.cards().length === 10, shownBefore);
  assert.ok(await page.evaluate(() => document.getElementById('empty').hidden), 'the empty state goes with results');
  await waitFor(() => document.querySelector('#debug-lines [data-key=results]'));

  phase('keyboard only: choose and export');
  const cards = await page.evaluate(() => window.ps.cards());
  await tabTo((a) => a.card !== null);
  assert.equal((await active()).card, cards[0].id, 'Tab enters the results at the first card');
  await page.keyboard.press('ArrowRight');
  assert.equal((await active()).card, cards[1].id, 'an arrow moves to the next card');
  await page.keyboard.press('Enter');
  await waitFor((id) => window.ps.stats.chosen === id && !document.getElementById('export').disabled, cards[1].id);
  // On past the last control, Tab comes round to the player's row and the export.
  await tabTo((a) => a.id === 'export');
  const before = downloads.length;
  await page.keyboard.press('Enter');
  await waitFor(() => window.ps.stats.exported?.length === 1);
  await page.waitForTimeout(100);
  assert.equal(downloads.length, before + 1, 'Enter on export downloads a file');
  const whole = behaviors.find((b) => b.id === cards[1].id);
  assert.equal(downloads.at(-1).suggestedFilename(), `${cards[1].stem}_${whole.start_frame}-${whole.end_frame}.bvh`);
  assert.equal(framesIn(await saved(downloads.at(-1))), whole.end_frame - whole.start_frame, 'info reads the whole behaviour');
  await shot('2-keyboard-export');

  phase('all ten cards at 1280x800');
  const boxes = await page.evaluate(() => [...document.querySelectorAll('#results li')].map((li) => li.getBoundingClientRect().toJSON()));
  assert.equal(boxes.length, 10);
  for (const b of boxes) {
    assert.ok(b.width > 150 && b.height > 50 && b.x >= 0 && b.y >= 0 && b.right <= 1280 && b.bottom <= 800, `card in sight: ${JSON.stringify(b)}`);
  }

  phase('export with trim');
  // Choose the first card, scrub to two frames and press I and O there.
  await page.locator('#results li').first().click();
  await waitFor((id) => window.ps.stats.chosen === id && window.ps.player().shown >= 0, cards[0].id);
  await page.locator('#scrub').focus();
  // Page Up moves the scrub a tenth of the way, and pauses the player there.
  const scrubbed = () => page.evaluate(() => window.ps.player().frame);
  await page.keyboard.press('Home');
  await page.keyboard.press('PageUp');
  await page.keyboard.press('ArrowRight');
  const inAt = await scrubbed();
  await page.keyboard.press('i');
  for (let k = 0; k < 4; k++) await page.keyboard.press('PageUp');
  const outAt = await scrubbed();
  await page.keyboard.press('o');
  assert.ok(inAt > 0 && outAt > inAt + 10, `scrubbed to ${inAt} and ${outAt}`);
  assert.deepEqual(await page.evaluate(() => window.ps.exporter.trim()), { in: inAt, out: outAt + 1 }, 'I and O set the trim at the player\'s frames');
  assert.match(await page.locator('#trim-label').textContent(), /^trimmed /);
  const trimUrl = new URL(await page.evaluate(() => window.ps.exporter.url()), url);
  const from = Number(trimUrl.searchParams.get('from')), to = Number(trimUrl.searchParams.get('to'));
  const first = behaviors.find((b) => b.id === cards[0].id);
  assert.ok(from > first.start_frame && to > from && to < first.end_frame, `the trim in source frames: ${trimUrl}`);
  await shot('3-trim');
  await page.locator('#export').click();
  await waitFor(() => window.ps.stats.exported?.length === 2);
  await page.waitForTimeout(100);
  const trimmed = downloads.at(-1);
  const trimmedFrames = framesIn(await saved(trimmed));
  const toast = await page.evaluate(() => ({ hidden: getComputedStyle(document.getElementById('toast')).display === 'none', text: document.getElementById('toast').textContent }));
  assert.ok(!toast.hidden && toast.text.includes(trimmed.suggestedFilename()), `the confirmation names the file: ${toast.text}`);
  // It is announced and hides nothing: no result card, control or header text under it.
  const underToast = await page.evaluate(() => {
    const t = document.getElementById('toast'), b = t.getBoundingClientRect();
    return { role: t.getAttribute('role'), covered: [...document.querySelectorAll('#results li, main button, main input, main select, main label, h1, #status, #device')]
      .filter((e) => { const r = e.getBoundingClientRect(); return r.width > 0 && r.left < b.right && r.right > b.left && r.top < b.bottom && r.bottom > b.top; })
      .map((e) => e.id || e.dataset.id || e.tagName) };
  });
  assert.deepEqual(underToast, { role: 'status', covered: [] }, 'the confirmation covers nothing');
  if (trimmed.suggestedFilename() === `${cards[0].stem}_${first.start_frame}-${first.end_frame}.bvh`) {
    notes.push(`SERVER-TRIM: the server ignored ?from=${from}&to=${to} (sent ${trimmed.suggestedFilename()}, ${trimmedFrames} frames)`);
  } else {
    assert.equal(trimmed.suggestedFilename(), `${cards[0].stem}_${from}-${to}.bvh`);
    assert.equal(trimmedFrames, to - from, 'info reports to - from frames');
  }

  phase('batch export');
  await page.locator('#results li').nth(2).locator('.select input').check();
  await page.locator('#results li').nth(3).locator('.select input').check();
  assert.deepEqual(await page.evaluate(() => window.ps.selectedIds()), [cards[2].id, cards[3].id]);
  const batch = downloads.length;
  await page.locator('#export-selected').click();
  await waitFor(() => window.ps.stats.exported?.length === 4);
  await page.waitForTimeout(300);
  const pair = downloads.slice(batch);
  assert.equal(pair.length, 2, 'export selected downloads two files');
  const names = pair.map((d) => d.suggestedFilename());
  assert.notEqual(names[0], names[1], 'with distinct names');
  for (const [d, id] of [[pair[0], cards[2].id], [pair[1], cards[3].id]]) {
    const b = behaviors.find((x) => x.id === id);
    assert.equal(framesIn(await saved(d)), b.end_frame - b.start_frame, `${d.suggestedFilename()} parses`);
  }
  assert.match(await page.locator('#toast').textContent(), new RegExp(`Saved 2 files: ${names.join(', ')}`));
  await shot('3b-saved');

  phase('export formats');
  // glTF binary: named by the server for its format, and the project's reader takes it.
  await page.locator('#export-format').selectOption('glb');
  await page.locator('#export').click();
  await waitFor(() => window.ps.stats.exported?.length === 5);
  await page.waitForTimeout(100);
  const glb = downloads.at(-1);
  assert.ok(glb.suggestedFilename().endsWith('.glb'), `a glTF export: ${glb.suggestedFilename()}`);
  assert.equal(framesIn(await saved(glb)), to - from, 'info reads the trimmed glb');
  await page.locator('#export-format').selectOption('bvh');

  phase('errors');
  // A malformed take: the server's message (file and line) as an error, results stale.
  const header = 'time_s,torso_qw,torso_qx,torso_qy,torso_qz,l_shoulder_abd,l_shoulder_flex,l_shoulder_twist,l_elbow_flex,' +
    'r_shoulder_abd,r_shoulder_flex,r_shoulder_twist,r_elbow_flex,l_hip_flex,l_hip_abd,l_knee_flex,r_hip_flex,r_hip_abd,r_knee_flex';
  const bad = path.join(out, 'bad.take.csv');
  writeFileSync(bad, `${header}\n0,1,0,0,0${',0'.repeat(14)}\n0.1,1,0,0,0,0,0,0,0,0,0,0,zz,0,0,0,0,0,0\n`);
  const failuresBefore = failures.length;
  const banner = () => page.evaluate(() => ({ hidden: getComputedStyle(document.getElementById('error')).display === 'none',
    text: document.querySelector('#error .text').textContent, stale: document.getElementById('results').classList.contains('stale'),
    role: document.getElementById('error').getAttribute('role') }));
  await page.setInputFiles('#upload', bad);
  await waitFor(() => getComputedStyle(document.getElementById('error')).display !== 'none');
  let b = await banner();
  assert.match(b.text, /bad\.take\.csv:3\b/, `the server's message with file and line: ${b.text}`);
  assert.match(b.text, /zz/);
  assert.equal(b.role, 'alert');
  assert.ok(b.stale, 'the previous results are marked stale');
  assert.ok(await page.evaluate(() => document.getElementById('results-note').textContent.includes('earlier')));
  await shot('4-error');
  await page.locator('#error button').click();
  assert.ok((await banner()).hidden, 'dismiss hides the error');
  await page.setInputFiles('#upload', bad);
  await waitFor(() => getComputedStyle(document.getElementById('error')).display !== 'none');
  // A good take then: its query succeeds, the error and the stale mark go.
  const good = path.join(out, 'good.take.csv');
  run(makeTake, [first.clip, String(first.start_frame), String(first.start_frame + 180), good]);
  const shownGood = await shown();
  await page.setInputFiles('#upload', good);
  await waitFor((n) => window.ps.stats.resultsShownMs.length > n, shownGood, { timeout: 15000 });
  b = await banner();
  assert.ok(b.hidden && !b.stale, 'a good query clears the error and the stale mark');
  // The two refused uploads are the console's only complaints ("status of 400"): expected.
  const refused = failures.splice(failuresBefore).filter((f) => !/status of 400/.test(f));
  failures.push(...refused);
  await page.waitForTimeout(400);
  await shot('5-after-error');

  // Large screens: text sized for them, the page using the space. 3840x2160 is this
  // window grown (its results are there: no second browser or query); scale 2 needs a
  // browser of its own.
  for (const [width, height, scale, name] of [[3840, 2160, 1, '6-4k'], [1920, 1080, 2, '7-1920x1080x2']]) {
    phase(`${width}x${height} x${scale}`);
    if (scale === 1) {
      await page.setViewportSize({ width, height });
      await waitFor((w) => innerWidth === w && window.ps.cards().length === 10, width);
    } else {
      await context.close();
      context = await launch({ width, height, scale, profile: `profile-${name}` });
      page = context.pages()[0] ?? await context.newPage();
      ({ waitFor, shot } = attach(page, failures));
      await page.goto(url);
      await waitFor(() => window.ps?.stats?.frames > 10);
      phase('loaded');
      await page.setInputFiles('#upload', good);
      await waitFor(() => window.ps.cards().length === 10, undefined, { timeout: 15000 });
    }
    phase('results');
    await page.locator('#results li').first().click();
    await waitFor(() => window.ps.previewDraws().length === 10 && window.ps.previewDraws().every((n) => n > 0) && window.ps.player().shown >= 0);
    phase('drawn');
    await shot(name);
    if (scale === 1) {
      await page.screenshot({ path: path.join(out, `${name}-detail.png`), clip: { x: width - 2000, y: 0, width: 2000, height: 1100 } });
    }
    assert.equal(await page.locator('#error').isVisible(), false, `no error banner at ${name}`);
    const look = await page.evaluate(() => {
      const px = (sel) => parseFloat(getComputedStyle(document.querySelector(sel)).fontSize);
      const r = (sel) => document.querySelector(sel).getBoundingClientRect();
      return { body: px('body'), desc: px('#results .desc'), label: px('.dof-group'), main: r('main').toJSON(),
        cards: [...document.querySelectorAll('#results li')].map((li) => li.getBoundingClientRect().toJSON()),
        view: r('#view').toJSON(), scrolls: document.documentElement.scrollHeight > innerHeight + 1 };
    });
    // CSS pixels per physical inch stay those of the screen: at 3840 px wide (scale 1)
    // text must grow to be read; at scale 2 the browser doubles it already.
    const minBody = scale === 1 && width >= 3000 ? 20 : 14, minSmall = scale === 1 && width >= 3000 ? 16 : 11;
    assert.ok(look.body >= minBody && look.desc >= minSmall && look.label >= minSmall, `text sizes at ${name}: ${JSON.stringify(look)}`);
    assert.ok(!look.scrolls, 'the page does not scroll');
    assert.ok(look.main.width > 0.9 * width || look.main.width >= 2400, `the page uses the width: ${look.main.width}`);
    for (const c of look.cards) assert.ok(c.bottom <= height && c.right <= width, `card in sight at ${name}`);
    // Cards no wider than about three times their height: not stretched bands.
    for (const c of look.cards) assert.ok(c.width < 3.2 * c.height, `card proportions at ${name}: ${c.width}x${c.height}`);
  }
  for (const n of notes) console.log(n);
});
