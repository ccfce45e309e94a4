// imucal live, the browser view: draws the snapshot the page came with, then each one the
// session publishes on /events (server-sent events). Hand-written, no framework, nothing loaded from elsewhere.
"use strict";
(function () {
  const token = new URLSearchParams(location.search).get("token") || "";
  const query = "?token=" + encodeURIComponent(token);
  const SVG = "http://www.w3.org/2000/svg";
  const UNITS = { uT: "\u00b5T", g: "g", "deg/s": "\u00b0/s" };
  // MotionCal's Send Cal limits (its quality.c), percent.
  const MOTIONCAL = [
    ["gaps", "gaps_percent", 15, "of 100 equal-area regions, an empty one counting 1, one with a single sample 0.2"],
    ["variance", "variance_percent", 4.5, "std of |B| / mean |B|"],
    ["wobble", "wobble_percent", 4, "centroid offset / radius"],
    ["fit error", "fit_error_percent", 5, "MotionCal's fit error"],
  ];
  let regions = null;
  let snap = null;
  const view = { yaw: -0.6, pitch: 0.45 };

  const $ = (id) => document.getElementById(id);
  const el = (tag, attrs, text) => {
    const e = tag.startsWith("svg:")
      ? document.createElementNS(SVG, tag.slice(4))
      : document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    return e;
  };
  const num = (v, digits) =>
    typeof v === "number" && isFinite(v) ? v.toFixed(digits) : "n/a";
  const unitOf = (s) => UNITS[s.unit] || s.unit || "";

  // ---- the coverage map: Lambert's cylindrical equal-area projection, longitude across
  // (0..360 deg), z of the direction up (+1 at the top), every region a rectangle of the
  // same area (the regions come from the library: /regions.json).
  const Y = (z) => (1 - z) * 100;
  function buildCoverage() {
    const svg = $("coverage");
    svg.textContent = "";
    regions.forEach((r, k) => {
      const rect = el("svg:rect", {
        x: r.lon_deg[0], y: Y(r.z[1]),
        width: r.lon_deg[1] - r.lon_deg[0], height: Y(r.z[0]) - Y(r.z[1]),
        class: "region waiting", "data-region": k, id: "region-" + k,
      });
      rect.appendChild(el("svg:title", {}, "region " + k));
      svg.appendChild(rect);
    });
    for (const lon of [0, 90, 180, 270, 360]) {
      svg.appendChild(el("svg:text", { x: lon, y: 214, class: "tick", "text-anchor": "middle" }, lon + "\u00b0"));
    }
    for (const z of [1, 0, -1]) {
      svg.appendChild(el("svg:text", { x: -6, y: Y(z) + 4, class: "tick", "text-anchor": "end" },
        (z > 0 ? "+" : z < 0 ? "\u2212" : "") + Math.abs(z)));
    }
    svg.appendChild(el("svg:text", { x: 180, y: 224, class: "axis", "text-anchor": "middle" },
      "longitude of the direction, atan2(y, x) (deg)"));
    svg.appendChild(el("svg:text", { x: -30, y: 100, class: "axis", "text-anchor": "middle",
      transform: "rotate(-90 -30 100)" }, "z of the direction (unit vector)"));
  }

  function drawCoverage(s) {
    if (!regions || !Array.isArray(s.regions)) return;
    let empty = 0;
    regions.forEach((r, k) => {
      const rect = $("region-" + k);
      const n = s.regions[k] || 0;
      if (n === 0) empty++;
      rect.setAttribute("class", n === 0 ? "region empty" : n === 1 ? "region filled sparse" : "region filled");
      rect.setAttribute("data-samples", n);
      rect.firstChild.textContent = "region " + k + ": " + n + " samples; z " + r.z[0].toFixed(2) +
        " to " + r.z[1].toFixed(2) + ", longitude " + r.lon_deg[0].toFixed(1) + " to " +
        r.lon_deg[1].toFixed(1) + " deg";
    });
    $("coverage-title").textContent = empty + " of " + regions.length + " regions empty (" +
      num(s.gaps_percent, 1) + " % gaps)";
  }

  // ---- the 3-D view: raw samples (left) and calibrated ones (right), each scaled to its
  // own extent about the origin, turned together by dragging.
  function project(p) {
    const [x, y, z] = p;
    const cy = Math.cos(view.yaw), sy = Math.sin(view.yaw);
    const cp = Math.cos(view.pitch), sp = Math.sin(view.pitch);
    const x1 = cy * x - sy * y, y1 = sy * x + cy * y;
    return [x1, -(cp * z - sp * y1), cp * y1 + sp * z];
  }

  function drawCloud(ctx, points, cx, cy, size, color, label, unit) {
    let r = 0, mean = 0;
    for (const p of points) { const n = Math.hypot(p[0], p[1], p[2]); r = Math.max(r, n); mean += n; }
    mean = points.length ? mean / points.length : 0;
    const scale = r > 0 ? (0.42 * size) / r : 1;
    ctx.save();
    ctx.font = "13px sans-serif";
    ctx.fillStyle = "#333";
    ctx.fillText(label, cx - size / 2 + 8, 18);
    ctx.strokeStyle = "#bbb";
    for (const [axis, name] of [[[1, 0, 0], "x"], [[0, 1, 0], "y"], [[0, 0, 1], "z"]]) {
      const a = project(axis.map((c) => c * (r || 1)));
      ctx.beginPath();
      ctx.moveTo(cx, cy);
      ctx.lineTo(cx + a[0] * scale, cy + a[1] * scale);
      ctx.stroke();
      ctx.fillText(name, cx + a[0] * scale * 1.06, cy + a[1] * scale * 1.06);
    }
    if (points.length === 0) {
      ctx.fillText("no points yet", cx - 40, cy + 40);
    } else {
      ctx.beginPath();
      ctx.arc(cx, cy, mean * scale, 0, 2 * Math.PI);
      ctx.setLineDash([4, 4]);
      ctx.stroke();
      ctx.setLineDash([]);
      const proj = points.map(project).sort((a, b) => a[2] - b[2]);
      ctx.fillStyle = color;
      for (const q of proj) {
        ctx.globalAlpha = 0.35 + 0.5 * (0.5 + 0.5 * Math.max(-1, Math.min(1, q[2] / (r || 1))));
        ctx.fillRect(cx + q[0] * scale - 1.5, cy + q[1] * scale - 1.5, 3, 3);
      }
    }
    ctx.restore();
    return r > 0 ? "(axes to " + num(r, r < 10 ? 3 : 1) + " " + unit + ", dashed: mean |v| " + num(mean, mean < 10 ? 3 : 1) + " " + unit + ")" : "";
  }

  function drawView() {
    const canvas = $("view3d");
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    const v = (snap && snap.view) || { raw: [], calibrated: [] };
    const h = canvas.height, w = canvas.width / 2;
    $("raw-scale").textContent = drawCloud(ctx, v.raw || [], w / 2, h / 2 + 8, Math.min(w, h),
      "#d9822b", "raw (input units)", "input units");
    const unit = snap ? unitOf(snap) : "";
    $("cal-scale").textContent = drawCloud(ctx, v.calibrated || [], w + w / 2, h / 2 + 8, Math.min(w, h),
      "#2b6cd9", "calibrated (" + unit + ")", unit);
    ctx.strokeStyle = "#ddd";
    ctx.beginPath();
    ctx.moveTo(w, 8);
    ctx.lineTo(w, h - 8);
    ctx.stroke();
  }

  let drag = null, pending = false;
  const canvas = $("view3d");
  canvas.addEventListener("pointerdown", (e) => {
    drag = { x: e.clientX, y: e.clientY };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    view.yaw += (e.clientX - drag.x) * 0.01;
    view.pitch = Math.max(-1.5, Math.min(1.5, view.pitch + (e.clientY - drag.y) * 0.01));
    drag = { x: e.clientX, y: e.clientY };
    if (!pending) {
      pending = true;
      requestAnimationFrame(() => { pending = false; drawView(); });
    }
  });
  const endDrag = () => { drag = null; };
  canvas.addEventListener("pointerup", endDrag);
  canvas.addEventListener("pointercancel", endDrag);

  // ---- the numbers, each with its unit.
  function rows(id, list) {
    const body = $(id).tBodies[0];
    body.textContent = "";
    for (const [name, value, cls, note] of list) {
      const tr = el("tr", cls ? { class: cls } : {});
      tr.appendChild(el("th", {}, name));
      tr.appendChild(el("td", {}, value));
      tr.appendChild(el("td", { class: "note" }, note || ""));
      body.appendChild(tr);
    }
  }
  const met = (m) => (m === true ? "met" : m === false ? "not-met" : "");
  const metWord = (m) => (m === true ? "met" : m === false ? "not met" : "");
  function criterionUnit(name) {
    if (/percent|gaps|variance|wobble|error|residual/.test(name)) return " %";
    if (/_s$|time/.test(name)) return " s";
    if (/samples|poses/.test(name)) return " " + name.replace(/_/g, " ");
    return "";
  }
  const vec = (v, d) => (Array.isArray(v) ? "[" + v.map((c) => num(c, d)).join(", ") + "]" : "n/a");

  function drawNumbers(s) {
    const unit = unitOf(s);
    const empty = Array.isArray(s.regions) ? s.regions.filter((n) => !n).length : null;
    rows("numbers", [
      ["time", num(s.t_s, 1) + " s", "", "since the session started"],
      ["mode", (s.mode || "n/a") + ", " + (s.sensor || "n/a") + " in " + unit, "", ""],
      ["samples", (s.samples ?? "n/a") + " samples", "", ""],
      ["gaps", num(s.gaps_percent, 1) + " %", "", (empty ?? "n/a") + " of 100 equal-area regions empty"],
      ["missing side", s.missing || "none", s.missing ? "not-met" : "met", "the side that still lacks samples"],
      ["saturated", (s.saturated ?? "n/a") + " samples", s.saturated ? "not-met" : "", "an axis at the end of its range"],
      ["bad lines", (s.bad_lines ?? "n/a") + " lines", s.bad_lines ? "not-met" : "", "lines that could not be read"],
    ]);
    const mc = s.motioncal || {};
    const mcRows = MOTIONCAL.map(([name, key, limit, note]) => {
      const v = mc[key];
      const ok = typeof v === "number" ? v < limit : null;
      return [name, num(v, 1) + " % (limit < " + limit + " %)", met(ok), metWord(ok) + "; " + note];
    });
    mcRows.push(["Send Cal", mc.send_cal ? "enabled" : "not enabled", met(!!mc.send_cal), "all four below their limits"]);
    rows("motioncal", mcRows);
    rows("criteria", (s.criteria || []).map((c) => {
      const u = criterionUnit(c.name || "");
      const value = c.value === null || c.value === undefined ? "n/a" : num(c.value, 2) + u;
      return [c.name, value + " (limit " + num(c.limit, 2) + u + ")", met(c.met), metWord(c.met)];
    }));
    const f = s.fit;
    rows("fit", f ? [
      ["residual", num(f.residual_percent, 2) + " % of the field", "", "RMS of |calibrated| \u2212 field"],
      ["largest relative standard error", num(100 * f.max_relative_std, 2) + " %", "", "of the fit's parameters"],
      ["determinacy", f.determinacy || "n/a", "", ""],
      ["offset", vec(f.offset, 2) + " input units", "", "subtracted from the raw values"],
      ["matrix", Array.isArray(f.matrix) ? f.matrix.map((r) => vec(r, 4)).join(" ") : "n/a", "",
        unit + " per input unit"],
    ] : [["fit", "none yet", "", "refitted as samples arrive"]]);
    const poses = $("poses");
    poses.textContent = "";
    if (Array.isArray(s.poses)) {
      poses.appendChild(el("h2", {}, "Poses"));
      const ul = el("ul", { class: "poses" });
      for (const p of s.poses) {
        ul.appendChild(el("li", { class: p.captured ? "met" : "not-met" },
          p.name + ": " + (p.captured ? "captured, " : "not yet, ") + p.samples + " samples"));
      }
      poses.appendChild(ul);
    }
  }

  function render() {
    const s = snap;
    const state = $("state");
    state.textContent = s.state || "n/a";
    state.setAttribute("class", "state " + (s.state || ""));
    $("session").textContent = num(s.t_s, 1) + " s, " + (s.samples ?? 0) + " samples";
    $("advice").textContent = s.advice || "";
    drawCoverage(s);
    drawNumbers(s);
    drawView();
    $("stop").disabled = ["stopped", "timeout", "samples"].includes(s.state);
  }

  function link(text) { $("link").textContent = text; }
  function post(what) {
    fetch(what + query, { method: "POST" })
      .then((r) => link(r.ok ? what + " sent" : what + " refused (" + r.status + ")"))
      .catch(() => link(what + " not sent: the session is gone"));
  }
  $("stop").addEventListener("click", () => post("stop"));
  $("save").addEventListener("click", () => post("save"));

  // The regions and the newest snapshot come inside the page, so that it shows the session
  // at once; the event stream brings each new snapshot.
  const initial = JSON.parse($("initial").textContent);
  regions = initial.regions;
  buildCoverage();
  snap = initial.snapshot;
  if (snap) render(); else drawView();
  const events = new EventSource("events" + query);
  events.onopen = () => link("live");
  events.onerror = () => link("reconnecting");
  events.onmessage = (e) => { snap = JSON.parse(e.data); render(); };
})();
