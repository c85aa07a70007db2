// words.js: rows, active sets and events in words, for students.
// A row is named by its label when the problem carries `meta.row_labels`
// (files written by `empc condense` and `empc example` do), else by its
// inequality written out: "row 7: -0.48 z1 <= 102 - θ1".
"use strict";

const Words = (() => {
  const SUB = "₀₁₂₃₄₅₆₇₈₉";
  const sub = (i) => String(i).split("").map((c) => SUB[+c]).join("");

  // Numbers with four significant digits, no exponent for everyday sizes.
  function num(x) {
    if (!Number.isFinite(x)) return String(x);
    if (x === 0 || Object.is(x, -0)) return "0";
    const a = Math.abs(x);
    if (a >= 1e5 || a < 1e-3) return x.toExponential(2);
    return String(Number(x.toPrecision(4)));
  }

  const vec = (v) => "(" + v.map(num).join(", ") + ")";

  function make(problem) {
    const meta = problem.meta || {};
    const m = problem.G.length;
    const labels = Array.isArray(meta.row_labels) && meta.row_labels.length === m ? meta.row_labels : null;
    const names = meta.names && Array.isArray(meta.names.states) ? meta.names.states : [];
    const thetaName = (j) => (names[j] ? names[j] : "θ" + sub(j + 1));
    const equalities = problem.equalities || [];

    // c1 v1 + c2 v2 + ... with signs folded in; at most `limit` terms.
    function linear(coeffs, name, limit) {
      const terms = [];
      coeffs.forEach((c, j) => {
        if (Math.abs(c) > 1e-12) terms.push([c, name(j)]);
      });
      if (terms.length === 0) return "";
      const shown = terms.slice(0, limit);
      let text = "";
      shown.forEach(([c, v], k) => {
        const sign = c < 0 ? (k === 0 ? "-" : " - ") : k === 0 ? "" : " + ";
        const mag = Math.abs(c);
        text += sign + (Math.abs(mag - 1) < 1e-12 ? "" : num(mag) + " ") + v;
      });
      if (terms.length > limit) text += " + … (" + (terms.length - limit) + " more)";
      return text;
    }

    // The inequality of row i: g_i'z <= w_i + s_i'theta (or = for equalities).
    function inequality(i) {
      const lhs = linear(problem.G[i], (j) => "z" + sub(j + 1), 4) || "0";
      const w = problem.w[i];
      const param = linear(problem.S[i], thetaName, 3);
      let rhs = w !== 0 || !param ? num(w) : "";
      if (param) rhs = rhs ? rhs + (param.startsWith("-") ? " - " + param.slice(1) : " + " + param) : param;
      return lhs + (equalities.includes(i) ? " = " : " ≤ ") + rhs;
    }

    const row = (i) => (labels ? "row " + i + ", " + labels[i] : "row " + i + ": " + inequality(i));
    const rowShort = (i) => (labels ? "row " + i + " (" + labels[i] + ")" : "row " + i);
    const set = (rows) => (rows.length === 0 ? "∅ (no constraint active)" : "{" + rows.join(", ") + "}");

    // One crossing in words: what enters and leaves, and the new active set.
    function crossing(c) {
      if (c.to === null) return "the path leaves the feasible parameter set: beyond this point QP(θ) has no solution";
      if (c.from === null) return "the path re-enters the feasible parameter set in region " + c.to;
      const parts = [];
      for (const r of c.removed) parts.push(row(r) + ", becomes inactive (its multiplier reaches zero)");
      for (const r of c.added) parts.push(row(r) + ", becomes active");
      if (parts.length === 0) parts.push("the active set stays the same (a boundary between two regions with one law)");
      return parts.join("; ");
    }

    function event(e) {
      return e.kind === "added" ? row(e.row) + ", becomes active" : row(e.row) + ", becomes inactive";
    }

    function origin(o) {
      if (!o) return "";
      if ("primal" in o) return "beyond it " + rowShort(o.primal) + " would be violated";
      if ("dual" in o) return "beyond it the multiplier of " + rowShort(o.dual) + " turns negative";
      if ("param_set" in o) return "edge " + o.param_set + " of the parameter set";
      return "";
    }

    return { row, rowShort, set, crossing, event, origin, thetaName, inequality, labels };
  }

  return { num, vec, make, sub };
})();
