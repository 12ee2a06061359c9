// The virtual puppet: the 17 DOF (14 pot angles in take-file order and the torso's
// yaw, pitch and roll), presets, mirroring a limb, and inverse kinematics for dragging
// a hand or foot (the controls are puppet_panel.js). Limb directions follow the shared puppet model (puppet_model.hpp): left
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

// Where each limb's angles sit in `angles`; the right side mirrors the left through
// x = 0 with the same angle values, so mirroring a limb is copying its numbers.
export const LIMB_ANGLES = { left_arm: [0, 1, 2, 3], right_arm: [4, 5, 6, 7], left_leg: [8, 9, 10], right_leg: [11, 12, 13] };
const OPPOSITE = { left_arm: 'right_arm', right_arm: 'left_arm', left_leg: 'right_leg', right_leg: 'left_leg' };

// Copies limb `from` onto the other side.
export function mirrorLimb(puppet, from) {
  const to = LIMB_ANGLES[OPPOSITE[from]];
  LIMB_ANGLES[from].forEach((i, k) => { puppet.angles[to[k]] = puppet.angles[i]; });
}

// Whole poses, in degrees (a limb given once applies to both sides unless one is named).
const arm = (abd, flex = 0, twist = 0, elbow = 0) => [abd, flex, twist, elbow];
const leg = (flex = 0, abd = 0, knee = 0) => [flex, abd, knee];
export const PRESETS = {
  stand: { label: 'stand', arms: [arm(-75), arm(-75)], legs: [leg(), leg()] },
  tpose: { label: 'T-pose', arms: [arm(0), arm(0)], legs: [leg(), leg()] },
  // Left leg forward, right arm forward (the opposite arm), the other two back.
  walk: { label: 'start of a walk', arms: [arm(-78, -20, 0, 15), arm(-78, 30, 0, 20)], legs: [leg(28, 0, 8), leg(-15, 0, 25)] },
  armsup: { label: 'arms up', arms: [arm(88, 0, 0, 5), arm(88, 0, 0, 5)], legs: [leg(), leg()] },
};
export function applyPreset(puppet, name) {
  const p = PRESETS[name];
  puppet.angles = [...p.arms[0], ...p.arms[1], ...p.legs[0], ...p.legs[1]];
  puppet.torso = [0, 0, 0];
}

// A copy of the pose, and back.
export const poseOf = (puppet) => ({ angles: puppet.angles.slice(), torso: puppet.torso.slice() });
export function setPose(puppet, pose) { puppet.angles = pose.angles.slice(); puppet.torso = pose.torso.slice(); }
