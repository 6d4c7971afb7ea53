// The cavemap live viewer (docs/viewer.md): the occupancy map in 3-D, the ROV, its track and the
// sonar beam, a slice, and the devices, from cavemapd's (or `cavemap view`'s) WebSocket at /ws.
// three.js r111 and its OrbitControls come from Debian's libjs-three, as globals.
//
// The map arrives as binary frames of whole bricks (8 x 8 x 8 cells; the occupied cells only,
// page_frames.hpp documents the layout), first all of it, then the bricks that changed. Bricks
// are grouped into chunks of 8 x 8 x 8 bricks, one THREE.Points each, so a change rebuilds only
// the chunks it touched.
"use strict";

(function () {
  const BRICK = 8;
  const CHUNK_SHIFT = 3; // bricks per chunk side: 8
  const UNKNOWN = 128;

  // --- colour maps (control points, interpolated to 256 entries) ---------------------------
  const MAPS = {
    height: ["#30123b", "#4662d7", "#36aaf9", "#1ae4b6", "#72fe5e", "#c8ef34", "#faba39",
      "#f66b19", "#ca2a04", "#7a0403"],
    probability: ["#2c0b4d", "#5a1270", "#8a226a", "#b8365a", "#e05536", "#f4841a", "#fbbc2c",
      "#f6f06e"],
    viridis: ["#440154", "#482878", "#3e4989", "#31688e", "#26828e", "#1f9e89", "#35b779",
      "#6ece58", "#b5de2b", "#fde725"],
  };
  function hex(c) { return [1, 3, 5].map((i) => parseInt(c.substr(i, 2), 16)); }
  function table(stops) {
    const out = new Uint8Array(256 * 3);
    const rgb = stops.map(hex);
    for (let i = 0; i < 256; i++) {
      const t = (i / 255) * (rgb.length - 1);
      const k = Math.min(Math.floor(t), rgb.length - 2);
      const f = t - k;
      for (let c = 0; c < 3; c++) out[i * 3 + c] = Math.round(rgb[k][c] * (1 - f) + rgb[k + 1][c] * f);
    }
    return out;
  }
  const TABLES = { height: table(MAPS.height), probability: table(MAPS.probability), viridis: table(MAPS.viridis) };
  function cssGradient(name) { return "linear-gradient(to right, " + MAPS[name].join(", ") + ")"; }

  // --- state ----------------------------------------------------------------------------------
  const S = {
    ws: null, params: null, hello: null, connected: false, authed: false,
    layers: [null, null], // measured, fill
    pose: null, poses: 0, firstPose: null, rovMoved: false,
    track: [], beams: [], profile: null,
    status: null, fix: null,
    frames: 0, bytes: 0, cells: 0, version: 0,
    loadStart: performance.now(), loadedAt: null, drawnAt: null, mapComplete: false,
    colourMode: 0, threshold: 154, pointScale: 1.2, follow: false,
    slice: { axis: "z", pos: 0, image: null, pending: false, asked: 0, lastAsk: 0, id: 0 },
    boundsDirty: true, bounds: null, viewFitted: false,
  };
  window.cavemapViewer = {
    stats: () => ({
      connected: S.connected, authed: S.authed, frames: S.frames, bytes: S.bytes,
      cells: S.layers[0] ? S.layers[0].cells : 0, fillCells: S.layers[1] ? S.layers[1].cells : 0,
      bricks: S.layers[0] ? S.layers[0].bricks.size : 0, version: S.version,
      poses: S.poses, rovMoved: S.rovMoved, trackPoints: S.track.length, beams: S.beams.length,
      mapComplete: S.mapComplete, loadMs: S.loadedAt === null ? null : S.loadedAt - S.loadStart,
      drawnMs: S.drawnAt === null ? null : S.drawnAt - S.loadStart,
      statusLine: document.getElementById("statusline").textContent,
      slice: S.slice.image ? { width: S.slice.image.width, height: S.slice.image.height, axis: S.slice.image.axis } : null,
    }),
  };

  // --- three.js scene -------------------------------------------------------------------------
  const container = document.getElementById("view");
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(0x0d1117);
  renderer.autoClear = false;
  container.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(50, 1, 0.05, 5000);
  camera.up.set(0, 0, 1); // z is up in the map's frame (x east, y north)
  camera.position.set(20, -30, 20);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.enableDamping = true;
  controls.dampingFactor = 0.15;
  controls.screenSpacePanning = true;
  controls.target.set(0, 0, 0);
  scene.add(new THREE.AmbientLight(0xffffff, 0.75));
  const sun = new THREE.DirectionalLight(0xffffff, 0.6);
  sun.position.set(10, -20, 40);
  scene.add(sun);

  function colourTexture(name) {
    const t = new THREE.DataTexture(TABLES[name], 256, 1, THREE.RGBFormat);
    t.magFilter = THREE.LinearFilter;
    t.minFilter = THREE.LinearFilter;
    t.needsUpdate = true;
    return t;
  }
  const heightTexture = colourTexture("height");
  const probabilityTexture = colourTexture("probability");

  const VERTEX = `
    uniform float uSize; uniform float uScale; uniform float uThreshold;
    attribute float value;
    varying float vValue; varying float vZ;
    void main() {
      vValue = value; vZ = position.z;
      vec4 mv = modelViewMatrix * vec4(position, 1.0);
      gl_Position = projectionMatrix * mv;
      gl_PointSize = value < uThreshold ? 0.0 : max(2.0, uSize * uScale / -mv.z);
    }`;
  const FRAGMENT = `
    uniform int uMode; uniform int uFill; uniform float uZmin; uniform float uZmax;
    uniform float uStep; uniform float uThreshold;
    uniform sampler2D uHeight; uniform sampler2D uProb; uniform vec3 uFillColour;
    varying float vValue; varying float vZ;
    void main() {
      if (vValue < uThreshold) discard;
      vec3 c;
      if (uFill == 1) {
        c = uFillColour;
      } else if (uMode == 0) {
        c = texture2D(uHeight, vec2(clamp((vZ - uZmin) / max(uZmax - uZmin, 0.01), 0.0, 1.0), 0.5)).rgb;
      } else {
        float p = 1.0 / (1.0 + exp(-(vValue - 128.0) * uStep));
        c = texture2D(uProb, vec2(clamp((p - 0.5) * 2.0, 0.0, 1.0), 0.5)).rgb;
      }
      vec2 q = abs(gl_PointCoord - 0.5);
      float edge = max(q.x, q.y);
      c *= edge > 0.40 ? 0.55 : 1.0 - 0.35 * (gl_PointCoord.y);
      gl_FragColor = vec4(c, 1.0);
    }`;
  function pointMaterial(fill) {
    return new THREE.ShaderMaterial({
      uniforms: {
        uSize: { value: 0.1 }, uScale: { value: 500 }, uThreshold: { value: 154 },
        uMode: { value: 0 }, uFill: { value: fill ? 1 : 0 }, uZmin: { value: -10 }, uZmax: { value: 0 },
        uStep: { value: 0.1 }, uHeight: { value: heightTexture }, uProb: { value: probabilityTexture },
        uFillColour: { value: new THREE.Color(0xd070ff) },
      },
      vertexShader: VERTEX, fragmentShader: FRAGMENT,
    });
  }

  // One layer of cells: bricks by key (and by chunk), chunks of bricks as THREE.Points.
  class Layer {
    constructor(fill) {
      this.fill = fill;
      this.material = pointMaterial(fill);
      this.bricks = new Map();
      this.byChunk = new Map();
      this.chunks = new Map();
      this.dirty = new Set();
      this.cells = 0;
      this.group = new THREE.Group();
      scene.add(this.group);
    }
  }
  Layer.prototype.setBrick = function (x, y, z, idx, val) {
    const key = x + "," + y + "," + z;
    const ck = (x >> CHUNK_SHIFT) + "," + (y >> CHUNK_SHIFT) + "," + (z >> CHUNK_SHIFT);
    let members = this.byChunk.get(ck);
    if (!members) { members = new Map(); this.byChunk.set(ck, members); }
    const old = this.bricks.get(key);
    if (old) this.cells -= old.idx.length;
    if (idx.length === 0) { this.bricks.delete(key); members.delete(key); }
    else { const b = { x, y, z, idx, val }; this.bricks.set(key, b); members.set(key, b); this.cells += idx.length; }
    if (!old || idx.length === 0) S.boundsDirty = true;
    this.dirty.add(ck);
  };
  Layer.prototype.clear = function () {
    for (const c of this.chunks.values()) { this.group.remove(c.points); c.points.geometry.dispose(); }
    this.chunks.clear(); this.bricks.clear(); this.dirty.clear(); this.cells = 0;
    this.byChunk = new Map();
    S.boundsDirty = true;
  };
  Layer.prototype.rebuild = function (budgetMs) {
    const t0 = performance.now();
    const res = S.params ? S.params.resolution_m : 0.1;
    for (const ck of Array.from(this.dirty)) {
      this.dirty.delete(ck);
      const members = this.byChunk.get(ck);
      let n = 0;
      if (members) for (const b of members.values()) n += b.idx.length;
      const old = this.chunks.get(ck);
      if (old) { this.group.remove(old.points); old.points.geometry.dispose(); this.chunks.delete(ck); }
      if (n > 0) {
        const pos = new Float32Array(n * 3);
        const val = new Float32Array(n);
        let k = 0;
        for (const b of members.values()) {
          const ox = b.x * BRICK, oy = b.y * BRICK, oz = b.z * BRICK;
          for (let i = 0; i < b.idx.length; i++) {
            const c = b.idx[i];
            pos[k * 3] = (ox + (c & 7) + 0.5) * res;
            pos[k * 3 + 1] = (oy + ((c >> 3) & 7) + 0.5) * res;
            pos[k * 3 + 2] = (oz + (c >> 6) + 0.5) * res;
            val[k] = b.val[i];
            k++;
          }
        }
        const g = new THREE.BufferGeometry();
        g.setAttribute("position", new THREE.BufferAttribute(pos, 3));
        g.setAttribute("value", new THREE.BufferAttribute(val, 1));
        g.computeBoundingSphere();
        const points = new THREE.Points(g, this.material);
        this.group.add(points);
        this.chunks.set(ck, { points });
      }
      if (performance.now() - t0 > budgetMs) break;
    }
  };
  S.layers[0] = new Layer(false);
  S.layers[1] = new Layer(true);

  // The map's extent in metres (from the brick keys: cheap, slightly generous).
  function bounds() {
    if (!S.boundsDirty && S.bounds) return S.bounds;
    const res = S.params ? S.params.resolution_m : 0.1;
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (const b of S.layers[0].bricks.values()) {
      lo = [Math.min(lo[0], b.x), Math.min(lo[1], b.y), Math.min(lo[2], b.z)];
      hi = [Math.max(hi[0], b.x + 1), Math.max(hi[1], b.y + 1), Math.max(hi[2], b.z + 1)];
    }
    S.boundsDirty = false;
    S.bounds = lo[0] === Infinity ? null : { lo: lo.map((v) => v * BRICK * res), hi: hi.map((v) => v * BRICK * res) };
    return S.bounds;
  }

  // --- track, ROV, beam ---------------------------------------------------------------------
  let trackCapacity = 4096;
  const trackGeometry = new THREE.BufferGeometry();
  trackGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(trackCapacity * 3), 3));
  trackGeometry.setDrawRange(0, 0);
  const trackLine = new THREE.Line(trackGeometry, new THREE.LineBasicMaterial({ color: 0xffd84a }));
  trackLine.frustumCulled = false;
  scene.add(trackLine);
  function setTrack() {
    if (S.track.length > trackCapacity) {
      while (trackCapacity < S.track.length) trackCapacity *= 2;
      trackGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(trackCapacity * 3), 3));
    }
    const a = trackGeometry.attributes.position;
    for (let i = 0; i < S.track.length; i++) a.setXYZ(i, S.track[i][0], S.track[i][1], S.track[i][2]);
    a.needsUpdate = true;
    trackGeometry.setDrawRange(0, S.track.length);
  }

  const rov = new THREE.Group();
  const body = new THREE.Mesh(new THREE.BoxGeometry(0.4, 0.3, 0.25),
    new THREE.MeshLambertMaterial({ color: 0xff8c1a, emissive: 0x331a00 }));
  rov.add(body);
  const nose = new THREE.Mesh(new THREE.ConeGeometry(0.09, 0.3, 12),
    new THREE.MeshLambertMaterial({ color: 0xffe070, emissive: 0x332200 }));
  nose.rotation.z = -Math.PI / 2; // the cone points along +x, the ROV's forward
  nose.position.x = 0.35;
  rov.add(nose);
  const sigmaSphere = new THREE.Mesh(new THREE.SphereGeometry(1, 20, 14),
    new THREE.MeshBasicMaterial({ color: 0xff8c1a, transparent: true, opacity: 0.12, depthWrite: false }));
  scene.add(sigmaSphere);
  rov.visible = false;
  sigmaSphere.visible = false;
  scene.add(rov);

  const MAX_BEAMS = 64;
  const beamGeometry = new THREE.BufferGeometry();
  beamGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(MAX_BEAMS * 9), 3));
  beamGeometry.setAttribute("color", new THREE.BufferAttribute(new Float32Array(MAX_BEAMS * 12), 4));
  beamGeometry.setDrawRange(0, 0);
  const beamMesh = new THREE.Mesh(beamGeometry, new THREE.ShaderMaterial({
    vertexShader: "attribute vec4 color; varying vec4 vC; void main(){ vC = color; gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0); }",
    fragmentShader: "varying vec4 vC; void main(){ gl_FragColor = vC; }",
    transparent: true, depthWrite: false, side: THREE.DoubleSide,
  }));
  beamMesh.frustumCulled = false;
  scene.add(beamMesh);
  const echoGeometry = new THREE.BufferGeometry();
  echoGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(64 * 3), 3));
  echoGeometry.setAttribute("color", new THREE.BufferAttribute(new Float32Array(64 * 3), 3));
  echoGeometry.setDrawRange(0, 0);
  const echoPoints = new THREE.Points(echoGeometry, new THREE.PointsMaterial({ size: 5, sizeAttenuation: false, vertexColors: THREE.VertexColors }));
  echoPoints.frustumCulled = false;
  scene.add(echoPoints);

  function drawBeams() {
    const half = ((S.hello && S.hello.beam_width_deg) || 3) * Math.PI / 360 * 1.5; // drawn a little wider to be seen
    const p = beamGeometry.attributes.position, c = beamGeometry.attributes.color;
    const n = Math.min(S.beams.length, MAX_BEAMS);
    for (let i = 0; i < n; i++) {
      const b = S.beams[S.beams.length - n + i];
      const d = b.d, nn = b.n;
      const across = [nn[1] * d[2] - nn[2] * d[1], nn[2] * d[0] - nn[0] * d[2], nn[0] * d[1] - nn[1] * d[0]];
      const end = (s) => [0, 1, 2].map((k) => b.o[k] + b.r * (d[k] * Math.cos(half) + s * across[k] * Math.sin(half)));
      const e1 = end(-1), e2 = end(1);
      p.setXYZ(i * 3, b.o[0], b.o[1], b.o[2]);
      p.setXYZ(i * 3 + 1, e1[0], e1[1], e1[2]);
      p.setXYZ(i * 3 + 2, e2[0], e2[1], e2[2]);
      const age = (n - 1 - i) / Math.max(n - 1, 1);
      const a = i === n - 1 ? 0.6 : 0.22 * (1 - age) * (1 - age) + 0.015;
      for (let v = 0; v < 3; v++) c.setXYZW(i * 3 + v, 0.25, 0.85, 1.0, v === 0 ? a : a * 0.6);
    }
    p.needsUpdate = true; c.needsUpdate = true;
    beamGeometry.setDrawRange(0, n * 3);
    // The newest beam's echo, coloured by intensity along its axis.
    const last = S.beams[S.beams.length - 1];
    if (last && last.profile && last.profile.length) {
      const ep = echoGeometry.attributes.position, ec = echoGeometry.attributes.color;
      const m = last.profile.length;
      for (let i = 0; i < m; i++) {
        const r = (i + 0.5) / m * last.r;
        ep.setXYZ(i, last.o[0] + last.d[0] * r, last.o[1] + last.d[1] * r, last.o[2] + last.d[2] * r);
        const t = TABLES.viridis, k = last.profile[i] * 3;
        ec.setXYZ(i, t[k] / 255, t[k + 1] / 255, t[k + 2] / 255);
      }
      ep.needsUpdate = true; ec.needsUpdate = true;
      echoGeometry.setDrawRange(0, m);
    }
  }

  // --- grid, labels, north, axis gizmo --------------------------------------------------------
  function textSprite(text, colour, px) {
    const c = document.createElement("canvas");
    const ctx = c.getContext("2d");
    const font = "bold " + (px || 40) + "px sans-serif";
    ctx.font = font;
    const w = Math.ceil(ctx.measureText(text).width) + 8, h = Math.ceil((px || 40) * 1.3);
    c.width = w; c.height = h;
    ctx.font = font; ctx.fillStyle = colour || "#cfd8e3"; ctx.textBaseline = "middle";
    ctx.fillText(text, 4, h / 2);
    const tex = new THREE.CanvasTexture(c);
    tex.minFilter = THREE.LinearFilter;
    const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: tex, depthTest: false, transparent: true }));
    s.userData.aspect = w / h;
    return s;
  }
  const gridGroup = new THREE.Group();
  scene.add(gridGroup);
  let gridKey = "";
  function updateGrid() {
    const b = bounds();
    if (!b) return;
    const x0 = Math.floor(b.lo[0] / 5) * 5 - 5, x1 = Math.ceil(b.hi[0] / 5) * 5 + 5;
    const y0 = Math.floor(b.lo[1] / 5) * 5 - 5, y1 = Math.ceil(b.hi[1] / 5) * 5 + 5;
    const z = Math.floor(b.lo[2]);
    const key = [x0, x1, y0, y1, z].join(",");
    if (key === gridKey) return;
    gridKey = key;
    while (gridGroup.children.length) gridGroup.remove(gridGroup.children[0]);
    const pts = [];
    const minor = (x1 - x0) > 200 ? 10 : 1;
    for (let x = x0; x <= x1; x += minor) pts.push(x, y0, z, x, y1, z);
    for (let y = y0; y <= y1; y += minor) pts.push(x0, y, z, x1, y, z);
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(new Float32Array(pts), 3));
    gridGroup.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0x1f2b3a })));
    const major = [];
    const step = minor * 5;
    for (let x = x0; x <= x1; x += step) major.push(x, y0, z, x, y1, z);
    for (let y = y0; y <= y1; y += step) major.push(x0, y, z, x1, y, z);
    const gm = new THREE.BufferGeometry();
    gm.setAttribute("position", new THREE.BufferAttribute(new Float32Array(major), 3));
    gridGroup.add(new THREE.LineSegments(gm, new THREE.LineBasicMaterial({ color: 0x33465e })));
    const size = Math.max(0.5, (x1 - x0) / 60);
    for (let x = x0; x <= x1; x += step * 2) {
      const s = textSprite(x + " m", "#7f91a6", 32);
      s.position.set(x, y0 - size, z); s.scale.set(size * s.userData.aspect, size, 1); gridGroup.add(s);
    }
    for (let y = y0 + step * 2; y <= y1; y += step * 2) {
      const s = textSprite(y + " m", "#7f91a6", 32);
      s.position.set(x0 - size * 2, y, z); s.scale.set(size * s.userData.aspect, size, 1); gridGroup.add(s);
    }
    // North: an arrow along +y at the grid's edge, and its letter.
    const nx = x1 - step, len = Math.max(2, (y1 - y0) / 8);
    const arrow = new THREE.ArrowHelper(new THREE.Vector3(0, 1, 0), new THREE.Vector3(nx, y1 - len - step * 0.2, z),
      len, 0xe05555, len * 0.3, len * 0.18);
    gridGroup.add(arrow);
    const n = textSprite("N", "#ff6a6a", 64);
    n.position.set(nx, y1 + size * 0.8, z); n.scale.set(size * 2 * n.userData.aspect, size * 2, 1);
    gridGroup.add(n);
  }

  // A small axis gizmo in the corner, turned with the camera.
  const gizmoScene = new THREE.Scene();
  const gizmoCamera = new THREE.PerspectiveCamera(50, 1, 0.1, 100);
  gizmoCamera.up.set(0, 0, 1);
  const axes = [[1, 0, 0, 0xe05555, "E"], [0, 1, 0, 0x55d46a, "N"], [0, 0, 1, 0x5a8cff, "up"]];
  for (const [x, y, z, col, name] of axes) {
    gizmoScene.add(new THREE.ArrowHelper(new THREE.Vector3(x, y, z), new THREE.Vector3(0, 0, 0), 1, col, 0.3, 0.15));
    const s = textSprite(name, "#" + col.toString(16).padStart(6, "0"), 48);
    s.position.set(x * 1.45, y * 1.45, z * 1.45);
    s.scale.set(0.45 * s.userData.aspect, 0.45, 1);
    gizmoScene.add(s);
  }

  // --- the slice plane in 3-D and the slice panel ----------------------------------------------
  const slicePlane = new THREE.Mesh(new THREE.PlaneGeometry(1, 1),
    new THREE.MeshBasicMaterial({ color: 0x4aa3ff, transparent: true, opacity: 0.07, side: THREE.DoubleSide, depthWrite: false }));
  const sliceEdge = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.PlaneGeometry(1, 1)),
    new THREE.LineBasicMaterial({ color: 0x4aa3ff }));
  slicePlane.add(sliceEdge);
  scene.add(slicePlane);
  function axisIndex(a) { return a === "x" ? 0 : a === "y" ? 1 : 2; }
  function placeSlicePlane() {
    const b = bounds();
    slicePlane.visible = !!b && document.getElementById("show-slice").checked;
    if (!b) return;
    const a = axisIndex(S.slice.axis);
    const c = [0, 1, 2].map((k) => (b.lo[k] + b.hi[k]) / 2);
    const e = [0, 1, 2].map((k) => b.hi[k] - b.lo[k]);
    c[a] = S.slice.pos;
    slicePlane.position.set(c[0], c[1], c[2]);
    slicePlane.rotation.set(0, 0, 0);
    if (a === 2) slicePlane.scale.set(e[0], e[1], 1);
    if (a === 1) { slicePlane.rotation.x = Math.PI / 2; slicePlane.scale.set(e[0], e[2], 1); }
    if (a === 0) { slicePlane.rotation.y = Math.PI / 2; slicePlane.scale.set(e[2], e[1], 1); }
  }
  const slider = document.getElementById("slice-pos");
  function syncSlider() {
    const b = bounds();
    if (!b) return;
    const a = axisIndex(S.slice.axis);
    const res = S.params ? S.params.resolution_m : 0.1;
    slider.min = b.lo[a].toFixed(2); slider.max = (b.hi[a] - res / 2).toFixed(2); slider.step = res;
    if (!S.slice.placed) {
      S.slice.placed = true;
      S.slice.pos = a === 2 ? densestLayer(res) : (b.lo[a] + b.hi[a]) / 2;
    }
    S.slice.pos = Math.min(Math.max(S.slice.pos, b.lo[a]), b.hi[a] - res / 2);
    slider.value = S.slice.pos;
    document.getElementById("slice-pos-value").textContent = S.slice.axis + " = " + S.slice.pos.toFixed(2) + " m";
  }
  // The z of the layer with the most occupied cells: a plan slice there shows the walls.
  function densestLayer(res) {
    const counts = new Map();
    for (const b of S.layers[0].bricks.values()) {
      for (let i = 0; i < b.idx.length; i++) {
        const z = b.z * BRICK + (b.idx[i] >> 6);
        counts.set(z, (counts.get(z) || 0) + 1);
      }
    }
    let best = 0, bestZ = 0;
    for (const [z, n] of counts) if (n > best) { best = n; bestZ = z; }
    return (bestZ + 0.5) * res;
  }
  // The heights that hold most of the occupied cells (2 % to 98 %): stray cells far above or
  // below do not squeeze the colour ramp.
  function heightRange() {
    const counts = new Map();
    let total = 0;
    for (const b of S.layers[0].bricks.values()) {
      counts.set(b.z, (counts.get(b.z) || 0) + b.idx.length);
      total += b.idx.length;
    }
    const zs = Array.from(counts.keys()).sort((p, q) => p - q);
    const res = S.params ? S.params.resolution_m : 0.1;
    let acc = 0, lo = null, hi = null;
    for (const z of zs) {
      acc += counts.get(z);
      if (lo === null && acc >= 0.02 * total) lo = z;
      if (hi === null && acc >= 0.98 * total) hi = z + 1;
    }
    if (lo === null) return null;
    return [lo * BRICK * res, (hi === null ? zs[zs.length - 1] + 1 : hi) * BRICK * res];
  }
  function askSlice(force) {
    if (!S.authed || !S.params || !bounds()) return;
    const now = performance.now();
    if (!force && now - S.slice.lastAsk < 150) return;
    S.slice.lastAsk = now;
    S.slice.id++;
    send({ type: "slice", axis: S.slice.axis, position: S.slice.pos, id: S.slice.id });
  }
  function moveSlice(to) {
    S.slice.pos = to;
    syncSlider();
    placeSlicePlane();
    askSlice(false);
  }
  slider.addEventListener("input", () => moveSlice(parseFloat(slider.value)));
  document.getElementById("slice-axis").addEventListener("change", (e) => {
    S.slice.axis = e.target.value; S.slice.placed = false; syncSlider(); placeSlicePlane(); askSlice(true);
  });
  document.getElementById("show-slice").addEventListener("change", placeSlicePlane);

  function drawSlice() {
    const im = S.slice.image;
    const canvas = document.getElementById("slice");
    const ctx = canvas.getContext("2d");
    const W = canvas.width, H = canvas.height;
    ctx.fillStyle = "#0a0d12"; ctx.fillRect(0, 0, W, H);
    if (!im) return;
    const margin = { l: 34, r: 6, t: 6, b: 30 };
    const zoom = Math.min((W - margin.l - margin.r) / im.width, (H - margin.t - margin.b) / im.height);
    const w = Math.max(1, Math.floor(im.width * zoom)), h = Math.max(1, Math.floor(im.height * zoom));
    const off = document.createElement("canvas");
    off.width = im.width; off.height = im.height;
    const octx = off.getContext("2d");
    const data = octx.createImageData(im.width, im.height);
    const t = TABLES.viridis;
    for (let r = 0; r < im.height; r++) {
      for (let c = 0; c < im.width; c++) {
        const v = im.cells[r * im.width + c];
        const o = ((im.height - 1 - r) * im.width + c) * 4; // row 0 is the lowest v: drawn at the bottom
        if (v === UNKNOWN) { data.data[o] = 48; data.data[o + 1] = 52; data.data[o + 2] = 58; }
        else { const k = v * 3; data.data[o] = t[k]; data.data[o + 1] = t[k + 1]; data.data[o + 2] = t[k + 2]; }
        data.data[o + 3] = 255;
      }
    }
    octx.putImageData(data, 0, 0);
    ctx.imageSmoothingEnabled = false;
    const x0 = margin.l, y0 = margin.t;
    ctx.drawImage(off, x0, y0, w, h);
    ctx.strokeStyle = "#33445a"; ctx.strokeRect(x0 - 0.5, y0 - 0.5, w + 1, h + 1);
    // Axes in metres: a few ticks on each.
    ctx.fillStyle = "#8d99a6"; ctx.font = "10px sans-serif";
    const span = im.width * im.pixel_m;
    const tick = niceStep(span / 4);
    for (let u = Math.ceil(im.origin[0] / tick) * tick; u <= im.origin[0] + span; u += tick) {
      const x = x0 + (u - im.origin[0]) / im.pixel_m * zoom;
      ctx.fillRect(x, y0 + h, 1, 4);
      ctx.fillText(u.toFixed(tick < 1 ? 1 : 0), x - 8, y0 + h + 14);
    }
    const vspan = im.height * im.pixel_m;
    const vt = niceStep(vspan / 4);
    for (let v = Math.ceil(im.origin[1] / vt) * vt; v <= im.origin[1] + vspan; v += vt) {
      const y = y0 + h - (v - im.origin[1]) / im.pixel_m * zoom;
      ctx.fillRect(x0 - 4, y, 4, 1);
      ctx.fillText(v.toFixed(vt < 1 ? 1 : 0), 2, y + 3);
    }
    ctx.fillText(im.plane[0] + " (m)", x0 + w - 28, y0 + h + 26);
    // Scale bar, bottom left inside the image.
    const bar = niceStep(span / 5);
    const bw = bar / im.pixel_m * zoom;
    ctx.fillStyle = "#ffffff"; ctx.fillRect(x0 + 6, y0 + h - 10, bw, 3);
    ctx.fillText(bar + " m", x0 + 8 + bw, y0 + h - 6);
    // The ROV, projected onto the plane.
    if (S.pose) {
      const a = [S.pose.x, S.pose.y, S.pose.z];
      const ua = axisIndex(im.plane[0]), va = axisIndex(im.plane[1]);
      const px = x0 + (a[ua] - im.origin[0]) / im.pixel_m * zoom, py = y0 + h - (a[va] - im.origin[1]) / im.pixel_m * zoom;
      ctx.fillStyle = "#ff8c1a"; ctx.beginPath(); ctx.arc(px, py, 4, 0, Math.PI * 2); ctx.fill();
    }
    document.getElementById("slice-info").textContent =
      im.axis + " = " + im.position.toFixed(2) + " m · " + im.width + " × " + im.height + " px of " +
      im.pixel_m.toFixed(2) + " m · map v" + im.version + " · dark free, bright wall, grey unknown";
  }
  function niceStep(x) {
    const p = Math.pow(10, Math.floor(Math.log10(Math.max(x, 1e-6))));
    const m = x / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  // --- the connection -----------------------------------------------------------------------
  function send(m) { if (S.ws && S.ws.readyState === 1) S.ws.send(JSON.stringify(m)); }
  function token() {
    const q = new URLSearchParams(location.search).get("token");
    return q || sessionStorage.getItem("cavemap-token") || "";
  }
  function connect() {
    const url = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws";
    const ws = new WebSocket(url, ["cavemap.viewer.v1"]);
    ws.binaryType = "arraybuffer";
    S.ws = ws;
    ws.onopen = () => { S.connected = true; setConn("live"); };
    ws.onclose = () => {
      S.connected = false; S.authed = false; setConn("down");
      document.getElementById("statusline").textContent = "disconnected: reconnecting…";
      setTimeout(connect, 2000);
    };
    ws.onmessage = (e) => {
      S.invalidate();
      S.bytes += typeof e.data === "string" ? e.data.length : e.data.byteLength;
      if (typeof e.data === "string") onText(JSON.parse(e.data));
      else onBinary(e.data);
    };
  }
  function setConn(c) { document.getElementById("conn").className = "dot " + c; }

  function onText(m) {
    switch (m.type) {
      case "hello":
        S.hello = m;
        if (m.auth_required) {
          const t = token();
          if (t) send({ type: "auth", token: t });
          else showLogin("");
        }
        break;
      case "welcome":
        S.authed = true;
        document.getElementById("login").hidden = true;
        break;
      case "auth_failed":
        sessionStorage.removeItem("cavemap-token");
        showLogin(m.message);
        break;
      case "map":
        if (m.layer === 0) { S.params = m.params; S.version = m.version; S.mapComplete = false; S.slice.placed = false; }
        S.layers[m.layer].clear();
        break;
      case "live": onLive(m); break;
      case "status": S.status = m.status; showStatus(); break;
      case "slice_error": document.getElementById("slice-info").textContent = m.message; break;
      case "error": console.warn("cavemap:", m.message); break;
      default: break;
    }
  }
  function showLogin(message) {
    document.getElementById("login").hidden = false;
    document.getElementById("login-error").textContent = message || "";
    document.getElementById("token").focus();
  }
  document.getElementById("login-form").addEventListener("submit", (e) => {
    e.preventDefault();
    const t = document.getElementById("token").value;
    sessionStorage.setItem("cavemap-token", t);
    send({ type: "auth", token: t });
  });

  function onBinary(buf) {
    const dv = new DataView(buf);
    const kind = dv.getUint8(0);
    if (kind === 1) return onBricks(dv, buf);
    if (kind === 2) return onSlice(dv, buf);
  }
  function onBricks(dv, buf) {
    const flags = dv.getUint8(1), layerIndex = dv.getUint8(2);
    const count = dv.getUint32(4, true);
    const version = dv.getFloat64(8, true);
    const layer = S.layers[layerIndex];
    if (!layer) return;
    if (flags & 1) layer.clear();
    let o = 16;
    for (let b = 0; b < count; b++) {
      const x = dv.getInt32(o, true), y = dv.getInt32(o + 4, true), z = dv.getInt32(o + 8, true);
      const n = dv.getUint16(o + 12, true), enc = dv.getUint8(o + 14);
      o += 16;
      const idx = new Uint16Array(n);
      if (enc === 0) {
        for (let i = 0; i < n; i++) idx[i] = dv.getUint16(o + 2 * i, true);
        o += 2 * n;
      } else {
        let k = 0;
        for (let byte = 0; byte < 64; byte++) {
          const bits = dv.getUint8(o + byte);
          if (bits === 0) continue;
          for (let bit = 0; bit < 8; bit++) if (bits & (1 << bit)) idx[k++] = byte * 8 + bit;
        }
        o += 64;
      }
      const val = new Uint8Array(buf, o, n).slice();
      o += n;
      layer.setBrick(x, y, z, idx, val);
    }
    S.frames++;
    if (layerIndex === 0) {
      S.version = version;
      if ((flags & 2) && !S.mapComplete) {
        S.mapComplete = true;
        if (S.loadedAt === null) S.loadedAt = performance.now();
      }
    }
  }
  function onSlice(dv, buf) {
    const len = dv.getUint32(4, true);
    const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 8, len)));
    header.cells = new Uint8Array(buf, 8 + len, header.width * header.height);
    S.slice.image = header;
    drawSlice();
  }

  function onLive(m) {
    if (m.pose) {
      const p = m.pose;
      if (!S.firstPose) S.firstPose = p;
      else if (Math.hypot(p.x - S.firstPose.x, p.y - S.firstPose.y, p.z - S.firstPose.z) > 0.05) S.rovMoved = true;
      S.pose = p; S.poses++;
      rov.visible = true;
      rov.position.set(p.x, p.y, p.z);
      rov.rotation.set(p.roll_deg * Math.PI / 180, -p.pitch_deg * Math.PI / 180, (90 - p.heading_deg) * Math.PI / 180, "ZYX");
      sigmaSphere.visible = p.sigma_m > 0;
      sigmaSphere.position.copy(rov.position);
      sigmaSphere.scale.setScalar(Math.max(p.sigma_m, 0.01));
    }
    if (m.track_reset) S.track = [];
    if (m.track_append) { for (const t of m.track_append) S.track.push(t); setTrack(); }
    if (m.beams) {
      for (const b of m.beams) S.beams.push(b);
      if (S.beams.length > MAX_BEAMS) S.beams.splice(0, S.beams.length - MAX_BEAMS);
      drawBeams();
    }
    if (m.fix) S.fix = m.fix;
  }

  // --- the device panel and the status line ---------------------------------------------------
  function fmtBytes(n) {
    if (n === undefined || n === null) return "-";
    if (n < 1e3) return n + " B";
    if (n < 1e6) return (n / 1e3).toFixed(1) + " kB";
    if (n < 1e9) return (n / 1e6).toFixed(1) + " MB";
    return (n / 1e9).toFixed(2) + " GB";
  }
  function el(tag, text, cls) { const e = document.createElement(tag); e.textContent = text; if (cls) e.className = cls; return e; }
  function showStatus() {
    const s = S.status || {};
    const parts = [];
    const devices = s.devices || [];
    for (const d of devices) parts.push(d.name + " " + d.state);
    if (s.mode === "file") parts.push("map file " + (s.file || ""));
    if (s.log) parts.push("log " + s.log.state + (s.log.file_bytes !== undefined ? " " + fmtBytes(s.log.file_bytes) : ""));
    if (s.pose && s.pose.state) parts.push(s.pose.state.known ? "pose σ " + s.pose.state.sigma_m.toFixed(2) + " m" : "pose unknown (" + s.pose.state.reason + ")");
    parts.push("map v" + S.version + ", " + (S.layers[0].cells).toLocaleString("en") + " cells shown" +
      (S.mapComplete ? "" : " (loading…)"));
    document.getElementById("statusline").textContent = parts.join(" · ");
    const tbody = document.querySelector("#devices tbody");
    tbody.textContent = "";
    document.getElementById("devices").hidden = devices.length === 0;
    for (const d of devices) {
      const tr = document.createElement("tr");
      tr.appendChild(el("td", d.name));
      tr.appendChild(el("td", d.state, "state-" + d.state));
      tr.appendChild(el("td", fmtBytes(d.bytes_in), "num"));
      tr.appendChild(el("td", String(d.frames), "num"));
      tr.appendChild(el("td", String((d.decode_errors || 0) + (d.bad_frames || 0)), "num"));
      tr.appendChild(el("td", d.last_frame_age_s === null || d.last_frame_age_s === undefined ? "-" : d.last_frame_age_s.toFixed(1) + " s", "num"));
      tbody.appendChild(tr);
    }
    const lines = [];
    if (s.log) {
      lines.push("log: " + s.log.state + ", " + fmtBytes(s.log.file_bytes) + " in " + (s.log.file || "-").split("/").pop() +
        ", dropped " + (s.log.dropped_messages || 0) + ", faults " + (s.log.faults || 0) +
        (s.log.free_bytes !== undefined ? ", " + fmtBytes(s.log.free_bytes) + " free" : "") + (s.log.fault ? " — " + s.log.fault : ""));
    }
    if (s.pose) {
      const st = s.pose.state || {};
      lines.push("pose: " + (st.known ? "σ " + st.sigma_m.toFixed(2) + " m (h " + st.sigma_horizontal_m.toFixed(2) + ", v " + st.sigma_vertical_m.toFixed(2) +
        "), heading " + st.heading_deg.toFixed(0) + "° from " + st.heading_source + ", depth " + st.depth_m.toFixed(1) + " m" : "unknown: " + st.reason) +
        (s.pose.rays ? ", " + s.pose.rays.placed + " rays placed" : "") + (s.pose.tether_mode ? ", tether " + s.pose.tether_mode : ""));
    }
    if (s.map) {
      lines.push("map: " + s.map.state + ", v" + s.map.version + ", " + s.map.bricks + " bricks, " +
        ((s.map.known_cells || 0) / 1e6).toFixed(2) + " M known cells" + (s.map.rays ? ", rays " + s.map.rays.integrated + " integrated, " + s.map.rays.dropped + " dropped" : ""));
    }
    if (S.fix) lines.push("GPS: " + S.fix.lat_deg.toFixed(6) + ", " + S.fix.lon_deg.toFixed(6) + (S.fix.hdop !== null ? ", HDOP " + S.fix.hdop : ""));
    if (s.viewer && s.viewer.http) lines.push("viewer: " + s.viewer.http.pages + " page(s), " + s.viewer.http.foxglove_clients + " Foxglove client(s)");
    const health = document.getElementById("health");
    health.textContent = "";
    for (const l of lines) health.appendChild(el("div", l));
  }

  // --- controls -------------------------------------------------------------------------------
  function fitView(top) {
    const b = bounds();
    if (!b) return;
    const c = new THREE.Vector3((b.lo[0] + b.hi[0]) / 2, (b.lo[1] + b.hi[1]) / 2, (b.lo[2] + b.hi[2]) / 2);
    const r = Math.max(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2], 2);
    controls.target.copy(c);
    if (top) camera.position.set(c.x, c.y - r * 0.001, c.z + r * 1.6);
    else camera.position.set(c.x + r * 0.6, c.y - r * 1.1, c.z + r * 0.8);
    camera.updateProjectionMatrix();
    controls.update();
  }
  function setColourMode(m) {
    S.colourMode = m;
    document.getElementById("colour").value = String(m);
    for (const l of S.layers) l.material.uniforms.uMode.value = m;
    setLegend();
  }
  function setLegend() {
    const m = S.colourMode;
    const legend = document.getElementById("legend");
    legend.style.background = cssGradient(m === 0 ? "height" : "probability");
    legend.textContent = "";
    const h = S.heights;
    const labels = m === 0 ? (h ? ["z " + h[0].toFixed(1) + " m", "height", h[1].toFixed(1) + " m"] : ["low", "height", "high"]) : ["p 0.5", "probability", "p 1.0"];
    labels.forEach((t, i) => {
      const s = el("span", t);
      if (i === 0) s.style.left = "0";
      else if (i === 1) { s.style.left = "50%"; s.style.transform = "translateX(-50%)"; }
      else s.style.right = "0";
      legend.appendChild(s);
    });
  }
  document.getElementById("colour").addEventListener("change", (e) => setColourMode(parseInt(e.target.value, 10)));
  const thr = document.getElementById("threshold");
  function setThreshold() {
    const p = parseFloat(thr.value);
    document.getElementById("threshold-value").textContent = p.toFixed(2);
    const step = S.params ? S.params.log_odds_step : 0.1;
    S.threshold = 128 + Math.log(p / (1 - p)) / step;
    for (const l of S.layers) l.material.uniforms.uThreshold.value = S.threshold;
  }
  thr.addEventListener("input", setThreshold);
  const ps = document.getElementById("pointscale");
  ps.addEventListener("input", () => { S.pointScale = parseFloat(ps.value); document.getElementById("pointscale-value").textContent = ps.value; });
  const toggles = { "show-fill": () => S.layers[1].group, "show-track": () => trackLine, "show-grid": () => gridGroup };
  for (const [id, obj] of Object.entries(toggles)) document.getElementById(id).addEventListener("change", (e) => { obj().visible = e.target.checked; });
  document.getElementById("show-beam").addEventListener("change", (e) => { beamMesh.visible = echoPoints.visible = e.target.checked; });
  document.getElementById("follow").addEventListener("change", (e) => { S.follow = e.target.checked; });
  document.getElementById("reset").addEventListener("click", () => fitView(false));
  document.getElementById("top").addEventListener("click", () => fitView(true));
  function toggle(id) { const c = document.getElementById(id); c.checked = !c.checked; c.dispatchEvent(new Event("change")); }
  window.addEventListener("keydown", (e) => {
    if (e.target && (e.target.tagName === "INPUT" || e.target.tagName === "SELECT")) return;
    const res = S.params ? S.params.resolution_m : 0.1;
    switch (e.key) {
      case "r": case "R": fitView(false); break;
      case "t": case "T": fitView(true); break;
      case "f": case "F": toggle("follow"); break;
      case "c": case "C": setColourMode(1 - S.colourMode); break;
      case "g": case "G": toggle("show-grid"); break;
      case "b": case "B": toggle("show-beam"); break;
      case "k": case "K": toggle("show-track"); break;
      case "[": moveSlice(S.slice.pos - 5 * res); break;
      case "]": moveSlice(S.slice.pos + 5 * res); break;
      case "h": case "H": case "?": document.getElementById("help").hidden = !document.getElementById("help").hidden; break;
      case "Escape": document.getElementById("help").hidden = true; break;
      default: return;
    }
  });
  // Shift-drag moves the slice plane along its axis (screen-up is +).
  let sliceDrag = null;
  renderer.domElement.addEventListener("pointerdown", (e) => {
    if (!e.shiftKey || !bounds()) return;
    sliceDrag = { y: e.clientY, pos: S.slice.pos };
    controls.enabled = false;
    e.preventDefault();
  });
  window.addEventListener("pointermove", (e) => {
    if (!sliceDrag) return;
    const b = bounds(), a = axisIndex(S.slice.axis);
    const span = b.hi[a] - b.lo[a];
    moveSlice(sliceDrag.pos - (e.clientY - sliceDrag.y) / container.clientHeight * span * 1.5);
  });
  window.addEventListener("pointerup", () => { if (sliceDrag) { sliceDrag = null; controls.enabled = true; askSlice(true); } });

  // --- the frame loop -------------------------------------------------------------------------
  function resize() {
    const w = container.clientWidth, h = container.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
  }
  window.addEventListener("resize", resize);
  resize();
  let lastSliceRefresh = 0, lastSliceVersion = -1;
  // Drawn only when something changed (new data, the view moved, a control): a laptop on
  // battery draws nothing while nothing happens. While the first load streams in, every 3 s at
  // most: the browser takes WebSocket messages in only between frames, so a slow renderer
  // drawing all the time would slow the load itself.
  let lastFrameMs = 0, lastRender = 0, needsRender = true;
  const invalidate = () => { needsRender = true; };
  controls.addEventListener("change", invalidate);
  for (const ev of ["input", "change", "keydown", "pointerdown", "wheel"]) {
    window.addEventListener(ev, invalidate, true);
    renderer.domElement.addEventListener(ev, () => { S.userMoved = true; });
  }
  window.addEventListener("resize", invalidate);
  S.invalidate = invalidate;
  function frame() {
    requestAnimationFrame(frame);
    const frameStart = performance.now();
    const loading = S.connected && !S.mapComplete;
    if (!needsRender || (loading && frameStart - lastRender < 3000)) {
      controls.update();
      return;
    }
    needsRender = false;
    lastRender = frameStart;
    // Rebuilding changed chunks gets at least as long as drawing took: where drawing is slow
    // (a software renderer, a million cells) the map still arrives in a few frames.
    for (const l of S.layers) l.rebuild(Math.max(25, lastFrameMs));
    const b = bounds();
    if (b && !S.viewFitted) { S.viewFitted = true; fitView(false); setColourMode(S.colourMode); syncSlider(); placeSlicePlane(); askSlice(true); }
    // Once the whole map is in, the view and the plan slice fit it (unless the user moved).
    if (b && S.mapComplete && !S.refitted) {
      S.refitted = true;
      if (!S.userMoved) { fitView(false); S.slice.placed = false; syncSlider(); placeSlicePlane(); askSlice(true); }
    }
    if (b) {
      updateGrid();
      if (S.boundsAt !== S.layers[0].cells) {
        S.boundsAt = S.layers[0].cells;
        S.heights = heightRange() || [b.lo[2], b.hi[2]];
        setLegend();
      }
      for (const l of S.layers) { l.material.uniforms.uZmin.value = S.heights[0]; l.material.uniforms.uZmax.value = S.heights[1]; }
      const now = performance.now();
      if (now - lastSliceRefresh > 5000 && S.version !== lastSliceVersion) {
        lastSliceRefresh = now; lastSliceVersion = S.version; syncSlider(); placeSlicePlane(); askSlice(true);
      }
    }
    // The ROV stays visible from afar: at least about 14 pixels long on the screen.
    if (rov.visible) {
      const dist = camera.position.distanceTo(rov.position);
      const px = 0.55 / dist * renderer.domElement.height / (2 * Math.tan(camera.fov * Math.PI / 360));
      rov.scale.setScalar(Math.max(1, 14 / Math.max(px, 1e-3)));
    }
    if (S.follow && S.pose) {
      const d = new THREE.Vector3(S.pose.x, S.pose.y, S.pose.z).sub(controls.target);
      controls.target.add(d); camera.position.add(d);
    }
    controls.update();
    const h = renderer.domElement.height;
    const scale = h / (2 * Math.tan(camera.fov * Math.PI / 360));
    for (const l of S.layers) {
      l.material.uniforms.uScale.value = scale;
      l.material.uniforms.uSize.value = (S.params ? S.params.resolution_m : 0.1) * S.pointScale;
      l.material.uniforms.uStep.value = S.params ? S.params.log_odds_step : 0.1;
    }
    renderer.clear();
    renderer.setViewport(0, 0, container.clientWidth, container.clientHeight);
    renderer.render(scene, camera);
    // The gizmo, bottom left.
    const g = 110;
    gizmoCamera.position.copy(camera.position).sub(controls.target).setLength(3.6);
    gizmoCamera.lookAt(0, 0, 0);
    renderer.clearDepth();
    renderer.setScissorTest(true);
    renderer.setScissor(0, 0, g, g);
    renderer.setViewport(0, 0, g, g);
    renderer.render(gizmoScene, gizmoCamera);
    renderer.setScissorTest(false);
    if (S.mapComplete && S.drawnAt === null && S.layers[0].dirty.size === 0) S.drawnAt = performance.now();
    for (const l of S.layers) if (l.dirty.size) needsRender = true;  // the rest of the chunks
    lastFrameMs = performance.now() - frameStart;
  }
  setColourMode(0);
  setThreshold();
  connect();
  frame();
})();
