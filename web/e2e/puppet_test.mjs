// The virtual puppet in headless Chromium, on an index of CMU subjects 13 and 14:
// controls named in words with the torso in sight, presets, mirror, undo/redo (a drag
// is one step), the hand and foot handles (hover glow; a near miss does not turn the
// view, a press well away does), Space records, a jumping-jacks-like performance
// keyframed on the timeline (stretched, moved, deleted, undone) and played: its results
// arrive and hold a jumping jacks trial; the performance saved as a take file, re-read
// and uploaded back, where it plays as a take. Screenshots at 1280x800 and 1920x1080x2.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';
import { data, out, importIndex, serve, launch, attach, main } from './harness.mjs';

await main(async (failures) => {
  const db = importIndex('index.db', ['cmu/asf-amc/13', 'cmu/asf-amc/14']);
  const url = await serve(db);
  const jumpingJacks = readFileSync(path.join(data, 'cmu/index.tsv'), 'utf8').split('\n')
    .map((l) => l.split('\t')).filter(([, d]) => d?.includes('jumping jacks')).map(([stem]) => stem);

  let context = await launch({ width: 1280, height: 800 });
  let page = context.pages()[0] ?? await context.newPage();
  let { waitFor, shot } = attach(page, failures);
  const angles = () => page.evaluate(() => window.ps.puppet.angles.slice());
  const shown = () => page.evaluate(() => window.ps.stats.resultsShownMs.length);
  // The error banner's text while it shows, else ''.
  const banner = () => page.evaluate(() => (getComputedStyle(document.getElementById('error')).display !== 'none'
    ? document.querySelector('#error .text').textContent : ''));
  // Waits until `fn` holds in the page, failing at once with the banner's text if an
  // error shows instead (a take the server would not write, say).
  const untilOrError = async (fn, arg, { timeout = 20000 } = {}) => {
    for (const end = Date.now() + timeout; !(await page.evaluate(fn, arg));) {
      const error = await banner();
      if (error) throw new Error(`the page shows an error: ${error}`);
      if (Date.now() > end) {
        const state = await page.evaluate(() => ({ errors: window.ps.stats.errors, note: document.getElementById('timeline-note').textContent,
          status: document.getElementById('status').textContent, recording: window.ps.recording(), shown: window.ps.stats.resultsShownMs.length }));
        throw new Error(`timed out waiting for ${fn}: ${JSON.stringify(state)}`);
      }
      await page.waitForTimeout(50);
    }
  };
  // The download a click on `selector` starts (or the error the page shows instead).
  const downloadFrom = async (selector) => {
    let got = null;
    const waiting = page.waitForEvent('download', { timeout: 20000 }).then((d) => { got = d; }, () => {});
    await page.locator(selector).click();
    for (const end = Date.now() + 20000; !got && Date.now() < end;) {
      const error = await banner();
      if (error) throw new Error(`${selector}: the page shows an error instead of a download: ${error}`);
      await page.waitForTimeout(50);
    }
    await waiting;
    assert.ok(got, `${selector} downloaded nothing`);
    return got;
  };
  await page.goto(url);
  await waitFor(() => document.getElementById('status').textContent.includes('behaviours'));
  await waitFor(() => window.ps.stats.frames > 10);
  const t0 = Date.now();
  const phase = (name) => console.log(`${((Date.now() - t0) / 1000).toFixed(1)} s: ${name}`);
  // Words, grouped by limb, the torso's controls in sight without scrolling.
  assert.equal(await page.locator('label[for=dof-l_shoulder_abd]').textContent(), 'raise sideways');
  assert.equal(await page.locator('label[for=dof-r_knee_flex]').textContent(), 'bend knee');
  const legends = await page.locator('.dof-group legend').allTextContents();
  assert.deepEqual(legends.map((t) => t.split(' mirror')[0].trim()), ['Torso', 'Left arm', 'Right arm', 'Left leg', 'Right leg']);
  const inSight = await page.evaluate(() => ['torso_yaw', 'torso_pitch', 'torso_roll'].every((n) => {
    const r = document.getElementById('dof-' + n).getBoundingClientRect();
    const box = document.getElementById('controls').getBoundingClientRect();
    return r.top >= box.top && r.bottom <= Math.min(box.bottom, innerHeight) && r.height > 0;
  }));
  assert.ok(inSight, 'the torso controls are visible without scrolling');
  await shot('1-loaded');

  phase('presets');
  // Presets.
  await page.locator('#preset-tpose').click();
  assert.deepEqual(await angles(), new Array(14).fill(0));
  await page.locator('#preset-armsup').click();
  let a = await angles();
  assert.ok(a[0] > 80 && a[4] > 80, `arms up: ${a}`);
  await waitFor(() => { const j = window.ps.live(); return j[5 * 3 + 1] > j[13 * 3 + 1]; });  // hands above the head
  await page.locator('#preset-walk').click();
  a = await angles();
  assert.ok(a[8] > 10 && a[11] < 0 && a[5] > 10 && a[1] < 0, `walk: left leg and right arm forward: ${a}`);
  await shot('2-walk-preset');
  await page.locator('#preset-stand').click();
  assert.equal((await angles())[0], -75);

  phase('mirror');
  // Mirror: the left arm's values copied onto the right arm, the right leg's onto the left.
  for (const [name, v] of [['l_shoulder_abd', 40], ['l_shoulder_flex', 30], ['l_shoulder_twist', 20], ['l_elbow_flex', 60], ['r_hip_abd', 25]]) {
    await page.locator('#dof-' + name).fill(String(v));
  }
  const beforeMirror = await angles();
  await page.locator('#mirror-left_arm').click();
  await page.locator('#mirror-right_leg').click();
  const mirrored = await angles();
  assert.deepEqual(mirrored.slice(4, 8), [40, 30, 20, 60], 'left arm onto right arm');
  assert.equal(mirrored[9], 25, 'right leg onto left leg');
  // The figure's arms mirror each other: each hand's place from its shoulder, x flipped.
  const arms = () => page.evaluate(() => {
    const j = window.ps.live(); const d = (a, b) => [0, 1, 2].map((c) => j[3 * a + c] - j[3 * b + c]);
    return [d(5, 1), d(6, 2)];
  });
  await page.waitForTimeout(300);
  const [l, r] = await arms();
  assert.ok(Math.abs(l[0] + r[0]) < 0.05 && Math.abs(l[1] - r[1]) < 0.05 && Math.abs(l[2] - r[2]) < 0.05, `hands mirror: ${l} / ${r}`);

  // Undo and redo restore exact arrays (keyboard and buttons).
  await page.locator('body').click({ position: { x: 5, y: 5 } });
  await page.keyboard.press('Control+z');
  await page.keyboard.press('Control+z');
  assert.deepEqual(await angles(), beforeMirror, 'undo twice: before both mirrors');
  await page.keyboard.press('Control+Shift+z');
  await page.keyboard.press('Control+y');
  assert.deepEqual(await angles(), mirrored, 'redo twice');
  await page.locator('#undo').click();
  assert.deepEqual((await angles())[9], 0);
  await page.locator('#redo').click();
  assert.deepEqual(await angles(), mirrored);
  // An arrow key on a slider is one step.
  await page.locator('#dof-l_elbow_flex').focus();
  await page.keyboard.press('ArrowRight');
  assert.equal((await angles())[3], 61, 'ArrowRight on a slider adds a degree');
  await page.keyboard.press('Control+z');
  assert.deepEqual(await angles(), mirrored);

  phase('handles');
  // Handles: hovering the left hand lights it; a drag of the right hand is one undo step.
  const hand = await page.evaluate(() => window.ps.screenOf(5));
  await page.mouse.move(hand.x + 6, hand.y + 6);
  await waitFor(() => window.ps.handles.hover === 5 && window.ps.stage.renderer.domElement.dataset.cursor === 'handle');
  await page.screenshot({ path: path.join(out, '3-hover-hand.png'), clip: { x: hand.x - 120, y: hand.y - 120, width: 240, height: 240 } });
  const steps = await page.evaluate(() => window.ps.history.undos.length);
  const preDrag = await angles();
  const right = await page.evaluate(() => window.ps.screenOf(6));
  await page.mouse.move(right.x + 20, right.y);  // inside the 40 px pick radius
  await page.mouse.down();
  for (let k = 1; k <= 8; k++) await page.mouse.move(right.x + 20 - 4 * k, right.y - 12 * k);
  await page.mouse.up();
  const postDrag = await angles();
  assert.ok(Math.abs(postDrag[4] - preDrag[4]) + Math.abs(postDrag[5] - preDrag[5]) > 5, 'the drag moved the right arm');
  assert.equal(await page.evaluate(() => window.ps.history.undos.length), steps + 1, 'a drag is one undo step');
  await page.keyboard.press('Control+z');
  assert.deepEqual(await angles(), preDrag);

  // The head's handle leans the torso: dragged to the screen's left, the figure's right.
  const headAt = await page.evaluate(() => window.ps.screenOf(13));
  await page.mouse.move(headAt.x, headAt.y);
  await page.mouse.down();
  await page.mouse.move(headAt.x - 60, headAt.y + 10, { steps: 6 });
  await page.mouse.up();
  const torso = await page.evaluate(() => window.ps.puppet.torso.slice());
  assert.ok(torso[2] > 10, `the torso leans to its right: ${torso}`);
  await page.keyboard.press('Control+z');
  assert.deepEqual(await page.evaluate(() => window.ps.puppet.torso.slice()), [0, 0, 0]);
  await waitFor(() => Math.abs(window.ps.live()[3 * 13]) < 0.03);  // the live view upright again
  await page.waitForTimeout(200);

  // A press 50 px off the nearest handle does not turn the view; one far away does.
  const near = await page.evaluate(() => {
    const h = window.ps.screenOf(11);
    for (let k = 0; k < 16; k++) {
      const p = { clientX: h.x + 50 * Math.cos(k * Math.PI / 8), clientY: h.y + 50 * Math.sin(k * Math.PI / 8) };
      const d = window.ps.stage.nearest(p, [5, 6, 11, 12, 13]).distance;
      if (d > 45 && d < 75) return { x: p.clientX, y: p.clientY, d };
    }
    return null;
  });
  assert.ok(near, 'a point 50 px off a handle');
  const yaw0 = await page.evaluate(() => window.ps.stage.yaw);
  await page.mouse.move(near.x, near.y);
  assert.equal(await page.evaluate(() => window.ps.stage.renderer.domElement.dataset.cursor), 'near');
  await page.mouse.down();
  await page.mouse.move(near.x + 60, near.y, { steps: 5 });
  await page.mouse.up();
  assert.equal(await page.evaluate(() => window.ps.stage.yaw), yaw0, 'a near miss leaves the camera');
  assert.deepEqual(await angles(), preDrag, 'and the pose');
  await page.mouse.move(near.x, near.y);
  await page.mouse.down({ button: 'right' });
  await page.mouse.move(near.x + 60, near.y, { steps: 5 });
  await page.mouse.up({ button: 'right' });
  const yaw1 = await page.evaluate(() => window.ps.stage.yaw);
  assert.notEqual(yaw1, yaw0, 'the right button turns the camera anywhere');
  const box = await page.locator('#view canvas').boundingBox();
  await page.mouse.move(box.x + 20, box.y + 20);
  await page.mouse.down();
  await page.mouse.move(box.x + 80, box.y + 20, { steps: 5 });
  await page.mouse.up();
  assert.notEqual(await page.evaluate(() => window.ps.stage.yaw), yaw1, 'a press well away turns the camera');

  phase('Space');
  // Space starts and stops a recording (not while typing in a number field).
  await page.locator('#val-torso_yaw').focus();
  await page.keyboard.press(' ');
  assert.equal(await page.evaluate(() => window.ps.recording()), false, 'Space in a value field types');
  await page.locator('#preset-stand').focus();
  const shownSpace = await shown();
  await page.keyboard.press(' ');
  assert.equal(await page.evaluate(() => window.ps.recording()), true, 'Space starts recording');
  assert.ok(await page.locator('#record.on').count() === 1);
  for (const v of [60, -40, 60]) { await page.locator('#dof-r_shoulder_abd').fill(String(v)); await page.waitForTimeout(300); }
  await page.locator('#preset-stand').focus();
  await page.keyboard.press(' ');
  assert.equal(await page.evaluate(() => window.ps.recording()), false, 'Space stops recording');
  assert.equal((await angles())[0], 40, 'Space did not also press the focused "stand" button');
  await waitFor((n) => window.ps.stats.resultsShownMs.length > n, shownSpace);
  // That live performance saves as a take too.
  await waitFor(() => !document.getElementById('take-save').disabled);
  const liveDownload = await downloadFrom('#take-save');
  const liveTake = path.join(out, 'live-' + liveDownload.suggestedFilename());
  await liveDownload.saveAs(liveTake);
  const liveRows = readFileSync(liveTake, 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
  assert.ok(liveRows[0].startsWith('time_s,') && liveRows.length > 8 && Number(liveRows.at(-1).split(',')[0]) > 0.5, `the live take has ${liveRows.length} rows`);
  assert.ok(liveRows.slice(1).some((r) => Number(r.split(',')[9]) > 55), 'with the right arm raised in it');

  phase('keyframes');
  // Keyframes: down / up (arms up, legs out) / down / up.
  const down = async () => { await page.locator('#preset-stand').click(); };
  const up = async () => {
    await page.locator('#preset-armsup').click();
    await page.locator('#dof-l_hip_abd').fill('22');
    await page.locator('#mirror-left_leg').click();
  };
  for (const pose of [down, up, down, up]) { await pose(); await page.locator('#key-add').click(); }
  const times = () => page.evaluate(() => window.ps.timeline.keys.map((k) => k.t));
  assert.deepEqual(await times(), [0, 0.5, 1, 1.5], 'keys 0.5 s apart by default');
  assert.equal(await page.locator('.key-strip .key').count(), 4);
  // Stretch 1.5 s -> 2.25 s: every time scales by 1.5; undo puts them back.
  await page.locator('#key-length').fill('2.25');
  await page.locator('#key-length').press('Enter');
  assert.deepEqual(await times(), [0, 0.75, 1.5, 2.25]);
  await page.locator('#undo').click();
  assert.deepEqual(await times(), [0, 0.5, 1, 1.5], 'undo the stretch');
  await page.locator('#key-length').fill('1.35');
  await page.locator('#key-length').press('Enter');
  assert.deepEqual(await times(), [0, 0.45, 0.9, 1.35]);
  // Select a key by keyboard, move it with the arrows and back; its pose shows.
  await page.locator('.key-strip .key').nth(1).focus();
  await page.keyboard.press('Enter');
  assert.ok((await angles())[0] > 80 && (await angles())[9] === 22, 'the selected key\'s pose is shown');
  await page.keyboard.press('ArrowRight');
  assert.deepEqual(await times(), [0, 0.5, 0.9, 1.35]);
  await page.keyboard.press('ArrowLeft');
  assert.deepEqual(await times(), [0, 0.45, 0.9, 1.35]);
  // Update a key from the current pose, and undo that.
  await page.locator('#dof-torso_pitch').fill('12');
  await page.locator('#key-update').click();
  assert.equal(await page.evaluate(() => window.ps.timeline.keys[1].torso[1]), 12, 'key 2 updated');
  await page.keyboard.press('Control+z');
  assert.equal(await page.evaluate(() => window.ps.timeline.keys[1].torso[1]), 0, 'undo the update');
  // Drag the last key along the strip, then undo; add a spare key and delete it.
  const last = await page.locator('.key-strip .key').nth(3).boundingBox();
  await page.mouse.move(last.x + last.width / 2, last.y + last.height / 2);
  await page.mouse.down();
  await page.mouse.move(last.x + last.width / 2 + 40, last.y + last.height / 2, { steps: 4 });
  await page.mouse.up();
  assert.ok((await times())[3] > 1.4, 'dragged later');
  await page.keyboard.press('Control+z');
  assert.deepEqual(await times(), [0, 0.45, 0.9, 1.35], 'undo the drag');
  await page.locator('#key-add').click();
  assert.equal((await times()).length, 5);
  await page.locator('#key-delete').click();
  assert.deepEqual(await times(), [0, 0.45, 0.9, 1.35]);
  await shot('4-keyframes');

  phase('play');
  // Play the keys three times over as a performance: it plays as a take, results come.
  await page.locator('#key-repeat').fill('3');
  const shownPlay = await shown();
  await page.locator('#key-play').click();
  await untilOrError(() => window.ps.lastFrame()?.source === 'take');
  await page.waitForTimeout(1500);
  await shot('5-performing');
  await untilOrError((n) => window.ps.stats.resultsShownMs.length > n, shownPlay, { timeout: 30000 });
  const behaviors = await page.evaluate(() => fetch('/api/behaviors').then((r) => r.json()));
  const ids = await page.evaluate(() => [...document.querySelectorAll('#results [data-id]')].map((e) => Number(e.dataset.id)));
  assert.ok(ids.length >= 5, `results shown: ${ids}`);
  const hits = ids.map((id) => behaviors.find((b) => b.id === id));
  const stem = (b) => b.stem ?? path.basename(b.clip).replace(/\.[^.]*$/, '');
  assert.ok(hits.some((b) => jumpingJacks.includes(stem(b))), `a jumping jacks trial (${jumpingJacks}) among ${hits.map(stem)}`);
  assert.ok(hits.some((b) => /jumping jacks/.test(b.description)), 'its description says jumping jacks');
  // The server wrote the keys' take (POST /api/take/format): nothing shows as an error.
  assert.ok(await page.evaluate(() => document.getElementById('error').hidden), 'no error banner after playing the keys');
  await page.waitForTimeout(500);
  await shot('6-results');

  phase('save and upload');
  // Save the performance as a take, re-read it, and upload it back: it plays as a take.
  await waitFor(() => !document.getElementById('take-save').disabled);
  const download = await downloadFrom('#take-save');
  assert.match(download.suggestedFilename(), /^performance-\d{4}-\d\d-\d\d-\d{6}\.take\.csv$/);
  const saved = path.join(out, download.suggestedFilename());
  await download.saveAs(saved);
  const rows = readFileSync(saved, 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
  assert.ok(rows[0].startsWith('time_s,torso_qw,'), rows[0]);
  const duration = Number(rows.at(-1).split(',')[0]);
  assert.ok(Math.abs(duration - (3 * 1.8 - 0.45)) < 0.05 && rows.length > 250, `the take lasts ${duration} s, ${rows.length} rows`);
  await page.waitForTimeout(600);  // the virtual puppet takes the live view back
  const shownUpload = await shown();
  await page.setInputFiles('#upload', saved);
  await waitFor((name) => document.getElementById('status').textContent.includes(name), download.suggestedFilename());
  await waitFor(() => window.ps.lastFrame()?.source === 'take');
  await untilOrError((n) => window.ps.stats.resultsShownMs.length > n, shownUpload, { timeout: 30000 });
  const errors = await page.evaluate(() => window.ps.stats.errors.filter((e) => !e.includes('live frame')));
  assert.deepEqual(errors, [], 'no request failed');
  await context.close();
  phase('the 1280x800 page');

  // A 4K-like look: 1920x1080 at scale 2, with keys on the strip.
  context = await launch({ width: 1920, height: 1080, scale: 2, profile: 'profile-hidpi' });
  page = context.pages()[0] ?? await context.newPage();
  ({ waitFor, shot } = attach(page, failures));
  await page.goto(url);
  await waitFor(() => window.ps?.stats?.frames > 10);
  for (const preset of ['armsup', 'walk']) { await page.locator('#preset-' + preset).click(); await page.locator('#key-add').click(); }
  const hand2 = await page.evaluate(() => window.ps.screenOf(12));
  await page.mouse.move(hand2.x, hand2.y);
  await waitFor(() => window.ps.handles.hover === 12);
  await shot('7-hidpi');
  phase('the 1920x1080x2 page');
});
