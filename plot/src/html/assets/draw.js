// draw.js: the SVG figure: axes, regions, the path, its crossings, the OASS
// events of a trace and the sample intervals of the real-time variant.
"use strict";

const Draw = (() => {
  const NS = "http://www.w3.org/2000/svg";
  const W = 660;
  const H = 540;
  const M = { left: 70, right: 16, top: 16, bottom: 56 };

  function el(name, attrs, parent) {
    const e = document.createElementNS(NS, name);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (parent) parent.appendChild(e);
    return e;
  }

  function title(node, text) {
    el("title", {}, node).textContent = text;
  }

  // Round ticks: about `count` of them over [lo, hi].
  function ticks(lo, hi, count) {
    const raw = (hi - lo) / count;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((f) => f * mag).find((s) => s >= raw) || raw;
    const out = [];
    for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
    return out;
  }

  function setup(svg, box, words, viewAxes) {
    svg.setAttribute("viewBox", "0 0 " + W + " " + H);
    const pad = [0.03 * (box.hi[0] - box.lo[0]) || 1, 0.03 * (box.hi[1] - box.lo[1]) || 1];
    const lo = [box.lo[0] - pad[0], box.lo[1] - pad[1]];
    const hi = [box.hi[0] + pad[0], box.hi[1] + pad[1]];
    const sx = (W - M.left - M.right) / (hi[0] - lo[0]);
    const sy = (H - M.top - M.bottom) / (hi[1] - lo[1]);
    const toScreen = (t) => [M.left + (t[0] - lo[0]) * sx, H - M.bottom - (t[1] - lo[1]) * sy];
    const fromScreen = (p) => [lo[0] + (p[0] - M.left) / sx, lo[1] + (H - M.bottom - p[1]) / sy];
    const axes = el("g", { class: "axes" }, svg);
    el("rect", { x: M.left, y: M.top, width: W - M.left - M.right, height: H - M.top - M.bottom, class: "frame" }, axes);
    for (const t of ticks(lo[0], hi[0], 7)) {
      const [x] = toScreen([t, lo[1]]);
      el("line", { x1: x, x2: x, y1: H - M.bottom, y2: H - M.bottom + 6 }, axes);
      el("text", { x, y: H - M.bottom + 20, "text-anchor": "middle" }, axes).textContent = Words.num(t);
    }
    for (const t of ticks(lo[1], hi[1], 6)) {
      const [, y] = toScreen([lo[0], t]);
      el("line", { x1: M.left - 6, x2: M.left, y1: y, y2: y }, axes);
      el("text", { x: M.left - 10, y: y + 5, "text-anchor": "end" }, axes).textContent = Words.num(t);
    }
    el("text", { x: (M.left + W - M.right) / 2, y: H - 10, "text-anchor": "middle", class: "axis-label" }, axes).textContent =
      words.thetaName(viewAxes[0]) + "  (parameter " + (viewAxes[0] + 1) + ")";
    const yl = el("text", { x: 18, y: (M.top + H - M.bottom) / 2, "text-anchor": "middle", class: "axis-label" }, axes);
    yl.setAttribute("transform", "rotate(-90 18 " + (M.top + H - M.bottom) / 2 + ")");
    yl.textContent = words.thetaName(viewAxes[1]) + "  (parameter " + (viewAxes[1] + 1) + ")";
    const clipId = "plot-area";
    const defs = el("defs", {}, svg);
    const cp = el("clipPath", { id: clipId }, defs);
    el("rect", { x: M.left, y: M.top, width: W - M.left - M.right, height: H - M.top - M.bottom }, cp);
    const setLayer = el("g", { class: "parameter-set", "clip-path": "url(#" + clipId + ")" }, svg);
    const regionsLayer = el("g", { class: "regions", "clip-path": "url(#" + clipId + ")" }, svg);
    const labelsLayer = el("g", { class: "region-labels", "aria-hidden": "true" }, svg);
    const pathLayer = el("g", { class: "path-layer", "clip-path": "url(#" + clipId + ")" }, svg);
    const markLayer = el("g", { class: "marks", "clip-path": "url(#" + clipId + ")" }, svg);
    return { svg, lo, hi, toScreen, fromScreen, setLayer, regionsLayer, labelsLayer, pathLayer, markLayer, sx, sy };
  }

  const pointsAttr = (ctx, poly) => poly.map((p) => ctx.toScreen(p).map((v) => v.toFixed(2)).join(",")).join(" ");

  // One polygon per region of the section (data-region = id), focusable,
  // with its id as a label where it fits; regions that meet the plane only
  // in an edge or a point get no shape. Each drawn region gets `view`: an
  // interior point and radius in the plane. Returns id -> shape.
  function regions(ctx, sec, colors, words) {
    const set = Geo.polygon(sec.set.A, sec.set.b, ctx.lo, ctx.hi);
    if (set.length > 2) {
      const s = el("polygon", { points: pointsAttr(ctx, set), class: "infeasible" }, ctx.setLayer);
      title(s, "inside the parameter set but outside every region: QP(θ) is infeasible here");
    }
    const boxArea = (ctx.hi[0] - ctx.lo[0]) * (ctx.hi[1] - ctx.lo[1]);
    const shapes = new Map();
    for (const r of sec.regions) {
      const poly = Geo.polygon(r.polytope.A, r.polytope.b, ctx.lo, ctx.hi);
      if (poly.length < 3 || Math.abs(Geo.area2(poly)) <= 1e-12 * boxArea) continue;
      r.view = Geo.inner(poly);
      const shape = el("polygon", {
        points: pointsAttr(ctx, poly),
        fill: colors[r.id] || "#ddd",
        "data-region": r.id,
        tabindex: "0",
        role: "button",
        "aria-label": "region " + r.id + ", active set " + words.set(r.active_set),
      }, ctx.regionsLayer);
      title(shape, "region " + r.id + ": active set " + words.set(r.active_set));
      shapes.set(r.id, shape);
      const [cx, cy] = ctx.toScreen(r.view.center);
      const rpx = r.view.radius * Math.min(ctx.sx, ctx.sy);
      if (rpx >= 7) {
        const size = Math.max(10, Math.min(16, rpx * 0.8));
        el("text", { x: cx, y: cy + size * 0.35, "text-anchor": "middle", "font-size": size.toFixed(1), class: "region-id" }, ctx.labelsLayer).textContent = r.id;
      }
    }
    return shapes;
  }

  function clear(ctx) {
    ctx.pathLayer.replaceChildren();
    ctx.markLayer.replaceChildren();
  }

  // An end point with its label placed beyond the path's end (away, a
  // screen direction pointing out of the path), kept inside the plot.
  function endpoint(ctx, theta, label, cls, away) {
    const [x, y] = ctx.toScreen(theta);
    const g = el("g", { class: "endpoint " + cls }, ctx.markLayer);
    if (cls === "start") el("circle", { cx: x, cy: y, r: 7 }, g);
    else el("rect", { x: x - 7, y: y - 7, width: 14, height: 14 }, g);
    const [ax, ay] = away || [1, -1];
    const width = 8.5 * label.length;
    let anchor = ax >= 0 ? "start" : "end";
    if (anchor === "start" && x + 12 + width > W - M.right) anchor = "end";
    if (anchor === "end" && x - 12 - width < M.left) anchor = "start";
    let ly = y + (ay > 0 ? 22 : -12);
    if (ly < M.top + 14) ly = y + 22;
    if (ly > H - M.bottom - 4) ly = y - 12;
    el("text", { x: anchor === "start" ? x + 12 : x - 12, y: ly, "text-anchor": anchor, class: "endpoint-label" }, g).textContent = label;
    title(g, label + " = " + Words.vec(theta));
  }

  // The path with its sample intervals, crossings and trace events.
  function path(ctx, view, words) {
    clear(ctx);
    const { theta0, theta1, crossings, events, ns, current } = view;
    if (!theta0) return [];
    if (!theta1) {
      endpoint(ctx, theta0, "θ₀ (start)", "start");
      return [];
    }
    const s0 = ctx.toScreen(theta0);
    const s1 = ctx.toScreen(theta1);
    const norm = Math.hypot(s1[0] - s0[0], s1[1] - s0[1]) || 1;
    const dir = [(s1[0] - s0[0]) / norm, (s1[1] - s0[1]) / norm];
    for (let k = 0; k < ns; k++) {
      const a = ctx.toScreen(Geo.along(theta0, theta1, k / ns));
      const b = ctx.toScreen(Geo.along(theta0, theta1, (k + 1) / ns));
      const last = k === ns - 1 && ns > 1;
      const seg = el("line", { x1: a[0], y1: a[1], x2: b[0], y2: b[1], class: "path" + (last ? " last-interval" : k % 2 ? " odd" : "") }, ctx.pathLayer);
      title(seg, ns > 1 ? "sample interval " + (k + 1) + " of " + ns + (last ? " (the last: its changes delay the control)" : "") : "the homotopy path");
    }
    if (ns > 1) {
      const d = ctx.toScreen(theta1).map((v, i) => v - ctx.toScreen(theta0)[i]);
      const len = Math.hypot(d[0], d[1]) || 1;
      const nx = -d[1] / len;
      const ny = d[0] / len;
      for (let k = 1; k < ns; k++) {
        const [x, y] = ctx.toScreen(Geo.along(theta0, theta1, k / ns));
        el("line", { x1: x - 9 * nx, y1: y - 9 * ny, x2: x + 9 * nx, y2: y + 9 * ny, class: "interval-tick" }, ctx.markLayer);
      }
    }
    for (const e of events) {
      const [x, y] = ctx.toScreen(Geo.along(theta0, theta1, e.tau));
      const g = el("rect", { x: x - 8, y: y - 8, width: 16, height: 16, transform: "rotate(45 " + x + " " + y + ")", class: "oass-event" }, ctx.markLayer);
      title(g, "OASS event at τ = " + Words.num(e.tau) + ": " + words.event(e));
    }
    const markers = [];
    crossings.forEach((c, k) => {
      const [x, y] = ctx.toScreen(c.theta);
      const mk = el("circle", { cx: x, cy: y, r: k === current ? 7 : 5, class: "crossing" + (k === current ? " current" : ""), "data-crossing": k, tabindex: "0", role: "button", "aria-label": "crossing " + (k + 1) + " at tau " + Words.num(c.tau) }, ctx.markLayer);
      title(mk, "crossing " + (k + 1) + ", τ = " + Words.num(c.tau) + ": " + words.crossing(c));
      if (k === current) {
        el("text", { x: x + 9, y: y + 18, class: "crossing-label" }, ctx.markLayer).textContent = String(k + 1);
      }
      markers.push(mk);
    });
    endpoint(ctx, theta0, "θ₀ (τ = 0)", "start", [-dir[0], -dir[1]]);
    endpoint(ctx, theta1, "θ₁ (τ = 1)", "end", dir);
    return markers;
  }

  // The pointer's probe point.
  function probe(ctx, theta) {
    let dot = ctx.svg.querySelector(".probe");
    if (!theta) {
      if (dot) dot.remove();
      return;
    }
    if (!dot) dot = el("circle", { r: 3.5, class: "probe" }, ctx.svg);
    const [x, y] = ctx.toScreen(theta);
    dot.setAttribute("cx", x);
    dot.setAttribute("cy", y);
  }

  // The legend: swatches drawn with the same classes as the figure.
  function legend(container) {
    const items = [
      ["region", "a critical region (colours only tell neighbours apart; the number is its id)"],
      ["entered", "dashed outline: the region entered at the current crossing"],
      ["infeasible", "parameter set where QP(θ) has no solution (no region)"],
      ["path", "the straight homotopy θ(τ) = θ₀ + τ (θ₁ − θ₀); sub-paths alternate black and blue"],
      ["crossing", "a facet crossing computed from the partition (step through them)"],
      ["oass-event", "an active-set change recorded in the OASS trace"],
      ["interval-tick", "end of a sample interval (real-time variant); the last interval is drawn thick"],
    ];
    for (const [cls, text] of items) {
      const li = document.createElement("li");
      const s = document.createElementNS(NS, "svg");
      s.setAttribute("viewBox", "0 0 28 18");
      s.setAttribute("aria-hidden", "true");
      if (cls === "region") el("rect", { x: 2, y: 2, width: 24, height: 14, fill: "#aec7e8", class: "swatch-region" }, s);
      if (cls === "entered") el("rect", { x: 2, y: 2, width: 24, height: 14, fill: "#98df8a", "data-legend": "entered", class: "swatch-entered" }, s);
      if (cls === "infeasible") el("rect", { x: 2, y: 2, width: 24, height: 14, class: "infeasible" }, s);
      if (cls === "path") el("line", { x1: 2, y1: 9, x2: 26, y2: 9, class: "path" }, s);
      if (cls === "crossing") el("circle", { cx: 14, cy: 9, r: 5, class: "crossing" }, s);
      if (cls === "oass-event") el("rect", { x: 9, y: 4, width: 10, height: 10, transform: "rotate(45 14 9)", class: "oass-event" }, s);
      if (cls === "interval-tick") {
        el("line", { x1: 2, y1: 9, x2: 26, y2: 9, class: "path last-interval" }, s);
        el("line", { x1: 14, y1: 1, x2: 14, y2: 17, class: "interval-tick" }, s);
      }
      li.appendChild(s);
      li.appendChild(document.createTextNode(" " + text));
      container.appendChild(li);
    }
  }

  return { setup, regions, path, probe, legend };
})();
