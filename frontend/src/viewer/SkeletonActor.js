import * as THREE from 'three';
import { BodyMesh } from './BodyMesh.js';
import { computeBounds, sampleFrames, skeletonLinks, unitScale } from './layout.js';

/**
 * One take in the scene, drawn as a shaded body (BodyMesh) or as a stick figure (two
 * InstancedMeshes, joints and bones); instance matrices are rewritten only when the shown
 * frame changes, so take length never affects frame cost. A rig the body cannot be built
 * for is drawn as the stick figure, and `bodyNote` says why.
 */

/** The drawings a take can have. */
export const DRAWINGS = ['body', 'stick'];

const UP = new THREE.Vector3(0, 1, 0);

function isFiniteVec(v) {
  return Number.isFinite(v.x) && Number.isFinite(v.y) && Number.isFinite(v.z);
}

/**
 * Positions in viewer space, y up: `scale` world units per file unit (by default metres per
 * unit when the unit is known, else 1; MotionViewer passes unitFit's scale). Copies only when
 * a conversion is needed (the parsed array is otherwise used in place).
 */
export function toViewerSpace(frames, scale = unitScale(frames.units) ?? 1) {
  const s = scale;
  const zUp = frames.up === 'z';
  if (s === 1 && !zUp) return { positions: frames.positions, scale: s };
  const src = frames.positions;
  const out = new Float32Array(src.length);
  for (let i = 0; i < src.length; i += 3) {
    if (zUp) {
      out[i] = src[i] * s;
      out[i + 1] = src[i + 2] * s;
      out[i + 2] = -src[i + 1] * s;
    } else {
      out[i] = src[i] * s;
      out[i + 1] = src[i + 1] * s;
      out[i + 2] = src[i + 2] * s;
    }
  }
  return { positions: out, scale: s };
}

export class SkeletonActor {
  /**
   * @param {object} frames parsed EMSF data (see api/frames.js)
   * @param {{color: THREE.ColorRepresentation, info?: object, drawing?: 'body'|'stick', shadowColor?: THREE.ColorRepresentation}} options
   */
  constructor(frames, { color, info = {}, drawing = 'body', shadowColor = 0x0b0d11 }) {
    this.info = info;
    this.names = frames.names;
    this.parents = frames.parents;
    this.endSite = frames.endSite;
    this.frames = frames.frames;
    this.points = frames.points;
    this.fps = frames.fps;
    this.units = frames.units;
    this._frames = frames;
    const world = toViewerSpace(frames);
    this.positions = world.positions;
    // World units per file unit: metres per unit when the unit is known, else 1 until the
    // viewer fits it to the scene (setUnitToWorld, see unitFit).
    this.unitToWorld = world.scale;
    this.fitted = false;
    const samples = sampleFrames(this.frames);
    this._samples = samples;
    // Links that are not bones (a reference root the hips walk away from) are not drawn, and
    // a reference root is neither drawn nor framed; its children are the body's roots.
    const links = skeletonLinks({ positions: this.positions, frames: this.frames, points: this.points, parents: this.parents, free: frames.free, samples });
    this.hiddenPoints = links.hidden;
    this.bones = links.bones;
    this.roots = links.roots;
    this.bounds = computeBounds(this.positions, this.frames, this.points, samples, this.hiddenPoints);
    // Body height in file units, kept from the first measure so refitting never drifts.
    this.fileHeight = this.bounds.height / this.unitToWorld;
    this.offset = new THREE.Vector3();
    this.frame = -1;
    this.color = new THREE.Color(color);

    this.group = new THREE.Group();
    this.group.name = `take:${info.name ?? ''}`;
    // Overlays added to the group (a SpineOverlay) find their take through it.
    this.group.userData.actor = this;

    const [jointGeometry, boneGeometry, shadowGeometry] = this._geometries();
    this.jointMaterial = new THREE.MeshStandardMaterial({
      color: this.color.clone().lerp(new THREE.Color('#ffffff'), 0.35),
      roughness: 0.45,
      metalness: 0.05,
    });
    this.joints = new THREE.InstancedMesh(jointGeometry, this.jointMaterial, Math.max(this.points, 1));
    this.joints.count = this.points;
    this.joints.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    // Bounds move with the motion; computing them per frame is cheaper than culling bugs.
    this.joints.frustumCulled = false;
    this.joints.userData.actor = this;

    this.boneMaterial = new THREE.MeshStandardMaterial({ color: this.color, roughness: 0.55, metalness: 0.05 });
    this.boneMesh = new THREE.InstancedMesh(boneGeometry, this.boneMaterial, Math.max(this.bones.length, 1));
    this.boneMesh.count = this.bones.length;
    this.boneMesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    this.boneMesh.frustumCulled = false;

    this.shadowMaterial = new THREE.MeshBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.22, depthWrite: false });
    this.shadow = new THREE.Mesh(shadowGeometry, this.shadowMaterial);
    this.shadow.renderOrder = -1;

    this.group.add(this.joints, this.boneMesh, this.shadow);
    this._shadowColor = shadowColor;
    this._buildBody();
    this.drawing = 'stick';
    this.setDrawing(drawing);

    this._m = new THREE.Matrix4();
    this._a = new THREE.Vector3();
    this._b = new THREE.Vector3();
    this._d = new THREE.Vector3();
    this._q = new THREE.Quaternion();
    this._s = new THREE.Vector3();
    this._floor = 0;
  }

  _buildBody() {
    this.body?.dispose();
    // A few hundred frames measure the bone lengths well enough (medians).
    const samples = this._samples.length > 240 ? sampleFrames(this.frames, 240) : this._samples;
    this.body = new BodyMesh(
      { names: this.names, parents: this.parents, bones: this.bones, positions: this.positions, points: this.points, samples, height: this.bounds.height, hidden: this.hiddenPoints },
      { color: this.color, shadowColor: this._shadowColor },
    );
    /** Why the take is drawn as a stick figure although the body was asked for (else null). */
    // Marker data has no rig to map: points are what it is, no note needed.
    this.bodyNote = this.bones.length ? this.body.note : null;
    this.group.add(this.body.group);
  }

  /**
   * 'body' (the default; falls back to the stick figure when the rig cannot be mapped) or
   * 'stick'. `drawn` says what is on screen.
   */
  setDrawing(mode) {
    this.drawing = mode === 'stick' ? 'stick' : 'body';
    this.drawn = this.drawing === 'body' && this.body.ok ? 'body' : 'stick';
    const body = this.drawn === 'body';
    this.body.setVisible(body);
    this.joints.visible = !body;
    this.boneMesh.visible = !body;
    this.shadow.visible = !body;
    this.frame = -1;
  }

  /** Joint, bone and shadow geometry sized by the body height (radii set here). */
  _geometries() {
    const h = this.bounds.height;
    this.jointRadius = h * 0.017;
    this.boneRadius = h * 0.009;
    const joint = new THREE.SphereGeometry(this.jointRadius, 16, 10);
    const bone = new THREE.CylinderGeometry(this.boneRadius, this.boneRadius, 1, 10, 1);
    // Soft contact shadow under the root: reads as "standing on the floor" at a glance.
    const shadow = new THREE.CircleGeometry(h * 0.13, 32);
    shadow.rotateX(-Math.PI / 2);
    return [joint, bone, shadow];
  }

  /**
   * Redraw the take at `scale` world units per file unit (MotionViewer calls this with
   * unitFit's scale whenever the set of takes changes; `fitted`: the scale is borrowed from
   * the other takes' heights, not the take's unit). Positions, bounds and joint sizes follow;
   * the offset is the caller's to set again (see MotionViewer._relayout).
   * @returns {boolean} whether the scale changed
   */
  setUnitToWorld(scale, fitted = false) {
    this.fitted = Boolean(fitted);
    if (!(scale > 0) || scale === this.unitToWorld) return false;
    this.positions = toViewerSpace(this._frames, scale).positions;
    this.unitToWorld = scale;
    this.bounds = computeBounds(this.positions, this.frames, this.points, this._samples, this.hiddenPoints);
    const [joint, bone, shadow] = this._geometries();
    for (const [mesh, geometry] of [
      [this.joints, joint],
      [this.boneMesh, bone],
      [this.shadow, shadow],
    ]) {
      mesh.geometry.dispose();
      mesh.geometry = geometry;
    }
    this._buildBody();
    this.setDrawing(this.drawing);
    // Overlays are sized by the height: the viewer builds them again when next needed.
    this.overlays?.dispose();
    this.overlays = null;
    this._lastRoot = null;
    this.frame = -1;
    return true;
  }

  setOffset(x, y, z) {
    this.offset.set(x, y, z);
    this.group.position.copy(this.offset);
    this.frame = -1;
  }

  setFloor(y) {
    this._floor = y;
  }

  /** Point p at frame f, in the actor's local space (before the group offset). */
  point(f, p, target = new THREE.Vector3()) {
    const i = (f * this.points + p) * 3;
    return target.set(this.positions[i], this.positions[i + 1], this.positions[i + 2]);
  }

  /** Point p of the shown frame in world space. */
  worldPoint(p, target = new THREE.Vector3()) {
    return this.point(Math.max(this.frame, 0), p, target).add(this.offset);
  }

  /**
   * Root of frame f in local space: the single root joint, or for marker sets (every point
   * its own root) the centroid of the markers present. NaN when nothing is present.
   */
  _rootLocal(f, target) {
    if (this.roots.length === 1) return this.point(f, this.roots[0], target);
    let n = 0;
    let x = 0;
    let y = 0;
    let z = 0;
    const v = this._d;
    for (const p of this.roots) {
      this.point(f, p, v);
      if (!isFiniteVec(v)) continue;
      x += v.x;
      y += v.y;
      z += v.z;
      n += 1;
    }
    return n ? target.set(x / n, y / n, z / n) : target.set(NaN, NaN, NaN);
  }

  /** Root of the shown frame in world space (the last known one while it is missing). */
  rootWorld(target = new THREE.Vector3()) {
    this._rootLocal(Math.max(this.frame, 0), target);
    if (isFiniteVec(target)) {
      this._lastRoot = (this._lastRoot ?? new THREE.Vector3()).copy(target);
    } else {
      target.copy(this._lastRoot ?? new THREE.Vector3((this.bounds.min[0] + this.bounds.max[0]) / 2, 0, (this.bounds.min[2] + this.bounds.max[2]) / 2));
    }
    return target.add(this.offset);
  }

  /** Highest point of the shown frame in world space: where the label sits. */
  headWorld(target = new THREE.Vector3()) {
    const f = Math.max(this.frame, 0);
    let best = -Infinity;
    for (let p = 0; p < this.points; p += 1) {
      if (this.hiddenPoints[p]) continue;
      const y = this.positions[(f * this.points + p) * 3 + 1];
      if (y > best) best = y;
    }
    if (!Number.isFinite(best)) best = this.bounds.max[1];
    this.rootWorld(target);
    target.y = (Number.isFinite(best) ? best : 0) + this.offset.y;
    return target;
  }

  /**
   * Screen box (CSS px, y down) of the drawn points of the shown frame, or null when none is
   * in front of the camera. Labels keep off it.
   */
  screenBox(camera, width, height, v = new THREE.Vector3()) {
    const f = Math.max(this.frame, 0);
    let x0 = Infinity;
    let y0 = Infinity;
    let x1 = -Infinity;
    let y1 = -Infinity;
    for (let p = 0; p < this.points; p += 1) {
      if (this.hiddenPoints[p]) continue;
      this.point(f, p, v);
      if (!isFiniteVec(v)) continue;
      v.add(this.offset).project(camera);
      if (v.z < -1 || v.z > 1) continue;
      const sx = ((v.x + 1) / 2) * width;
      const sy = ((1 - v.y) / 2) * height;
      if (sx < x0) x0 = sx;
      if (sx > x1) x1 = sx;
      if (sy < y0) y0 = sy;
      if (sy > y1) y1 = sy;
    }
    if (!(x1 >= x0)) return null;
    if (this.drawn === 'body') {
      // The body's head rises above the highest joint: keep labels off it too.
      this.headWorld(v).sub(this.offset);
      v.y += this.bounds.height * 0.12;
      v.add(this.offset).project(camera);
      if (v.z > -1 && v.z < 1) y0 = Math.min(y0, ((1 - v.y) / 2) * height);
    }
    const pad = 3;
    return { x0: x0 - pad, y0: y0 - pad, x1: x1 + pad, y1: y1 + pad };
  }

  /** @returns {boolean} whether anything changed */
  showFrame(frame) {
    const f = Math.min(Math.max(frame, 0), Math.max(this.frames - 1, 0));
    if (f === this.frame || this.frames === 0) return false;
    this.frame = f;
    if (this.drawn === 'body') {
      this.body.setFloor(this._floor - this.offset.y + this.bounds.height * 0.001);
      this.body.update(this.positions, f, this.points);
      return true;
    }
    this._showStick(f);
    return true;
  }

  _showStick(f) {
    const m = this._m;
    const a = this._a;
    const b = this._b;
    const s = this._s;

    const endScale = 0.6;
    for (let p = 0; p < this.points; p += 1) {
      this.point(f, p, a);
      // Missing samples (NaN, e.g. an occluded marker) are collapsed rather than drawn.
      const k = isFiniteVec(a) && !this.hiddenPoints[p] ? (this.endSite[p] ? endScale : 1) : 0;
      if (k === 0) a.set(0, 0, 0);
      s.set(k, k, k);
      m.compose(a, this._q.identity(), s);
      this.joints.setMatrixAt(p, m);
    }
    for (let i = 0; i < this.bones.length; i += 1) {
      const [from, to] = this.bones[i];
      this.point(f, from, a);
      this.point(f, to, b);
      const d = this._d.subVectors(b, a);
      const len = d.length();
      if (!(len > 1e-9)) {
        a.set(0, 0, 0);
        s.set(0, 0, 0);
        m.compose(a, this._q.identity(), s);
      } else {
        this._q.setFromUnitVectors(UP, d.divideScalar(len));
        a.add(b).multiplyScalar(0.5);
        s.set(1, len, 1);
        m.compose(a, this._q, s);
      }
      this.boneMesh.setMatrixAt(i, m);
    }
    this.joints.instanceMatrix.needsUpdate = true;
    this.boneMesh.instanceMatrix.needsUpdate = true;
    this.joints.computeBoundingSphere();

    this._rootLocal(f, a);
    this.shadow.visible = isFiniteVec(a);
    if (this.shadow.visible) this.shadow.position.set(a.x, this._floor - this.offset.y + this.bounds.height * 0.001, a.z);
  }

  setHighlight(on) {
    this.jointMaterial.emissive.set(on ? this.color : 0x000000);
    this.jointMaterial.emissiveIntensity = on ? 0.25 : 0;
    this.body.setHighlight(on, this.color);
  }

  dispose() {
    this.group.removeFromParent();
    this.body.dispose();
    this.overlays?.dispose();
    this.joints.geometry.dispose();
    this.boneMesh.geometry.dispose();
    this.shadow.geometry.dispose();
    this.jointMaterial.dispose();
    this.boneMaterial.dispose();
    this.shadowMaterial.dispose();
    this.joints.dispose();
    this.boneMesh.dispose();
  }
}
