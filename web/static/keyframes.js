// Keyframed poses into a performance: the 14 angles by Catmull-Rom through the keys
// (smooth, passing every key exactly), the torso by slerp with eased timing, sampled
// at 60 Hz (the server writes them as a take file: POST /api/take/format).
import * as THREE from './three.module.js';
import { ANGLES } from './puppet.js';

export const RATE_HZ = 60;
const D = Math.PI / 180;

export function torsoQuaternion([yaw, pitch, roll]) {
  // As VirtualPuppet.quaternion: Ry(yaw)·Rx(pitch)·Rz(roll).
  return new THREE.Quaternion().setFromEuler(new THREE.Euler(pitch * D, yaw * D, roll * D, 'YXZ'));
}

// Keys {t, angles, torso} sorted by time, played `repeat` times; between one pass's
// last key and the next pass's first the keys' mean spacing. Times start at 0.
export function performanceKeys(keys, repeat = 1) {
  const sorted = [...keys].sort((a, b) => a.t - b.t);
  const t0 = sorted[0].t;
  const span = sorted.at(-1).t - t0;
  const gap = sorted.length > 1 ? span / (sorted.length - 1) : 0.5;
  const out = [];
  for (let r = 0; r < repeat; r++) {
    for (const k of sorted) out.push({ ...k, t: k.t - t0 + r * (span + gap) });
  }
  return out;
}

// Frames {t, angles, torso: [w, x, y, z]} at RATE_HZ from the first key to the last.
export function sampleKeys(keys, repeat = 1) {
  const K = performanceKeys(keys, repeat);
  if (K.length < 2) throw new Error('a performance needs at least two keys');
  const quats = K.map((k) => torsoQuaternion(k.torso));
  const end = K.at(-1).t;
  const frames = [];
  let seg = 0;
  const count = Math.floor(end * RATE_HZ + 1e-9);
  for (let n = 0; n <= count; n++) {
    const t = n === count ? end : n / RATE_HZ;
    while (seg < K.length - 2 && t > K[seg + 1].t) seg++;
    const a = K[seg], b = K[seg + 1];
    const len = b.t - a.t;
    const u = len > 0 ? Math.min(1, Math.max(0, (t - a.t) / len)) : 1;
    const p0 = K[Math.max(0, seg - 1)].angles, p3 = K[Math.min(K.length - 1, seg + 2)].angles;
    const angles = a.angles.map((p1, i) => {
      const p2 = b.angles[i];
      const v = 0.5 * (2 * p1 + (p2 - p0[i]) * u + (2 * p0[i] - 5 * p1 + 4 * p2 - p3[i]) * u * u +
        (3 * p1 - p0[i] - 3 * p2 + p3[i]) * u * u * u);
      return Math.min(ANGLES[i][2], Math.max(ANGLES[i][1], v));
    });
    const ease = u * u * (3 - 2 * u);
    const q = new THREE.Quaternion().slerpQuaternions(quats[seg], quats[seg + 1], ease);
    frames.push({ t, angles, torso: [q.w, q.x, q.y, q.z] });
  }
  // Sample times must rise strictly (the last one may land on the one before).
  return frames.filter((f, i) => i === 0 || f.t > frames[i - 1].t + 1e-6);
}
