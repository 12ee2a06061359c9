// The page: live view fed by the server's stream of puppet frames, the virtual
// puppet, recording and live queries, ranked previews, the chosen behaviour's player
// and BVH export. API: docs/api.md.
import { Stage } from './view.js';
import { VirtualPuppet } from './puppet.js';
import { mountPuppetPanel } from './puppet_panel.js';
import { mountHandles } from './handles.js';
import { mountTimeline } from './timeline.js';
import { initResults, showResults, markChosen, resultsFilter, selectedIds, cardsShown, previewDraws, trialOnly } from './results.js';
import { Replay } from './replay.js';
import { showError, clearError, confirm, debug, setupFeedback } from './feedback.js';
import { setupExport } from './export.js';
import { pausePreviews } from './preview.js';

const $ = (id) => document.getElementById(id);
const token = document.querySelector('meta[name="ps-token"]').content;

async function api(path, body) {
  const init = body === undefined ? {} : {
    method: 'POST', body: JSON.stringify(body),
    headers: { 'Content-Type': 'application/json', 'X-Puppetsearch-Token': token },
  };
  const res = await fetch(path, init);
  const data = await res.json().catch(() => ({}));  // a 404 of an unknown path has no body
  if (!res.ok) throw Object.assign(new Error(data.error || `${res.status} ${res.statusText}`), { status: res.status });
  return data;
}

// What tests and the latency figures read.
const stats = { frames: 0, frameLatencyMs: [], resultsShownMs: [], lastQueryMs: 0, results: 0, chosen: null, errors: [] };
window.ps = { stats };

const info = await api('/api/info');
// Server host time = performance.now()/1000 + clock, from the quickest of a few round
// trips (its error is at most half that round trip), for frame-to-screen latency.
const clock = await (async () => {
  let best = { rtt: Infinity, offset: 0 };
  for (let k = 0; k < 7; k++) {
    const t0 = performance.now(); const i = await api('/api/info'); const t1 = performance.now();
    if (t1 - t0 < best.rtt) best = { rtt: t1 - t0, offset: i.now_s - (t0 + t1) / 2000 };
  }
  stats.clockRttMs = best.rtt;
  return best.offset;
})();
const serverNow = () => performance.now() / 1000 + clock;

// The server's defaults (the same as the command line's) and only the methods this
// index can answer.
const defaults = info.defaults;
info.methods.forEach((m) => $('method').add(new Option(m, m, m === defaults.method, m === defaults.method)));
$('jvh').checked = defaults.jvh;
const limbBox = (name, text) => {
  const label = document.createElement('label'); const box = document.createElement('input');
  box.type = 'checkbox'; box.value = name; label.append(box, ' ' + text);
  $('limbs').append(label); return box;
};
// "auto" weighs each limb by how much it moved; ticking limbs instead makes those count.
const autoLimbs = limbBox('auto', 'auto (by how much each moved)');
autoLimbs.id = 'limbs-auto';
autoLimbs.checked = defaults.limbs === 'auto';
const limbBoxes = info.limbs.map((name) => limbBox(name, name.replace('_', ' ')));
autoLimbs.addEventListener('change', () => { if (autoLimbs.checked) limbBoxes.forEach((b) => { b.checked = false; }); });
limbBoxes.forEach((b) => b.addEventListener('change', () => { if (b.checked) autoLimbs.checked = false; }));
setupFeedback();
const stage = new Stage($('view'), info.bones);
const replay = new Replay(stage, $('replay'), () => {
  player.frame = 0; player.playing = true; $('play-pause').textContent = 'pause';
});
const status = (text) => { $('status').textContent = text; };
status(`${info.behaviors} behaviours`);

// ---- the live stream --------------------------------------------------------------
let lastFrame = null;
let motion = 0;  // smoothed joint speed, m/s
const stream = new EventSource('/api/live/stream');
stream.addEventListener('frame', (event) => {
  const frame = JSON.parse(event.data);
  if (lastFrame) {
    let d = 0; for (let k = 0; k < 42; k++) d = Math.max(d, Math.abs(frame.joints[k] - lastFrame.joints[k]));
    const dt = Math.max(1e-3, frame.t - lastFrame.t);
    motion = 0.8 * motion + 0.2 * (d / dt);
  }
  lastFrame = frame;
  stats.frames++;
  replay.keep(frame);
  if (!replay.replaying) stage.live.set(frame.joints);
  stage.afterRender(() => {
    stats.frameLatencyMs.push((serverNow() - frame.t) * 1000);
    if (stats.frameLatencyMs.length > 600) stats.frameLatencyMs.shift();
  });
  autoRecord(frame);
});
stream.onerror = () => status('live stream interrupted; reconnecting…');
// Figures for developers, out of the way in the debug panel.
setInterval(() => {
  const l = stats.frameLatencyMs; if (!l.length) return;
  const sorted = [...l].sort((a, b) => a - b);
  // Below zero only by the clock sync's error (up to half its round trip, a loaded machine's).
  const median = sorted[sorted.length >> 1];
  const within = median < 0 ? ` (measured ${median.toFixed(1)}, within the clock's ±${(stats.clockRttMs / 2).toFixed(1)})` : '';
  debug('frame', `frame → screen: median ${Math.max(0, median).toFixed(1)} ms${within} over ${sorted.length} frames`);
  if (stats.resultsShownMs.length) debug('results', `results shown ${stats.resultsShownMs.at(-1).toFixed(0)} ms after the end of the performance`);
  debug('clock', `clock sync round trip ${stats.clockRttMs.toFixed(1)} ms`);
}, 1000);

// ---- the puppet's connection ---------------------------------------------------------
// With a device attached (serve --device) its frames are the live view, so the
// virtual puppet starts off; the badge shows the session's state and counts.
async function showDevice() {
  try {
    const d = await api('/api/device');
    stats.device = d;
    const badge = $('device');
    badge.hidden = !d.attached;
    if (!d.attached) return d;
    badge.className = `badge ${d.state}`;
    const who = d.hello ? `${d.hello.name} ${d.hello.firmware}` : d.port;
    badge.textContent = `puppet ${d.state}: ${who} · ${d.frames} frames` +
      (d.dropped || d.bad_frames ? ` · ${d.dropped} dropped, ${d.bad_frames} bad` : '') +
      (d.reconnects ? ` · ${d.reconnects} reconnects` : '');
    badge.title = d.message;
    return d;
  } catch (e) { stats.errors.push(e.message); return null; }
}
if ((await showDevice())?.attached) $('virtual-on').checked = false;
setInterval(showDevice, 1000);

// ---- the virtual puppet (puppet_panel.js, handles.js, timeline.js) -----------------
const puppet = new VirtualPuppet();
let sending = false;
async function sendVirtual() {
  if (!$('virtual-on').checked || sending) return;
  sending = true;
  try { await api('/api/live/frames', { frames: [puppet.frame()] }); } catch (e) { stats.errors.push(e.message); }
  sending = false;
}
setInterval(sendVirtual, 33);  // a steady 30 Hz, as a still device would stream
const toggleRecording = () => (recording ? stopRecording() : startRecording());
let panel = null;
const timeline = mountTimeline({
  container: $('timeline'), puppet, api, playTake, lastQuery: () => lastQuery, isRecording: () => !!recording,
  onPose: () => panel.applyPose(), commit: () => panel.commit(),
});
const handles = mountHandles({ stage, puppet, enabled: () => $('virtual-on').checked,
  onPose: () => panel.applyPose(), onDragEnd: () => panel.commit() });
panel = mountPuppetPanel({ container: $('puppet-panel'), resetButton: $('virtual-reset'), puppet,
  onPose: () => { replay.stopReplay(); sendVirtual(); handles.refresh(); }, record: toggleRecording, extra: timeline });
// Posing the puppet during a replay ends it, so the left figure shows the puppet again:
// any change of the pose (above), and already the press on a handle (handles.js has
// taken the drag by the time this listener runs).
stage.renderer.domElement.addEventListener('pointerdown', () => { if (handles.state.drag?.joint !== undefined) replay.stopReplay(); });
Object.assign(window.ps, {
  puppet, live: () => stage.live.joints, lastFrame: () => lastFrame, player: () => ({ ...player, motion: undefined }),
  screenOf: (j) => stage.screenOf(j), stage, toggleRecording, recording: () => !!recording,
  history: panel.history, timeline: timeline.state, handles: handles.state,
  // Results (results.js) and the side-by-side replay (replay.js).
  cards: cardsShown, selectedIds, previewDraws,
  replay: () => ({ ...replay.state(), chosenFrame: player.shown, chosenFrames: player.motion?.frames.length ?? 0 }),
});
$('virtual-on').addEventListener('change', () => {
  if ($('virtual-on').checked) api('/api/live/stop', {});
  handles.refresh();
});

// ---- recording and queries -------------------------------------------------------
let recording = null;  // {from_s, timer}
let lastQuery = null;  // re-run when the metric, Jvh or limbs change

function settings() {
  const ticked = limbBoxes.filter((b) => b.checked).map((b) => b.value).join(',');
  const limbs = autoLimbs.checked ? 'auto' : (ticked || 'all');
  // 30 hits, so that ten cards remain once the formats of one trial are folded.
  return { method: $('method').value, jvh: $('jvh').checked, limbs, top: 30, filter: resultsFilter() };
}

async function runQuery(query, endedAt) {
  lastQuery = query;
  const started = performance.now();
  try {
    const out = query.take !== undefined ? { results: await api('/api/query', { ...settings(), take: query.take }) }
      // While the performance goes on, no explanation: quicker, so that the final query
      // does not wait behind a partial one.
      : await api('/api/live/query', { ...settings(), from_s: query.from_s, to_s: query.to_s, explain: !query.partial });
    // A refresh answered after the performance ended is already stale: drawing it would
    // only hold up the final results.
    if (query.partial && !recording) return;
    stats.lastQueryMs = performance.now() - started;
    debug('query', `last query ${stats.lastQueryMs.toFixed(0)} ms (server ${out.elapsed_ms ? out.elapsed_ms.toFixed(0) : '?'} ms)`);
    clearError();
    if (!query.partial) replay.capture(query);
    showPage(out.results, query.partial);
    if (query.partial) stats.partialQueries = (stats.partialQueries || 0) + 1;
    if (endedAt !== undefined) {
      requestAnimationFrame(() => { stats.resultsShownMs.push(performance.now() - endedAt); });
    }
  } catch (e) {
    stats.errors.push(e.message);
    if (!query.partial) pausePreviews(false);
    markStale('these results are from an earlier performance: the last query failed');
    showError(`The search failed: ${e.message}`);
  }
}

// Results that no longer answer what is being performed are marked, not left as if current.
function markStale(why) {
  if (!$('results').children.length) return;
  $('results').classList.add('stale');
  $('results-note').textContent = `(${why})`;
}

function startRecording(from_s = lastFrame ? lastFrame.t : serverNow()) {
  if (recording) return;
  replay.stopReplay();
  recording = { from_s };
  pausePreviews(true);
  markStale('from your previous performance; recording a new one');
  $('record').classList.add('on'); $('record').textContent = '■ stop';
  // Results refresh while the performance goes on: the last 3 s, every second.
  recording.timer = setInterval(() => {
    const now = lastFrame ? lastFrame.t : serverNow();
    if (now - recording.from_s >= 1) runQuery({ from_s: Math.max(recording.from_s, now - 3), to_s: now, partial: true });
  }, 1000);
}

function stopRecording() {
  if (!recording) return;
  const endedAt = performance.now();
  clearInterval(recording.timer);
  const query = { from_s: recording.from_s, to_s: lastFrame ? lastFrame.t : serverNow() };
  recording = null;
  $('record').classList.remove('on'); $('record').textContent = '● record';
  return runQuery(query, endedAt);
}
$('record').addEventListener('click', () => (recording ? stopRecording() : startRecording()));

// Auto: motion starts a recording, half a second of stillness ends it.
let stillSince = null;
function autoRecord(frame) {
  if (!$('auto-record').checked) return;
  if (motion > 0.6) { stillSince = null; if (!recording) startRecording(frame.t - 0.2); }
  else if (recording) {
    stillSince ??= frame.t;
    if (frame.t - stillSince > 0.5) { stillSince = null; stopRecording(); }
  }
}

for (const el of [$('method'), $('jvh'), autoLimbs, ...limbBoxes]) {
  el.addEventListener('change', () => { if (lastQuery && !recording) runQuery({ ...lastQuery, partial: false }); });
}

// Upload: the take plays into the live view as a device would stream it, recorded
// from its first frame to its last; "query whole file" ranks the file itself.
let fileTake = null;
// Plays a take into the live view and records it from its first frame to its last (an
// upload, or the timeline's keyframed performance); the play's {start_s, duration_s}.
async function playTake(take, name) {
  $('virtual-on').checked = false;
  const play = await api('/api/live/play', { take, name });
  status(`playing ${name} (${play.duration_s.toFixed(1)} s)`);
  if (recording) { clearInterval(recording.timer); recording = null; }
  startRecording(play.start_s);
  setTimeout(() => { stopRecording(); status(`played ${name}`); }, play.duration_s * 1000 + 100);
  return play;
}
$('upload').addEventListener('change', async () => {
  const file = $('upload').files[0];
  if (!file) return;
  fileTake = await file.text();
  $('upload').value = '';  // choosing the same file again (fixed on disk) uploads it again
  $('query-file').disabled = false;
  try { await playTake(fileTake, file.name); } catch (e) {
    // The results shown no longer answer what was asked: marked until a query succeeds.
    markStale('from an earlier performance: the uploaded take was refused');
    showError(`The take could not be played: ${e.message}`); stats.errors.push(e.message);
  }
});
$('query-file').addEventListener('click', () => fileTake && runQuery({ take: fileTake }, performance.now()));

// ---- results and the chosen behaviour ----------------------------------------------
const motions = new Map();  // behaviour id -> {fps, bones, frames}
// At most two preview reads at a time, so that a query always finds a free
// connection (the browser opens six per host and the live stream holds one).
const waiting = [];
let reading = 0;
const nextRead = () => {
  while (reading < 2 && waiting.length) {
    const { id, resolve, reject } = waiting.shift();
    reading++;
    api(`/api/behaviors/${id}/joints`).then(resolve, reject).finally(() => { reading--; nextRead(); });
  }
};
const getMotion = (id) => {
  if (!motions.has(id)) {
    motions.set(id, new Promise((resolve, reject) => { waiting.push({ id, resolve, reject }); nextRead(); }));
  }
  return motions.get(id);
};
const clipName = (path) => path.split('/').pop();
const seconds = (frames, fps) => (frames / fps).toFixed(1);
initResults({ getMotion, onChoose: (hit) => choose(hit), stats,
  onFilterChange: () => { if (lastQuery && !recording) runQuery({ ...lastQuery, partial: false }); } });

// New results: no longer stale, the empty state only when nothing passes.
function showPage(results, partial) {
  if (!partial) pausePreviews(false);
  showResults(results, { partial });
  $('results').classList.remove('stale');
  const none = cardsShown().length === 0;
  $('empty').hidden = !none;
  if (none && !partial) $('empty').textContent = 'Nothing in the library passes the filters: loosen them and perform again.';
  if (!partial) stats.finalResults = (stats.finalResults || 0) + 1;
}

const player = { motion: null, frame: 0, playing: true, last: 0 };
async function choose(hit) {
  stats.chosen = hit.id;
  markChosen(hit.id);
  player.motion = await getMotion(hit.id);
  replay.chosen(player.motion);
  player.frame = 0; player.playing = true; player.shown = -1;
  $('scrub').max = player.motion.frames.length - 1; $('scrub').disabled = false; $('play-pause').disabled = false;
  $('play-pause').textContent = 'pause';
  $('chosen-label').textContent = `#${hit.rank} ${clipName(hit.clip)} ${seconds(hit.start_frame, hit.fps)}–${seconds(hit.end_frame, hit.fps)} s: ${trialOnly(hit) ? 'trial: ' : ''}${hit.description}`;
  chosenHit = hit;
  for (const id of ['export', 'export-format', 'trim-in', 'trim-out', 'set-in', 'set-out']) $(id).disabled = false;
  exporter.reset();
}

// ---- export --------------------------------------------------------------------------
let chosenHit = null;
const exporter = setupExport({
  chosen: () => (chosenHit && player.motion ? { hit: chosenHit, frames: player.motion.frames.length, fps: player.motion.fps } : null),
  selected: () => selectedIds(),
  feedback: { confirm, showError },
  onExported: (names) => { stats.exported = (stats.exported || []).concat(names); },
});
window.ps.exporter = exporter;
$('set-in').addEventListener('click', () => exporter.setIn(Math.floor(player.frame)));
$('set-out').addEventListener('click', () => exporter.setOut(Math.floor(player.frame) + 1));
document.addEventListener('keydown', (e) => {
  if (e.target.closest('input[type=text], input[type=search], input[type=number], textarea, select') || e.ctrlKey || e.metaKey || e.altKey) return;
  if (e.key === 'i' && chosenHit) exporter.setIn(Math.floor(player.frame));
  if (e.key === 'o' && chosenHit) exporter.setOut(Math.floor(player.frame) + 1);
});
document.addEventListener('change', (e) => {
  if (e.target.closest('#results')) $('export-selected').disabled = selectedIds().length === 0;
});
$('play-pause').addEventListener('click', () => {
  player.playing = !player.playing; $('play-pause').textContent = player.playing ? 'pause' : 'play';
});
$('scrub').addEventListener('input', () => { player.frame = Number($('scrub').value); player.playing = false; $('play-pause').textContent = 'play'; });
const tick = (now) => {
  const m = player.motion;
  if (m && m.frames.length) {
    // Replaying side by side, the loop is as long as the longer of the two.
    const length = replay.replaying ? replay.loopFrames(m) : m.frames.length;
    if (Number($('scrub').max) !== length - 1) $('scrub').max = length - 1;
    if (player.playing) { player.frame = (player.frame + Math.max(0, now - player.last) / 1000 * m.fps) % length; $('scrub').value = Math.floor(player.frame); }
    const f = Math.min(m.frames.length - 1, Math.floor(player.frame));
    if (f !== player.shown) { stage.chosen.set(m.frames[f], m.root?.[f]); player.shown = f; }
    if (replay.replaying) replay.show(player.frame / m.fps);
    $('chosen-time').textContent = `${(player.frame / m.fps).toFixed(2)} / ${(length / m.fps).toFixed(2)} s`;
  }
  player.last = now;
  requestAnimationFrame(tick);
};
requestAnimationFrame(tick);
