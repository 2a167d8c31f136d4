import * as THREE from 'three';
import { boneLengths } from './body.js';
import { fillTrail, footContacts, jointAxes, trailWindow } from './overlays.js';

/**
 * The analysis overlays of one take, in its actor's group (so they follow its offset):
 * fading trails of chosen joints (dots, shrinking and fading into the floor colour with
 * age), the local axes of one joint, and a ring under each planted foot. Built lazily by
 * MotionViewer when an overlay is switched on; update() runs after the actor's showFrame.
 */

const MAX_DOTS = 90;

export class TakeOverlays {
  /**
   * @param {import('./SkeletonActor.js').SkeletonActor} actor
   * @param {{background: THREE.Color}} options
   */
  constructor(actor, { background }) {
    this.actor = actor;
    this.background = new THREE.Color(background);
    this.group = new THREE.Group();
    this.group.name = 'overlays';
    this.group.renderOrder = 5;
    const h = actor.bounds.height;
    this.dotMaterial = new THREE.MeshBasicMaterial({ color: 0xffffff });
    this.dots = new THREE.InstancedMesh(new THREE.SphereGeometry(h * 0.012, 8, 6), this.dotMaterial, MAX_DOTS * 4);
    this.dots.count = 0;
    this.dots.frustumCulled = false;
    this.dots.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    this.axes = new THREE.AxesHelper(h * 0.12);
    this.axes.matrixAutoUpdate = false;
    this.axes.material.depthTest = false;
    this.axes.renderOrder = 20;
    this.axes.visible = false;
    const ankles = TakeOverlays.ankles(actor);
    this.ankles = ankles;
    this.ringMaterial = new THREE.MeshBasicMaterial({ color: actor.color.clone().lerp(new THREE.Color('#ffffff'), 0.5), side: THREE.DoubleSide, transparent: true, opacity: 0.9, depthWrite: false });
    const ring = new THREE.RingGeometry(h * 0.045, h * 0.062, 28);
    ring.rotateX(-Math.PI / 2);
    this.rings = new THREE.InstancedMesh(ring, this.ringMaterial, Math.max(ankles.length, 1));
    this.rings.count = 0;
    this.rings.frustumCulled = false;
    this.group.add(this.dots, this.axes, this.rings);
    actor.group.add(this.group);
    this._contacts = null;
    this._xyz = new Float32Array(MAX_DOTS * 8 * 3);
    this._alpha = new Float32Array(MAX_DOTS * 8);
    this._m = new THREE.Matrix4();
    this._v = new THREE.Vector3();
    this._c = new THREE.Color();
    /** Trail joints drawn at the last update and their dot counts (for tests). */
    this.drawn = { trails: [], dots: 0, planted: [] };
  }

  /** Ankle joints of the body (where its feet start), none for a rig without a body. */
  static ankles(actor) {
    const plan = actor.body?.plan;
    if (!plan?.ok) return [];
    const feet = plan.ellipsoids.filter((e) => e.part === 'foot').map((e) => e.a);
    return [...new Set(feet.length ? feet : plan.capsules.filter((c) => c.part === 'shin').map((c) => c.b))];
  }

  /** Default trail joints: the body's hands and feet (ankles). */
  static effectors(actor) {
    const plan = actor.body?.plan;
    if (!plan?.ok) return [];
    return [...new Set([...plan.ellipsoids.filter((e) => e.part === 'hand').map((e) => e.a), ...TakeOverlays.ankles(actor)])];
  }

  _contactMasks() {
    if (this._contacts) return this._contacts;
    const a = this.actor;
    const hip = a.body?.plan?.hips?.[0];
    let leg = 0.5 * a.bounds.height;
    if (hip !== undefined && this.ankles.length) {
      const measured = boneLengths(a.positions, a.points, [[hip, this.ankles[0]]], a._samples.slice(0, 400))[0];
      if (measured > 0) leg = measured;
    }
    this._contacts = footContacts(a.positions, a.frames, a.points, a.fps, this.ankles, leg);
    return this._contacts;
  }

  /**
   * @param {{trails: boolean, trailSeconds: number, axes: boolean, contacts: boolean}} options
   * @param {number[]} trailJoints joints to trail
   * @param {number|null} axesJoint joint whose local axes are drawn (null: none)
   */
  update(options, trailJoints, axesJoint) {
    const a = this.actor;
    const f = Math.max(a.frame, 0);
    const m = this._m;
    let dots = 0;
    const trails = [];
    if (options.trails) {
      const win = trailWindow(f, a.fps, options.trailSeconds, a.frames);
      const span = win.end - win.start + 1;
      const stride = Math.max(1, Math.ceil(span / MAX_DOTS));
      const perJoint = Math.max(1, Math.floor((MAX_DOTS * 4) / Math.max(trailJoints.length, 1)));
      for (const j of trailJoints) {
        const n = fillTrail(a.positions, a.points, j, win, this._xyz, this._alpha);
        let placed = 0;
        // Newest first so the current end is never the one cut by the per-joint budget.
        for (let i = n - 1; i >= 0 && placed < perJoint; i -= stride) {
          const k = this._alpha[i];
          const s = 0.35 + 0.65 * k;
          m.makeScale(s, s, s).setPosition(this._xyz[i * 3], this._xyz[i * 3 + 1], this._xyz[i * 3 + 2]);
          this.dots.setMatrixAt(dots, m);
          this.dots.setColorAt(dots, this._c.copy(this.background).lerp(a.color, 0.15 + 0.85 * k));
          dots += 1;
          placed += 1;
        }
        trails.push({ joint: j, dots: placed });
      }
    }
    this.dots.count = dots;
    this.dots.instanceMatrix.needsUpdate = true;
    if (this.dots.instanceColor) this.dots.instanceColor.needsUpdate = true;

    this.axes.visible = false;
    if (options.axes && axesJoint !== null && axesJoint >= 0) {
      const child = a.bones.find(([q]) => q === axesJoint)?.[1] ?? -1;
      const parent = a.bones.find(([, c]) => c === axesJoint)?.[0] ?? -1;
      const basis = jointAxes(a.positions, a.points, f, axesJoint, parent, child);
      if (basis) {
        const [x, y, z] = basis;
        a.point(f, axesJoint, this._v);
        m.set(x[0], y[0], z[0], this._v.x, x[1], y[1], z[1], this._v.y, x[2], y[2], z[2], this._v.z, 0, 0, 0, 1);
        this.axes.matrix.copy(m);
        this.axes.matrixWorldNeedsUpdate = true;
        this.axes.visible = true;
      }
    }

    const planted = [];
    if (options.contacts && this.ankles.length) {
      const masks = this._contactMasks();
      const floor = a._floor - a.offset.y + a.bounds.height * 0.002;
      this.ankles.forEach((j, i) => {
        if (!masks[i][f]) return;
        a.point(f, j, this._v);
        m.makeTranslation(this._v.x, floor, this._v.z);
        this.rings.setMatrixAt(planted.length, m);
        planted.push(j);
      });
    }
    this.rings.count = planted.length;
    this.rings.instanceMatrix.needsUpdate = true;
    this.drawn = { trails, dots, planted };
  }

  dispose() {
    this.group.removeFromParent();
    this.dots.geometry.dispose();
    this.dots.dispose();
    this.dotMaterial.dispose();
    this.axes.dispose();
    this.rings.geometry.dispose();
    this.rings.dispose();
    this.ringMaterial.dispose();
  }
}
