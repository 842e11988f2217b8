# ruff: noqa: E501  (the file is JavaScript and CSS text, wrapped as written)
"""The replay page's own HTML, CSS and JavaScript (hand-written WebGL, no library).

``PAGE`` has two slots: ``__TITLE__`` and ``__DATA__`` (the JSON of
``replay_data``). The script reads only that data: no network, no files.
"""

from __future__ import annotations

CSS = r"""
html, body { margin: 0; height: 100%; font: 14px/1.35 system-ui, sans-serif; color: #222; }
body { display: flex; background: #f4f4f2; }
#side { width: 290px; padding: 12px 14px; box-sizing: border-box; overflow-y: auto;
  background: #fff; border-right: 1px solid #ddd; }
#side h1 { font-size: 18px; margin: 0 0 4px; }
#side .sub { color: #666; font-size: 12px; margin-bottom: 10px; }
#main { flex: 1; position: relative; overflow: hidden; }
#view { width: 100%; height: 100%; display: block; cursor: grab; }
#labels { position: absolute; inset: 0; pointer-events: none; }
.lbl { position: absolute; transform: translate(-50%, -130%); font-size: 11px; padding: 1px 4px;
  background: rgba(255,255,255,.8); border-radius: 3px; white-space: nowrap; }
.lbl.cur { font-weight: 700; background: #fff3b0; }
.lbl.arm { background: rgba(40,40,60,.8); color: #fff; }
.row { display: flex; gap: 6px; align-items: center; margin: 6px 0; }
.row input[type=range] { flex: 1; }
button { font: inherit; padding: 3px 10px; }
#steps { list-style: none; padding: 0; margin: 8px 0; }
#steps li { padding: 3px 6px; border-radius: 4px; cursor: pointer; display: flex; gap: 6px;
  align-items: center; }
#steps li:hover { background: #eef; }
#steps li.cur { background: #fff3b0; font-weight: 600; }
#steps li.done { color: #777; }
.sw { width: 12px; height: 12px; border-radius: 2px; flex: none; }
#legend div { display: flex; gap: 6px; align-items: center; font-size: 12px; margin: 2px 0; }
.ln { width: 18px; height: 3px; flex: none; }
#msg { position: absolute; left: 12px; top: 10px; background: rgba(255,255,255,.85);
  padding: 4px 8px; border-radius: 4px; font-size: 12px; }
#noplan { margin: 8px 0; padding: 8px; background: #fde2e2; border-radius: 4px;
  white-space: pre-wrap; font-size: 12px; }
#nogl { display: none; position: absolute; inset: 30% 10% auto; padding: 16px;
  background: #fde2e2; border-radius: 6px; }
"""

JS = r"""
(function () {
"use strict";
const D = JSON.parse(document.getElementById("furniplan-data").textContent);
function f32(s) {
  const b = atob(s), u = new Uint8Array(b.length);
  for (let i = 0; i < b.length; i++) u[i] = b.charCodeAt(i);
  return new Float32Array(u.buffer);
}
const $ = (id) => document.getElementById(id);
const canvas = $("view");
const gl = canvas.getContext("webgl", { antialias: true, preserveDrawingBuffer: true });
if (!gl) { $("nogl").style.display = "block"; return; }

// ---- shaders ------------------------------------------------------------
const VS = "attribute vec3 aPos; attribute vec3 aNor; uniform mat4 uModel, uViewProj;" +
  "varying vec3 vNor; void main() { vNor = mat3(uModel) * aNor;" +
  "gl_Position = uViewProj * uModel * vec4(aPos, 1.0); }";
const FS = "precision mediump float; varying vec3 vNor; uniform vec4 uColor; uniform float uLit;" +
  "uniform vec3 uKey, uEye; void main() { vec3 n = normalize(vNor + vec3(1e-6));" +
  "float d = 0.55 * abs(dot(n, uKey)) + 0.3 * abs(dot(n, uEye));" +
  "vec3 c = mix(uColor.rgb, uColor.rgb * (0.3 + d), uLit); gl_FragColor = vec4(c, uColor.a); }";
function shader(type, src) {
  const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
  return s;
}
const prog = gl.createProgram();
gl.attachShader(prog, shader(gl.VERTEX_SHADER, VS));
gl.attachShader(prog, shader(gl.FRAGMENT_SHADER, FS));
gl.linkProgram(prog);
if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(prog));
gl.useProgram(prog);
const aPos = gl.getAttribLocation(prog, "aPos"), aNor = gl.getAttribLocation(prog, "aNor");
const U = {};
for (const n of ["uModel", "uViewProj", "uColor", "uLit", "uKey", "uEye"])
  U[n] = gl.getUniformLocation(prog, n);

// ---- small matrix helpers (column-major 4x4) ------------------------------
function mul(a, b) {
  const o = new Float32Array(16);
  for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
    let s = 0; for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k]; o[c * 4 + r] = s;
  }
  return o;
}
function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2), o = new Float32Array(16);
  o[0] = f / aspect; o[5] = f; o[10] = (far + near) / (near - far); o[11] = -1;
  o[14] = 2 * far * near / (near - far); return o;
}
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
function norm(a) { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; }
function lookAt(eye, at, up) {
  const z = norm(sub(eye, at)), x = norm(cross(up, z)), y = cross(z, x);
  return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0,
    -dot(x, eye), -dot(y, eye), -dot(z, eye), 1]);
}
const IDENT = new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
function poseMatrix(p, o) {  // 3x4 row-major at offset o -> column-major 4x4
  return new Float32Array([p[o], p[o + 4], p[o + 8], 0, p[o + 1], p[o + 5], p[o + 9], 0,
    p[o + 2], p[o + 6], p[o + 10], 0, p[o + 3], p[o + 7], p[o + 11], 1]);
}
function axisMatrix(p0, p1, r) {  // unit shape along z in [0, 1] -> from p0 to p1, radius r
  const d = sub(p1, p0), L = Math.hypot(d[0], d[1], d[2]) || 1e-9, z = [d[0] / L, d[1] / L, d[2] / L];
  const h = Math.abs(z[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0], x = norm(cross(h, z)), y = cross(z, x);
  return new Float32Array([x[0] * r, x[1] * r, x[2] * r, 0, y[0] * r, y[1] * r, y[2] * r, 0,
    z[0] * L, z[1] * L, z[2] * L, 0, p0[0], p0[1], p0[2], 1]);
}
function sphereMatrix(p, r) {
  return new Float32Array([r, 0, 0, 0, 0, r, 0, 0, 0, 0, r, 0, p[0], p[1], p[2], 1]);
}

// ---- geometry buffers -----------------------------------------------------
function mesh(pos, nor, mode) {
  const pb = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, pb);
  gl.bufferData(gl.ARRAY_BUFFER, pos, gl.STATIC_DRAW);
  let nb = null;
  if (nor) { nb = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, nb); gl.bufferData(gl.ARRAY_BUFFER, nor, gl.STATIC_DRAW); }
  return { pb, nb, n: pos.length / 3, mode: mode === undefined ? gl.TRIANGLES : mode };
}
function flatNormals(p) {
  const n = new Float32Array(p.length);
  for (let i = 0; i < p.length; i += 9) {
    const a = [p[i], p[i + 1], p[i + 2]];
    const c = norm(cross(sub([p[i + 3], p[i + 4], p[i + 5]], a), sub([p[i + 6], p[i + 7], p[i + 8]], a)));
    for (let k = 0; k < 3; k++) { n[i + 3 * k] = c[0]; n[i + 3 * k + 1] = c[1]; n[i + 3 * k + 2] = c[2]; }
  }
  return n;
}
function triMesh(tris) { return mesh(tris, flatNormals(tris)); }
function cylinderMesh(k) {
  const P = [], N = [];
  for (let i = 0; i < k; i++) {
    const a0 = 2 * Math.PI * i / k, a1 = 2 * Math.PI * (i + 1) / k;
    const c0 = Math.cos(a0), s0 = Math.sin(a0), c1 = Math.cos(a1), s1 = Math.sin(a1);
    P.push(c0, s0, 0, c1, s1, 0, c1, s1, 1, c0, s0, 0, c1, s1, 1, c0, s0, 1);
    N.push(c0, s0, 0, c1, s1, 0, c1, s1, 0, c0, s0, 0, c1, s1, 0, c0, s0, 0);
    P.push(0, 0, 0, c1, s1, 0, c0, s0, 0, 0, 0, 1, c0, s0, 1, c1, s1, 1);
    N.push(0, 0, -1, 0, 0, -1, 0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 1);
  }
  return mesh(new Float32Array(P), new Float32Array(N));
}
function sphereMesh(nu, nv) {
  const P = [], N = [];
  const pt = (i, j) => { const u = 2 * Math.PI * i / nu, v = Math.PI * j / nv;
    return [Math.cos(u) * Math.sin(v), Math.sin(u) * Math.sin(v), Math.cos(v)]; };
  for (let i = 0; i < nu; i++) for (let j = 0; j < nv; j++) {
    const q = [pt(i, j), pt(i + 1, j), pt(i + 1, j + 1), pt(i, j + 1)];
    for (const k of [0, 1, 2, 0, 2, 3]) { P.push(...q[k]); N.push(...q[k]); }
  }
  return mesh(new Float32Array(P), new Float32Array(N));
}
function boxMesh() {  // the cube [-1, 1]^3, flat faces
  const P = [], N = [];
  for (let ax = 0; ax < 3; ax++) for (const sg of [-1, 1]) {
    const u = (ax + 1) % 3, v = (ax + 2) % 3, c = [];
    for (const [a, b] of [[-1, -1], [1, -1], [1, 1], [-1, -1], [1, 1], [-1, 1]]) {
      const p = [0, 0, 0]; p[ax] = sg; p[u] = a * sg; p[v] = b; c.push(p);
    }
    for (const p of c) { P.push(...p); const n = [0, 0, 0]; n[ax] = sg; N.push(...n); }
  }
  return mesh(new Float32Array(P), new Float32Array(N));
}
function boxMatrix(p, o, h) {  // 3x4 row-major pose at offset o, half extents h -> model matrix of BOX
  const m = poseMatrix(p, o);
  for (let c = 0; c < 3; c++) for (let r = 0; r < 3; r++) m[c * 4 + r] *= h[c];
  return m;
}
const CYL = cylinderMesh(18), SPH = sphereMesh(16, 8), BOX = boxMesh();

function draw(m, model, colour, lit) {
  gl.uniformMatrix4fv(U.uModel, false, model);
  gl.uniform4f(U.uColor, colour[0], colour[1], colour[2], colour.length > 3 ? colour[3] : 1);
  gl.uniform1f(U.uLit, lit === undefined ? 1 : lit);
  gl.bindBuffer(gl.ARRAY_BUFFER, m.pb);
  gl.enableVertexAttribArray(aPos); gl.vertexAttribPointer(aPos, 3, gl.FLOAT, false, 0, 0);
  if (m.nb) {
    gl.bindBuffer(gl.ARRAY_BUFFER, m.nb);
    gl.enableVertexAttribArray(aNor); gl.vertexAttribPointer(aNor, 3, gl.FLOAT, false, 0, 0);
  } else { gl.disableVertexAttribArray(aNor); gl.vertexAttrib3f(aNor, 0, 0, 1); }
  gl.drawArrays(m.mode, 0, m.n);
}

// ---- the scene ---------------------------------------------------------------
const NF = D.times.n, DUR = D.duration;
const parts = D.parts.map((p) => ({ ...p, mesh: triMesh(f32(p.tris)), P: f32(p.poses) }));
const arms = D.arms.map((a) => ({ ...a, E: f32(a.ends), ns: a.shapes.length, B: f32(a.box_poses), nb: a.boxes.length, TF: a.tool_frames ? f32(a.tool_frames) : null }));
const show = { boxes: true };
let drawn = {};  // arm -> the boxes drawn in the last frame: name, world centre, canvas pixel
const finishing = D.finishing.map((f) => ({ ...f, mesh: mesh(f32(f.points), null, gl.LINE_STRIP) }));
const tcp = D.tcp.map((t) => ({ ...t, mesh: mesh(f32(t.points), null, gl.LINE_STRIP) }));
const centre = D.centre, size = Math.max(D.size, 0.2);
let extent = size * 1.5;
for (const a of D.statics) extent = Math.max(extent, Math.hypot(a.p0[0], a.p0[1]) + 0.6);
for (const s of D.staging) extent = Math.max(extent, ...s.map(Math.abs));
extent = Math.ceil(extent * 10 + 2) / 10;
const floor = mesh(new Float32Array([-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, -1, 0, 1, 1, 0, -1, 1, 0].map((v, i) => i % 3 === 2 ? -0.0005 : v * extent)),
  new Float32Array(18).map((v, i) => i % 3 === 2 ? 1 : 0));
const gridPts = [];
for (let x = -extent; x <= extent + 1e-9; x += 0.1) gridPts.push(x, -extent, 0, x, extent, 0, -extent, x, 0, extent, x, 0);
const grid = mesh(new Float32Array(gridPts), null, gl.LINES);
const staging = D.staging.map((s) => mesh(new Float32Array([s[0], s[1], 0, s[2], s[1], 0, s[2], s[3], 0,
  s[0], s[1], 0, s[2], s[3], 0, s[0], s[3], 0]), new Float32Array(18).map((v, i) => i % 3 === 2 ? 1 : 0)));

// ---- UI ----------------------------------------------------------------------
const state = { t: 0, playing: false, speed: 1, frames: 0 };
const stepList = $("steps"), stepSlider = $("step"), timeSlider = $("time");
const colourOf = {}; for (const p of D.parts) colourOf[p.name] = p.colour;
const css = (c) => "rgb(" + c.map((v) => Math.round(v * 255)).join(",") + ")";
D.steps.forEach((s, i) => {
  const li = document.createElement("li");
  li.innerHTML = "<span class='sw'></span><span></span>";
  li.firstChild.style.background = css(colourOf[s.part] || [0.5, 0.5, 0.5]);
  li.lastChild.textContent = (i + 1) + ". " + s.part + (s.arm ? "  (arm " + s.arm + ")" : "")
    + (s.changes ? "  · " + s.changes.join("; ") : "");  // tool changes in the step
  li.addEventListener("click", () => { setTime(s.start); });
  stepList.appendChild(li);
});
stepSlider.max = Math.max(D.steps.length - 1, 0);
stepSlider.disabled = D.steps.length === 0;
timeSlider.max = DUR;
stepSlider.addEventListener("input", () => { const s = D.steps[+stepSlider.value]; if (s) setTime(s.start); });
timeSlider.addEventListener("input", () => setTime(+timeSlider.value));
$("play").addEventListener("click", () => (state.playing ? pause() : play()));
$("speed").addEventListener("change", () => { state.speed = +$("speed").value; });
function play() { if (state.t >= DUR - 1e-9) state.t = 0; state.playing = true; $("play").textContent = "Pause"; }
function pause() { state.playing = false; $("play").textContent = "Play"; }
function setTime(t) { state.t = Math.min(Math.max(t, 0), DUR); redraw = true; }
const labels = $("labels");
function label(text, cls) { const d = document.createElement("div"); d.className = "lbl " + cls; d.textContent = text; labels.appendChild(d); return d; }
for (const p of parts) p.label = label(p.name, "");
for (const a of arms) a.labelEl = label("arm " + a.name, "arm");

// ---- camera --------------------------------------------------------------------
const cam = { az: -0.9, el: 0.55, dist: Math.max(extent * 2.4, 1.2), target: [centre[0], centre[1], Math.max(centre[2], 0.2)] };
let drag = null;
canvas.addEventListener("contextmenu", (e) => e.preventDefault());
canvas.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.button !== 0 || e.shiftKey }; });
window.addEventListener("mouseup", () => { drag = null; });
window.addEventListener("mousemove", (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y; drag.x = e.clientX; drag.y = e.clientY;
  if (drag.pan) {
    // Screen right is (-sin az, cos az, 0); the scene follows the pointer.
    const s = cam.dist / canvas.clientHeight, ca = Math.cos(cam.az), sa = Math.sin(cam.az);
    cam.target[0] += s * dx * sa; cam.target[1] -= s * dx * ca; cam.target[2] += s * dy;
  } else {
    cam.az -= dx * 0.008; cam.el = Math.min(Math.max(cam.el + dy * 0.008, -0.2), 1.5);
  }
  redraw = true;
});
canvas.addEventListener("wheel", (e) => { e.preventDefault(); cam.dist *= Math.exp(e.deltaY * 0.001); cam.dist = Math.min(Math.max(cam.dist, 0.3), 30); redraw = true; }, { passive: false });

// ---- one frame ---------------------------------------------------------------------
function currentStep(t) { let k = -1; D.steps.forEach((s, i) => { if (s.start <= t + 1e-9) k = i; }); return k; }
function render() {
  const w = canvas.clientWidth * devicePixelRatio | 0, h = canvas.clientHeight * devicePixelRatio | 0;
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  gl.viewport(0, 0, w, h);
  gl.clearColor(0.93, 0.94, 0.96, 1); gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  gl.enable(gl.DEPTH_TEST);
  const ce = Math.cos(cam.el), eye = [cam.target[0] + cam.dist * ce * Math.cos(cam.az),
    cam.target[1] + cam.dist * ce * Math.sin(cam.az), cam.target[2] + cam.dist * Math.sin(cam.el)];
  const vp = mul(perspective(0.7, w / Math.max(h, 1), 0.02, 100), lookAt(eye, cam.target, [0, 0, 1]));
  gl.uniformMatrix4fv(U.uViewProj, false, vp);
  gl.uniform3fv(U.uKey, norm([0.3, -0.5, 0.8])); gl.uniform3fv(U.uEye, norm(sub(eye, cam.target)));

  gl.enable(gl.POLYGON_OFFSET_FILL); gl.polygonOffset(2, 2);
  draw(floor, IDENT, [0.86, 0.86, 0.84], 0);
  gl.polygonOffset(1, 1);
  for (const s of staging) draw(s, IDENT, [0.98, 0.9, 0.62], 0);
  gl.disable(gl.POLYGON_OFFSET_FILL);
  draw(grid, IDENT, [0.74, 0.74, 0.72], 0);

  const fi = DUR > 0 ? state.t / DUR * (NF - 1) : 0, i0 = Math.min(Math.floor(fi), NF - 1);
  const i1 = Math.min(i0 + 1, NF - 1), a = fi - i0;
  drawn = {};
  const k = currentStep(state.t), cur = k >= 0 ? D.steps[k] : null;
  const pose = new Float32Array(12);
  const rect = canvas.getBoundingClientRect();
  const project = (p) => {
    const x = vp[0] * p[0] + vp[4] * p[1] + vp[8] * p[2] + vp[12], y = vp[1] * p[0] + vp[5] * p[1] + vp[9] * p[2] + vp[13];
    const ww = vp[3] * p[0] + vp[7] * p[1] + vp[11] * p[2] + vp[15];
    return ww <= 0 ? null : [(x / ww * 0.5 + 0.5) * rect.width, (0.5 - y / ww * 0.5) * rect.height];
  };
  const place = (el, p) => { const s = p && project(p); el.style.display = s ? "block" : "none"; if (s) { el.style.left = s[0] + "px"; el.style.top = s[1] + "px"; } };
  for (const p of parts) {
    const shown = i0 >= p.shown_from || (a > 0 && i1 >= p.shown_from);
    if (!shown) { p.label.style.display = "none"; continue; }
    for (let j = 0; j < 12; j++) pose[j] = p.P[i0 * 12 + j] * (1 - a) + p.P[i1 * 12 + j] * a;
    const isCur = cur && cur.part === p.name;
    const c = isCur ? p.colour.map((v) => Math.min(1, v * 1.15 + 0.08)) : p.colour;
    draw(p.mesh, poseMatrix(pose, 0), c, 1);
    p.label.classList.toggle("cur", !!isCur);
    place(p.label, [pose[3], pose[7], pose[11]]);
  }
  for (const s of D.statics) draw(CYL, axisMatrix(s.p0, s.p1, s.radius), s.colour, 1);
  for (const arm of arms) {
    const E = arm.E, base = arm.ns * 6;
    const on = arm.TF ? arm.TF[a < 0.5 ? i0 : i1] : -1;  // the tool on the arm (tool changes)
    const hidden = (s) => arm.TF && s.tool >= 0 && s.tool !== on;
    let top = null;
    arm.shapes.forEach((s, j) => {
      if (hidden(s)) return;
      const o0 = i0 * base + j * 6, o1 = i1 * base + j * 6, e = [];
      for (let m = 0; m < 6; m++) e.push(E[o0 + m] * (1 - a) + E[o1 + m] * a);
      const p0 = e.slice(0, 3), p1 = e.slice(3, 6);
      draw(CYL, axisMatrix(p0, p1, s.radius), s.colour, 1);
      if (s.kind === "capsule") { draw(SPH, sphereMatrix(p0, s.radius), s.colour, 1); draw(SPH, sphereMatrix(p1, s.radius), s.colour, 1); }
      if (j === 3) top = p1;
    });
    place(arm.labelEl, top);
    const out = drawn[arm.name] = [], box = new Float32Array(12);
    if (!show.boxes) continue;
    arm.boxes.forEach((b, j) => {
      if (hidden(b)) return;
      const o0 = (i0 * arm.nb + j) * 12, o1 = (i1 * arm.nb + j) * 12;
      for (let m = 0; m < 12; m++) box[m] = arm.B[o0 + m] * (1 - a) + arm.B[o1 + m] * a;
      draw(BOX, boxMatrix(box, 0, b.half), b.colour, 1);
      const c = [box[3], box[7], box[11]];
      out.push({ name: b.name, centre: c, pixel: project(c) });
    });
  }
  document.body.dataset.boxes = JSON.stringify(Object.fromEntries(arms.map((m) => [m.name, (drawn[m.name] || []).length])));
  gl.disable(gl.DEPTH_TEST);
  for (const f of finishing) draw(f.mesh, IDENT, cur && f.step === cur.index ? [0.05, 0.25, 1.0] : [0.55, 0.65, 0.95], 0);
  for (const p of tcp) if (cur && p.step === cur.index) draw(p.mesh, IDENT, [0.9, 0.08, 0.08], 0);
  gl.enable(gl.DEPTH_TEST);

  stepSlider.value = Math.max(k, 0); timeSlider.value = state.t;
  [...stepList.children].forEach((li, i) => { li.classList.toggle("cur", i === k); li.classList.toggle("done", i < k); });
  let ev = ""; for (const e of D.events) if (e.t <= state.t + 1e-9) ev = "arm " + e.arm + ": " + e.text;
  $("clock").textContent = state.t.toFixed(1) + " / " + DUR.toFixed(1) + " s";
  $("msg").textContent = (cur ? "step " + (k + 1) + " of " + D.steps.length + ": " + cur.part : (D.steps.length ? "before the first step" : "no steps")) + (ev ? "  ·  " + ev : "");
  state.frames++;
  document.body.dataset.frames = state.frames;
  document.body.dataset.ready = "1";
}
let redraw = true, last = null;
function tick(now) {
  if (last !== null && state.playing) {
    state.t += (now - last) / 1000 * state.speed;
    if (state.t >= DUR) { state.t = DUR; pause(); }
    redraw = true;
  }
  last = now;
  if (redraw) { redraw = false; render(); }
  requestAnimationFrame(tick);
}
window.addEventListener("resize", () => { redraw = true; });
window.furniplan = { play, pause, setTime, state, data: D, cam, show, drawn: () => drawn, render };
render();
requestAnimationFrame(tick);
})();
"""

PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="furniplan-plan-id" content="__PLANID__">
<title>__TITLE__ · furniplan</title>
<style>__CSS__</style></head>
<body>
<div id="side">
  <h1>__TITLE__</h1>
  <div class="sub">__SUBTITLE__</div>
  <div class="sub">plan <code id="plan-id">__PLANID__</code></div>
  __NOPLAN__
  <div class="row"><button id="play">Play</button>
    <label>speed <select id="speed"><option value="0.25">¼×</option><option value="0.5">½×</option>
    <option value="1" selected>1×</option><option value="2">2×</option><option value="4">4×</option>
    <option value="8">8×</option></select></label></div>
  <div class="row">time <input id="time" type="range" min="0" step="0.01" value="0">
    <span id="clock"></span></div>
  <div class="row">step <input id="step" type="range" min="0" step="1" value="0"></div>
  <ol id="steps"></ol>
  <div id="legend">
    <div><span class="ln" style="background:#0d40ff"></span>finishing path of the part</div>
    <div><span class="ln" style="background:#e61414"></span>tool path of the placing arm</div>
    <div><span class="ln" style="background:#fae69e;height:10px"></span>staging area</div>
  </div>
  <div class="sub" style="margin-top:10px">Drag to orbit, shift- or right-drag to pan,
    wheel to zoom. Metres, z up.</div>
</div>
<div id="main"><canvas id="view"></canvas><div id="labels"></div><div id="msg"></div>
  <div id="nogl">This replay needs WebGL, which this browser has turned off.</div></div>
<script type="application/json" id="furniplan-data">__DATA__</script>
<script>__JS__</script>
</body></html>
"""
