// twor-sym view: an arm in 3-D on a 2-D canvas, with no library and no network. The page's data (the arm's joint
// placements, joint types and ranges, its tool, gravity and the motions to play) is the JSON in #arm-data, written
// by twor_sym/view.py. Forward kinematics: T_i = T_{i-1} P_i J_i(q_i), J_i a turn about z (revolute) or a shift
// along z (prismatic), the tool T_n P_tool: the same chain as the URDF that twor-sym exports.
"use strict";

(function () {
  const errors = [];
  const report = document.getElementById("errors");
  window.addEventListener("error", function (event) {
    errors.push(String(event.message));
    report.textContent = errors.join("\n");
  });

  const data = JSON.parse(document.getElementById("arm-data").textContent);
  const n = data.placements.length;
  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");

  function mul(a, b) {
    const c = new Array(16).fill(0);
    for (let i = 0; i < 4; ++i)
      for (let j = 0; j < 4; ++j) {
        let s = 0;
        for (let k = 0; k < 4; ++k) s += a[4 * i + k] * b[4 * k + j];
        c[4 * i + j] = s;
      }
    return c;
  }
  function joint(type, value) {
    const c = Math.cos(value), s = Math.sin(value);
    if (type === "prismatic") return [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, value, 0, 0, 0, 1];
    return [c, -s, 0, 0, s, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  }
  // The frames of the chain at q: [base, joint 1 before its motion, link 1, ..., link n, tool].
  function chain(q) {
    let t = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
    const joints = [], links = [];
    for (let i = 0; i < n; ++i) {
      const at = mul(t, data.placements[i]);
      joints.push(at);
      t = mul(at, joint(data.joint_types[i], q[i]));
      links.push(t);
    }
    return { joints: joints, links: links, tool: mul(t, data.tool) };
  }
  const origin = (m) => [m[3], m[7], m[11]];
  const axis = (m, k) => [m[k], m[4 + k], m[8 + k]];

  // The camera orbits the base; "up" is against gravity (the 2-R's plane is x-y, gravity along -y).
  const g = data.gravity;
  const gn = Math.hypot(g[0], g[1], g[2]) || 1;
  const up = [-g[0] / gn, -g[1] / gn, -g[2] / gn];
  const helper = Math.abs(up[2]) < 0.9 ? [0, 0, 1] : [1, 0, 0];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const unit = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };
  const east = unit(cross(helper, up)), north = cross(up, east);
  const camera = { azimuth: data.planar ? Math.PI : 0.7, elevation: data.planar ? 0.05 : 0.45, zoom: 1 };
  let reach = 0;
  for (const p of data.placements) reach += Math.hypot(p[3], p[7], p[11]);
  reach += Math.hypot(data.tool[3], data.tool[7], data.tool[11]) + data.prismatic_reach;
  reach = Math.max(reach, 1e-3);

  function project(p) {
    const ca = Math.cos(camera.azimuth), sa = Math.sin(camera.azimuth);
    const ce = Math.cos(camera.elevation), se = Math.sin(camera.elevation);
    const e = dot(p, east), nn = dot(p, north), u = dot(p, up);
    const x = ca * e + sa * nn, y = -sa * e + ca * nn;  // turned by the azimuth
    const depth = ce * y + se * u, height = -se * y + ce * u;
    const distance = 3 * reach / camera.zoom;
    // A planar arm turns about its base (it reaches below it too); a spatial one stands on it.
    const span = data.planar ? 2 * reach : 1.2 * reach;
    const scale = (Math.min(canvas.width, canvas.height) * 0.9) / span * distance / (distance - depth);
    return [canvas.width / 2 + scale * x, canvas.height * (data.planar ? 0.5 : 0.85) - scale * height, depth];
  }
  function line(a, b, colour, width) {
    const p = project(a), r = project(b);
    ctx.strokeStyle = colour;
    ctx.lineWidth = width;
    ctx.beginPath();
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(r[0], r[1]);
    ctx.stroke();
  }
  function dot2(p, colour, radius) {
    const s = project(p);
    ctx.fillStyle = colour;
    ctx.beginPath();
    ctx.arc(s[0], s[1], radius, 0, 2 * Math.PI);
    ctx.fill();
  }

  const state = { q: data.q0.slice(), playing: null, start: 0 };
  let frames = 0;
  function draw() {
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    // the floor: a grid through the base, normal to "up"
    const step = reach / 4;
    for (let k = -4; k <= 4; ++k) {
      const a = [0, 1, 2].map((j) => k * step * east[j] - 4 * step * north[j]);
      const b = [0, 1, 2].map((j) => k * step * east[j] + 4 * step * north[j]);
      const c = [0, 1, 2].map((j) => -4 * step * east[j] + k * step * north[j]);
      const d = [0, 1, 2].map((j) => 4 * step * east[j] + k * step * north[j]);
      line(a, b, "#e3e3e3", 1);
      line(c, d, "#e3e3e3", 1);
    }
    const f = chain(state.q);
    let previous = [0, 0, 0];
    for (let i = 0; i < n; ++i) {
      const at = origin(f.joints[i]);
      line(previous, at, "#1f5fbf", 7);
      dot2(at, data.joint_types[i] === "prismatic" ? "#d9822b" : "#333333", 6);
      const reachOfLink = origin(f.links[i]);
      if (data.joint_types[i] === "prismatic") line(at, reachOfLink, "#d9822b", 9);
      previous = reachOfLink;
    }
    line(previous, origin(f.tool), "#1f5fbf", 7);
    dot2(origin(f.tool), "#c23b22", 5);
    const size = reach / 10;
    for (const m of [...f.links, f.tool]) {
      const o = origin(m);
      ["#d62728", "#2ca02c", "#1f77b4"].forEach((colour, k) => {
        const a = axis(m, k);
        line(o, [o[0] + size * a[0], o[1] + size * a[1], o[2] + size * a[2]], colour, 2);
      });
    }
    const tool = origin(f.tool);
    document.getElementById("tool").textContent = tool.map((v) => v.toFixed(9)).join(" ");
    frames += 1;
    document.body.dataset.frames = String(frames);
  }

  // One slider per joint, in degrees for a revolute joint (what a user types), metres for a prismatic one.
  const sliders = document.getElementById("joints");
  const inputs = [];
  for (let i = 0; i < n; ++i) {
    const row = document.createElement("label");
    const revolute = data.joint_types[i] !== "prismatic";
    const [lo, hi] = data.ranges[i];
    const input = document.createElement("input");
    input.type = "range";
    input.min = lo;
    input.max = hi;
    input.step = (hi - lo) / 1000;
    input.value = state.q[i];
    const value = document.createElement("span");
    const show = () => {
      value.textContent = revolute ? (state.q[i] * 180 / Math.PI).toFixed(1) + "\u00b0" : state.q[i].toFixed(4) + " m";
    };
    input.addEventListener("input", function () {
      state.q[i] = Number(input.value);
      state.playing = null;
      show();
      draw();
    });
    row.append("q" + (i + 1) + " ", input, " ", value);
    sliders.append(row);
    inputs.push([input, show]);
    show();
  }
  function setQ(q) {
    state.q = q.slice();
    inputs.forEach(([input, show], i) => { input.value = q[i]; show(); });
  }

  // The motions: play one in real time, by linear interpolation between its samples.
  const choice = document.getElementById("motion");
  data.motions.forEach((m, k) => {
    const option = document.createElement("option");
    option.value = k;
    option.textContent = m.name;
    choice.append(option);
  });
  document.getElementById("player").hidden = data.motions.length === 0;
  function sample(m, time) {
    const t = m.t;
    if (time <= t[0]) return m.q[0];
    if (time >= t[t.length - 1]) return m.q[t.length - 1];
    let lo = 0, hi = t.length - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (t[mid] <= time) lo = mid; else hi = mid; }
    const w = (time - t[lo]) / (t[hi] - t[lo]);
    return m.q[lo].map((v, j) => v + w * (m.q[hi][j] - v));
  }
  function tick(now) {
    if (state.playing === null) return;
    const m = data.motions[state.playing];
    const time = (now - state.start) / 1000 + m.t[0];
    setQ(sample(m, time));
    document.getElementById("clock").textContent = Math.min(time, m.t[m.t.length - 1]).toFixed(3) + " s";
    draw();
    if (time < m.t[m.t.length - 1]) requestAnimationFrame(tick);
    else state.playing = null;
  }
  function play(k) {
    state.playing = k;
    state.start = performance.now();
    requestAnimationFrame(tick);
  }
  document.getElementById("play").addEventListener("click", () => play(Number(choice.value)));

  // Drag to turn the view, wheel to zoom.
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; });
  window.addEventListener("pointerup", () => { drag = null; });
  window.addEventListener("pointermove", (e) => {
    if (drag === null) return;
    camera.azimuth += (e.clientX - drag[0]) * 0.01;
    camera.elevation = Math.max(-1.5, Math.min(1.5, camera.elevation + (e.clientY - drag[1]) * 0.01));
    drag = [e.clientX, e.clientY];
    draw();
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    camera.zoom = Math.max(0.2, Math.min(5, camera.zoom * Math.exp(-e.deltaY * 0.001)));
    draw();
  }, { passive: false });

  draw();
  // view.html#play=K plays motion K on load; view.html#motion=K&t=T shows motion K at time T s (a link from a
  // report can open the page at a moment of a plan).
  const autoplay = /^#play=(\d+)$/.exec(window.location.hash);
  const moment = /^#motion=(\d+)&t=([0-9.eE+-]+)$/.exec(window.location.hash);
  if (autoplay !== null && Number(autoplay[1]) < data.motions.length) {
    choice.value = autoplay[1];
    play(Number(autoplay[1]));
  } else if (moment !== null && Number(moment[1]) < data.motions.length) {
    choice.value = moment[1];
    setQ(sample(data.motions[Number(moment[1])], Number(moment[2])));
    document.getElementById("clock").textContent = Number(moment[2]).toFixed(3) + " s";
    draw();
  }
})();
