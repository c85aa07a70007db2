// geometry.js: the partition's geometry, computed from its H-representation.
// Every region is { theta : A theta <= b } with unit-norm rows; a row's origin
// says where it comes from: primal(i) (beyond it row i of G becomes active),
// dual(i) (beyond it row i leaves the active set), param_set(j) (the edge of
// the parameter set). Nothing here touches the DOM.
"use strict";

const Geo = (() => {
  // Slack tolerance relative to max(1, |b_i|) (rows have unit norm), and the
  // tau tolerance under which two crossings count as simultaneous: set from
  // the page data (the Rust side's tolerances) by configure() before use.
  let SLACK_TOL = NaN;
  let TAU_TOL = NaN;
  function configure(tolerances) {
    if (!(tolerances && tolerances.slack > 0 && tolerances.tau > 0)) {
      throw new Error("page data: tolerances must hold positive slack and tau");
    }
    SLACK_TOL = tolerances.slack;
    TAU_TOL = tolerances.tau;
  }
  const tauTolerance = () => TAU_TOL;

  const dot = (a, b) => a.reduce((s, x, i) => s + x * b[i], 0);
  const matVec = (m, x) => m.map((row) => dot(row, x));
  const add = (a, b) => a.map((x, i) => x + b[i]);
  const sub = (a, b) => a.map((x, i) => x - b[i]);
  const scale = (a, t) => a.map((x) => x * t);
  const along = (t0, t1, tau) => add(t0, scale(sub(t1, t0), tau));

  // Sutherland-Hodgman: the part of a convex polygon with a . x <= b.
  function clip(poly, a, b) {
    const out = [];
    for (let i = 0; i < poly.length; i++) {
      const p = poly[i];
      const q = poly[(i + 1) % poly.length];
      const sp = b - dot(a, p);
      const sq = b - dot(a, q);
      if (sp >= 0) out.push(p);
      if ((sp >= 0) !== (sq >= 0)) {
        const t = sp / (sp - sq);
        out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
      }
    }
    return out;
  }

  // The polygon of { A x <= b } inside a box [lo, hi].
  function polygon(a, b, lo, hi) {
    let poly = [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]];
    for (let i = 0; i < a.length && poly.length > 0; i++) poly = clip(poly, a[i], b[i]);
    return poly;
  }

  // Smallest scaled slack of theta in a region: positive inside.
  function depth(region, theta) {
    const { A, b } = region.polytope;
    let best = Infinity;
    for (let i = 0; i < A.length; i++) {
      best = Math.min(best, (b[i] - dot(A[i], theta)) / Math.max(1, Math.abs(b[i])));
    }
    return best;
  }

  // The region holding theta (the deepest of those within tolerance), or null.
  function locate(regions, theta) {
    let best = null;
    let bestDepth = -SLACK_TOL;
    for (const r of regions) {
      const d = depth(r, theta);
      if (d >= bestDepth) {
        best = r.id;
        bestDepth = d;
      }
    }
    return best;
  }

  // Liang-Barsky: the tau interval on which theta0 + tau d lies in the
  // region, with the rows that bound it, or null when it is empty or a point.
  function interval(region, theta0, d) {
    const { A, b } = region.polytope;
    let lo = 0;
    let hi = 1;
    let loRow = -1;
    let hiRow = -1;
    for (let i = 0; i < A.length; i++) {
      const num = b[i] - dot(A[i], theta0);
      const den = dot(A[i], d);
      const tol = SLACK_TOL * Math.max(1, Math.abs(b[i]));
      if (Math.abs(den) <= tol) {
        if (num < -tol) return null;
        continue;
      }
      const t = num / den;
      if (den > 0 && t < hi) {
        hi = t;
        hiRow = i;
      } else if (den < 0 && t > lo) {
        lo = t;
        loRow = i;
      }
    }
    return hi - lo > TAU_TOL ? { lo, hi, loRow, hiRow } : null;
  }

  const difference = (a, b) => a.filter((x) => !b.includes(x));

  // Every facet crossing of the segment theta0 -> theta1, in tau order:
  // { tau, theta, from, to, added, removed, facet } where from/to are region
  // ids (null outside the feasible parameter set) and facet the origin of the
  // row of `from` that the segment leaves through.
  function crossings(regions, theta0, theta1) {
    const d = sub(theta1, theta0);
    const pieces = [];
    for (const r of regions) {
      const iv = interval(r, theta0, d);
      if (iv) pieces.push({ region: r.id, ...iv });
    }
    pieces.sort((p, q) => p.lo - q.lo || p.hi - q.hi);
    const result = [];
    const byId = new Map(regions.map((r) => [r.id, r]));
    const activeOf = (id) => (id === null ? [] : byId.get(id).active_set);
    const push = (tau, from, to, facet) => {
      const before = activeOf(from);
      const after = activeOf(to);
      result.push({
        tau,
        theta: along(theta0, theta1, tau),
        from,
        to,
        added: to === null ? [] : difference(after, before),
        removed: to === null ? [] : difference(before, after),
        facet,
      });
    };
    const facetOf = (piece, row) =>
      row < 0 ? null : byId.get(piece.region).polytope.origins[row];
    if (pieces.length > 0 && pieces[0].lo > TAU_TOL) {
      push(pieces[0].lo, null, pieces[0].region, null);
    }
    for (let k = 1; k < pieces.length; k++) {
      const p = pieces[k - 1];
      const q = pieces[k];
      if (q.lo - p.hi > TAU_TOL) {
        push(p.hi, p.region, null, facetOf(p, p.hiRow));
        push(q.lo, null, q.region, null);
      } else {
        push(0.5 * (p.hi + q.lo), p.region, q.region, facetOf(p, p.hiRow));
      }
    }
    const last = pieces[pieces.length - 1];
    if (last && last.hi < 1 - TAU_TOL) push(last.hi, last.region, null, facetOf(last, last.hiRow));
    return { pieces, crossings: result };
  }

  // The active-set changes of a list of crossings, one entry per row, in the
  // order the online strategy makes them at one tau: removals, then
  // additions, each by row index.
  function changes(list) {
    const out = [];
    list.forEach((c, k) => {
      const sorted = (rows) => [...rows].sort((x, y) => x - y);
      for (const row of sorted(c.removed)) out.push({ crossing: k, tau: c.tau, row, kind: "removed" });
      for (const row of sorted(c.added)) out.push({ crossing: k, tau: c.tau, row, kind: "added" });
    });
    return out;
  }

  // The region law at theta: z, lambda_A (ordered like the active set) and
  // the objective 1/2 z'Hz + (f + F theta)'z.
  function law(problem, region, theta) {
    const z = add(matVec(region.primal.K, theta), region.primal.k);
    const lambda = add(matVec(region.dual.L, theta), region.dual.l);
    const grad = add(problem.f, matVec(problem.F, theta));
    const objective = 0.5 * dot(z, matVec(problem.H, z)) + dot(grad, z);
    return { z, lambda, objective };
  }

  // A box around the parameter set { setA x <= setB }: its clipped polygon
  // within a large box, or the regions' polygons when it is unbounded there.
  function viewBox(setA, setB, regions) {
    const big = 1e7;
    let pts = polygon(setA, setB, [-big, -big], [big, big]);
    const unbounded = pts.some((p) => Math.abs(p[0]) >= big * 0.999 || Math.abs(p[1]) >= big * 0.999);
    if (unbounded || pts.length === 0) {
      pts = [];
      for (const r of regions) {
        const poly = polygon(r.polytope.A, r.polytope.b, [-big, -big], [big, big]);
        if (!poly.some((p) => Math.abs(p[0]) >= big * 0.999 || Math.abs(p[1]) >= big * 0.999)) pts.push(...poly);
      }
    }
    if (pts.length === 0) pts = [[-1, -1], [1, 1]];
    const xs = pts.map((p) => p[0]);
    const ys = pts.map((p) => p[1]);
    return { lo: [Math.min(...xs), Math.min(...ys)], hi: [Math.max(...xs), Math.max(...ys)] };
  }

  // Rows a theta <= b restricted to the plane where every coordinate but
  // axes[0], axes[1] is fixed at `at`: a_i x + a_j y <= b - sum_k a_k at_k,
  // scaled to unit norm. Rows that vanish in the plane are dropped when they
  // hold there; null when one fails (the set misses the plane).
  function restrict(A, b, origins, axes, at) {
    const [i, j] = axes;
    const out = { A: [], b: [], origins: [] };
    for (let r = 0; r < A.length; r++) {
      let rest = b[r];
      A[r].forEach((v, k) => {
        if (k !== i && k !== j) rest -= v * at[k];
      });
      const norm = Math.hypot(A[r][i], A[r][j]);
      if (norm <= 1e-12 * Math.max(1, Math.abs(b[r]))) {
        if (rest < -SLACK_TOL * Math.max(1, Math.abs(b[r]))) return null;
        continue;
      }
      out.A.push([A[r][i] / norm, A[r][j] / norm]);
      out.b.push(rest / norm);
      out.origins.push(origins ? origins[r] : null);
    }
    return out;
  }

  // The section of the partition by the plane of two coordinates through
  // `at` (for p = 2 the whole plane): regions with 2D polytopes, the
  // parameter set's rows, and the maps between the plane and theta.
  function section(problem, regions, axes, at) {
    const toView = (theta) => [theta[axes[0]], theta[axes[1]]];
    const toFull = (u) => {
      const theta = at.slice();
      theta[axes[0]] = u[0];
      theta[axes[1]] = u[1];
      return theta;
    };
    const set = restrict(problem.theta_A, problem.theta_b, null, axes, at) || { A: [], b: [] };
    const cut = [];
    for (const r of regions) {
      const polytope = restrict(r.polytope.A, r.polytope.b, r.polytope.origins, axes, at);
      if (polytope) cut.push({ ...r, polytope });
    }
    return { regions: cut, set, toView, toFull };
  }

  // An interior point of a convex polygon (its vertex centroid) and the
  // radius of the largest circle around it inside the polygon.
  function inner(poly) {
    const c = [0, 1].map((k) => poly.reduce((s, p) => s + p[k], 0) / poly.length);
    let radius = Infinity;
    for (let k = 0; k < poly.length; k++) {
      const p = poly[k];
      const q = poly[(k + 1) % poly.length];
      const len = Math.hypot(q[0] - p[0], q[1] - p[1]);
      if (len > 0) radius = Math.min(radius, Math.abs((q[0] - p[0]) * (p[1] - c[1]) - (p[0] - c[0]) * (q[1] - p[1])) / len);
    }
    return { center: c, radius: Number.isFinite(radius) ? radius : 0 };
  }

  // Twice the signed area of a polygon.
  const area2 = (poly) => poly.reduce((s, p, k) => {
    const q = poly[(k + 1) % poly.length];
    return s + p[0] * q[1] - q[0] * p[1];
  }, 0);

  // Which of n_s equal sample intervals a tau falls in (tau = k / n_s belongs
  // to interval k - 1: the sub-path that ends there reaches it).
  function intervalOf(tau, ns) {
    return Math.min(ns - 1, Math.max(0, Math.ceil(tau * ns - 1e-9) - 1));
  }

  return { configure, tauTolerance, along, clip, polygon, locate, interval, crossings, changes, law, viewBox, section, inner, area2, intervalOf };
})();
