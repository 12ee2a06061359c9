// The virtual puppet: the 17 DOF (14 pot angles in take-file order and the torso's
// yaw, pitch and roll), per-joint sliders, and inverse kinematics for dragging a hand
// or foot. Limb directions follow the shared puppet model (puppet_model.hpp): left
// shoulder Rz(abd)·Ry(-flex)·Rx(twist), elbow Ry(-flex), hip Rx(-flex)·Rz(abd),
// knee Rx(flex); the right side is the mirror image through x = 0.
import * as THREE from './three.module.js';

export const ANGLES = [
  ['l_shoulder_abd', -90, 180], ['l_shoulder_flex', -90, 180], ['l_shoulder_twist', -90, 90], ['l_elbow_flex', 0, 150],
  ['r_shoulder_abd', -90, 180], ['r_shoulder_flex', -90, 180], ['r_shoulder_twist', -90, 90], ['r_elbow_flex', 0, 150],
  ['l_hip_flex', -45, 120], ['l_hip_abd', -30, 60], ['l_knee_flex', 0, 150],
  ['r_hip_flex', -45, 120], ['r_hip_abd', -30, 60], ['r_knee_flex', 0, 150],
];
export const TORSO = [['torso_yaw', -180, 180], ['torso_pitch', -90, 90], ['torso_roll', -90, 90]];

const D = Math.PI / 180;
const axis = { x: new THREE.Vector3(1, 0, 0), y: new THREE.Vector3(0, 1, 0), z: new THREE.Vector3(0, 0, 1) };
const rot = (a, deg) => new THREE.Quaternion().setFromAxisAngle(axis[a], deg * D);
const mirror = (v) => new THREE.Vector3(-v.x, v.y, v.z);

export class VirtualPuppet {
  constructor() { this.reset(); }
  reset() {
    this.angles = new Array(14).fill(0);
    this.angles[0] = this.angles[4] = -75;  // arms down, as a person stands
    this.torso = [0, 0, 0];
  }
  quaternion() {
    const [yaw, pitch, roll] = this.torso;
    const q = rot('y', yaw).multiply(rot('x', pitch)).multiply(rot('z', roll));
    return [q.w, q.x, q.y, q.z];
  }
  frame() { return { angles: this.angles.slice(), torso: this.quaternion() }; }

  // Directions (torso frame) of the two segments of a limb for angles a.
  static limbDirections(limb, a) {
    const left = limb === 'l_arm' || limb === 'l_leg';
    let upper, lower;
    if (limb.endsWith('arm')) {
      const qs = rot('z', a[0]).multiply(rot('y', -a[1])).multiply(rot('x', a[2]));
      const qe = qs.clone().multiply(rot('y', -a[3]));
      upper = axis.x.clone().applyQuaternion(qs); lower = axis.x.clone().applyQuaternion(qe);
    } else {
      const qh = rot('x', -a[0]).multiply(rot('z', a[1]));
      const qk = qh.clone().multiply(rot('x', a[2]));
      const down = new THREE.Vector3(0, -1, 0);
      upper = down.clone().applyQuaternion(qh); lower = down.clone().applyQuaternion(qk);
    }
    return left ? [upper, lower] : [mirror(upper), mirror(lower)];
  }

  // Moves the limb's angles so that its end reaches `target` (torso frame, metres),
  // given the joint at its root and the two segment lengths (from the live view):
  // Gauss-Newton with a numerical Jacobian, keeping the twist.
  solve(limb, root, lengths, target) {
    const idx = { l_arm: [0, 1, 3], r_arm: [4, 5, 7], l_leg: [8, 9, 10], r_leg: [11, 12, 13] }[limb];
    const all = limb.endsWith('arm') ? [idx[0], idx[1], idx[0] + 2, idx[2]] : idx;
    const end = (a) => {
      const [u, l] = VirtualPuppet.limbDirections(limb, all.map((i) => a[i]));
      return root.clone().addScaledVector(u, lengths[0]).addScaledVector(l, lengths[1]);
    };
    const a = this.angles.slice();
    for (let iter = 0; iter < 30; iter++) {
      const e0 = end(a);
      const r = target.clone().sub(e0);
      if (r.length() < 1e-3) break;
      const J = idx.map((i) => { const b = a.slice(); b[i] += 0.5; return end(b).sub(e0).multiplyScalar(1 / 0.5); });
      // Damped least squares: da = J^T (J J^T + λI)^-1 r.
      const m = new THREE.Matrix3().set(
        J[0].x * J[0].x + J[1].x * J[1].x + J[2].x * J[2].x, J[0].x * J[0].y + J[1].x * J[1].y + J[2].x * J[2].y, J[0].x * J[0].z + J[1].x * J[1].z + J[2].x * J[2].z,
        J[0].y * J[0].x + J[1].y * J[1].x + J[2].y * J[2].x, J[0].y * J[0].y + J[1].y * J[1].y + J[2].y * J[2].y, J[0].y * J[0].z + J[1].y * J[1].z + J[2].y * J[2].z,
        J[0].z * J[0].x + J[1].z * J[1].x + J[2].z * J[2].x, J[0].z * J[0].y + J[1].z * J[1].y + J[2].z * J[2].y, J[0].z * J[0].z + J[1].z * J[1].z + J[2].z * J[2].z);
      const lambda = 1e-4;
      m.elements[0] += lambda; m.elements[4] += lambda; m.elements[8] += lambda;
      const y = r.clone().applyMatrix3(m.invert());
      idx.forEach((i, k) => {
        const [, lo, hi] = ANGLES[i];
        a[i] = Math.min(hi, Math.max(lo, a[i] + Math.max(-20, Math.min(20, J[k].dot(y)))));
      });
    }
    this.angles = a;
  }
}

// One row per DOF: name, slider, value. onChange runs after every move.
export function buildSliders(container, puppet, onChange) {
  const inputs = [];
  const add = (name, lo, hi, get, set) => {
    const label = document.createElement('label'); label.textContent = name; label.htmlFor = 'dof-' + name;
    const input = document.createElement('input');
    Object.assign(input, { type: 'range', min: lo, max: hi, step: 1, id: 'dof-' + name });
    const value = document.createElement('span');
    input.addEventListener('input', () => { set(Number(input.value)); value.textContent = input.value; onChange(); });
    container.append(label, input, value);
    inputs.push(() => { input.value = get(); value.textContent = Math.round(get()); });
  };
  ANGLES.forEach(([name, lo, hi], i) => add(name, lo, hi, () => puppet.angles[i], (v) => { puppet.angles[i] = v; }));
  TORSO.forEach(([name, lo, hi], i) => add(name, lo, hi, () => puppet.torso[i], (v) => { puppet.torso[i] = v; }));
  const refresh = () => inputs.forEach((f) => f());
  refresh();
  return refresh;
}
