/* cedo's 3-D replay of a design, for the self-contained report (moo/replay3d.py writes the
   payload). Plain WebGL 1, no library, nothing loaded: the scene's meshes and each person's
   shapes are uploaded once, and a frame only sets the shapes' poses. Flat shading (a normal per
   triangle) with one light; the floor grid, the targets, the effectors' traces and the lines of
   sight. Drag to orbit, shift-drag or right-drag to pan, wheel to zoom, double-click to reset. */
(function () {
  "use strict";
  var TYPES = { uint8: Uint8Array, uint16: Uint16Array, int16: Int16Array, uint32: Uint32Array,
                float32: Float32Array };
  var U16 = 65535, I16 = 32767;

  function decoder(data) {
    var cache = {};
    return function (ref) {
      if (!cache[ref.blob]) {
        var bin = atob(data.blobs[ref.blob]), bytes = new Uint8Array(bin.length);
        for (var i = 0; i < bin.length; i++) { bytes[i] = bin.charCodeAt(i); }
        cache[ref.blob] = bytes.buffer;
      }
      return new TYPES[ref.dtype](cache[ref.blob]);
    };
  }

  function unquantise(q, box) {
    var out = new Float32Array(q.length);
    for (var i = 0; i < q.length; i++) {
      var a = i % 3;
      out[i] = box[0][a] + q[i] / U16 * Math.max(box[1][a] - box[0][a], 1e-9);
    }
    return out;
  }

  function rgb(hex) {
    var h = /^#[0-9a-fA-F]{6}$/.test(String(hex)) ? hex.slice(1) : "808080";
    return [parseInt(h.slice(0, 2), 16) / 255, parseInt(h.slice(2, 4), 16) / 255, parseInt(h.slice(4, 6), 16) / 255];
  }

  // ------------------------------------------------------------------ 4x4 matrices, column-major
  function multiply(a, b) {
    var o = new Float32Array(16);
    for (var c = 0; c < 4; c++) {
      for (var r = 0; r < 4; r++) {
        var s = 0;
        for (var k = 0; k < 4; k++) { s += a[k * 4 + r] * b[c * 4 + k]; }
        o[c * 4 + r] = s;
      }
    }
    return o;
  }
  function perspective(fovy, aspect, near, far) {
    var f = 1 / Math.tan(fovy / 2), o = new Float32Array(16);
    o[0] = f / aspect; o[5] = f; o[10] = (far + near) / (near - far); o[11] = -1;
    o[14] = 2 * far * near / (near - far);
    return o;
  }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function normalise(a) { var n = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / n, a[1] / n, a[2] / n]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function lookAt(eye, at, up) {
    var z = normalise(sub(eye, at)), x = normalise(cross(up, z)), y = cross(z, x);
    return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0,
                             -dot(x, eye), -dot(y, eye), -dot(z, eye), 1]);
  }
  function pose(p, q) {         // position (3) and unit quaternion (w, x, y, z)
    var w = q[0], x = q[1], y = q[2], z = q[3];
    return new Float32Array([
      1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y), 0,
      2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x), 0,
      2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y), 0,
      p[0], p[1], p[2], 1]);
  }
  var IDENTITY = new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);

  // ------------------------------------------------------------------ WebGL
  var VERTEX = "attribute vec3 p; attribute vec3 n; uniform mat4 proj, view, model; varying vec3 vn;" +
    "void main() { vn = mat3(model) * n; gl_Position = proj * view * model * vec4(p, 1.0); }";
  var FRAGMENT = "precision mediump float; varying vec3 vn; uniform vec3 colour; uniform float alpha, lit;" +
    "uniform vec3 light;" +
    "void main() { float d = abs(dot(normalize(vn), light));" +
    "  vec3 c = mix(colour, colour * (0.38 + 0.62 * d), lit); gl_FragColor = vec4(c, alpha); }";

  function program(gl) {
    function shader(type, text) {
      var s = gl.createShader(type);
      gl.shaderSource(s, text); gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) { throw new Error(gl.getShaderInfoLog(s)); }
      return s;
    }
    var pr = gl.createProgram();
    gl.attachShader(pr, shader(gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(pr, shader(gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(pr);
    if (!gl.getProgramParameter(pr, gl.LINK_STATUS)) { throw new Error(gl.getProgramInfoLog(pr)); }
    var u = {};
    ["proj", "view", "model", "colour", "alpha", "lit", "light"].forEach(function (k) { u[k] = gl.getUniformLocation(pr, k); });
    return { id: pr, p: gl.getAttribLocation(pr, "p"), n: gl.getAttribLocation(pr, "n"), u: u };
  }

  // A geometry as un-indexed triangles with one normal per triangle (flat shading).
  function triangles(gl, geometry, get) {
    var v = unquantise(get(geometry.vertices), geometry.box), f = get(geometry.faces);
    var pos = new Float32Array(f.length * 3), nor = new Float32Array(f.length * 3);
    for (var t = 0; t < f.length; t += 3) {
      var a = [v[f[t] * 3], v[f[t] * 3 + 1], v[f[t] * 3 + 2]];
      var b = [v[f[t + 1] * 3], v[f[t + 1] * 3 + 1], v[f[t + 1] * 3 + 2]];
      var c = [v[f[t + 2] * 3], v[f[t + 2] * 3 + 1], v[f[t + 2] * 3 + 2]];
      var n = normalise(cross(sub(b, a), sub(c, a)));
      [a, b, c].forEach(function (p, k) {
        for (var i = 0; i < 3; i++) { pos[(t + k) * 3 + i] = p[i]; nor[(t + k) * 3 + i] = n[i]; }
      });
    }
    return { pos: buffer(gl, pos), nor: buffer(gl, nor), count: f.length };
  }
  function buffer(gl, data) {
    var b = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, b);
    gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
    return b;
  }

  // ------------------------------------------------------------------ one replay
  function Replay(root) {
    var data = JSON.parse(root.querySelector(".cedo-replay-data").textContent);
    var get = decoder(data);
    var canvas = root.querySelector(".cedo-replay-canvas");
    var slider = root.querySelector(".cedo-replay-frame"), play = root.querySelector(".cedo-replay-play");
    var personBox = root.querySelector(".cedo-replay-person"), taskBox = root.querySelector(".cedo-replay-task");
    var status = root.querySelector(".cedo-replay-status");
    var gl = canvas.getContext("webgl", { antialias: true, preserveDrawingBuffer: true }) ||
             canvas.getContext("experimental-webgl", { preserveDrawingBuffer: true });
    if (!gl) {
      status.textContent = "This browser cannot draw WebGL: the 3-D replay is not shown.";
      canvas.dataset.webgl = "0";
      return;
    }
    canvas.dataset.webgl = "1";
    var prog = program(gl);
    var box = data.box;
    var centre = [0, 1, 2].map(function (a) { return (box[0][a] + box[1][a]) / 2; });
    var size = Math.max(Math.hypot(box[1][0] - box[0][0], box[1][1] - box[0][1], box[1][2] - box[0][2]), 0.5);
    var geometries = data.geometries.map(function (g) { return triangles(gl, g, get); });
    var cases = data.cases.map(function (c) {
      var pos = unquantise(get(c.positions), box), rot = get(c.rotations);
      var S = c.shapes.length, n = c.positions.shape[0];
      var frames = [];
      for (var k = 0; k < n; k++) {
        var mats = [];
        for (var s = 0; s < S; s++) {
          var i = k * S + s;
          mats.push(pose([pos[i * 3], pos[i * 3 + 1], pos[i * 3 + 2]],
                         [rot[i * 4] / I16, rot[i * 4 + 1] / I16, rot[i * 4 + 2] / I16, rot[i * 4 + 3] / I16]));
        }
        frames.push(mats);
      }
      return { info: c, frames: frames, steps: get(c.steps), trace: buffer(gl, unquantise(get(c.trace), box)),
               traceCount: c.trace.shape[0], eyes: c.eyes ? unquantise(get(c.eyes), box) : null };
    });
    var grid = gridLines(box, data.floor);
    var gridBuffer = buffer(gl, grid), lineBuffer = gl.createBuffer();
    var camera = {};
    function reset() {
      camera.az = -Math.PI / 3; camera.el = 0.45; camera.dist = 1.15 * size; camera.at = centre.slice();
    }
    reset();
    var frame = 0, timer = null;

    function shown(c) {
      return (personBox.value === "" || +personBox.value === c.info.person) &&
             (!taskBox || taskBox.value === "" || data.tasks[+taskBox.value] === c.info.task);
    }
    function lines(points, colour) {            // points: Float32Array of segment ends
      gl.bindBuffer(gl.ARRAY_BUFFER, lineBuffer);
      gl.bufferData(gl.ARRAY_BUFFER, points, gl.DYNAMIC_DRAW);
      drawArrays(gl.LINES, points.length / 3, IDENTITY, colour, 1, 0);
    }
    function drawArrays(mode, count, model, colour, alpha, lit) {
      gl.vertexAttribPointer(prog.p, 3, gl.FLOAT, false, 0, 0);
      gl.disableVertexAttribArray(prog.n);
      gl.vertexAttrib3f(prog.n, 0, 0, 1);
      gl.uniformMatrix4fv(prog.u.model, false, model);
      gl.uniform3fv(prog.u.colour, colour);
      gl.uniform1f(prog.u.alpha, alpha);
      gl.uniform1f(prog.u.lit, lit);
      gl.drawArrays(mode, 0, count);
    }
    function mesh(g, model, colour, alpha) {
      gl.bindBuffer(gl.ARRAY_BUFFER, g.pos);
      gl.vertexAttribPointer(prog.p, 3, gl.FLOAT, false, 0, 0);
      gl.bindBuffer(gl.ARRAY_BUFFER, g.nor);
      gl.enableVertexAttribArray(prog.n);
      gl.vertexAttribPointer(prog.n, 3, gl.FLOAT, false, 0, 0);
      gl.uniformMatrix4fv(prog.u.model, false, model);
      gl.uniform3fv(prog.u.colour, colour);
      gl.uniform1f(prog.u.alpha, alpha);
      gl.uniform1f(prog.u.lit, 1);
      gl.drawArrays(gl.TRIANGLES, 0, g.count);
    }

    function draw() {
      var ratio = window.devicePixelRatio || 1;
      var w = Math.max(1, Math.round(canvas.clientWidth * ratio)), h = Math.max(1, Math.round(canvas.clientHeight * ratio));
      if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
      gl.viewport(0, 0, w, h);
      gl.clearColor(0.97, 0.98, 0.99, 1);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      gl.enable(gl.DEPTH_TEST);
      gl.useProgram(prog.id);
      gl.enableVertexAttribArray(prog.p);
      var ce = Math.cos(camera.el), eye = [camera.at[0] + camera.dist * ce * Math.cos(camera.az),
        camera.at[1] + camera.dist * ce * Math.sin(camera.az), camera.at[2] + camera.dist * Math.sin(camera.el)];
      gl.uniformMatrix4fv(prog.u.proj, false, perspective(0.8, w / h, size / 200, size * 20));
      gl.uniformMatrix4fv(prog.u.view, false, lookAt(eye, camera.at, [0, 0, 1]));
      gl.uniform3fv(prog.u.light, normalise([0.35 + 0.4 * (eye[0] - camera.at[0]) / camera.dist,
        -0.5 + 0.4 * (eye[1] - camera.at[1]) / camera.dist, 0.8]));
      gl.disable(gl.BLEND);
      gl.depthMask(true);
      gl.bindBuffer(gl.ARRAY_BUFFER, gridBuffer);
      drawArrays(gl.LINES, grid.length / 3, IDENTITY, [0.78, 0.8, 0.84], 1, 0);
      var markerGeometry = geometries[data.marker], text = [];
      data.markers.forEach(function (m) {
        mesh(markerGeometry, pose(m.position, [1, 0, 0, 0]), rgb(m.colour), 1);
      });
      cases.forEach(function (c) {
        if (!shown(c)) { return; }
        var k = Math.min(frame, c.frames.length - 1);
        c.info.shapes.forEach(function (s, i) { mesh(geometries[s.geometry], c.frames[k][i], rgb(s.colour), 1); });
        gl.bindBuffer(gl.ARRAY_BUFFER, c.trace);
        if (c.traceCount > 1) { drawArrays(gl.LINE_STRIP, k + 1, IDENTITY, rgb(data.trace_colour), 1, 0); }
        if (c.eyes && c.info.gaze) {
          var e = c.eyes.subarray(k * 3, k * 3 + 3);
          lines(new Float32Array([e[0], e[1], e[2]].concat(c.info.gaze)), rgb(data.gaze_colour));
        }
        text.push(c.info.text + (k < c.frames.length - 1 ? " (step " + c.steps[k] + ")" : ""));
      });
      gl.enable(gl.BLEND);                          // the scene see-through, so that people behind it show
      gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
      gl.depthMask(false);
      data.scene.forEach(function (s) { mesh(geometries[s.geometry], IDENTITY, rgb(s.colour), 0.7); });
      gl.depthMask(true);
      status.textContent = "frame " + (frame + 1) + " of " + data.n_frames + " \u00b7 " +
        (text.length ? text.join("; ") : "nobody chosen");
      canvas.dataset.frame = String(frame);
      canvas.dataset.drawn = String((+canvas.dataset.drawn || 0) + 1);
    }

    function setFrame(k) {
      frame = Math.max(0, Math.min(data.n_frames - 1, k | 0));
      slider.value = String(frame);
      draw();
    }
    function toggle() {
      if (timer) { clearInterval(timer); timer = null; play.textContent = "Play"; return; }
      if (frame >= data.n_frames - 1) { setFrame(0); }
      play.textContent = "Pause";
      timer = setInterval(function () { setFrame(frame >= data.n_frames - 1 ? 0 : frame + 1); },
                          Math.max(30, 1000 * data.stride / data.fps));
    }
    slider.addEventListener("input", function () { setFrame(+slider.value); });
    play.addEventListener("click", toggle);
    personBox.addEventListener("change", draw);
    if (taskBox) { taskBox.addEventListener("change", draw); }

    var drag = null;
    canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
    canvas.addEventListener("pointerdown", function (e) {
      drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener("pointerup", function () { drag = null; });
    canvas.addEventListener("pointermove", function (e) {
      if (!drag) { return; }
      var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag.x = e.clientX; drag.y = e.clientY;
      if (drag.pan) {
        var s = camera.dist / canvas.clientHeight, ce = Math.cos(camera.el), se = Math.sin(camera.el);
        var right = [-Math.sin(camera.az), Math.cos(camera.az), 0];
        var up = [-se * Math.cos(camera.az), -se * Math.sin(camera.az), ce];
        for (var a = 0; a < 3; a++) { camera.at[a] += s * (-dx * right[a] + dy * up[a]); }
      } else {
        camera.az -= dx * 0.008;
        camera.el = Math.max(-1.5, Math.min(1.5, camera.el + dy * 0.008));
      }
      draw();
    });
    canvas.addEventListener("wheel", function (e) {
      e.preventDefault();
      camera.dist = Math.max(size / 50, Math.min(size * 10, camera.dist * Math.exp(e.deltaY * 0.001)));
      draw();
    }, { passive: false });
    canvas.addEventListener("dblclick", function () { reset(); draw(); });
    window.addEventListener("resize", draw);
    legend(root.querySelector(".cedo-replay-legend"), data);
    setFrame(0);
  }

  function gridLines(box, floor) {
    var step = 0.1, out = [];
    var x0 = Math.floor(box[0][0] / step) * step, x1 = Math.ceil(box[1][0] / step) * step;
    var y0 = Math.floor(box[0][1] / step) * step, y1 = Math.ceil(box[1][1] / step) * step;
    for (var x = x0; x <= x1 + 1e-9; x += step) { out.push(x, y0, floor, x, y1, floor); }
    for (var y = y0; y <= y1 + 1e-9; y += step) { out.push(x0, y, floor, x1, y, floor); }
    return new Float32Array(out);
  }

  function legend(el, data) {
    var items = data.legend.slice();
    el.textContent = "";
    items.forEach(function (it) {
      var span = document.createElement("span"), dot = document.createElement("i");
      dot.style.cssText = "display:inline-block;width:10px;height:10px;border-radius:2px;margin:0 4px 0 10px;";
      if (/^#[0-9a-fA-F]{6}$/.test(String(it[0]))) { dot.style.backgroundColor = it[0]; }   // a colour, never CSS
      
      span.appendChild(dot);
      span.appendChild(document.createTextNode(it[1]));
      el.appendChild(span);
    });
  }

  function start() {
    Array.prototype.forEach.call(document.querySelectorAll(".cedo-replay"), function (root) {
      if (!root.dataset.started) { root.dataset.started = "1"; Replay(root); }
    });
  }
  if (document.readyState === "loading") { document.addEventListener("DOMContentLoaded", start); } else { start(); }
})();
