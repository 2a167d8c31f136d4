import * as THREE from 'three';
import { catmullRom, chainPaths } from '../ui/spine.js';

/**
 * The deformable spine drawn over a take: one sphere per control point and a smooth curve
 * (centripetal Catmull-Rom through the chain, one curve per branch) as a tube of short
 * cylinders. Both are InstancedMeshes whose matrices are rewritten only when the shown
 * frame or the data changes. Added to a SkeletonActor's group, so it follows the actor's
 * offset (side by side or overlaid). Drawn without depth test so the body never hides it.
 */

const UP = new THREE.Vector3(0, 1, 0);
const SAMPLES_PER_SPAN = 8;

export class SpineOverlay {
  /**
   * @param {{parents: number[], radius: number, color: THREE.ColorRepresentation, opacity?: number, renderOrder?: number}} options
   */
  constructor({ parents, radius, color, opacity = 1, renderOrder = 10 }) {
    this.parents = parents;
    this.K = parents.length;
    this.paths = chainPaths(parents);
    this.frames = 0;
    this.positions = null;
    this.frame = -1;
    this.group = new THREE.Group();
    this.group.name = 'spine';
    this.group.renderOrder = renderOrder;

    // Always transparent, so the page can fade the neutral spine under a preview.
    const transparent = true;
    this.pointMaterial = new THREE.MeshBasicMaterial({ color, depthTest: false, depthWrite: false, transparent, opacity });
    this.tubeMaterial = new THREE.MeshBasicMaterial({
      color: new THREE.Color(color).multiplyScalar(0.8),
      depthTest: false,
      depthWrite: false,
      transparent,
      opacity,
    });
    this.points = new THREE.InstancedMesh(new THREE.SphereGeometry(radius, 14, 10), this.pointMaterial, Math.max(this.K, 1));
    this.points.count = this.K;
    this.points.frustumCulled = false;
    this.points.renderOrder = renderOrder + 1;
    this.points.instanceMatrix.setUsage(THREE.DynamicDrawUsage);

    // Upper bound on tube pieces: every path with SAMPLES_PER_SPAN samples per edge.
    const pieces = this.paths.reduce((n, p) => n + (p.length - 1) * SAMPLES_PER_SPAN, 0);
    this.tubeRadius = radius * 0.5;
    this.tube = new THREE.InstancedMesh(new THREE.CylinderGeometry(this.tubeRadius, this.tubeRadius, 1, 8, 1), this.tubeMaterial, Math.max(pieces, 1));
    this.tube.count = 0;
    this.tube.frustumCulled = false;
    this.tube.renderOrder = renderOrder;
    this.tube.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    // Round joints between the cylinders so the tube reads as one smooth curve.
    this.knots = new THREE.InstancedMesh(new THREE.SphereGeometry(this.tubeRadius, 8, 6), this.tubeMaterial, Math.max(pieces + this.paths.length, 1));
    this.knots.count = 0;
    this.knots.frustumCulled = false;
    this.knots.renderOrder = renderOrder;
    this.knots.instanceMatrix.setUsage(THREE.DynamicDrawUsage);

    this.group.add(this.tube, this.knots, this.points);
    this._m = new THREE.Matrix4();
    this._q = new THREE.Quaternion();
    this._s = new THREE.Vector3();
    this._a = new THREE.Vector3();
    this._b = new THREE.Vector3();
    this._d = new THREE.Vector3();
    /** The last drawn curve (viewer space, actor-local), one sample list per path: for tests. */
    this.curves = [];
  }

  /**
   * @param {Float32Array} positions T*K*3 in viewer space (see spinePositionsToViewer)
   * @param {number} frames T
   */
  setData(positions, frames) {
    if (positions.length !== frames * this.K * 3) throw new Error(`spine positions hold ${positions.length} values, expected ${frames} x ${this.K} x 3`);
    this.positions = positions;
    this.frames = frames;
    const f = this.frame;
    this.frame = -1;
    if (f >= 0) this.showFrame(f);
  }

  setVisible(on) {
    this.group.visible = Boolean(on);
  }

  _point(f, k) {
    const i = (f * this.K + k) * 3;
    return [this.positions[i], this.positions[i + 1], this.positions[i + 2]];
  }

  /** @returns {boolean} whether anything changed */
  showFrame(frame) {
    if (!this.positions || this.frames === 0) return false;
    const f = Math.min(Math.max(frame, 0), this.frames - 1);
    if (f === this.frame) return false;
    this.frame = f;
    const m = this._m;
    const s = this._s;
    for (let k = 0; k < this.K; k += 1) {
      const [x, y, z] = this._point(f, k);
      const ok = Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z);
      s.setScalar(ok ? 1 : 0);
      m.compose(this._a.set(ok ? x : 0, ok ? y : 0, ok ? z : 0), this._q.identity(), s);
      this.points.setMatrixAt(k, m);
    }
    let piece = 0;
    let knot = 0;
    this.curves = this.paths.map((path) => {
      const samples = catmullRom(path.map((k) => this._point(f, k)), SAMPLES_PER_SPAN);
      for (let i = 0; i < samples.length; i += 1) {
        if (knot < this.knots.instanceMatrix.count) {
          m.compose(this._a.set(...samples[i]), this._q.identity(), s.setScalar(1));
          this.knots.setMatrixAt(knot, m);
          knot += 1;
        }
        if (i === 0 || piece >= this.tube.instanceMatrix.count) continue;
        const a = this._a.set(...samples[i - 1]);
        const b = this._b.set(...samples[i]);
        const d = this._d.subVectors(b, a);
        const len = d.length();
        if (!(len > 1e-9)) continue;
        this._q.setFromUnitVectors(UP, d.divideScalar(len));
        a.add(b).multiplyScalar(0.5);
        m.compose(a, this._q, s.set(1, len, 1));
        this.tube.setMatrixAt(piece, m);
        piece += 1;
      }
      return samples;
    });
    this.tube.count = piece;
    this.knots.count = knot;
    // Shown over a take drawn as a body, the spine bends its torso (the main chain, from the
    // pelvis up); the last visible overlay shown wins (a preview over the neutral spine).
    const actor = this.group.parent?.userData?.actor;
    if (this.group.visible && actor?.drawn === 'body' && this.curves[0]) actor.body.bendTorso(this.curves[0]);
    this.points.instanceMatrix.needsUpdate = true;
    this.tube.instanceMatrix.needsUpdate = true;
    this.knots.instanceMatrix.needsUpdate = true;
    return true;
  }

  dispose() {
    this.group.removeFromParent();
    for (const mesh of [this.points, this.tube, this.knots]) {
      mesh.geometry.dispose();
      mesh.dispose();
    }
    this.pointMaterial.dispose();
    this.tubeMaterial.dispose();
  }
}
