//! The verification report: what was checked, what failed, the worst
//! residuals. A check is a named predicate evaluated many times (`checked`),
//! some of which fail (`failed`); each failure keeps where it happened, the
//! number found and the value expected, so that a CI log says what broke
//! without a rerun. Counts are exact; failure details are capped at
//! [`Report::MAX_FAILURES`] per check so that a broken input cannot flood
//! the output.
//!
//! A warning is a finding that does not fail the run (a trace that names
//! another problem than the file, say); it is printed and kept in the JSON.
//!
//! JSON shape (stable, documented in docs/verify.md):
//! `{"ok": bool, "checks": {name: {"checked": n, "failed": k}},
//!   "failures": [{check, location, message, found, expected}],
//!   "warnings": [{check, location, message}],
//!   "worst": {measure: {value, location}}}`.

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;

/// How often one check ran and failed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct CheckCount {
    pub checked: usize,
    pub failed: usize,
}

/// One failed evaluation of a check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failure {
    /// The check's name, e.g. `homotopy.event`.
    pub check: String,
    /// Where: `step 3`, `region 12`, `sample 40 at theta = [..]`.
    pub location: String,
    /// What is wrong, in words.
    pub message: String,
    /// The value found.
    pub found: String,
    /// The value expected (or the limit it had to respect).
    pub expected: String,
}

/// A finding that does not fail the run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Warning {
    pub check: String,
    pub location: String,
    pub message: String,
}

/// The largest value of one measure and where it occurred.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Worst {
    pub value: f64,
    pub location: String,
}

/// Counts per check, failures, and worst measures. Merge reports of
/// independent checks (run in parallel) with [`Report::merge`].
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Report {
    checks: BTreeMap<String, CheckCount>,
    failures: Vec<Failure>,
    warnings: Vec<Warning>,
    worst: BTreeMap<String, Worst>,
}

impl Report {
    /// Failure details kept per check (counts stay exact beyond it).
    pub const MAX_FAILURES: usize = 50;

    pub fn new() -> Self {
        Self::default()
    }

    /// True when no check failed.
    pub fn ok(&self) -> bool {
        self.checks.values().all(|c| c.failed == 0)
    }

    /// Counts of one check (zero when it never ran).
    pub fn count(&self, check: &str) -> CheckCount {
        self.checks.get(check).copied().unwrap_or_default()
    }

    /// All checks, by name.
    pub fn checks(&self) -> &BTreeMap<String, CheckCount> {
        &self.checks
    }

    /// Recorded failures (capped per check).
    pub fn failures(&self) -> &[Failure] {
        &self.failures
    }

    /// Failures of one check.
    pub fn failures_of<'a>(&'a self, check: &'a str) -> impl Iterator<Item = &'a Failure> + 'a {
        self.failures.iter().filter(move |f| f.check == check)
    }

    /// Recorded warnings (capped at [`Report::MAX_FAILURES`] per check).
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }

    /// Records a warning: kept and printed, but `ok()` stays true.
    pub fn warn(&mut self, check: &str, location: impl Into<String>, message: impl Into<String>) {
        if self.warnings.iter().filter(|w| w.check == check).count() < Self::MAX_FAILURES {
            self.warnings.push(Warning {
                check: check.to_string(),
                location: location.into(),
                message: message.into(),
            });
        }
    }

    /// The worst value of one measure.
    pub fn worst(&self, measure: &str) -> Option<&Worst> {
        self.worst.get(measure)
    }

    /// Records one passed evaluation.
    pub fn pass(&mut self, check: &str) {
        self.checks.entry(check.to_string()).or_default().checked += 1;
    }

    /// Records one failed evaluation with its details.
    pub fn fail(
        &mut self,
        check: &str,
        location: impl Into<String>,
        message: impl Into<String>,
        found: impl Into<String>,
        expected: impl Into<String>,
    ) {
        let count = self.checks.entry(check.to_string()).or_default();
        count.checked += 1;
        count.failed += 1;
        if count.failed <= Self::MAX_FAILURES {
            self.failures.push(Failure {
                check: check.to_string(),
                location: location.into(),
                message: message.into(),
                found: found.into(),
                expected: expected.into(),
            });
        }
    }

    /// Records a pass when `holds`, else a failure built lazily.
    pub fn check(&mut self, check: &str, holds: bool, failure: impl FnOnce() -> FailureDetail) {
        if holds {
            self.pass(check);
        } else {
            let d = failure();
            self.fail(check, d.location, d.message, d.found, d.expected);
        }
    }

    /// Keeps the largest value seen of a measure. NaN counts as worst of all.
    pub fn observe(&mut self, measure: &str, value: f64, location: impl FnOnce() -> String) {
        let replace = match self.worst.get(measure) {
            None => true,
            Some(w) => value.is_nan() || (!w.value.is_nan() && value > w.value),
        };
        if replace {
            self.worst.insert(
                measure.to_string(),
                Worst {
                    value,
                    location: location(),
                },
            );
        }
    }

    /// Adds another report's counts, failures and worst values.
    pub fn merge(&mut self, other: Report) {
        for (name, c) in other.checks {
            let mine = self.checks.entry(name.clone()).or_default();
            let kept_before = mine.failed.min(Self::MAX_FAILURES);
            mine.checked += c.checked;
            mine.failed += c.failed;
            let room = Self::MAX_FAILURES - kept_before;
            self.failures.extend(
                other
                    .failures
                    .iter()
                    .filter(|f| f.check == name)
                    .take(room)
                    .cloned(),
            );
        }
        for w in other.warnings {
            self.warn(&w.check, w.location, w.message);
        }
        for (measure, w) in other.worst {
            let location = w.location;
            self.observe(&measure, w.value, || location);
        }
    }

    /// The report as the documented JSON value.
    pub fn to_json(&self) -> serde_json::Value {
        let mut value = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if let Some(obj) = value.as_object_mut() {
            obj.insert("ok".into(), serde_json::Value::Bool(self.ok()));
        }
        value
    }
}

/// The parts of a failure other than the check's name.
pub struct FailureDetail {
    pub location: String,
    pub message: String,
    pub found: String,
    pub expected: String,
}

impl FailureDetail {
    pub fn new(
        location: impl Into<String>,
        message: impl Into<String>,
        found: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        Self {
            location: location.into(),
            message: message.into(),
            found: found.into(),
            expected: expected.into(),
        }
    }
}

impl fmt::Display for Report {
    /// A table of checks, then the worst measures, then the failures.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let width = self
            .checks
            .keys()
            .map(|k| k.len())
            .max()
            .unwrap_or(5)
            .max(5);
        writeln!(f, "{:<width$}  {:>9}  {:>7}", "check", "checked", "failed")?;
        for (name, c) in &self.checks {
            let mark = if c.failed > 0 { "  FAIL" } else { "" };
            writeln!(f, "{name:<width$}  {:>9}  {:>7}{mark}", c.checked, c.failed)?;
        }
        if !self.worst.is_empty() {
            writeln!(f)?;
            let width = self.worst.keys().map(|k| k.len()).max().unwrap_or(5);
            writeln!(f, "worst")?;
            for (name, w) in &self.worst {
                writeln!(f, "  {name:<width$}  {:.3e}  at {}", w.value, w.location)?;
            }
        }
        if !self.failures.is_empty() {
            writeln!(f)?;
            writeln!(f, "failures")?;
            for x in &self.failures {
                writeln!(
                    f,
                    "  [{}] {}: {} (found {}, expected {})",
                    x.check, x.location, x.message, x.found, x.expected
                )?;
            }
        }
        if !self.warnings.is_empty() {
            writeln!(f)?;
            writeln!(f, "warnings")?;
            for w in &self.warnings {
                writeln!(f, "  [{}] {}: {}", w.check, w.location, w.message)?;
            }
        }
        let total: usize = self.checks.values().map(|c| c.checked).sum();
        let failed: usize = self.checks.values().map(|c| c.failed).sum();
        write!(
            f,
            "\n{}: {total} checks, {failed} failed",
            if self.ok() { "OK" } else { "FAILED" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_failures_and_json_shape() {
        let mut r = Report::new();
        r.pass("a");
        r.pass("a");
        r.fail("b", "step 1", "bad", "1", "0");
        r.observe("residual", 1e-9, || "x".into());
        r.observe("residual", 1e-12, || "y".into());
        assert!(!r.ok());
        assert_eq!(
            r.count("a"),
            CheckCount {
                checked: 2,
                failed: 0
            }
        );
        assert_eq!(
            r.count("b"),
            CheckCount {
                checked: 1,
                failed: 1
            }
        );
        assert_eq!(r.worst("residual").unwrap().location, "x");
        let v = r.to_json();
        assert_eq!(v["ok"], false);
        assert_eq!(v["checks"]["a"]["checked"], 2);
        assert_eq!(v["checks"]["b"]["failed"], 1);
        assert_eq!(v["failures"][0]["location"], "step 1");
        assert_eq!(v["worst"]["residual"]["value"], 1e-9);
        let text = r.to_string();
        assert!(text.contains("FAIL") && text.contains("step 1"), "{text}");
    }

    #[test]
    fn merge_adds_counts_and_caps_details() {
        let mut a = Report::new();
        let mut b = Report::new();
        for _ in 0..Report::MAX_FAILURES {
            a.fail("c", "here", "m", "1", "0");
        }
        b.fail("c", "there", "m", "1", "0");
        b.pass("d");
        b.observe("w", f64::NAN, || "nan".into());
        a.merge(b);
        assert_eq!(a.count("c").failed, Report::MAX_FAILURES + 1);
        assert_eq!(a.failures().len(), Report::MAX_FAILURES);
        assert_eq!(a.count("d").checked, 1);
        assert!(a.worst("w").unwrap().value.is_nan());
        let mut clean = Report::new();
        clean.pass("x");
        clean.warn("x", "trace t", "names another problem");
        assert!(clean.ok());
        assert_eq!(clean.to_json()["warnings"][0]["location"], "trace t");
        assert!(clean.to_string().contains("names another problem"));
        assert_eq!(clean.to_json()["ok"], true);
    }
}
