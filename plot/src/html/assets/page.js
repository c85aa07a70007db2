// page.js: state and interaction. The reader points at the plot (region
// readout), clicks two points or picks a saved trace (a path), and steps
// through the crossings with the buttons or the keys. `#selftest` and
// `#selftest-clicks` in the address make the page drive itself with key and
// mouse events and write what it visited into the hidden element #selftest
// for the browser test (section 5).
"use strict";

(() => {
  const data = JSON.parse(document.getElementById("empc-data").textContent);
  Geo.configure(data.tolerances);
  // A trace's events (the Rust homotopy) and the crossings computed here
  // agree in tau to within a few tau tolerances.
  const EVENT_TAU = 10 * Geo.tauTolerance();
  const problem = data.partition.problem;
  const regions = data.partition.regions;
  const words = Words.make(problem);
  const $ = (id) => document.getElementById(id);
  const svg = $("plot");
  // The plane shown: two coordinates, the others fixed (p > 2), in which
  // every point and path below lives; sec.toFull gives the full theta.
  const p = problem.theta_A[0] ? problem.theta_A[0].length : 2;
  const view = data.view || { axes: [0, 1], at: null };
  const sec = Geo.section(problem, regions, view.axes, view.at || new Array(p).fill(0));
  const byId = new Map(regions.map((r) => [r.id, r]));
  // The visible box (zoom changes it) and what is drawn in it.
  const fullBox = Geo.viewBox(sec.set.A, sec.set.b, sec.regions);
  let box = fullBox;
  let ctx = null;
  let shapes = new Map();
  function layout() {
    svg.replaceChildren();
    ctx = Draw.setup(svg, box, words, view.axes);
    shapes = Draw.regions(ctx, sec, data.colors, words);
    bindShapes();
  }
  layout();
  const drawn = sec.regions.filter((r) => shapes.has(r.id));
  if (view.at) {
    const fixed = view.at.map((v, k) => [k, v]).filter(([k]) => !view.axes.includes(k));
    const note = $("slice-note");
    note.hidden = false;
    note.textContent = "A slice of the " + p + "-dimensional parameter space: " + words.thetaName(view.axes[0]) + " and " + words.thetaName(view.axes[1]) + " vary, " + fixed.map(([k, v]) => words.thetaName(k) + " = " + Words.num(v)).join(", ") + " stay fixed. " + drawn.length + " of " + regions.length + " regions meet this plane.";
  }
  Draw.legend($("legend"));

  const state = { source: "user", theta0: null, theta1: null, crossings: [], changes: [], events: [], trace: null, current: -1, ns: Math.max(1, data.ns | 0) };
  const h = (tag, text, cls) => {
    const e = document.createElement(tag);
    if (text !== undefined) e.textContent = text;
    if (cls) e.className = cls;
    return e;
  };

  // 1. Region readout at a point.
  function showRegion(u, how) {
    const body = $("region-body");
    body.replaceChildren();
    const theta = sec.toFull(u);
    const id = Geo.locate(sec.regions, u);
    body.appendChild(h("p", how + " θ = " + Words.vec(theta), "where"));
    shapes.forEach((s) => s.classList.toggle("selected", +s.dataset.region === id));
    if (id === null) {
      body.appendChild(h("p", "Outside every region: QP(θ) is infeasible here (or θ is outside the parameter set)."));
      return;
    }
    const r = byId.get(id);
    const law = Geo.law(problem, r, theta);
    body.appendChild(h("p", "Region " + id + " · active set " + words.set(r.active_set), "region-title"));
    const dl = h("dl");
    const item = (k, v) => {
      dl.appendChild(h("dt", k));
      dl.appendChild(h("dd", v));
    };
    item("z(θ) = Kθ + k", Words.vec(law.z));
    item("objective ½z'Hz + (f + Fθ)'z", Words.num(law.objective));
    body.appendChild(dl);
    if (r.active_set.length > 0) {
      body.appendChild(h("p", "Active rows and their multipliers λ(θ) = Lθ + l:"));
      const ul = h("ul", undefined, "rows");
      r.active_set.forEach((row, k) => ul.appendChild(h("li", words.row(row) + " — λ = " + Words.num(law.lambda[k]))));
      body.appendChild(ul);
    } else {
      body.appendChild(h("p", "No constraint is active: z(θ) is the unconstrained minimizer."));
    }
  }

  // Changes at one tau (a path through a vertex, or a degenerate exchange)
  // have no geometric order: within each group of events closer than
  // EVENT_TAU in tau, removals first, then additions, each by row, as Geo.changes
  // orders the rows of one crossing.
  function canonical(events) {
    const out = [];
    let group = [];
    const flush = () => {
      group.sort((a, b) => (a.kind === b.kind ? a.row - b.row : a.kind === "removed" ? -1 : 1));
      out.push(...group);
      group = [];
    };
    for (const e of events) {
      if (group.length > 0 && Math.abs(e.tau - group[group.length - 1].tau) > EVENT_TAU) flush();
      group.push(e);
    }
    flush();
    return out;
  }

  // 2. A path and its crossings.
  function setPath(theta0, theta1, trace) {
    state.theta0 = theta0;
    state.theta1 = theta1;
    state.trace = trace;
    state.events = trace ? canonical(trace.events) : [];
    state.current = -1;
    if (theta0 && theta1) {
      state.crossings = Geo.crossings(sec.regions, theta0, theta1).crossings;
    } else {
      state.crossings = [];
    }
    state.changes = Geo.changes(state.crossings);
    render();
  }

  function stepTo(k) {
    if (!state.theta1) return;
    state.current = Math.max(-1, Math.min(state.crossings.length - 1, k));
    render();
  }

  const tauOk = (a, b) => Math.abs(a - b) <= EVENT_TAU;
  const sameChange = (g, e) => g && e && g.row === e.row && g.kind === e.kind && tauOk(g.tau, e.tau);

  function render() {
    const view = { ...state, events: state.trace ? state.events : [] };
    const markers = Draw.path(ctx, view, words);
    markers.forEach((mk, k) => {
      mk.addEventListener("click", (ev) => {
        ev.stopPropagation();
        stepTo(k);
      });
    });
    const c = state.crossings[state.current];
    // The region entered at the current crossing, outlined and drawn last
    // so that its neighbours do not hide the outline.
    shapes.forEach((s) => s.classList.toggle("highlight", c !== undefined && +s.dataset.region === c.to));
    const entered = c !== undefined && c.to !== null ? shapes.get(c.to) : null;
    if (entered) entered.parentNode.appendChild(entered);
    renderSummary();
    renderStep();
    renderList();
    renderCompare();
    renderRealtime();
    $("computed").textContent = JSON.stringify({
      regions_drawn: svg.querySelectorAll("[data-region]").length,
      source: state.source,
      verdict: state.trace ? state.trace.verdict.summary : null,
      crossings: state.crossings.map((x) => ({ tau: x.tau, from: x.from, to: x.to, added: x.added, removed: x.removed })),
      changes: state.changes.map(({ tau, row, kind }) => ({ tau, row, kind })),
    });
  }

  function renderSummary() {
    const p = $("path-summary");
    if (!state.theta0) p.textContent = "No path yet: click a start point θ₀ in the plot, then an end point θ₁ (or pick a saved trace).";
    else if (!state.theta1) p.textContent = "Start θ₀ = " + Words.vec(sec.toFull(state.theta0)) + ". Now click the end point θ₁.";
    else p.textContent = "From θ₀ = " + Words.vec(sec.toFull(state.theta0)) + " to θ₁ = " + Words.vec(sec.toFull(state.theta1)) + ": " + state.crossings.length + " facet crossing" + (state.crossings.length === 1 ? "" : "s") + ".";
    for (const id of ["first", "prev", "next", "last"]) $(id).disabled = !state.theta1 || state.crossings.length === 0;
  }

  function renderStep() {
    const box = $("step");
    box.replaceChildren();
    if (!state.theta1) return;
    if (state.current < 0) {
      const start = Geo.locate(sec.regions, state.theta0);
      box.appendChild(h("p", "τ = 0: " + (start === null ? "θ₀ is outside the feasible parameter set." : "region " + start + ", active set " + words.set(byId.get(start).active_set) + "."), "step-head"));
      box.appendChild(h("p", "Press Next (→) to move to the first crossing."));
      return;
    }
    const c = state.crossings[state.current];
    box.appendChild(h("p", "Crossing " + (state.current + 1) + " of " + state.crossings.length + " · τ = " + Words.num(c.tau) + " · θ = " + Words.vec(sec.toFull(c.theta)), "step-head"));
    box.appendChild(h("p", words.crossing(c) + "."));
    if (c.to !== null) box.appendChild(h("p", "New active set " + words.set(byId.get(c.to).active_set) + " (region " + c.to + ")."));
    if (c.facet) box.appendChild(h("p", "Facet of region " + c.from + ": " + words.origin(c.facet) + ".", "aside"));
    if (state.trace) {
      const mine = state.changes.map((g, i) => [g, i]).filter(([g]) => g.crossing === state.current);
      for (const [g, i] of mine) {
        const e = state.events[i];
        const ok = sameChange(g, e);
        box.appendChild(h("p", (ok ? "✓ the OASS trace makes the same change: " : "✗ the OASS trace differs here: ") + (e ? words.event(e) + " at τ = " + Words.num(e.tau) : "no event left"), ok ? "agree" : "disagree"));
      }
    }
  }

  function renderList() {
    const ol = $("crossing-list");
    ol.replaceChildren();
    state.crossings.forEach((c, k) => {
      const li = h("li");
      const b = h("button", "τ = " + Words.num(c.tau) + ": " + (c.to === null ? "leaves the feasible set" : c.from === null ? "re-enters" : [...c.removed.map((r) => "−" + r), ...c.added.map((r) => "+" + r)].join(" ") + " → region " + c.to), k === state.current ? "current" : "");
      b.addEventListener("click", () => stepTo(k));
      li.appendChild(b);
      ol.appendChild(li);
    });
  }

  function renderCompare() {
    const section = $("trace-section");
    section.hidden = !state.trace;
    if (!state.trace) return;
    const v = state.trace.verdict;
    const verdict = $("verdict");
    verdict.textContent = "Verifier (Clarabel reference, KKT, event checks): " + v.summary;
    verdict.className = v.unverified ? "aside" : v.ok ? "agree" : "disagree";
    const table = $("compare");
    table.replaceChildren();
    const head = h("tr");
    for (const t of ["#", "partition: τ", "change", "OASS trace: τ", "change", ""]) head.appendChild(h("th", t));
    table.appendChild(head);
    const n = Math.max(state.changes.length, state.events.length);
    let agree = 0;
    for (let i = 0; i < n; i++) {
      const g = state.changes[i];
      const e = state.events[i];
      const ok = sameChange(g, e);
      if (ok) agree++;
      const tr = h("tr", undefined, ok ? "" : "disagree");
      const change = (x) => (x ? (x.kind === "added" ? "+ row " : "− row ") + x.row : "—");
      for (const t of [String(i + 1), g ? Words.num(g.tau) : "—", change(g), e ? Words.num(e.tau) : "—", change(e), ok ? "✓" : "✗"]) tr.appendChild(h("td", t));
      table.appendChild(tr);
    }
    $("compare-summary").textContent = n === 0 ? "Neither the partition nor the trace has a change on this path." : agree === n ? "All " + n + " active-set changes of the trace are exactly the region boundaries crossed." : agree + " of " + n + " changes agree.";
  }

  function renderRealtime() {
    const body = $("realtime-body");
    body.replaceChildren();
    $("ns").value = state.ns;
    if (!state.theta1) {
      body.appendChild(h("p", "Draw or pick a path to see its sample intervals."));
      return;
    }
    const ns = state.ns;
    const counts = new Array(ns).fill(0);
    for (const g of state.changes) counts[Geo.intervalOf(g.tau, ns)]++;
    const split = state.trace && state.trace.split && state.trace.split.ns === ns ? state.trace.split : null;
    const table = h("table");
    const head = h("tr");
    for (const t of ["interval", "τ range", "changes (partition)", split ? "OASS changes" : ""]) if (t) head.appendChild(h("th", t));
    table.appendChild(head);
    counts.forEach((cnt, k) => {
      const tr = h("tr", undefined, k === ns - 1 ? "last" : "");
      tr.appendChild(h("td", String(k + 1) + (k === ns - 1 ? " (last)" : "")));
      tr.appendChild(h("td", Words.num(k / ns) + " – " + Words.num((k + 1) / ns)));
      tr.appendChild(h("td", String(cnt)));
      if (split) tr.appendChild(h("td", k < split.changes.length ? String(split.changes[k]) : "—"));
      table.appendChild(tr);
    });
    const total = state.changes.length;
    body.appendChild(h("p", "The cycle is cut into n_s = " + ns + " sample intervals; the solver follows one sub-path per interval, and only the changes of the last interval delay the control action: " + counts[ns - 1] + " of " + total + " left for the last interval.", "step-head"));
    body.appendChild(table);
    if (state.trace && !split) body.appendChild(h("p", "OASS counts were computed for n_s = " + (state.trace.split ? state.trace.split.ns : "—") + " (empc html --ns); change n_s back to compare.", "aside"));
    if (split && split.status !== "reached") body.appendChild(h("p", "The split run stopped: " + split.status, "disagree"));
  }

  // 3. Path sources: the saved traces, or the reader's two clicks.
  const select = $("path-source");
  data.traces.forEach((t, k) => {
    const o = h("option", "Trace " + (k + 1) + ": " + t.name + " (" + (t.verdict.ok ? "verified" : "verification FAILED") + ")");
    o.value = "trace:" + k;
    select.appendChild(o);
  });
  const mine = h("option", "My path: click two points in the plot");
  mine.value = "user";
  select.appendChild(mine);

  function useSource(value) {
    state.source = value;
    select.value = value;
    if (value.startsWith("trace:")) {
      const t = data.traces[+value.slice(6)];
      setPath(sec.toView(t.trace.theta_from), sec.toView(t.trace.theta_to), t);
    } else {
      setPath(null, null, null);
    }
  }
  select.addEventListener("change", () => useSource(select.value));

  // A trace file opened in the page: its shape is checked and it is drawn
  // against the partition, but not verified (that needs Clarabel: pass it
  // to `empc html --trace`). Returns an error message or null.
  function loadTrace(text, name) {
    let t;
    try {
      t = JSON.parse(text);
    } catch (e) {
      return name + " is not JSON: " + e.message;
    }
    if (!t || t.format !== "empc-trace-v1") return name + " is not an empc-trace-v1 file";
    const finite = (v) => Array.isArray(v) && v.length === p && v.every(Number.isFinite);
    if (!finite(t.theta_from) || !finite(t.theta_to)) return name + ": theta_from and theta_to need " + p + " finite numbers";
    if (!Array.isArray(t.steps)) return name + ": no steps";
    const inPlane = (theta) => !view.at || theta.every((v, k) => view.axes.includes(k) || Math.abs(v - view.at[k]) <= 1e-9 * Math.max(1, Math.abs(view.at[k])));
    if (!inPlane(t.theta_from) || !inPlane(t.theta_to)) return name + ": the path leaves the plane of this slice";
    const events = [];
    for (const st of t.steps) {
      const e = (st && st.event) || {};
      if ((e.kind === "added" || e.kind === "removed") && Number.isInteger(e.row) && Number.isFinite(st.tau_to)) events.push({ tau: st.tau_to, row: e.row, kind: e.kind });
    }
    const summary = "not verified: a page cannot run the verifier; give the file to empc html --trace for the verdict";
    data.traces.push({ name, trace: t, events, verdict: { ok: false, unverified: true, summary }, split: null });
    const k = data.traces.length - 1;
    const o = h("option", "Trace " + (k + 1) + ": " + name + " (opened here, not verified)");
    o.value = "trace:" + k;
    select.insertBefore(o, mine);
    useSource(o.value);
    return null;
  }
  $("load-trace").addEventListener("change", () => {
    const file = $("load-trace").files[0];
    if (!file) return;
    const reader = new FileReader();
    reader.onload = () => {
      $("load-error").textContent = loadTrace(String(reader.result), file.name) || "";
    };
    reader.readAsText(file);
  });

  function pick(theta) {
    if (state.source !== "user" || !state.theta0 || state.theta1) {
      state.source = "user";
      select.value = "user";
      setPath(theta, null, null);
    } else {
      setPath(state.theta0, theta, null);
    }
    showRegion(theta, "Picked");
  }

  const pointer = (ev) => {
    const p = svg.createSVGPoint();
    p.x = ev.clientX;
    p.y = ev.clientY;
    const q = p.matrixTransform(svg.getScreenCTM().inverse());
    return ctx.fromScreen([q.x, q.y]);
  };
  svg.addEventListener("mousemove", (ev) => {
    const theta = pointer(ev);
    Draw.probe(ctx, theta);
    showRegion(theta, "Under the pointer:");
  });
  svg.addEventListener("click", (ev) => pick(pointer(ev)));
  // Zoom by `factor` around the plane point `center`; never beyond the
  // whole partition.
  function zoom(factor, center) {
    const lo = box.lo.map((v, k) => center[k] + (v - center[k]) * factor);
    const hi = box.hi.map((v, k) => center[k] + (v - center[k]) * factor);
    box = hi[0] - lo[0] >= fullBox.hi[0] - fullBox.lo[0] ? fullBox : { lo, hi };
    layout();
    render();
    $("zoom-note").textContent = box === fullBox ? "" : "zoomed in: +/− or the wheel to zoom, 0 for the whole partition";
  }
  const focusPoint = () => {
    const c = state.crossings[state.current];
    return c ? c.theta : [0.5 * (box.lo[0] + box.hi[0]), 0.5 * (box.lo[1] + box.hi[1])];
  };
  $("zoom-in").addEventListener("click", () => zoom(0.5, focusPoint()));
  $("zoom-out").addEventListener("click", () => zoom(2, focusPoint()));
  $("zoom-reset").addEventListener("click", () => zoom(1e9, focusPoint()));
  svg.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    zoom(ev.deltaY < 0 ? 0.8 : 1.25, pointer(ev));
  }, { passive: false });

  function bindShapes() {
    shapes.forEach((s) => bindShape(s));
  }
  function bindShape(s) {
    const r = sec.regions.find((x) => x.id === +s.dataset.region);
    s.addEventListener("focus", () => showRegion(r.view.center, "Region centre:"));
    s.addEventListener("keydown", (ev) => {
      if (ev.key === "Enter" || ev.key === " ") {
        ev.preventDefault();
        ev.stopPropagation();
        pick(r.view.center);
      }
    });
  }

  // 4. Buttons and keys.
  $("first").addEventListener("click", () => stepTo(0));
  $("prev").addEventListener("click", () => stepTo(state.current - 1));
  $("next").addEventListener("click", () => stepTo(state.current + 1));
  $("last").addEventListener("click", () => stepTo(state.crossings.length - 1));
  $("clear").addEventListener("click", () => useSource("user"));
  $("ns").addEventListener("change", () => {
    const v = Math.round(+$("ns").value);
    state.ns = Number.isFinite(v) && v >= 1 ? Math.min(v, 200) : 1;
    render();
  });
  document.addEventListener("keydown", (ev) => {
    const tag = ev.target && ev.target.tagName ? ev.target.tagName.toLowerCase() : "";
    if (tag === "input" || tag === "select" || tag === "textarea") return;
    const keys = {
      ArrowRight: () => stepTo(state.current + 1),
      n: () => stepTo(state.current + 1),
      ArrowLeft: () => stepTo(state.current - 1),
      p: () => stepTo(state.current - 1),
      Home: () => stepTo(-1),
      End: () => stepTo(state.crossings.length - 1),
      Escape: () => useSource("user"),
      "+": () => zoom(0.5, focusPoint()),
      "=": () => zoom(0.5, focusPoint()),
      "-": () => zoom(2, focusPoint()),
      0: () => zoom(1e9, focusPoint()),
    };
    if (keys[ev.key]) {
      ev.preventDefault();
      keys[ev.key]();
    }
  });

  useSource(data.traces.length > 0 ? "trace:0" : "user");
  if (data.traces.length > 0) showRegion(sec.toView(data.traces[0].trace.theta_from), "At θ₀:");
  else if (drawn.length > 0) showRegion(drawn[0].view.center, "Region centre:");

  // An address ending in #crossing=K opens at crossing K (1-based), and
  // #crossing=K&zoom=F magnified F times around it, so that a link or a
  // screenshot can show one step.
  const linked = /^#crossing=(\d+)(?:&zoom=(\d+(?:\.\d+)?))?$/.exec(location.hash);
  if (linked) {
    stepTo(+linked[1] - 1);
    if (linked[2] && +linked[2] > 1) zoom(1 / +linked[2], focusPoint());
  }

  // 5. Self-test for the browser test: `#selftest` steps through the first
  // trace by keyboard events; `#selftest-clicks` first clicks (mouse events
  // at the screen points of two region centres, delivered to whatever lies
  // under them) to make the reader's own path, then steps through it.
  const selftest = { "#selftest": "trace", "#selftest-clicks": "clicks", "#selftest-open": "open" }[location.hash];
  if (selftest === "open") {
    const error = loadTrace(JSON.stringify(data.traces[0].trace), "opened.json");
    if (error) $("load-error").textContent = error;
  }
  if (selftest === "clicks") {
    const sum = (r) => r.view.center[0] + r.view.center[1];
    const ends = [...drawn].sort((a, b) => sum(a) - sum(b));
    for (const r of [ends[0], ends[ends.length - 1]]) {
      const [x, y] = ctx.toScreen(r.view.center);
      const m = svg.getScreenCTM();
      const clientX = m.a * x + m.c * y + m.e;
      const clientY = m.b * x + m.d * y + m.f;
      const target = document.elementFromPoint(clientX, clientY) || svg;
      target.dispatchEvent(new MouseEvent("click", { clientX, clientY, bubbles: true }));
    }
  }
  if (selftest) {
    const visited = [];
    const press = (key) => document.dispatchEvent(new KeyboardEvent("keydown", { key, bubbles: true }));
    press("Home");
    for (let k = 0; k <= state.crossings.length; k++) {
      press("ArrowRight");
      const marker = svg.querySelector("[data-crossing].current");
      const c = state.crossings[state.current];
      visited.push({ marker: marker ? +marker.dataset.crossing : null, tau: c ? c.tau : null, added: c ? c.added : [], removed: c ? c.removed : [], text: $("step").textContent });
    }
    const record = {
      regions_drawn: svg.querySelectorAll("[data-region]").length,
      crossing_markers: svg.querySelectorAll("[data-crossing]").length,
      changes: state.changes.map(({ tau, row, kind }) => ({ tau, row, kind })),
      visited,
      source: state.source,
      verdict: state.trace ? state.trace.verdict.summary : null,
      path_from: state.theta0 ? sec.toFull(state.theta0) : null,
      path_to: state.theta1 ? sec.toFull(state.theta1) : null,
    };
    // Violation events arrive as later tasks: rewrite the record on each.
    const write = () => {
      $("selftest").textContent = JSON.stringify({ ...record, csp_violations: window.empcCspViolations || [] });
    };
    write();
    document.addEventListener("securitypolicyviolation", () => setTimeout(write, 0));
    window.addEventListener("load", write);
  }
})();
