// The results as cards people can judge: match quality in plain words, which limbs
// made it match, rank, clip, span, formats; one card per trial span whatever formats
// hold it (hits of the same clip stem whose spans overlap by more than half fold into
// the best one); filters over descriptions, clip names, duration and source; cards
// operable from the keyboard (Tab to the list, arrows between cards, Enter or Space
// chooses) with a "select" box each for batch export.
import { loopPreview } from './preview.js';

const $ = (id) => document.getElementById(id);
const MAX_CARDS = 10;
const LIMBS = [['left_arm', 'L arm'], ['right_arm', 'R arm'], ['left_leg', 'L leg'], ['right_leg', 'R leg'], ['torso', 'torso']];

let options = null;  // {getMotion, onChoose, onFilterChange, stats}
let previews = [];
let cards = [];  // [{hit, also: [hits], stem, format, li}]
const selected = new Set();  // behaviour ids ticked for export
let chosenId = null;

const fileName = (clip) => clip.split('/').pop();
// The server names each hit's trial and format (the same trial in two formats shares the stem).
export const stemOf = (hit) => hit.stem;
export const formatOf = (hit) => hit.format;
const spanOf = (hit) => [hit.start_frame / hit.fps, hit.end_frame / hit.fps];

// Folds hits (best first) into at most `max` cards: a hit joins an earlier card of the
// same stem when their spans (seconds) overlap by more than half of the shorter one.
export function foldResults(results, max = MAX_CARDS) {
  const out = [];
  for (const hit of results) {
    const stem = stemOf(hit), [a0, a1] = spanOf(hit);
    const card = out.find((c) => {
      if (c.stem !== stem) return false;
      const [b0, b1] = spanOf(c.hit);
      return Math.min(a1, b1) - Math.max(a0, b0) > 0.5 * Math.min(a1 - a0, b1 - b0);
    });
    if (card) card.also.push(hit);
    else if (out.length < max) out.push({ hit, also: [], stem, format: formatOf(hit) });
  }
  return out;
}

// The filter of the query body ({text?, min_s?, max_s?, source?}), or undefined when
// nothing is set.
export function resultsFilter() {
  const f = {};
  const text = $('filter-text').value.trim();
  const min = parseFloat($('filter-min').value), max = parseFloat($('filter-max').value);
  if (text) f.text = text;
  if (Number.isFinite(min)) f.min_s = min;
  if (Number.isFinite(max)) f.max_s = max;
  if ($('filter-source').value) f.source = $('filter-source').value;
  return Object.keys(f).length ? f : undefined;
}

// CMU's index.tsv describes a whole trial in one line, often a list of activities
// ("jumping jacks, jog, squats"), and every behaviour cut from that trial carries it.
// A description that lists several activities, in a clip cut into several behaviours,
// is the trial's, not the behaviour's: the card says "trial:". The behaviours per clip
// come from GET /api/behaviors, read once. A behaviour labelled apart from its trial
// (import --descriptions with FROM-TO spans) shows its own label, and the trial's in
// its tooltip.
let perClip = null;  // clip path -> number of behaviours
const loadClips = () => fetch('/api/behaviors').then((r) => (r.ok ? r.json() : [])).then((list) => {
  perClip = new Map();
  for (const b of list) perClip.set(b.clip, (perClip.get(b.clip) || 0) + 1);
}).catch(() => {});
export const ownDescription = (hit) =>
  typeof hit.trial_description === 'string' && !!hit.description && hit.description !== hit.trial_description;
export function trialOnly(hit) {
  if (ownDescription(hit)) return false;
  const activities = (hit.description || '').split(/[,;]/).filter((w) => w.trim()).length;
  return activities > 1 && (!perClip || (perClip.get(hit.clip) ?? 2) > 1);
}

export const selectedIds = () => cards.filter((c) => selected.has(c.hit.id)).map((c) => c.hit.id);
export const cardsShown = () => cards.map((c) => ({ id: c.hit.id, stem: c.stem, format: c.format, span: spanOf(c.hit),
  also: c.also.map((h) => ({ id: h.id, format: formatOf(h) })), quality: c.hit.quality, trial: trialOnly(c.hit) }));
export const previewDraws = () => previews.map((p) => p.draws());

export function initResults(opts) {
  options = opts;
  loadClips();
  let timer = 0;
  const changed = (delay) => { clearTimeout(timer); timer = setTimeout(() => opts.onFilterChange(), delay); };
  $('filter-text').addEventListener('input', () => changed(300));
  for (const id of ['filter-min', 'filter-max']) $(id).addEventListener('input', () => changed(400));
  $('filter-source').addEventListener('change', () => changed(0));
  $('results').addEventListener('keydown', onKey);
}

export function markChosen(id) {
  chosenId = id;
  cards.forEach((c) => c.li.classList.toggle('chosen', c.hit.id === id));
}

const el = (tag, cls, text) => {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text !== undefined) e.textContent = text;
  return e;
};

// Five bars, each as high as that limb's match quality; the limbs that moved and
// matched well (those that made the match) highlighted.
function limbBars(limbs) {
  const box = el('div', 'limbs');
  const best = Math.max(...limbs.map((l) => l.quality ?? 0));
  const most = Math.max(1e-6, ...limbs.map((l) => l.moved ?? 0));
  const made = [];
  for (const [name, short] of LIMBS) {
    const l = limbs.find((x) => x.name === name);
    const bar = el('span', 'limb'); const track = el('span', 'track'); const fill = el('span', 'fill');
    track.append(fill);
    if (l) {
      fill.style.height = `${Math.max(4, Math.min(100, l.quality))}%`;
      const key = l.quality >= Math.max(60, best - 15) && (l.moved ?? 0) >= 0.5 * most;
      if (key) { bar.classList.add('key'); made.push(short); }
      if ((l.moved ?? 0) < 0.2 * most) bar.classList.add('still');
      bar.title = `${name.replace('_', ' ')}: ${Math.round(l.quality)}% match, ` +
        `${l.error_m !== undefined ? `${Math.round(l.error_m * 100)} cm off, ` : ''}${(l.moved ?? 0) >= 0.5 * most ? 'moved a lot' : 'moved little'}`;
    }
    bar.append(track, el('span', 'name', short));
    box.append(bar);
  }
  box.setAttribute('aria-label', made.length ? `matched by ${made.join(', ')}` : 'no limb stands out');
  return box;
}

function card(c, k) {
  const { hit } = c;
  const li = el('li', 'card'); li.dataset.id = hit.id; li.dataset.stem = c.stem;
  li.tabIndex = -1;
  const canvas = el('canvas');
  const info = el('div', 'info');
  const top = el('div', 'top');
  top.append(el('span', 'rank', `#${k + 1}`));
  if (hit.quality !== undefined) {
    // Coloured by level, so that a weak best match does not look like a good one.
    const q = el('span', `quality ${hit.quality >= 70 ? 'good' : hit.quality >= 40 ? 'fair' : 'poor'}`, `${Math.round(hit.quality)}% match`);
    q.title = '100% is the same motion; 37% is 15 cm off on average, after aligning the two in time';
    top.append(q);
  }
  else top.append(el('span', 'score', `dist. ${hit.distance?.toFixed(3) ?? hit.score.toFixed(3)}`));  // an older server
  const pick = el('label', 'select'); const box = el('input'); box.type = 'checkbox';
  box.checked = selected.has(hit.id); box.tabIndex = -1;
  box.setAttribute('aria-label', `select #${k + 1} for export`);
  box.addEventListener('click', (e) => e.stopPropagation());
  box.addEventListener('keydown', (e) => e.stopPropagation());
  box.addEventListener('change', () => { if (box.checked) selected.add(hit.id); else selected.delete(hit.id); });
  pick.append(box, 'select'); pick.addEventListener('click', (e) => e.stopPropagation());
  info.append(top);
  if (hit.mean_error_m !== undefined) {
    const error = el('div', 'error', `joints ${Math.round(hit.mean_error_m * 100)} cm off on average`);
    error.title = `after aligning the two in time, the 14 joints are ${(hit.mean_error_m * 100).toFixed(1)} cm apart on average`;
    info.append(error);
  }
  if (Array.isArray(hit.limbs) && hit.limbs.length) info.append(limbBars(hit.limbs));
  const [s0, s1] = spanOf(hit);
  const where = el('div', 'clip');
  where.append(el('span', 'stem', c.stem), ` ${s0.toFixed(1)}–${s1.toFixed(1)} s`);
  info.append(where);
  // The formats over the preview's corner: the best hit's, then the folded ones.
  const formats = el('div', 'formats');
  formats.append(el('span', 'fmt', c.format.toUpperCase()));
  const others = [...new Set(c.also.map(formatOf).filter((f) => f !== c.format))];
  if (others.length) { formats.append(el('span', 'also', `also as ${others.map((f) => f.toUpperCase()).join(', ')}`)); li.dataset.also = c.also.map((h) => h.id).join(','); }
  const trial = trialOnly(hit);
  const desc = el('div', 'desc');
  if (trial) {
    desc.append(el('span', 'scope', 'trial: '));
    desc.title = `the description of the whole trial ${c.stem}; this behaviour is one part of it`;
  } else if (ownDescription(hit)) {
    desc.classList.add('own');
    desc.title = `what happens in this part of ${c.stem}; the whole trial: ${hit.trial_description || '—'}`;
  }
  desc.append(hit.description || '—');
  info.append(desc);
  li.title = `${fileName(hit.clip)} ${s0.toFixed(2)}–${s1.toFixed(2)} s: ${trial ? 'trial: ' : ''}${hit.description || ''}` +
    (ownDescription(hit) && hit.trial_description ? ` (the whole trial: ${hit.trial_description})` : '');
  li.setAttribute('aria-label', `#${k + 1}${hit.quality !== undefined ? `, ${Math.round(hit.quality)}% match` : ''}, ` +
    `${c.stem} ${s0.toFixed(1)} to ${s1.toFixed(1)} s, ${c.format}${others.length ? ` and ${others.join(', ')}` : ''}: ` +
    `${trial ? 'trial: ' : ''}${hit.description || ''}`);
  li.append(canvas, info, formats, pick);
  li.addEventListener('click', () => { focusCard(k); choose(c); });
  li.addEventListener('focus', () => rove(k));  // however it got focus, Tab goes on from here
  c.li = li; c.box = box;
  return li;
}

export function showResults(results, { partial = false } = {}) {
  previews.forEach((p) => p.stop()); previews = [];
  const hadFocus = $('results').contains(document.activeElement) ? cards.findIndex((c) => c.li.contains(document.activeElement)) : -1;
  cards = foldResults(results);
  const list = $('results');
  list.replaceChildren(...cards.map(card));
  const folded = cards.reduce((n, c) => n + c.also.length, 0);  // not the hits past the tenth card
  // The server ranks only the behaviours passing the filter, so every hit is shown.
  const filter = resultsFilter();
  $('results-note').textContent = partial ? '(refreshing while you perform)'
    : !cards.length ? (filter ? 'no result passes the filter' : 'no results')
      : `(${cards.length} best${folded > 0 ? `; ${folded === 1 ? 'another format of the same take' : `${folded} other formats of the same takes`} folded in` : ''})`;
  const current = Math.max(0, cards.findIndex((c) => c.hit.id === chosenId));
  rove(current);
  if (hadFocus >= 0 && cards.length) focusCard(Math.min(hadFocus, cards.length - 1));
  markChosen(chosenId);
  for (const c of cards) {
    const canvas = c.li.querySelector('canvas');
    // Until its motion arrives (two reads at a time), the preview says so. The cards
    // refreshed while a performance goes on get no preview: each would be drawn once
    // and replaced a second later, and a dozen WebGL pictures at once hold up the
    // live view (software WebGL on a machine without a GPU).
    canvas.width = canvas.clientWidth || 80; canvas.height = canvas.clientHeight || 120;
    const ctx = canvas.getContext('2d');
    ctx.fillStyle = '#6b7280'; ctx.font = '11px system-ui, sans-serif'; ctx.textAlign = 'center';
    ctx.fillText(partial ? 'performing…' : 'loading…', canvas.width / 2, canvas.height / 2);
    if (partial) continue;
    options.getMotion(c.hit.id).then((m) => { if (canvas.isConnected) previews.push(loopPreview(canvas, m)); })
      .catch((e) => options.stats.errors.push(e.message));
  }
  options.stats.results = cards.length;
}

// The hit with the card's own rank (after folding), so that the page names it as the card does.
const choose = (c) => options.onChoose({ ...c.hit, rank: cards.indexOf(c) + 1 });

// One card at a time is in the Tab order (with its select box); arrows move it.
const rove = (k) => cards.forEach((c, i) => { c.li.tabIndex = i === k ? 0 : -1; c.box.tabIndex = i === k ? 0 : -1; });
function focusCard(k) { rove(k); cards[k]?.li.focus(); }

function onKey(e) {
  const k = cards.findIndex((c) => c.li === e.target);
  if (k < 0) return;
  const columns = Math.max(1, cards.filter((c) => c.li.offsetTop === cards[0].li.offsetTop).length);
  const moves = { ArrowLeft: -1, ArrowRight: 1, ArrowUp: -columns, ArrowDown: columns, Home: -k, End: cards.length - 1 - k };
  if (e.key in moves) {
    e.preventDefault();
    focusCard(Math.max(0, Math.min(cards.length - 1, k + moves[e.key])));
  } else if (e.key === 'Enter' || e.key === ' ') {
    e.preventDefault(); e.stopPropagation();  // Space here chooses; it does not record
    choose(cards[k]);
  }
}
