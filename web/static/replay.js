// The performance beside the chosen behaviour, in sync: the page keeps the live
// frames it was shown (the last two minutes, as the server does), takes those between
// a query's from_s and to_s as "the performance", and "replay side by side" plays it
// on the live (left) figure from its start together with the chosen behaviour (right),
// looping over the longer of the two; the page's scrub bar drives both.
const KEEP_S = 125;

export class Replay {
  // stage: the Stage; button: the toggle; restart(): the page's player back to frame 0, playing.
  constructor(stage, button, restart) {
    this.stage = stage; this.button = button; this.restart = restart;
    this.history = [];  // {t, joints} as streamed
    this.frames = [];  // the last performance
    this.motion = null;  // the chosen behaviour
    this.replaying = false;
    this.index = -1;  // the performance's frame shown
    button.addEventListener('click', () => (this.replaying ? this.stopReplay() : this.start()));
    this.update();
  }
  keep(frame) {
    this.history.push({ t: frame.t, joints: frame.joints });
    const old = frame.t - KEEP_S;
    let k = 0; while (k < this.history.length && this.history[k].t < old) k++;
    if (k > 256) this.history.splice(0, k);  // in batches, not every frame
  }
  // After a query: a live one (from_s..to_s) is the performance; a whole-file query
  // keeps the frames that played.
  capture(query) {
    if (query.from_s === undefined) return;
    const frames = this.history.filter((f) => f.t >= query.from_s && f.t <= query.to_s);
    if (frames.length > 1) { this.frames = frames; this.update(); }
  }
  chosen(motion) { this.motion = motion; this.update(); }
  duration() { return this.frames.length ? this.frames.at(-1).t - this.frames[0].t : 0; }
  // The loop's length in the chosen behaviour's frames.
  loopFrames(motion) { return Math.max(motion.frames.length, Math.ceil(this.duration() * motion.fps) + 1); }
  start() {
    if (!this.frames.length || !this.motion) return;
    this.replaying = true; this.index = -1; this.update();
    this.restart();
  }
  stopReplay() {
    if (!this.replaying) return;
    this.replaying = false; this.index = -1; this.update();
    // Back to the live pose, also when no frame is streaming now.
    if (this.history.length) this.stage.live.set(this.history.at(-1).joints);
  }
  // Shows the performance at t seconds from its start (its last frame once it ended).
  show(t) {
    const f = this.frames, t0 = f[0].t;
    let lo = 0, hi = f.length - 1;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (f[mid].t - t0 <= t) lo = mid; else hi = mid - 1; }
    if (lo !== this.index) { this.index = lo; this.stage.live.set(f[lo].joints); }
  }
  update() {
    this.button.disabled = !(this.frames.length > 1 && this.motion);
    this.button.textContent = this.replaying ? 'stop replay' : 'replay side by side';
    this.button.classList.toggle('on', this.replaying);
    this.button.title = this.frames.length > 1 ? `your last performance (${this.duration().toFixed(1)} s) beside the chosen behaviour`
      : 'perform or upload a take first';
  }
  state() {
    return { on: this.replaying, performanceFrame: this.index, performanceFrames: this.frames.length,
      performanceTime: this.index >= 0 ? this.frames[this.index].t - this.frames[0].t : null };
  }
}
