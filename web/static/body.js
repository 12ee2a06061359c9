// A body with volume for the 14 feature joints: a capsule (cylinder with a sphere at
// each end) per bone, a thick trunk from the hips' middle to the neck and a head,
// with a shadow disc on the ground. Joints are body-centred (metres, origin the
// pelvis, +Y up, +Z the figure's facing); `root` [x, y, z, yaw] places the body in the
// world (world = Ry(yaw) * joint + [x, y, z]), so walks travel.
import * as THREE from './three.module.js';

const UP = new THREE.Vector3(0, 1, 0);
const cylinder = new THREE.CylinderGeometry(1, 1, 1, 14, 1, true);
const ball = new THREE.SphereGeometry(1, 16, 10);
const disc = new THREE.CircleGeometry(1, 32).rotateX(-Math.PI / 2);

// Radii (metres) by bone, from the joints' names: arms thin, legs thicker.
const radiusOf = (a, b) => {
  const legs = [7, 8, 9, 10, 11, 12];
  if (a === 0 && b === 13) return 0.045;  // neck
  if (a === 7 && b === 8) return 0.075;  // pelvis
  if (a === 0 && (b === 7 || b === 8)) return 0.06;  // trunk sides
  if (legs.includes(a) && legs.includes(b)) return a >= 9 ? 0.045 : 0.06;
  return a <= 2 ? 0.045 : 0.037;  // upper arm, forearm
};

class Capsule {
  constructor(parent, material, radius) {
    this.radius = radius;
    this.shaft = new THREE.Mesh(cylinder, material);
    this.ends = [new THREE.Mesh(ball, material), new THREE.Mesh(ball, material)];
    this.ends.forEach((e) => e.scale.setScalar(radius));
    parent.add(this.shaft, ...this.ends);
  }
  place(p, q) {
    const d = new THREE.Vector3().subVectors(q, p);
    const length = Math.max(1e-4, d.length());
    this.shaft.position.addVectors(p, q).multiplyScalar(0.5);
    this.shaft.quaternion.setFromUnitVectors(UP, d.divideScalar(length));
    this.shaft.scale.set(this.radius, length, this.radius);
    this.ends[0].position.copy(p); this.ends[1].position.copy(q);
  }
}

export class Body {
  constructor(bones, color) {
    this.bones = bones;
    this.group = new THREE.Group();  // world placement (root motion)
    this.material = new THREE.MeshStandardMaterial({ color, roughness: 0.6, metalness: 0.05 });
    this.capsules = bones.map(([a, b]) => new Capsule(this.group, this.material, radiusOf(a, b)));
    this.trunk = new Capsule(this.group, this.material, 0.12);
    this.head = new THREE.Mesh(ball, this.material); this.head.scale.setScalar(0.1);
    this.group.add(this.head);
    // The shadow stays on the ground under the pelvis, outside the posed group.
    this.shadow = new THREE.Mesh(disc, new THREE.MeshBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.35, depthWrite: false }));
    this.shadow.scale.setScalar(0.35);
    this.ground = 0;  // the world height of the ground
  }
  addTo(scene) { scene.add(this.group, this.shadow); return this; }
  set visible(v) { this.group.visible = v; this.shadow.visible = v; }
  get visible() { return this.group.visible; }

  // Poses the body: joints (42 numbers); base: the world position of the body's origin
  // before root motion (THREE.Vector3); root: [x, y, z, yaw] or undefined.
  pose(joints, base, root) {
    const p = (j) => new THREE.Vector3(joints[3 * j], joints[3 * j + 1], joints[3 * j + 2]);
    this.bones.forEach(([a, b], k) => this.capsules[k].place(p(a), p(b)));
    const hips = p(7).add(p(8)).multiplyScalar(0.5);
    const neck = p(0);
    this.trunk.place(hips.clone().lerp(neck, 0.2), neck.clone().lerp(hips, 0.18));
    this.head.position.copy(p(13));
    this.group.position.copy(base);
    if (root) {
      this.group.position.x += root[0]; this.group.position.z += root[2];
      this.group.position.y = this.ground + root[1];
    }
    this.group.rotation.set(0, root ? root[3] : 0, 0);
    this.shadow.position.set(this.group.position.x, this.ground + 0.002, this.group.position.z);
  }
}

// The world height the pelvis should have so that the lowest foot of `frames` touches
// the ground (for motions without `root`).
export function standingHeight(frames) {
  let low = Infinity;
  for (const f of frames) low = Math.min(low, f[34], f[37]);
  return Number.isFinite(low) ? -low + 0.04 : 1.0;
}
