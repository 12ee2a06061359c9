// The 3D stage (three.js): the live performance on the human skeleton at the left,
// the chosen behaviour beside it at the right. Joints are body-centred (metres,
// +X the figure's left, +Y up, +Z forward); the camera looks at the figures' fronts.
import * as THREE from './three.module.js';

const OFFSET = 0.95;  // figures stand this far left and right of the centre

class Figure {
  constructor(scene, bones, color, x) {
    this.bones = bones;
    this.group = new THREE.Group(); this.group.position.set(x, 1.0, 0); scene.add(this.group);
    this.positions = new Float32Array(bones.length * 6);
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(this.positions, 3));
    this.lines = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color }));
    this.group.add(this.lines);
    this.spheres = [];
    for (let j = 0; j < 14; j++) {
      const s = new THREE.Mesh(new THREE.SphereGeometry(j === 13 ? 0.09 : 0.035, 12, 8),
        new THREE.MeshStandardMaterial({ color }));
      this.group.add(s); this.spheres.push(s);
    }
    this.group.visible = false;
    this.joints = null;
  }
  set(joints) {
    this.joints = joints;
    this.bones.forEach(([a, b], k) => {
      for (let c = 0; c < 3; c++) { this.positions[6 * k + c] = joints[3 * a + c]; this.positions[6 * k + 3 + c] = joints[3 * b + c]; }
    });
    this.lines.geometry.attributes.position.needsUpdate = true;
    this.lines.geometry.computeBoundingSphere();
    this.spheres.forEach((s, j) => s.position.set(joints[3 * j], joints[3 * j + 1], joints[3 * j + 2]));
    this.group.visible = true;
    this.onChange();
  }
}

export class Stage {
  constructor(container, bones) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x20232a);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 2.5));
    const grid = new THREE.GridHelper(6, 24, 0x555b66, 0x33373f); this.scene.add(grid);
    this.camera = new THREE.PerspectiveCamera(40, 2, 0.05, 50);
    this.yaw = 0.25; this.pitch = 0.12;
    this.live = new Figure(this.scene, bones, 0x4fb3ff, -OFFSET);
    this.chosen = new Figure(this.scene, bones, 0xe0a030, OFFSET);
    // Draw only when something changed: software WebGL on a busy machine is costly.
    this.dirty = true;
    this.live.onChange = this.chosen.onChange = () => { this.dirty = true; };
    this.frameCallbacks = [];
    this.resize();
    window.addEventListener('resize', () => this.resize());
    const loop = () => { if (this.dirty) this.render(); requestAnimationFrame(loop); };
    requestAnimationFrame(loop);
  }
  resize() {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    this.renderer.setSize(w, h); this.camera.aspect = w / h; this.camera.updateProjectionMatrix();
    this.dirty = true;
  }
  render() {
    this.dirty = false;
    const r = 4.6;
    this.camera.position.set(r * Math.sin(this.yaw) * Math.cos(this.pitch), 1.0 + r * Math.sin(this.pitch),
      r * Math.cos(this.yaw) * Math.cos(this.pitch));
    this.camera.lookAt(0, 0.95, 0);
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
