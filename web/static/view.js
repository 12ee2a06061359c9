// The 3D stage (three.js): the live performance at the left, the chosen behaviour
// beside it at the right, as bodies with volume (body.js). Joints are body-centred
// (metres, +X the figure's left, +Y up, +Z forward); the chosen behaviour's root
// motion makes it travel, and the camera keeps both figures in view. The camera
// orbits (stage.orbit, called by the page's background drag), zooms (wheel, pinch,
// +/- keys while the view has focus) and resets (double-click, 0, "reset view").
import * as THREE from './three.module.js';
import { Body } from './body.js';

const OFFSET = 0.95;  // figures stand this far left and right of the centre
const HOME = { yaw: 0.25, pitch: 0.12, zoom: 1 };

class Figure {
  constructor(scene, bones, color, x) {
    this.bones = bones;
    this.base = new THREE.Vector3(x, 0.93, 0);  // the feet of a standing figure on the grid
    this.body = new Body(bones, color).addTo(scene);
    this.group = this.body.group;
    // Joint markers, also what pick/screenOf/pointerOnPlane measure.
    this.spheres = [];
    const marker = new THREE.MeshStandardMaterial({ color: new THREE.Color(color).multiplyScalar(0.7) });
    for (let j = 0; j < 14; j++) {
      const s = new THREE.Mesh(new THREE.SphereGeometry(j === 13 ? 0.02 : 0.035, 12, 8), marker);
      this.group.add(s); this.spheres.push(s);
    }
    this.body.visible = false;
    this.joints = null;
    this.root = null;
  }
  // joints: 42 numbers; root: [x, y, z, yaw] of the behaviour (absent: stays in place).
  set(joints, root) {
    this.joints = joints;
    this.root = root || null;
    this.body.pose(joints, this.base, root);
    this.spheres.forEach((s, j) => s.position.set(joints[3 * j], joints[3 * j + 1], joints[3 * j + 2]));
    this.body.visible = true;
    this.onChange();
  }
  hide() { this.body.visible = false; this.joints = null; this.onChange(); }
}

export class Stage {
  constructor(container, bones) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    const canvas = this.renderer.domElement;
    canvas.tabIndex = 0;
    canvas.setAttribute('aria-label', '3D view: arrow keys turn it, + and - zoom, 0 resets');
    container.appendChild(canvas);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x20232a);
    this.scene.fog = new THREE.Fog(0x20232a, 9, 22);  // the grid fades out before its edge
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6); sun.position.set(2, 5, 4); this.scene.add(sun);
    const grid = new THREE.GridHelper(40, 160, 0x555b66, 0x33373f); this.scene.add(grid);
    this.camera = new THREE.PerspectiveCamera(40, 2, 0.05, 80);
    Object.assign(this, HOME);
    this.target = new THREE.Vector3(0, 0.95, 0);
    this.live = new Figure(this.scene, bones, 0x4fb3ff, -OFFSET);
    this.chosen = new Figure(this.scene, bones, 0xe0a030, OFFSET);
    // Draw only when something changed: software WebGL on a busy machine is costly.
    this.dirty = true;
    this.live.onChange = this.chosen.onChange = () => { this.dirty = true; };
    this.frameCallbacks = [];
    this.lastRender = performance.now();
    this.controls(canvas);
    this.resize();
    // The view's box changes with the page's layout too (panels mounted, fonts), not only the window.
    new ResizeObserver(() => this.resize()).observe(container);
    const loop = () => { if (this.dirty) this.render(); requestAnimationFrame(loop); };
    requestAnimationFrame(loop);
  }
  resize() {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    if (!w || !h) return;
    // At most about 2 megapixels: on a 4K screen the view stays fluid (also in software WebGL).
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, Math.max(1, Math.sqrt(2e6 / Math.max(1, w * h)))));
    this.renderer.setSize(w, h); this.camera.aspect = w / h; this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  // ---- the camera -------------------------------------------------------------------
  orbit(dx, dy) {
    if (this.pinching) return;
    this.yaw -= dx * 0.01; this.pitch = Math.max(-0.2, Math.min(1.3, this.pitch + dy * 0.005));
    this.dirty = true;
  }
  zoomBy(factor) { this.zoom = Math.max(0.35, Math.min(4, this.zoom * factor)); this.dirty = true; }
  resetView() { Object.assign(this, HOME); this.dirty = true; }
  controls(canvas) {
    canvas.addEventListener('wheel', (e) => { e.preventDefault(); this.zoomBy(Math.exp(e.deltaY * 0.0015)); }, { passive: false });
    canvas.addEventListener('dblclick', () => this.resetView());
    canvas.addEventListener('keydown', (e) => {
      const keys = { '+': () => this.zoomBy(0.85), '=': () => this.zoomBy(0.85), '-': () => this.zoomBy(1 / 0.85),
        0: () => this.resetView(), ArrowLeft: () => this.orbit(-15, 0), ArrowRight: () => this.orbit(15, 0),
        ArrowUp: () => this.orbit(0, 15), ArrowDown: () => this.orbit(0, -15) };
      if (keys[e.key] && !e.ctrlKey && !e.metaKey) { e.preventDefault(); keys[e.key](); }
    });
    // Two pointers pinch-zoom (touch); one pointer is the page's (orbit or drag a limb).
    const pointers = new Map();
    let spread = 0;
    const gap = () => { const [a, b] = [...pointers.values()]; return Math.hypot(a.x - b.x, a.y - b.y); };
    canvas.addEventListener('pointerdown', (e) => {
      pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
      if (pointers.size === 2) { this.pinching = true; spread = gap(); }
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!pointers.has(e.pointerId)) return;
      pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
      if (pointers.size === 2) { const g = gap(); if (spread > 0 && g > 0) this.zoomBy(spread / g); spread = g; }
    });
    const up = (e) => { pointers.delete(e.pointerId); if (pointers.size < 2) this.pinching = false; };
    canvas.addEventListener('pointerup', up); canvas.addEventListener('pointercancel', up);
    const reset = document.createElement('button');
    reset.className = 'reset-view'; reset.textContent = 'reset view'; reset.type = 'button';
    reset.addEventListener('click', () => this.resetView());
    this.container.appendChild(reset);
  }
  // Looks at the middle of the two figures (a hidden one where it would stand), far
  // enough for both to fit the view's width and height, and glides there, so that a
  // walking figure is followed without jumps; once the chosen one has gone more than
  // 4 m away, the camera follows it alone (both would be too small to judge).
  aim(dt) {
    const at = [this.live, this.chosen].map((f) => (f.body.visible ? f.group.position : f.base));
    const spread = at[0].distanceTo(at[1]), alone = spread > 4;
    const mid = alone ? at[1] : at[0].clone().add(at[1]).multiplyScalar(0.5);
    const goal = new THREE.Vector3(mid.x, 0.95, mid.z);
    const half = Math.tan((this.camera.fov / 2) * Math.PI / 180);
    const wide = ((alone ? 0 : spread) + 1.4) / 2 / (half * this.camera.aspect);
    const want = Math.max(1.35 / half, wide) * 1.08;
    const k = 1 - Math.exp(-dt * 3);
    this.target.lerp(goal, k);
    this.reach = (this.reach ?? want) + (want - (this.reach ?? want)) * k;
    return this.target.distanceTo(goal) > 0.005 || Math.abs(want - this.reach) > 0.01;
  }
  render() {
    const now = performance.now();
    const moving = this.aim(Math.min(0.1, (now - this.lastRender) / 1000));
    this.lastRender = now;
    this.dirty = moving;
    const r = this.reach * this.zoom, t = this.target;
    this.camera.position.set(t.x + r * Math.sin(this.yaw) * Math.cos(this.pitch), t.y + 0.05 + r * Math.sin(this.pitch),
      t.z + r * Math.cos(this.yaw) * Math.cos(this.pitch));
    this.camera.lookAt(t);
    this.renderer.render(this.scene, this.camera);
    const callbacks = this.frameCallbacks; this.frameCallbacks = [];
    callbacks.forEach((f) => f());
  }
  // Runs f once the next frame has been drawn (for frame-to-screen latency).
  afterRender(f) { this.frameCallbacks.push(f); }

  // Page coordinates of the live figure's joint j.
  screenOf(j) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const p = this.live.spheres[j].getWorldPosition(new THREE.Vector3()).project(this.camera);
    return { x: (p.x + 1) / 2 * rect.width + rect.left, y: (1 - p.y) / 2 * rect.height + rect.top };
  }
  // The live figure's joint nearest the pointer among `candidates` and its distance in
  // px (from the joints themselves, so it holds whatever draws them); pick() takes it
  // within `radius` px (the puppet's handles: 40).
  nearest(event, candidates) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const J = this.live.joints;
    let joint = null, distance = Infinity;
    if (!J) return { joint, distance };
    for (const j of candidates) {
      const p = this.live.group.localToWorld(new THREE.Vector3(J[3 * j], J[3 * j + 1], J[3 * j + 2])).project(this.camera);
      const x = (p.x + 1) / 2 * rect.width + rect.left, y = (1 - p.y) / 2 * rect.height + rect.top;
      const d = Math.hypot(x - event.clientX, y - event.clientY);
      if (d < distance) { distance = d; joint = j; }
    }
    return { joint, distance };
  }
  pick(event, candidates, radius = 40) {
    const { joint, distance } = this.nearest(event, candidates);
    return distance <= radius ? joint : null;
  }
  // The pointer's position on the plane through joint j facing the camera, in the
  // live figure's own (body-centred) coordinates.
  pointerOnPlane(event, j) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2((event.clientX - rect.left) / rect.width * 2 - 1, -(event.clientY - rect.top) / rect.height * 2 + 1);
    const ray = new THREE.Raycaster(); ray.setFromCamera(ndc, this.camera);
    const point = this.live.spheres[j].getWorldPosition(new THREE.Vector3());
    const normal = this.camera.getWorldDirection(new THREE.Vector3());
    const hit = new THREE.Vector3();
    if (!ray.ray.intersectPlane(new THREE.Plane().setFromNormalAndCoplanarPoint(normal, point), hit)) return null;
    return this.live.group.worldToLocal(hit);
  }
}
