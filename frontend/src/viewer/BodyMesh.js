import * as THREE from 'three';
import { bodyPlan } from './body.js';

/**
 * A shaded body drawn on a take's joint positions (see body.js for the plan): two
 * InstancedMeshes, unit spheres (capsule ends and every ellipsoid) and open unit cylinders
 * (capsule shafts), lit by the scene; and a flat projected ground shadow that reuses their
 * instance matrices. Only the matrices change per frame.
 */

const UP = new THREE.Vector3(0, 1, 0);
// Direction the light that casts the ground shadow shines in (mostly from above).
const LIGHT = new THREE.Vector3(-0.25, -1, -0.3).normalize();

const PART_SHADE = { torso: 0.82, pelvis: 0.72, head: 1.12, hand: 1.05, foot: 0.7, toe: 0.7, neck: 0.95, clavicle: 0.85 };

function finite(v) {
  return Number.isFinite(v.x) && Number.isFinite(v.y) && Number.isFinite(v.z);
}

/**
 * Planar projection onto y = h along LIGHT, as a matrix (columns for three.js `set` rows).
 * @param {number} h floor height in the mesh's parent space
 */
export function shadowMatrix(h, target = new THREE.Matrix4()) {
  const kx = LIGHT.x / LIGHT.y;
  const kz = LIGHT.z / LIGHT.y;
  return target.set(1, -kx, 0, kx * h, 0, 0, 0, h, 0, -kz, 1, kz * h, 0, 0, 0, 1);
}

export class BodyMesh {
  /**
   * @param {object} rig see bodyPlan
   * @param {{color: THREE.Color, shadowColor?: THREE.ColorRepresentation}} options
   */
  constructor(rig, { color, shadowColor = 0x0b0d11 }) {
    this.plan = bodyPlan(rig);
    this.ok = this.plan.ok;
    this.note = this.plan.note;
    this.group = new THREE.Group();
    this.group.name = 'body';
    if (!this.ok) return;
    const { capsules, ellipsoids, pelvis } = this.plan;
    this.sphereCount = capsules.length * 2 + ellipsoids.length + (pelvis ? 1 : 0);
    this.cylinderCount = capsules.length;
    // Lambert shading: a software renderer (headless Chromium's SwiftShader) draws it at
    // about half the cost of the standard material, and a matte body reads as well.
    this.material = new THREE.MeshLambertMaterial({ color: 0xffffff });
    this.spheres = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 14, 9), this.material, Math.max(this.sphereCount, 1));
    this.cylinders = new THREE.InstancedMesh(new THREE.CylinderGeometry(1, 1, 1, 14, 1, true), this.material, Math.max(this.cylinderCount, 1));
    this.spheres.count = this.sphereCount;
    this.cylinders.count = this.cylinderCount;
    const base = new THREE.Color(color).lerp(new THREE.Color('#ffffff'), 0.12);
    const c = new THREE.Color();
    const shade = (part) => c.copy(base).multiplyScalar(PART_SHADE[part] ?? 1);
    let s = 0;
    capsules.forEach((cap, i) => {
      shade(cap.part);
      this.cylinders.setColorAt(i, c);
      this.spheres.setColorAt(s++, c);
      this.spheres.setColorAt(s++, c);
    });
    for (const e of ellipsoids) this.spheres.setColorAt(s++, shade(e.part));
    if (pelvis) this.spheres.setColorAt(s++, shade('pelvis'));
    for (const mesh of [this.spheres, this.cylinders]) {
      mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
      mesh.frustumCulled = false;
      if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
    }
    // The shadow: the same instances flattened onto the floor, one flat colour. Opaque, so
    // overlapping parts do not darken twice; drawn before the body, never on top of it.
    this.shadowMaterial = new THREE.MeshBasicMaterial({ color: shadowColor, depthWrite: false });
    this.shadowMaterial.polygonOffset = true;
    this.shadowMaterial.polygonOffsetFactor = -1;
    // Coarse shapes are enough for a flat shadow (a software renderer pays per triangle).
    const coarse = [new THREE.SphereGeometry(1, 8, 5), new THREE.CylinderGeometry(1, 1, 1, 6, 1, true)];
    this.shadows = [this.spheres, this.cylinders].map((mesh, k) => {
      const sh = new THREE.InstancedMesh(coarse[k], this.shadowMaterial, mesh.instanceMatrix.count);
      sh.instanceMatrix = mesh.instanceMatrix;
      sh.count = mesh.count;
      sh.frustumCulled = false;
      sh.matrixAutoUpdate = false;
      sh.renderOrder = -1;
      return sh;
    });
    this.group.add(this.spheres, this.cylinders, ...this.shadows);
    this._m = new THREE.Matrix4();
    this._q = new THREE.Quaternion();
    this._a = new THREE.Vector3();
    this._b = new THREE.Vector3();
    this._d = new THREE.Vector3();
    this._x = new THREE.Vector3();
    this._z = new THREE.Vector3();
    this._s = new THREE.Vector3();
    this._c = new THREE.Vector3();
    this._hipLat = new THREE.Vector3(1, 0, 0);
    this._shoLat = new THREE.Vector3(1, 0, 0);
    // Sphere instances of the torso ellipsoids, from the hips up (bendTorso lays them out).
    const first = capsules.length * 2;
    this._torso = ellipsoids
      .map((e, i) => ({ index: first + i, e }))
      .filter(({ e }) => e.part === 'torso')
      .sort((p, q) => p.e.s - q.e.s);
  }

  /** Floor height in the actor's local space (the shadow lies on it). */
  setFloor(y) {
    if (!this.ok) return;
    for (const sh of this.shadows) shadowMatrix(y, sh.matrix);
    for (const sh of this.shadows) sh.matrixWorldNeedsUpdate = true;
  }

  _point(positions, base, p, target) {
    const i = base + p * 3;
    return target.set(positions[i], positions[i + 1], positions[i + 2]);
  }

  _lateral(positions, base, pair, target) {
    if (!pair) return target;
    const a = this._point(positions, base, pair[0], this._a);
    const b = this._point(positions, base, pair[1], this._b);
    const d = this._d.subVectors(b, a);
    if (finite(d) && d.lengthSq() > 1e-12) target.copy(d).normalize();
    return target;
  }

  /** Put the body in the pose of frame f (positions T*P*3, actor-local viewer space). */
  update(positions, f, points) {
    if (!this.ok) return;
    const base = f * points * 3;
    const { capsules, ellipsoids, pelvis, hips, shoulders } = this.plan;
    const m = this._m;
    const a = this._a;
    const b = this._b;
    const d = this._d;
    const s = this._s;
    // Lateral axes of the hips and shoulders this frame; the torso's turns between them.
    this._lateral(positions, base, hips, this._hipLat);
    this._lateral(positions, base, shoulders ?? hips, this._shoLat);
    const hide = (mesh, i) => mesh.setMatrixAt(i, m.makeScale(0, 0, 0));
    let si = 0;
    capsules.forEach((cap, i) => {
      this._point(positions, base, cap.a, a);
      this._point(positions, base, cap.b, b);
      d.subVectors(b, a);
      const len = d.length();
      if (!finite(a) || !finite(b) || !(len > 1e-9)) {
        hide(this.cylinders, i);
        hide(this.spheres, si++);
        hide(this.spheres, si++);
        return;
      }
      this._q.setFromUnitVectors(UP, d.divideScalar(len));
      this._c.addVectors(a, b).multiplyScalar(0.5);
      m.compose(this._c, this._q, s.set(cap.r, len, cap.r));
      this.cylinders.setMatrixAt(i, m);
      this._q.identity();
      s.setScalar(cap.r);
      this.spheres.setMatrixAt(si++, m.compose(a, this._q, s));
      this.spheres.setMatrixAt(si++, m.compose(b, this._q, s));
    });
    for (const e of ellipsoids) {
      this._point(positions, base, e.a, a);
      this._point(positions, base, e.b, b);
      if (this._ellipsoid(a, b, e, m)) this.spheres.setMatrixAt(si++, m);
      else hide(this.spheres, si++);
    }
    if (pelvis) {
      const l = this._point(positions, base, pelvis.left, a);
      const r = this._point(positions, base, pelvis.right, b);
      const root = this._point(positions, base, pelvis.root, this._c);
      if (finite(l) && finite(r) && finite(root)) {
        const x = this._x.subVectors(r, l).normalize();
        // Centre between the hip joints, raised a little towards the root.
        const centre = l.add(r).multiplyScalar(0.5).lerp(root, 0.35);
        const y = this._z.copy(UP).addScaledVector(x, -UP.dot(x)).normalize();
        const z = this._d.crossVectors(x, y);
        m.makeBasis(x.multiplyScalar(pelvis.w), y.multiplyScalar(pelvis.h), z.multiplyScalar(pelvis.d));
        m.setPosition(centre);
        this.spheres.setMatrixAt(si++, m);
      } else {
        hide(this.spheres, si++);
      }
    }
    this.spheres.instanceMatrix.needsUpdate = true;
    this.cylinders.instanceMatrix.needsUpdate = true;
  }

  /** Matrix of ellipsoid `e` on the segment a -> b (false when the segment is missing). */
  _ellipsoid(a, b, e, m) {
    const d = this._d.subVectors(b, a);
    const len = d.length();
    if (!finite(a) || !finite(b) || !(len > 1e-9)) return false;
    const y = d.divideScalar(len);
    const x = this._x;
    if (e.frame === 'floor') x.crossVectors(y, UP);
    else x.copy(this._hipLat).lerp(this._shoLat, Math.min(Math.max(e.s, 0), 1));
    x.addScaledVector(y, -x.dot(y));
    if (!(x.lengthSq() > 1e-10)) x.set(1, 0, 0).addScaledVector(y, -y.x);
    x.normalize();
    const z = this._z.crossVectors(x, y).normalize();
    this._c.copy(a).addScaledVector(y, Math.max(len * e.centre, e.minOffset ?? 0) + (e.beyond ?? 0));
    m.makeBasis(x.multiplyScalar(e.w), y.multiplyScalar(Math.max(len * e.stretch, e.minAlong)), z.multiplyScalar(e.d));
    m.setPosition(this._c);
    return true;
  }

  /**
   * Bend the torso along a spine curve (actor-local points from the pelvis up, e.g. the
   * deformable spine's drawn curve, SpineOverlay.curves[0]): the torso ellipsoids are laid on
   * equal stretches of it instead of on the rig's spine bones, so an exaggerated spine
   * bends the body. Call after update() for the same frame.
   * @param {number[][]} curve
   */
  bendTorso(curve) {
    if (!this.ok || !curve || curve.length < 2 || this._torso.length === 0) return false;
    const pts = curve[0][1] > curve[curve.length - 1][1] ? [...curve].reverse() : curve;
    const n = this._torso.length;
    const m = this._m;
    const a = new THREE.Vector3();
    const b = new THREE.Vector3();
    this._torso.forEach(({ index, e }, k) => {
      const i0 = Math.round((k * (pts.length - 1)) / n);
      const i1 = Math.max(Math.round(((k + 1) * (pts.length - 1)) / n), i0 + 1);
      a.fromArray(pts[i0]);
      b.fromArray(pts[Math.min(i1, pts.length - 1)]);
      if (this._ellipsoid(a, b, e, m)) this.spheres.setMatrixAt(index, m);
    });
    this.spheres.instanceMatrix.needsUpdate = true;
    return true;
  }

  /** The meshes a click can hit (their bounds refreshed for the current pose). */
  pickables() {
    if (!this.ok) return [];
    this.spheres.computeBoundingSphere();
    this.cylinders.computeBoundingSphere();
    return [this.spheres, this.cylinders];
  }

  /**
   * The joint a hit on instance `id` of `mesh` stands for: the nearer end of its bone
   * (`point` in the actor's local space), or null.
   */
  jointAt(mesh, id, point, positions, f, points) {
    const { capsules, ellipsoids, pelvis } = this.plan;
    let seg = null;
    if (mesh === this.cylinders) seg = capsules[id];
    else if (id < capsules.length * 2) seg = capsules[Math.floor(id / 2)];
    else if (id < capsules.length * 2 + ellipsoids.length) seg = ellipsoids[id - capsules.length * 2];
    else if (pelvis) return pelvis.root;
    if (!seg) return null;
    const base = Math.max(f, 0) * points * 3;
    const da = this._point(positions, base, seg.a, this._a).distanceToSquared(point);
    const db = this._point(positions, base, seg.b, this._b).distanceToSquared(point);
    return da <= db ? seg.a : seg.b;
  }

  setVisible(on) {
    this.group.visible = Boolean(on) && this.ok;
  }

  setHighlight(on, color) {
    if (!this.ok) return;
    this.material.emissive.set(on ? color : 0x000000);
    this.material.emissiveIntensity = on ? 0.2 : 0;
  }

  dispose() {
    this.group.removeFromParent();
    if (!this.ok) return;
    this.spheres.geometry.dispose();
    this.cylinders.geometry.dispose();
    for (const sh of this.shadows) sh.geometry.dispose();
    this.material.dispose();
    this.shadowMaterial.dispose();
    this.spheres.dispose();
    this.cylinders.dispose();
  }
}
