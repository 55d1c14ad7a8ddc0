// The three.js side of the viewer: one THREE.Points per scan (its points in the scan's
// own frame, its matrix = the scan's current pose T_map_scan), the trajectory, the
// scan poses, and two views: orbit (perspective) and top (orthographic from above,
// like the thesis's figures). Rendering is on demand: a frame is drawn only when
// something changed (a scan arrived, a pose moved, the camera moved, a setting changed),
// and nothing is allocated per frame. The API's frame is right-handed, z up, metres,
// so the cameras use z as "up".

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { drawCount, drawFraction, shuffleTriplets, tripletBounds } from './point_order.js';

export const BACKGROUND = 0x101418;
const SAMPLE = 512; // points per scan used for bounds and the height range

const VERTEX_SHADER = /* glsl */ `
uniform float uPointSize;
uniform float uPixelRatio;
uniform float uZMin;
uniform float uZMax;
uniform int uColorMode;
uniform vec3 uScanColor;
varying vec3 vColor;

// Turbo colour map, polynomial fit by A. Mikhailov (Google AI blog, 2019).
vec3 turbo(float x) {
  const vec4 kR4 = vec4(0.13572138, 4.61539260, -42.66032258, 132.13108234);
  const vec4 kG4 = vec4(0.09140261, 2.19418839, 4.84296658, -14.18503333);
  const vec4 kB4 = vec4(0.10667330, 12.64194608, -60.58204836, 110.36276771);
  const vec2 kR2 = vec2(-152.94239396, 59.28637943);
  const vec2 kG2 = vec2(4.27729857, 2.82956604);
  const vec2 kB2 = vec2(-89.90310912, 27.34824973);
  x = clamp(x, 0.0, 1.0);
  vec4 v4 = vec4(1.0, x, x * x, x * x * x);
  vec2 v2 = v4.zw * v4.z;
  return vec3(dot(v4, kR4) + dot(v2, kR2), dot(v4, kG4) + dot(v2, kG2), dot(v4, kB4) + dot(v2, kB2));
}

void main() {
  vec4 world = modelMatrix * vec4(position, 1.0);
  gl_Position = projectionMatrix * viewMatrix * world;
  gl_PointSize = uPointSize * uPixelRatio;
  if (uColorMode == 0) {
    // start at turbo's blue, not its near-black end, so the floor stays visible
    vColor = turbo(0.1 + 0.9 * clamp((world.z - uZMin) / max(uZMax - uZMin, 1e-3), 0.0, 1.0));
  } else {
    vColor = uScanColor;
  }
}
`;

const FRAGMENT_SHADER = /* glsl */ `
uniform float uPointSize;
varying vec3 vColor;
void main() {
  // Round points only when they are big enough for the shape to show.
  if (uPointSize > 2.5 && length(gl_PointCoord - vec2(0.5)) > 0.5) discard;
  gl_FragColor = vec4(vColor, 1.0);
}
`;

/** A distinct colour per scan index (golden-ratio hue steps). */
export function scanColor(index, target = new THREE.Color()) {
  const h = (index * 0.618033988749895) % 1;
  return target.setHSL(h, 0.7, 0.55, THREE.SRGBColorSpace);
}

/** Sets a Matrix4 from the API's row-major 16 numbers. */
export function setPoseMatrix(m, pose) {
  if (!Array.isArray(pose) || pose.length !== 16) throw new Error('pose must be 16 numbers (row-major 4x4)');
  return m.set(...pose);
}

/** Growable float buffer behind a BufferGeometry attribute: reallocates only when it doubles. */
class GrowableLines {
  constructor(obj, itemSize, withColor) {
    this.obj = obj;
    this.itemSize = itemSize;
    this.withColor = withColor;
    this.capacity = 0;
  }

  ensure(vertices) {
    if (vertices <= this.capacity) return;
    this.capacity = Math.max(64, 2 ** Math.ceil(Math.log2(vertices)));
    const g = this.obj.geometry;
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(this.capacity * 3), 3));
    if (this.withColor) g.setAttribute('color', new THREE.BufferAttribute(new Float32Array(this.capacity * 3), 3));
  }

  commit(vertices) {
    const g = this.obj.geometry;
    g.setDrawRange(0, vertices);
    g.attributes.position.needsUpdate = true;
    if (this.withColor) g.attributes.color.needsUpdate = true;
    g.computeBoundingSphere();
  }
}

export class MapView {
  /**
   * @param {HTMLElement} container  element the canvas fills
   * @param {object} opts
   * @param {boolean} [opts.preserveDrawingBuffer]  lets tests read canvas pixels
   */
  constructor(container, { preserveDrawingBuffer = false } = {}) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer, powerPreference: 'high-performance' });
    this.renderer.setPixelRatio(Math.min(globalThis.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(BACKGROUND, 1);
    container.appendChild(this.renderer.domElement);
    this.renderer.domElement.id = 'map-canvas';

    this.scene = new THREE.Scene();
    this.scanGroup = new THREE.Group();
    this.scene.add(this.scanGroup);

    // Shared uniform objects: every scan material references the same ones, so changing
    // point size, colour mode or height range touches no per-scan state.
    this.uniforms = {
      uPointSize: { value: 2 },
      uPixelRatio: { value: this.renderer.getPixelRatio() },
      uZMin: { value: 0 },
      uZMax: { value: 1 },
      uColorMode: { value: 0 },
    };

    this.grid = new THREE.GridHelper(100, 100, 0x3a4450, 0x222a33);
    this.grid.rotation.x = Math.PI / 2; // GridHelper lies in x-z; our ground is x-y
    this.scene.add(this.grid);

    // The traversability layer (GET /api/terrain): one textured quad on the ground, hidden until set.
    this.terrain = null;
    this.terrainVisible = false;

    const trajGeom = new THREE.BufferGeometry();
    this.trajectory = new THREE.Line(trajGeom, new THREE.LineBasicMaterial({ color: 0xffffff }));
    this.trajectory.frustumCulled = false;
    this.trajLines = new GrowableLines(this.trajectory, 3, false);
    this.scene.add(this.trajectory);

    const axesGeom = new THREE.BufferGeometry();
    this.poseAxes = new THREE.LineSegments(axesGeom, new THREE.LineBasicMaterial({ vertexColors: true }));
    this.poseAxes.frustumCulled = false;
    this.axesLines = new GrowableLines(this.poseAxes, 3, true);
    this.scene.add(this.poseAxes);
    this.axisLength = 0.5; // metres

    /** index -> { index, points: THREE.Points|null, pose: number[16], accepted, localBounds, count } */
    this.scans = new Map();
    this.totalLoaded = 0;
    this.decimation = 'auto';
    this.pointBudget = 2_000_000;
    this.fraction = 1;

    this.perspective = new THREE.PerspectiveCamera(50, 1, 0.05, 5000);
    this.perspective.up.set(0, 0, 1);
    this.perspective.position.set(-10, -15, 12);
    this.orbit = new OrbitControls(this.perspective, this.renderer.domElement);
    this.orbit.enableDamping = false; // damping would need a frame loop; we render on demand
    this.orbit.screenSpacePanning = true;

    this.ortho = new THREE.OrthographicCamera(-10, 10, 10, -10, 0.1, 10000);
    this.ortho.up.set(0, 1, 0); // top view: x to the right, y up the screen
    this.ortho.position.set(0, 0, 500);
    this.ortho.lookAt(0, 0, 0);
    this.topControls = new OrbitControls(this.ortho, this.renderer.domElement);
    this.topControls.enableRotate = false;
    this.topControls.screenSpacePanning = true;
    this.topControls.enabled = false;
    this.orthoHalfHeight = 10;

    this.view = 'orbit';
    this.follow = true; // refit the camera as the map grows until the user moves it
    this.frames = 0;
    this.pending = false;

    for (const c of [this.orbit, this.topControls]) {
      c.addEventListener('change', () => this.requestRender());
      c.addEventListener('start', () => { this.follow = false; });
    }

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  get camera() {
    return this.view === 'top' ? this.ortho : this.perspective;
  }

  requestRender() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.renderer.render(this.scene, this.camera);
      this.frames++;
    });
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.perspective.aspect = w / h;
    this.perspective.updateProjectionMatrix();
    this.updateOrthoFrustum();
    this.requestRender();
  }

  updateOrthoFrustum() {
    const { width, height } = this.renderer.getSize(new THREE.Vector2());
    const aspect = width / Math.max(1, height);
    const hh = this.orthoHalfHeight;
    this.ortho.left = -hh * aspect;
    this.ortho.right = hh * aspect;
    this.ortho.top = hh;
    this.ortho.bottom = -hh;
    this.ortho.updateProjectionMatrix();
  }

  // ---- scans --------------------------------------------------------------------------

  /** Registers a scan (its pose) before its points arrive; the pose moves the trajectory at once. */
  addScan({ index, pose, accepted = true, points = 0 }) {
    if (this.scans.has(index)) return this.scans.get(index);
    const s = { index, pose: pose.slice(), accepted, expected: points, points: null, localBounds: null, sample: null, count: 0 };
    this.scans.set(index, s);
    this.rebuildPoseGeometry();
    this.requestRender();
    return s;
  }

  /** Attaches a scan's points (float32 xyz in its own frame); called once per scan. */
  setScanPoints(index, xyz) {
    const s = this.scans.get(index);
    if (!s) throw new Error(`scan ${index} not registered`);
    if (s.points) return false; // already loaded: never twice
    shuffleTriplets(xyz, 0x9e3779b9 ^ index);
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
    const b = tripletBounds(xyz);
    s.localBounds = b;
    if (!b.empty) {
      geom.boundingBox = new THREE.Box3(new THREE.Vector3(...b.min), new THREE.Vector3(...b.max));
      geom.boundingSphere = geom.boundingBox.getBoundingSphere(new THREE.Sphere());
    }
    const material = new THREE.ShaderMaterial({
      uniforms: { ...this.uniforms, uScanColor: { value: scanColor(index) } },
      vertexShader: VERTEX_SHADER,
      fragmentShader: FRAGMENT_SHADER,
    });
    const obj = new THREE.Points(geom, material);
    obj.matrixAutoUpdate = false;
    setPoseMatrix(obj.matrix, s.pose);
    obj.matrixWorldNeedsUpdate = true;
    obj.userData.index = index;
    s.points = obj;
    s.count = xyz.length / 3;
    s.sample = xyz.subarray(0, 3 * Math.min(s.count, SAMPLE)); // a view, no copy
    this.totalLoaded += s.count;
    this.scanGroup.add(obj);
    this.applyDecimation();
    this.updateHeightRange();
    if (this.follow) this.fit();
    this.requestRender();
    return true;
  }

  /** Moves scans to new poses; their points stay where they are on the GPU. */
  setPoses(poses) {
    let moved = 0;
    for (const { index, pose } of poses) {
      const s = this.scans.get(index);
      if (!s) continue;
      s.pose = pose.slice();
      if (s.points) {
        setPoseMatrix(s.points.matrix, pose);
        s.points.matrixWorldNeedsUpdate = true;
      }
      moved++;
    }
    if (moved) {
      this.rebuildPoseGeometry();
      this.updateHeightRange();
      this.requestRender();
    }
    return moved;
  }

  /** Forgets everything (the server restarted). */
  clear() {
    for (const s of this.scans.values()) {
      if (s.points) {
        this.scanGroup.remove(s.points);
        s.points.geometry.dispose();
        s.points.material.dispose();
      }
    }
    this.scans.clear();
    this.totalLoaded = 0;
    this.follow = true;
    this.rebuildPoseGeometry();
    this.requestRender();
  }

  rebuildPoseGeometry() {
    const list = [...this.scans.values()].sort((a, b) => a.index - b.index);
    this.trajLines.ensure(list.length);
    this.axesLines.ensure(list.length * 6);
    const tp = this.trajectory.geometry.attributes.position;
    const ap = this.poseAxes.geometry.attributes.position;
    const ac = this.poseAxes.geometry.attributes.color;
    list.forEach((s, i) => {
      const p = s.pose;
      const L = i === list.length - 1 ? 3 * this.axisLength : this.axisLength; // the robot's newest pose stands out
      const tx = p[3], ty = p[7], tz = p[11];
      tp.setXYZ(i, tx, ty, tz);
      for (let axis = 0; axis < 3; axis++) {
        // column `axis` of the rotation is the scan frame's axis in the map
        const v = 6 * i + 2 * axis;
        ap.setXYZ(v, tx, ty, tz);
        ap.setXYZ(v + 1, tx + L * p[axis], ty + L * p[4 + axis], tz + L * p[8 + axis]);
        const r = axis === 0 ? 1 : 0.15, g = axis === 1 ? 1 : 0.15, b = axis === 2 ? 1 : 0.15;
        ac.setXYZ(v, r, g, b);
        ac.setXYZ(v + 1, r, g, b);
      }
    });
    this.trajLines.commit(list.length);
    this.axesLines.commit(list.length * 6);
  }

  // ---- settings -----------------------------------------------------------------------

  setPointSize(px) {
    this.uniforms.uPointSize.value = px;
    this.requestRender();
  }

  setColorMode(mode) {
    this.uniforms.uColorMode.value = mode === 'scan' ? 1 : 0;
    this.requestRender();
  }

  /** 'auto' (keep under the point budget) or a fraction such as '0.25'. */
  setDecimation(mode) {
    this.decimation = mode;
    this.applyDecimation();
    this.requestRender();
  }

  applyDecimation() {
    this.fraction = drawFraction(this.decimation, this.totalLoaded, this.pointBudget);
    for (const s of this.scans.values()) {
      if (s.points) s.points.geometry.setDrawRange(0, drawCount(s.count, this.fraction));
    }
  }

  setVisible(what, on) {
    if (what === 'terrain') {
      this.terrainVisible = on;
      if (this.terrain) this.terrain.visible = on;
      this.requestRender();
      return;
    }
    const obj = { points: this.scanGroup, trajectory: this.trajectory, poses: this.poseAxes, grid: this.grid }[what];
    if (obj) obj.visible = on;
    this.requestRender();
  }

  /**
   * Shows a terrain grid (GET /api/terrain) as a texture on the ground plane at the map's
   * lowest height, one texel per cell, nearest filtering so cells stay cells.
   * @param {object} t  the API's JSON; texels from terrain.js
   * @param {Uint8Array} texels  nx*ny*4 RGBA
   */
  setTerrain(t, texels) {
    if (this.terrain) {
      this.scene.remove(this.terrain);
      this.terrain.geometry.dispose();
      this.terrain.material.map.dispose();
      this.terrain.material.dispose();
      this.terrain = null;
    }
    if (t.nx === 0 || t.ny === 0) {
      this.requestRender();
      return;
    }
    const tex = new THREE.DataTexture(texels, t.nx, t.ny, THREE.RGBAFormat);
    tex.magFilter = THREE.NearestFilter;
    tex.minFilter = THREE.NearestFilter;
    tex.needsUpdate = true;
    const w = t.nx * t.cell_size, h = t.ny * t.cell_size;
    // An overlay: drawn after the points and without the depth test, so the classes show
    // through the cloud (the texels are half transparent) in the top view and in orbit.
    const mat = new THREE.MeshBasicMaterial({ map: tex, transparent: true, depthWrite: false, depthTest: false,
                                              side: THREE.DoubleSide });
    this.terrain = new THREE.Mesh(new THREE.PlaneGeometry(w, h), mat);
    // PlaneGeometry lies in x-y with its centre at 0 and v = 0 at the bottom (y0): row j = y0 + j*cell.
    this.terrain.position.set(t.x0 + w / 2, t.y0 + h / 2, this.uniforms.uZMin.value - 0.01);
    this.terrain.renderOrder = 10;
    this.terrain.visible = this.terrainVisible;
    this.scene.add(this.terrain);
    this.requestRender();
  }

  // ---- bounds and views ---------------------------------------------------------------

  /**
   * World bounds of the map, from each scan's sample (the first SAMPLE points of its
   * shuffled buffer: a uniform random subset) moved by its current pose. Tighter than
   * moving each scan's local box (a rotated box grows), and cheap: O(scans * SAMPLE).
   * Also returns the 2nd and 98th height percentiles, which colour by height uses so
   * that a few stray points do not wash out the colour map.
   */
  worldBounds() {
    const box = new THREE.Box3();
    const v = new THREE.Vector3();
    let total = 0;
    for (const s of this.scans.values()) if (s.sample) total += s.sample.length / 3;
    const zStep = Math.max(1, Math.ceil(total / 20000));
    const zs = [];
    let k = 0;
    for (const s of this.scans.values()) {
      if (!s.points || !s.sample || s.sample.length === 0) {
        box.expandByPoint(v.set(s.pose[3], s.pose[7], s.pose[11]));
        continue;
      }
      const m = s.points.matrix;
      const a = s.sample;
      for (let i = 0; i + 2 < a.length; i += 3) {
        v.set(a[i], a[i + 1], a[i + 2]);
        if (!Number.isFinite(v.x) || !Number.isFinite(v.y) || !Number.isFinite(v.z)) continue;
        v.applyMatrix4(m);
        box.expandByPoint(v);
        if (k++ % zStep === 0) zs.push(v.z);
      }
    }
    let zLow = box.min.z, zHigh = box.max.z;
    if (zs.length > 20) {
      zs.sort((p, q) => p - q);
      zLow = zs[Math.floor(0.02 * (zs.length - 1))];
      zHigh = zs[Math.ceil(0.98 * (zs.length - 1))];
    }
    box.zLow = zLow;
    box.zHigh = zHigh;
    return box;
  }

  updateHeightRange() {
    const b = this.worldBounds();
    if (b.isEmpty()) return;
    this.uniforms.uZMin.value = b.zLow;
    this.uniforms.uZMax.value = b.zHigh > b.zLow ? b.zHigh : b.zLow + 1;
  }

  drawnPoints() {
    let n = 0;
    for (const s of this.scans.values()) if (s.points) n += s.points.geometry.drawRange.count === Infinity ? s.count : Math.min(s.count, s.points.geometry.drawRange.count);
    return n;
  }

  setView(view) {
    this.view = view === 'top' ? 'top' : 'orbit';
    this.orbit.enabled = this.view === 'orbit';
    this.topControls.enabled = this.view === 'top';
    this.fit();
    this.requestRender();
  }

  fit() {
    const box = this.worldBounds();
    if (box.isEmpty()) return;
    const center = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3());
    const radius = Math.max(0.5 * size.length(), 1);
    // orbit: look from the south-west, above
    const dir = new THREE.Vector3(-0.55, -0.8, 0.75).normalize();
    const dist = radius / Math.sin(THREE.MathUtils.degToRad(this.perspective.fov / 2)) * 0.9;
    this.perspective.position.copy(center).addScaledVector(dir, dist);
    this.perspective.near = Math.max(0.01, dist / 1000);
    this.perspective.far = dist * 10 + radius * 4;
    this.perspective.updateProjectionMatrix();
    this.orbit.target.copy(center);
    this.orbit.update();
    // top: straight down, frame the x-y extent
    const aspect = this.perspective.aspect;
    this.orthoHalfHeight = Math.max(size.y / 2, size.x / 2 / aspect, 1) * 1.05;
    this.ortho.zoom = 1;
    this.ortho.position.set(center.x, center.y, box.max.z + radius + 10);
    this.ortho.near = 0.1;
    this.ortho.far = box.max.z - box.min.z + 2 * radius + 20;
    this.updateOrthoFrustum();
    this.topControls.target.set(center.x, center.y, center.z);
    this.topControls.update();
    this.requestRender();
  }

  resetFollow() {
    this.follow = true;
    this.fit();
  }
}
