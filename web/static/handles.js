// Handles on the live figure's hands and feet: large spheres that glow under the
// pointer, dragged to pose the limb by inverse kinematics; the head's leans the torso
// (forward and back, sideways: the pelvis-to-head direction). A press within NEAR px of a
// handle that misses it does nothing (a near miss must not turn the camera); only a
// press well away from every handle, or the right button, turns the view.
import * as THREE from './three.module.js';

const PICK = 40;  // px: a press this close takes the handle
const NEAR = 80;  // px: closer than this, a miss is still meant for a handle
// joint -> [limb, root joint, middle joint]
const ENDS = { 5: ['l_arm', 1, 3], 6: ['r_arm', 2, 4], 11: ['l_leg', 7, 9], 12: ['r_leg', 8, 10] };
const HEAD = 13;
const JOINTS = [...Object.keys(ENDS).map(Number), HEAD];
const DEG = 180 / Math.PI;
const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));

export function mountHandles({ stage, puppet, enabled, onPose, onDragEnd }) {
  const view = stage.renderer.domElement;
  const spheres = new Map();
  for (const j of JOINTS) {
    const material = new THREE.MeshStandardMaterial({ color: 0x9fd8ff, emissive: 0x000000, transparent: true, opacity: 0.55 });
    const s = new THREE.Mesh(new THREE.SphereGeometry(j === HEAD ? 0.13 : 0.075, 20, 14), material);
    s.visible = false;
    stage.live.group.add(s); spheres.set(j, s);
  }
  const state = { hover: null, drag: null };

  // Follow the live figure: after each of its updates, put the handles on its joints.
  const place = () => {
    const J = stage.live.joints;
    const on = enabled() && !!J;
    for (const [j, s] of spheres) {
      s.visible = on;
      if (J) s.position.set(J[3 * j], J[3 * j + 1], J[3 * j + 2]);
    }
  };
  const previous = stage.live.onChange;
  stage.live.onChange = () => { place(); previous?.(); };

  const highlight = (j) => {
    if (state.hover === j) return;
    state.hover = j;
    for (const [k, s] of spheres) {
      const lit = k === j;
      s.material.emissive.setHex(lit ? 0x3a8fd0 : 0x000000);
      s.material.opacity = lit ? 0.9 : 0.55;
      s.scale.setScalar(lit ? 1.3 : 1);
    }
    stage.dirty = true;
  };
  // What the pointer is over: 'handle' (with its joint), 'near' (a miss close to one),
  // or 'away'; the canvas's cursor says which.
  const under = (e) => {
    if (!enabled() || !stage.live.joints) return { zone: 'away', joint: null };
    const { joint, distance } = stage.nearest(e, JOINTS);
    if (distance <= PICK) return { zone: 'handle', joint };
    return { zone: distance <= NEAR ? 'near' : 'away', joint: null };
  };
  const cursor = (zone) => { view.dataset.cursor = zone; };
  // For any other pointer handling on the stage (an orbit camera): a press for which
  // this is true belongs to the handles.
  stage.pointerClaimed = (e) => e.button !== 2 && under(e).zone !== 'away';

  view.addEventListener('pointerdown', (e) => {
    const u = e.button === 2 ? { zone: 'away', joint: null } : under(e);
    if (u.zone === 'near') { state.drag = null; return; }
    state.drag = u.zone === 'handle' ? { joint: u.joint, moved: false } : { turn: true, x: e.clientX, y: e.clientY };
    cursor(u.zone === 'handle' ? 'dragging' : 'turning');
    view.setPointerCapture(e.pointerId);
  });
  view.addEventListener('contextmenu', (e) => e.preventDefault());
  view.addEventListener('pointermove', (e) => {
    const drag = state.drag;
    if (!drag) { const u = under(e); highlight(u.joint); cursor(u.zone); return; }
    if (drag.turn) {
      stage.orbit(e.clientX - drag.x, e.clientY - drag.y);  // the stage's camera (view.js)
      drag.x = e.clientX; drag.y = e.clientY; return;
    }
    const target = stage.pointerOnPlane(e, drag.joint);
    const J = stage.live.joints;
    if (!target || !J) return;
    if (drag.joint === HEAD) {
      // The torso turns about the pelvis (the origin): head = Rx(pitch)·Rz(roll)·up.
      const v = target.clone().normalize();
      puppet.torso[1] = clamp(Math.atan2(v.z, v.y) * DEG, -90, 90);
      puppet.torso[2] = clamp(Math.asin(clamp(-v.x, -1, 1)) * DEG, -90, 90);
      drag.moved = true; onPose(); return;
    }
    const [limb, root, mid] = ENDS[drag.joint];
    const p = (j) => new THREE.Vector3(J[3 * j], J[3 * j + 1], J[3 * j + 2]);
    puppet.solve(limb, p(root), [p(root).distanceTo(p(mid)), p(mid).distanceTo(p(drag.joint))], target);
    drag.moved = true;
    onPose();
  });
  const end = (e) => {
    const drag = state.drag; state.drag = null;
    if (drag?.moved) onDragEnd();  // the whole drag is one undo step
    const u = under(e); highlight(u.joint); cursor(u.zone);
  };
  view.addEventListener('pointerup', end);
  view.addEventListener('pointercancel', end);
  view.addEventListener('pointerleave', () => { if (!state.drag) { highlight(null); cursor('away'); } });
  return { state, place, refresh: () => { place(); stage.dirty = true; } };
}
