// Looping previews of the results: one shared offscreen WebGL renderer draws each
// card's body (body.js) into the card's own 2D canvas in turn (a WebGL context per
// card would be too many), from a 3/4 view over a ground grid, the camera gliding
// after the figure's ground position so that walks travel. Each animation frame draws
// the cards that waited longest, within a small time budget, so ten previews cost
// little and a busy machine only lowers their frame rate.
import * as THREE from './three.module.js';
import { Body, standingHeight } from './body.js';

const BUDGET_MS = 5;
// A card is redrawn at most this often (10 per second): each draw reads the shared
// renderer back into the card's canvas, which waits for the GPU (or the CPU, with
// software WebGL), and the page's other work (queries, the live view) comes first.
const CARD_INTERVAL_MS = 100;
let paused = false;
const VIEW = { yaw: 0.65, pitch: 0.28, distance: 3.4 };
let shared = null;  // {renderer, scene, camera, body, bones}
const active = new Set();
let scheduled = false;

function setup(bones) {
  if (shared && shared.bones === bones) return shared;
  if (!shared) {
    const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0x191b20);
    scene.fog = new THREE.Fog(0x191b20, 4, 9);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6); sun.position.set(2, 5, 4); scene.add(sun);
    scene.add(new THREE.GridHelper(40, 80, 0x4a505c, 0x2c3038));
    shared = { renderer, scene, camera: new THREE.PerspectiveCamera(35, 1, 0.05, 60) };
  } else {
    shared.scene.remove(shared.body.group, shared.body.shadow);
  }
  shared.bones = bones;
  shared.body = new Body(bones, 0xe0a030).addTo(shared.scene);
  return shared;
}

function draw(item, now) {
  const { motion, canvas } = item;
  const n = motion.frames.length;
  // rAF times can precede `start` by a frame; draw each motion frame once.
  const f = Math.max(0, Math.floor(((now - item.start) / 1000) * motion.fps)) % n;
  if (f === item.shown) return false;
  const s = setup(motion.bones);
  const ratio = Math.min(1.5, window.devicePixelRatio || 1);  // sharp enough for a thumbnail
  const w = Math.max(1, Math.round((canvas.clientWidth || 120) * ratio));
  const h = Math.max(1, Math.round((canvas.clientHeight || 120) * ratio));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const size = s.renderer.getSize(new THREE.Vector2());
  if (size.x !== w || size.y !== h) s.renderer.setSize(w, h, false);
  const root = motion.root?.[f];
  s.body.pose(motion.frames[f], new THREE.Vector3(0, item.height, 0), root);
  // Follow the ground position, snapping when the loop starts over.
  const at = s.body.group.position;
  const dt = item.drawnAt ? Math.min(0.5, (now - item.drawnAt) / 1000) : 1;
  if (!item.follow || item.follow.distanceTo(new THREE.Vector3(at.x, 0, at.z)) > 1.5) item.follow = new THREE.Vector3(at.x, 0, at.z);
  else item.follow.lerp(new THREE.Vector3(at.x, 0, at.z), 1 - Math.exp(-dt * 4));
  const c = s.camera, t = item.follow;
  c.aspect = w / h; c.updateProjectionMatrix();
  c.position.set(t.x + VIEW.distance * Math.sin(VIEW.yaw) * Math.cos(VIEW.pitch), 0.85 + VIEW.distance * Math.sin(VIEW.pitch),
    t.z + VIEW.distance * Math.cos(VIEW.yaw) * Math.cos(VIEW.pitch));
  c.lookAt(t.x, 0.85, t.z);
  s.renderer.render(s.scene, c);
  item.ctx.drawImage(s.renderer.domElement, 0, 0, w, h);
  item.shown = f; item.drawnAt = now; item.draws++;
  return true;
}

function frame(now) {
  scheduled = false;
  if (!active.size) return;
  const started = performance.now();
  // The longest-waiting first, so every card gets its turn.
  for (const item of [...active].sort((a, b) => a.drawnAt - b.drawnAt)) {
    // Sorted: the rest waited less. Paused, a new card still gets its first picture.
    if ((paused && item.draws > 0) || now - item.drawnAt < CARD_INTERVAL_MS) break;
    if (item.canvas.isConnected && item.motion.frames.length) draw(item, now);
    if (performance.now() - started > BUDGET_MS) break;
  }
  scheduled = true;
  requestAnimationFrame(frame);
}

// While a performance is recorded and its results are awaited, the previews (of
// results about to be replaced) hold still, leaving the machine to the live view and
// the query.
export function pausePreviews(on) { paused = on; }

// Plays `motion` ({fps, bones, frames, root?}) in a loop on `canvas` until stop().
export function loopPreview(canvas, motion) {
  const item = { canvas, ctx: canvas.getContext('2d'), motion, start: performance.now(), shown: -1, drawnAt: 0,
    draws: 0, follow: null, height: standingHeight(motion.frames) };
  active.add(item);
  if (!scheduled) { scheduled = true; requestAnimationFrame(frame); }
  return { stop: () => active.delete(item), draws: () => item.draws };
}
