// The keyframe timeline: poses stored as keys at a playhead time on a strip, each
// selectable (click, Tab), movable (drag, ←/→), deletable (Delete) and updatable; a
// length that stretches every key's time; "play as performance" plays the interpolated
// keys into the live view as a take plays (recorded and queried); "save take" downloads
// the last performance as a take file. Take files have one writer, the server's (POST
// /api/take/format, /api/live/take): its errors are shown as errors, never papered over.
import { poseOf, setPose } from './puppet.js';
import { sampleKeys } from './keyframes.js';
import { showError } from './feedback.js';

const el = (tag, props = {}, ...children) => {
  const e = Object.assign(document.createElement(tag), props);
  e.append(...children);
  return e;
};
const round = (t) => Math.round(t * 1000) / 1000;
const stamp = (d = new Date()) => {
  const p = (n) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())}-${p(d.getHours())}${p(d.getMinutes())}${p(d.getSeconds())}`;
};

// api(path, body): the page's JSON caller (throws Error with .status on failure).
// playTake(text, name) -> {start_s, duration_s}: app.js's upload path.
// lastQuery(): the last performance's query ({from_s, to_s} or {take}).
export function mountTimeline({ container, puppet, api, playTake, lastQuery, isRecording, onPose, commit }) {
  const state = { keys: [], selected: -1, playhead: 0, played: null };
  const strip = el('div', { className: 'key-strip', id: 'key-strip', title: 'click to set the playhead' });
  const head = el('div', { className: 'playhead' });
  strip.append(head);
  const num = (id, label, props) => {
    const input = el('input', { type: 'number', id, className: 'time-value', ...props });
    return [el('label', { htmlFor: id, textContent: label }), input];
  };
  const [atLabel, at] = num('key-at', 'at', { min: 0, max: 120, step: 0.05 });
  const [lenLabel, length] = num('key-length', 'length', { min: 0.1, max: 120, step: 0.1 });
  const [repLabel, repeat] = num('key-repeat', 'repeat', { min: 1, max: 20, step: 1, value: 1 });
  const button = (id, text, title) => el('button', { type: 'button', id, textContent: text, title });
  const add = button('key-add', '+ add key', 'store the current pose at the playhead time');
  const update = button('key-update', 'update key', 'store the current pose in the selected key');
  const remove = button('key-delete', 'delete key', 'Delete');
  const play = button('key-play', '▶ play as performance', 'interpolate the keys, play them into the live view and query');
  const save = button('take-save', 'save take', 'download the last performance as a take file');
  const note = el('span', { id: 'timeline-note', className: 'hint' });
  container.append(strip,
    el('div', { className: 'row' }, add, atLabel, at, el('span', { textContent: 's' }), update, remove, lenLabel, length,
      el('span', { textContent: 's' }), repLabel, repeat, el('span', { textContent: '×' })),
    el('div', { className: 'row' }, play, save, note));

  const lastTime = () => (state.keys.length ? Math.max(...state.keys.map((k) => k.t)) : 0);
  let span = 2;  // seconds shown on the strip; held still during a drag
  const fitSpan = () => { span = Math.max(2, lastTime() + 0.75, state.playhead + 0.25); };

  function render({ focus = false } = {}) {
    const chosen = state.keys[state.selected];
    state.keys.sort((a, b) => a.t - b.t);
    state.selected = chosen ? state.keys.indexOf(chosen) : -1;
    strip.querySelectorAll('.key, .tick').forEach((k) => k.remove());
    // A ruler: a tick every half second, labelled every second.
    for (let t = 0.5; t < span; t += 0.5) {
      const tick = el('span', { className: 'tick' + (t % 1 === 0 ? ' whole' : ''), textContent: t % 1 === 0 ? `${t}s` : '' });
      tick.style.left = `${(t / span) * 100}%`;
      strip.append(tick);
    }
    state.keys.forEach((k, i) => {
      const b = el('button', { type: 'button', className: 'key' + (i === state.selected ? ' selected' : '') });
      b.dataset.index = i;
      b.style.left = `${(k.t / span) * 100}%`;
      b.setAttribute('aria-label', `key ${i + 1} at ${k.t.toFixed(2)} s`);
      b.title = `key ${i + 1}: ${k.t.toFixed(2)} s (←/→ move, Delete removes)`;
      strip.append(b);
      if (focus && i === state.selected) b.focus();
    });
    head.style.left = `${(state.playhead / span) * 100}%`;
    if (document.activeElement !== at) at.value = state.playhead.toFixed(2);
    if (document.activeElement !== length) length.value = lastTime().toFixed(2);
    update.disabled = remove.disabled = state.selected < 0;
    play.disabled = state.keys.length < 2;
  }

  const select = (i, { load = true, focus = false } = {}) => {
    state.selected = i;
    if (load && i >= 0) { setPose(puppet, state.keys[i]); onPose(); commit(); }
    render({ focus });
  };
  const keyOf = (e) => e.target.closest?.('.key');

  add.addEventListener('click', () => {
    const t = round(state.playhead);
    const same = state.keys.findIndex((k) => Math.abs(k.t - t) < 1e-3);
    const key = { t, ...poseOf(puppet) };
    if (same >= 0) state.keys[same] = key; else state.keys.push(key);
    state.keys.sort((a, b) => a.t - b.t);
    state.selected = state.keys.indexOf(key);  // render() keeps it through its sort
    state.playhead = round(lastTime() + 0.5);  // the next key's default time
    fitSpan(); render(); commit();
  });
  update.addEventListener('click', () => {
    if (state.selected < 0) return;
    Object.assign(state.keys[state.selected], poseOf(puppet)); render(); commit();
  });
  const deleteSelected = () => {
    if (state.selected < 0) return;
    state.keys.splice(state.selected, 1);
    state.selected = Math.min(state.selected, state.keys.length - 1);
    state.playhead = round(lastTime() + (state.keys.length ? 0.5 : 0));
    fitSpan(); render({ focus: true }); commit();
  };
  remove.addEventListener('click', deleteSelected);
  at.addEventListener('change', () => {
    const v = Number(at.value);
    if (Number.isFinite(v) && v >= 0) { state.playhead = round(v); fitSpan(); render(); }
  });
  // Stretching: every key's time scales by new length / old length.
  length.addEventListener('change', () => {
    const old = lastTime(), v = Number(length.value);
    if (!(old > 0) || !(v > 0)) { render(); return; }
    for (const k of state.keys) k.t = round(k.t * v / old);
    state.playhead = round(lastTime() + 0.5);
    fitSpan(); render(); commit();
  });

  // The strip: a click off the keys sets the playhead; a key is selected by a click
  // (its pose shown on the puppet) and dragged along.
  const timeAt = (e) => Math.max(0, ((e.clientX - strip.getBoundingClientRect().left) / strip.clientWidth) * span);
  let drag = null;
  strip.addEventListener('pointerdown', (e) => {
    const k = keyOf(e);
    if (!k) { state.playhead = round(timeAt(e)); fitSpan(); render(); return; }
    const key = state.keys[Number(k.dataset.index)];
    select(Number(k.dataset.index), { focus: true });
    drag = { key, moved: false };
    strip.setPointerCapture(e.pointerId);
    e.preventDefault();
  });
  strip.addEventListener('pointermove', (e) => {
    if (!drag) return;
    drag.key.t = round(Math.min(span, timeAt(e))); drag.moved = true;
    render();
  });
  const endDrag = () => {
    if (!drag) return;
    const moved = drag.moved; drag = null;
    fitSpan(); render({ focus: true });
    if (moved) commit();
  };
  strip.addEventListener('pointerup', endDrag);
  strip.addEventListener('pointercancel', endDrag);
  strip.addEventListener('keydown', (e) => {
    const k = keyOf(e);
    if (!k) return;
    const i = Number(k.dataset.index);
    if (e.key === 'ArrowLeft' || e.key === 'ArrowRight') {
      e.preventDefault();
      const key = state.keys[i];
      key.t = round(Math.max(0, key.t + (e.key === 'ArrowRight' ? 1 : -1) * (e.shiftKey ? 0.25 : 0.05)));
      state.selected = i;
      fitSpan(); render({ focus: true }); commit();
    } else if (e.key === 'Delete' || e.key === 'Backspace') {
      e.preventDefault(); state.selected = i; deleteSelected();
    } else if (e.key === 'Enter') {
      e.preventDefault(); select(i, { focus: true });
    }
  });
  strip.addEventListener('click', (e) => { const k = keyOf(e); if (k && e.detail === 0) select(Number(k.dataset.index), { focus: true }); });

  // ---- play as performance and save ----------------------------------------------------
  // A failure shows in the page's error banner and, briefly, beside the buttons.
  const fail = (what, e) => {
    note.textContent = `${what} failed`; note.classList.add('error');
    showError(`${what} failed: ${e.message}`);
  };
  const say = (text) => { note.textContent = text; note.classList.remove('error'); };
  const formatTake = async (frames) => (await api('/api/take/format', { frames, name: 'keyframed performance' })).take;
  play.addEventListener('click', async () => {
    try {
      const frames = sampleKeys(state.keys, Math.max(1, Math.round(Number(repeat.value) || 1)));
      const take = await formatTake(frames);
      const virtualWasOn = document.getElementById('virtual-on').checked;
      const p = await playTake(take, 'keyframed performance');
      state.played = { start_s: p.start_s, take };
      say(`playing ${frames.length} frames (${p.duration_s.toFixed(1)} s)`);
      // Afterwards the virtual puppet takes the live view back, as it had it.
      setTimeout(() => {
        say(`played ${frames.length} frames (${p.duration_s.toFixed(1)} s): save take keeps it`);
        const on = document.getElementById('virtual-on');
        if (virtualWasOn && !on.checked) { on.checked = true; on.dispatchEvent(new Event('change')); }
      }, p.duration_s * 1000 + 400);
    } catch (e) { fail('Playing the keys', e); }
  });

  async function lastTake() {
    const q = lastQuery();
    if (!q) throw new Error('no performance yet: record one, play the keys or upload a take');
    if (q.take !== undefined) return q.take;
    if (state.played && Math.abs(state.played.start_s - q.from_s) < 1e-6) return state.played.take;
    return (await api('/api/live/take', { from_s: q.from_s, to_s: q.to_s })).take;
  }
  save.addEventListener('click', async () => {
    try {
      const text = await lastTake();
      const name = `performance-${stamp()}.take.csv`;
      const a = el('a', { href: URL.createObjectURL(new Blob([text], { type: 'text/csv' })), download: name });
      document.body.append(a); a.click(); a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
      state.saved = { name, text };
      say(`saved ${name}`);
    } catch (e) { fail('Saving the take', e); }
  });
  setInterval(() => { save.disabled = !lastQuery() || isRecording(); }, 300);

  fitSpan(); render();
  return {
    state,
    // The undo state's share: the keys (the selection is kept where it still fits).
    snapshot: () => ({ keys: state.keys.map((k) => ({ t: k.t, angles: k.angles.slice(), torso: k.torso.slice() })) }),
    restore: (s) => {
      state.keys = s.keys.map((k) => ({ ...k, angles: k.angles.slice(), torso: k.torso.slice() }));
      state.selected = Math.min(state.selected, state.keys.length - 1);
      fitSpan(); render();
    },
  };
}
