// The result cards and previews end to end in headless Chromium: an index holding the
// same CMU trials as AMC and as BVH, a take made from one of them uploaded: ten cards,
// no trial span twice, all inside a 1280x800 window, quality and limb bars (when the
// server sends them), previews drawn (pixels read), the text, duration and source
// filters, keyboard choice, the performance replayed beside the chosen behaviour in
// sync (and stopped by posing the puppet), the orbit camera, batch selection, trial
// descriptions marked as such; the server's explanation of each hit (quality,
// mean_error_m, limbs) and the walk's root motion; screenshots at 1280x800 and
// 1920x1080 x2.
import path from 'node:path';
import assert from 'node:assert/strict';
import { makeTake, out, repo, data, run, importIndex, serve, launch, attach, main } from './harness.mjs';

await main(async (failures) => {
  // CMU's trial lines, and the activities of 14_06 labelled second by second.
  const fs = await import('node:fs');
  const described = path.join(out, 'descriptions.tsv');
  fs.writeFileSync(described, fs.readFileSync(path.join(data, 'cmu/index.tsv'), 'utf8') + '\n' +
    fs.readFileSync(path.join(repo, 'tests/app/data/activities.tsv'), 'utf8'));
  const db = importIndex('index.db', ['cmu/asf-amc/14', 'cmu/bvh-daz/14', 'cmu/asf-amc/02', 'cmu/bvh-daz/02'], described);
  const url = await serve(db);
  const context = await launch({ width: 1280, height: 800 });
  const page = context.pages()[0] ?? await context.newPage();
  const { waitFor, shot } = attach(page, failures);
  await page.goto(url);
  await waitFor(() => document.getElementById('status').textContent.includes('behaviours'));

  // A take made from the walk 02_01 (staged as 02_01.amc and 02_01.bvh).
  const behaviors = await page.evaluate(() => fetch('/api/behaviors').then((r) => r.json()));
  const target = behaviors.find((b) => b.clip.endsWith('02_01.amc'));
  assert.ok(behaviors.some((b) => b.clip.endsWith('02_01.bvh')), 'the index holds 02_01 as BVH too');
  const takePath = path.join(out, 'walk.take.csv');
  run(makeTake, [target.clip, String(target.start_frame), String(target.end_frame), takePath]);
  const upload = async () => {
    const shown = await page.evaluate(() => window.ps.stats.resultsShownMs.length);
    await page.setInputFiles('#upload', takePath);
    await waitFor((n) => window.ps.stats.resultsShownMs.length > n, shown, { timeout: 30000 });
  };
  // While the walk plays, the cards refresh each second without previews (they would
  // hold up the live view); the final results then get theirs.
  const partialSeen = page.evaluate(() => new Promise((resolve) => {
    let started = false, refreshed = 0, previews = 0, cards = 0;
    const look = () => {
      if (window.ps.recording()) {
        started = true;
        if (window.ps.stats.partialQueries > 0) {
          refreshed = window.ps.stats.partialQueries;
          previews = Math.max(previews, window.ps.previewDraws().length);
          cards = Math.max(cards, document.querySelectorAll('#results li').length);
        }
      } else if (started) return resolve({ refreshed, previews, cards });
      setTimeout(look, 20);
    };
    look();
  }));
  await upload();
  const partial = await partialSeen;
  assert.ok(partial.refreshed > 0 && partial.cards > 0 && partial.previews === 0, `cards without previews while performing: ${JSON.stringify(partial)}`);

  // What the server sends for this performance: every hit explained.
  const raw = await page.evaluate(async (take) => {
    const token = document.querySelector('meta[name="ps-token"]').content;
    const r = await fetch('/api/query', { method: 'POST', body: JSON.stringify({ take, top: 30 }),
      headers: { 'Content-Type': 'application/json', 'X-Puppetsearch-Token': token } });
    return r.json();
  }, (await import('node:fs')).readFileSync(takePath, 'utf8'));
  for (const f of ['quality', 'mean_error_m', 'limbs', 'stem', 'format']) {
    assert.ok(raw.every((h) => h[f] !== undefined), `every hit has ${f}: ${JSON.stringify(raw[0])}`);
  }
  // The take made from the walk matches the walk best, and well; its legs moved most.
  const mine = raw.find((h) => h.id === target.id);
  assert.ok(mine && mine.quality >= 60 && mine.quality >= Math.max(...raw.map((h) => h.quality)) - 5,
    `the walk's own behaviour matches well: ${JSON.stringify(mine)}; best ${Math.max(...raw.map((h) => h.quality))}`);
  const moved = Object.fromEntries(mine.limbs.map((l) => [l.name, l.moved]));
  assert.ok(Math.min(moved.left_leg, moved.right_leg) > Math.max(moved.torso, 0), `a walk moves its legs: ${JSON.stringify(mine.limbs)}`);

  // Ten cards; no two of one stem whose spans overlap by more than half; the walk's
  // AMC and BVH hits folded into one card.
  await page.waitForTimeout(800);  // previews draw
  const cards = await page.evaluate(() => window.ps.cards());
  assert.equal(cards.length, 10);
  for (let a = 0; a < cards.length; a++) {
    for (let b = a + 1; b < cards.length; b++) {
      const [x, y] = [cards[a], cards[b]];
      const overlap = Math.min(x.span[1], y.span[1]) - Math.max(x.span[0], y.span[0]);
      assert.ok(x.stem !== y.stem || overlap <= 0.5 * Math.min(x.span[1] - x.span[0], y.span[1] - y.span[0]),
        `cards ${x.id} and ${y.id} are one trial span (${x.stem})`);
    }
  }
  const walk = cards.find((c) => c.stem === '02_01');
  assert.ok(walk && walk.also.some((h) => h.format !== walk.format), `02_01 shown once, also as the other format: ${JSON.stringify(walk)}`);
  assert.match(await page.locator(`#results li[data-id="${walk.id}"] .also`).textContent(), /also as (AMC|BVH)/);
  assert.ok(cards.slice(0, 3).some((c) => c.stem === '02_01'), 'the walk among the first three');

  // Every card inside the 1280x800 window, none scrolled away.
  const boxes = () => page.evaluate(() => [...document.querySelectorAll('#results li')].map((li) => li.getBoundingClientRect().toJSON()));
  for (const box of await boxes()) {
    assert.ok(box.width > 150 && box.x >= 0 && box.y >= 0 && box.right <= 1280 && box.bottom <= 800,
      `card inside the viewport: ${JSON.stringify(box)}`);
  }
  assert.ok(await page.evaluate(() => document.documentElement.scrollHeight <= innerHeight + 1), 'the page does not scroll');

  // Quality in words and limb bars; the walk's legs made it match.
  const texts = await page.evaluate(() => [...document.querySelectorAll('#results li')].map((li) => ({
    quality: li.querySelector('.quality')?.textContent, level: li.querySelector('.quality')?.classList[1],
    error: li.querySelector('.error')?.textContent, limbs: li.querySelectorAll('.limb').length, key: [...li.querySelectorAll('.limb.key .name')].map((n) => n.textContent), fills: [...li.querySelectorAll('.limb .fill')].map((f) => f.style.height),
    desc: li.querySelector('.desc').textContent, scope: li.querySelector('.desc .scope')?.textContent, stem: li.dataset.stem,
    id: Number(li.dataset.id), title: li.title })));
  texts.forEach((t) => assert.match(t.quality, /^\d+% match$/));
  texts.forEach((t) => assert.match(t.error, /^joints \d+ cm off on average$/));
  texts.forEach((t) => { assert.equal(t.limbs, 5); assert.ok(t.fills.every((h) => /%$/.test(h))); });
  const walkCard = texts.find((t) => t.stem === '02_01');
  assert.ok(walkCard.key.includes('L leg') && walkCard.key.includes('R leg'), `the walk's legs highlighted: ${walkCard.key}`);
  assert.equal(walkCard.level, 'good', 'a good match looks good');
  texts.forEach((t) => assert.equal(t.level, parseInt(t.quality, 10) >= 70 ? 'good' : parseInt(t.quality, 10) >= 40 ? 'fair' : 'poor'));
  texts.forEach((t) => assert.ok(t.title.includes(t.desc), 'the whole description in the tooltip'));
  // A trial's description that lists several activities, on a behaviour cut from that
  // trial, is marked "trial:"; the walk's ("walk") is the behaviour's own, and so is a
  // label of its own span.
  const perClip = new Map();
  for (const b of behaviors) perClip.set(b.clip, (perClip.get(b.clip) || 0) + 1);
  for (const t of texts) {
    const b = behaviors.find((x) => x.id === t.id);
    const listed = b.description.split(/[,;]/).filter((w) => w.trim()).length > 1;
    const own = b.description !== b.trial_description;
    assert.equal(t.scope === 'trial: ', listed && !own && perClip.get(b.clip) > 1, `card ${t.id} (${b.clip}: ${b.description}): ${t.desc}`);
  }
  assert.equal(texts.find((t) => t.stem === '02_01').scope, undefined, 'the walk is described as itself');
  assert.ok(texts.some((t) => t.scope && /^trial: .+,/.test(t.desc)), `some card shows a trial's list: ${texts.map((t) => t.desc)}`);

  // Previews drawn: each card's canvas holds a figure (orange pixels, 0.5% or more).
  const painted = () => [...document.querySelectorAll('#results canvas')].map((c) => {
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0; for (let k = 0; k < d.length; k += 4) if (d[k] > 120 && d[k + 1] > 80 && d[k + 2] < 90) n++;
    return n / (c.width * c.height);
  });
  await waitFor(() => [...document.querySelectorAll('#results canvas')].every((c) => {
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0; for (let k = 0; k < d.length; k += 4) if (d[k] > 120 && d[k + 1] > 80 && d[k + 2] < 90) n++;
    return n / (c.width * c.height) > 0.005;
  }), null, { timeout: 45000 }).catch(async (e) => { throw new Error(`${e.message}: previews ${await page.evaluate(painted)}`); });
  await waitFor(() => { const d = window.ps.previewDraws(); return d.length === 10 && d.every((n) => n > 1); }, null, { timeout: 10000 })
    .catch(async (e) => { throw new Error(`${e.message}: every preview plays: ${await page.evaluate(() => window.ps.previewDraws())}`); });
  assert.equal(await page.locator('#error').isVisible(), false, 'no error banner after a search that worked');
  await shot('1-results-1280x800');

  // Keyboard: Tab from the filters reaches the cards, arrows move, Enter chooses.
  await page.locator('#filter-source').focus();
  await page.keyboard.press('Tab');
  assert.equal(await page.evaluate(() => document.activeElement.closest('#results li') === document.querySelector('#results li')), true, 'Tab reaches the first card');
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('ArrowDown');
  const focused = await page.evaluate(() => Number(document.activeElement.dataset.id));
  assert.equal(focused, cards[3].id, 'right then down is the fourth card (two columns)');
  await page.keyboard.press('Enter');
  await waitFor((id) => window.ps.stats.chosen === id && window.ps.player().frame > 2, focused);
  assert.ok(await page.locator(`#results li[data-id="${focused}"]`).evaluate((li) => li.classList.contains('chosen')));
  assert.match(await page.locator('#chosen-label').textContent(), /^#4 /, 'the stage names the card by its rank');
  await shot('2-focused-card');

  // Choose the walk; replay side by side: both figures advance, the scrub drives both.
  await page.locator(`#results li[data-id="${walk.id}"]`).focus();
  await page.keyboard.press(' ');
  await waitFor((id) => window.ps.stats.chosen === id, walk.id);
  assert.equal(await page.locator('#record').evaluate((b) => b.classList.contains('on')), false, 'Space on a card chooses, it does not record');
  await page.locator('#replay').focus();
  await page.keyboard.press('Enter');
  await waitFor(() => window.ps.replay().on && window.ps.replay().performanceFrame >= 0);
  const r1 = await page.evaluate(() => ({ ...window.ps.replay(), live: window.ps.live().slice() }));
  await page.waitForTimeout(500);
  const r2 = await page.evaluate(() => ({ ...window.ps.replay(), live: window.ps.live().slice() }));
  assert.ok(r1.performanceFrames > 60, `the performance was kept: ${r1.performanceFrames} frames`);
  assert.notEqual(r2.performanceFrame, r1.performanceFrame, 'the performance advances');
  assert.notEqual(r2.chosenFrame, r1.chosenFrame, 'the chosen behaviour advances');
  assert.ok(r1.live.some((v, k) => Math.abs(v - r2.live[k]) > 0.02), 'the left figure moves with the replay');
  await shot('3-replay');
  await page.locator('#play-pause').click();
  await page.locator('#scrub').fill('30');  // 1 s at the index's 30 fps
  // Generous: on a loaded machine (the sanitizer tests beside it) frames come seconds apart.
  await waitFor(() => Math.abs(window.ps.replay().performanceTime - 1) < 0.05 && window.ps.replay().chosenFrame === 30,
                null, { timeout: 60000 });
  // The chosen walk travels with the server's root path: as far as its pelvis went.
  const joints = await page.evaluate((id) => fetch(`/api/behaviors/${id}/joints`).then((r) => r.json()), walk.id);
  assert.ok(Array.isArray(joints.root) && joints.root.length === joints.frames.length, `root: one [x, y, z, yaw] a frame (${joints.root_error})`);
  const at = () => page.evaluate(() => window.ps.stage.chosen.group.position.clone());
  const p0 = await at(); await page.locator('#scrub').fill('75'); await page.waitForTimeout(100);
  const p1 = await at();
  const [q0, q1] = [joints.root[30], joints.root[75]];
  const went = Math.hypot(q1[0] - q0[0], q1[2] - q0[2]);
  assert.ok(went > 0.8, `a walk goes somewhere in 1.5 s: ${went} m`);
  assert.ok(Math.abs(Math.hypot(p1.x - p0.x, p1.z - p0.z) - went) < 0.05, `the figure travels as its root: ${JSON.stringify([p0, p1])} vs ${went} m`);
  await page.locator('#play-pause').click();
  await page.locator('#replay').click();
  assert.equal(await page.evaluate(() => window.ps.replay().on), false, 'the replay stops');

  // Dragging a puppet handle during a replay stops it: the left figure is the puppet again.
  await page.locator('#replay').click();
  await page.locator('#virtual-on').check();
  await page.locator('#scrub').fill('0');  // the walk back at its start, both figures in view
  await page.waitForTimeout(1200);  // the camera glides there
  assert.equal(await page.evaluate(() => window.ps.replay().on), true, 'replaying again');
  const hand = await page.evaluate(() => window.ps.screenOf(5));
  const before = await page.evaluate(() => window.ps.puppet.angles.slice());
  await page.mouse.move(hand.x, hand.y); await page.mouse.down();
  assert.equal(await page.evaluate(() => window.ps.replay().on), false, 'the press on a handle stops the replay');
  await page.mouse.move(hand.x - 35, hand.y - 35, { steps: 6 }); await page.mouse.up();
  const after = await page.evaluate(() => window.ps.puppet.angles.slice());
  assert.ok(after.some((v, k) => Math.abs(v - before[k]) > 3), `the drag posed the puppet: ${before} -> ${after}`);
  // The left figure is the streamed puppet again (its joints are the newest frame's).
  await waitFor(() => window.ps.lastFrame().source === 'virtual' && window.ps.live() === window.ps.lastFrame().joints);
  assert.equal(await page.evaluate(() => window.ps.replay().performanceFrame), -1, 'the left figure no longer replays');
  await page.locator('#virtual-on').uncheck();

  // The orbit camera: wheel zooms, keys zoom and reset, a background drag turns it.
  const cam = () => page.evaluate(() => ({ zoom: window.ps.stage.zoom, yaw: window.ps.stage.yaw }));
  const view = await page.locator('#view').boundingBox();
  const canvasBox = await page.locator('#view canvas').boundingBox();
  assert.ok(Math.abs(canvasBox.height - view.height) < 2 && Math.abs(canvasBox.width - view.width) < 2, 'the canvas fills its box');
  await page.mouse.move(view.x + 20, view.y + view.height - 20);
  await page.mouse.wheel(0, 300);
  assert.ok((await cam()).zoom > 1.2, 'the wheel zooms out');
  await page.locator('#view canvas').focus();
  await page.keyboard.press('0');
  await page.keyboard.press('+');
  assert.ok(Math.abs((await cam()).zoom - 0.85) < 1e-6, '+ zooms in after 0 reset');
  await page.mouse.move(view.x + 15, view.y + 15); await page.mouse.down();
  await page.mouse.move(view.x + 90, view.y + 20, { steps: 5 }); await page.mouse.up();
  assert.ok(Math.abs((await cam()).yaw - 0.25) > 0.3, 'a background drag orbits');
  await page.mouse.dblclick(view.x + 15, view.y + 15);
  assert.deepEqual(await cam(), { zoom: 1, yaw: 0.25 }, 'double-click resets the view');

  // Batch selection, from the keyboard: the focused card's box is the next Tab stop.
  await page.locator('#results li').nth(1).focus();
  await page.keyboard.press('Tab');
  assert.equal(await page.evaluate(() => document.activeElement.closest('#results li')?.dataset.id), String(cards[1].id));
  await page.keyboard.press(' ');
  await page.locator('#results li').nth(2).locator('.select input').check();
  assert.deepEqual(await page.evaluate(() => window.ps.selectedIds()), [cards[1].id, cards[2].id]);

  // Filters: a text, a duration range and a source re-run the query; the cards obey.
  await page.locator('#filter-text').fill('jog');
  await waitFor(() => { const c = [...document.querySelectorAll('#results li')];
    return c.length > 0 && c.every((li) => li.title.toLowerCase().includes('jog')); });
  const jog = await page.evaluate(() => window.ps.cards().map((c) => c.stem));
  assert.ok(!jog.includes('02_01') && jog.includes('02_03'), `jog: ${jog}`);
  await shot('4-filter-jog');
  // A label only 14_06's spans carry: its behaviours show it as their own, the trial's
  // line in the tooltip.
  await page.locator('#filter-text').fill('left arm overhead');
  await waitFor(() => { const c = window.ps.cards(); return c.length > 0 && c.every((x) => x.stem === '14_06'); });
  const labelled = await page.evaluate(() => [...document.querySelectorAll('#results li')].map((li) => {
    const d = li.querySelector('.desc');
    return { text: d.textContent, title: d.title, own: d.classList.contains('own') };
  }));
  for (const l of labelled) {
    assert.ok(l.own && l.text.includes('left arm overhead') && !l.text.startsWith('trial:'), `own label: ${JSON.stringify(l)}`);
    assert.ok(l.title.includes('jumping jacks, jog'), `the trial's line in the tooltip: ${l.title}`);
  }
  await shot('4-filter-own-label');
  await page.locator('#filter-text').fill('');
  await page.locator('#filter-source').selectOption('bvh');
  await page.locator('#filter-min').fill('2');
  await waitFor(() => { const c = window.ps.cards();
    return c.length > 0 && c.every((x) => x.format === 'bvh' && x.span[1] - x.span[0] >= 2); });
  await page.locator('#filter-source').selectOption('');
  await page.locator('#filter-min').fill('');
  await waitFor(() => window.ps.cards().length === 10);

  // A large screen (1920x1080 at scale 2, as a 4K display): ten cards fit, the real
  // answers on them; the chosen walk travels and the camera follows.
  assert.deepEqual(await page.evaluate(() => window.ps.stats.errors), [], 'no request failed');
  await context.close();  // one Chromium at a time
  const big = await launch({ width: 1920, height: 1080, scale: 2, profile: 'profile-4k' });
  const page4k = big.pages()[0] ?? await big.newPage();
  const at4k = attach(page4k, failures);
  await page4k.goto(url);
  await at4k.waitFor(() => document.getElementById('status').textContent.includes('behaviours'));
  await page4k.setInputFiles('#upload', takePath);
  await at4k.waitFor(() => window.ps.stats.resultsShownMs.length > 0, null, { timeout: 30000 });
  const cards4k = await page4k.evaluate(() => [...document.querySelectorAll('#results li')].map((li) => ({
    quality: li.querySelector('.quality')?.textContent, level: li.querySelector('.quality')?.classList[1],
    error: li.querySelector('.error')?.textContent, limbs: li.querySelectorAll('.limb').length, key: [...li.querySelectorAll('.limb.key .name')].map((n) => n.textContent) })));
  cards4k.forEach((c) => {
    assert.match(c.quality, /^\d+% match$/); assert.match(c.error, /^joints \d+ cm off on average$/); assert.equal(c.limbs, 5);
  });
  const walk4k = await page4k.evaluate(() => window.ps.cards().findIndex((c) => c.stem === '02_01'));
  assert.ok(cards4k[walk4k].key.includes('L leg') && cards4k[walk4k].key.includes('R leg'), 'the legs made the walk match');
  await page4k.locator('#results li').nth(walk4k).click();
  await at4k.waitFor(() => window.ps.player().frame > 3);
  const where = () => page4k.evaluate(() => ({ figure: window.ps.stage.chosen.group.position.clone(), target: window.ps.stage.target.clone() }));
  const w0 = await where(); await page4k.waitForTimeout(700); const w1 = await where();
  const apart = (a, b) => Math.hypot(b.x - a.x, b.z - a.z);
  assert.ok(apart(w0.figure, w1.figure) > 0.3, `the walk travels: ${JSON.stringify([w0.figure, w1.figure])}`);
  assert.ok(apart(w0.target, w1.target) > 0.05, 'the camera follows');
  const boxes4k = await page4k.evaluate(() => [...document.querySelectorAll('#results li')].map((li) => li.getBoundingClientRect().toJSON()));
  assert.equal(boxes4k.length, 10);
  boxes4k.forEach((box) => assert.ok(box.bottom <= 1080 && box.right <= 1920, `card inside the large window: ${JSON.stringify(box)}`));
  await at4k.shot('5-results-1920x1080x2');
  // The chosen walk's card, focused: its whole description over the text column, its select box visible.
  await page4k.locator('#results li').nth(walk4k).screenshot({ path: path.join(out, '5b-card-x2.png') });
  assert.ok(await page4k.locator('#results li').nth(walk4k).locator('.select').isVisible());
  // With every field shown, the cards still fit 1280x800, descriptions included.
  await page4k.setViewportSize({ width: 1280, height: 800 });
  await page4k.waitForTimeout(300);
  const fit = await page4k.evaluate(() => [...document.querySelectorAll('#results li')].map((li) => {
    const box = li.getBoundingClientRect(), desc = li.querySelector('.desc').getBoundingClientRect();
    return { bottom: box.bottom, right: box.right, descTop: desc.top, descBottom: desc.bottom, cardBottom: box.bottom };
  }));
  fit.forEach((f) => assert.ok(f.bottom <= 800 && f.right <= 1280 && f.descTop + 14 <= f.cardBottom, `fits: ${JSON.stringify(f)}`));
  await at4k.shot('6-all-fields-1280x800');
  assert.deepEqual(await page4k.evaluate(() => window.ps.stats.errors), [], 'no request failed (large screen)');
});
