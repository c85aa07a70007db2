//! The `empc-trace-v1` format: the steps of one homotopy, written by the
//! online solver and read by the verifier. Another solver (qpOASES, DAQP, ...)
//! can write the same file to have its path checked.
//!
//! A trace follows `theta(tau) = theta_from + tau (theta_to - theta_from)`.
//! `initial` is the optimum at tau = 0. Step k covers `[tau_from, tau_to]`
//! with the active set `active_set` in force on the open interval; `z` and
//! `lambda` (ordered like `active_set`) are the optimum at `tau_to` for that
//! active set; then `event` happens at `tau_to`: a row enters or leaves the
//! active set, the target is reached, the QP turns infeasible, or the solver
//! was interrupted (its change budget spent). Several events at one tau are
//! consecutive steps with `tau_from == tau_to`.

use std::path::Path;

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::active_set::ActiveSet;
use crate::error::ProblemError;

/// The format tag of a trace file.
pub const TRACE_FORMAT: &str = "empc-trace-v1";

/// What ends a step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TraceEvent {
    /// Row `row` becomes active at `tau_to` (primal ratio test).
    Added { row: usize },
    /// Row `row` becomes inactive at `tau_to` (dual ratio test).
    Removed { row: usize },
    /// tau_to = 1: the target QP is solved.
    Reached,
    /// QP(theta(tau)) is infeasible just beyond `tau_to`; `rows` block.
    Infeasible { rows: Vec<usize> },
    /// The solver stopped at `tau_to` (budget spent); the point is optimal.
    Interrupted,
}

/// An optimum: active set, z, and the multipliers of the active rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TracePoint {
    pub active_set: ActiveSet,
    #[serde(with = "crate::serde_rows::vector")]
    pub z: DVector<f64>,
    #[serde(with = "crate::serde_rows::vector")]
    pub lambda: DVector<f64>,
}

/// One step of a homotopy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceStep {
    pub tau_from: f64,
    pub tau_to: f64,
    /// The active set in force on (tau_from, tau_to).
    pub active_set: ActiveSet,
    /// Optimum at tau_to for `active_set`.
    #[serde(with = "crate::serde_rows::vector")]
    pub z: DVector<f64>,
    /// Multipliers at tau_to, ordered like `active_set`.
    #[serde(with = "crate::serde_rows::vector")]
    pub lambda: DVector<f64>,
    pub event: TraceEvent,
}

/// A whole homotopy from `theta_from` to `theta_to`.
///
/// Unknown keys are ignored when reading, as in the other file formats;
/// [`Trace::from_json_str_with_warnings`] lists them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Always [`TRACE_FORMAT`].
    pub format: String,
    /// Who wrote the trace (free text, e.g. "empc-oass 0.1.0").
    pub solver: String,
    /// The name of the mpQP it belongs to (informational).
    #[serde(default)]
    pub problem: String,
    #[serde(with = "crate::serde_rows::vector")]
    pub theta_from: DVector<f64>,
    #[serde(with = "crate::serde_rows::vector")]
    pub theta_to: DVector<f64>,
    pub initial: TracePoint,
    pub steps: Vec<TraceStep>,
}

impl Trace {
    /// theta at tau.
    pub fn theta_at(&self, tau: f64) -> DVector<f64> {
        &self.theta_from + (&self.theta_to - &self.theta_from) * tau
    }

    /// Checks the format tag, dimensions against (n, p), and that taus are
    /// finite, within [0, 1] and nondecreasing.
    pub fn validate(&self, n: usize, p: usize) -> Result<(), ProblemError> {
        if self.format != TRACE_FORMAT {
            return Err(ProblemError::Invalid {
                field: "format".into(),
                reason: format!("expected \"{TRACE_FORMAT}\", found \"{}\"", self.format),
            });
        }
        for (field, v, len) in [
            ("theta_from", &self.theta_from, p),
            ("theta_to", &self.theta_to, p),
            ("initial.z", &self.initial.z, n),
        ] {
            if v.len() != len {
                return Err(ProblemError::DimensionMismatch {
                    field: field.into(),
                    expected: crate::mpqp::entries(len),
                    got: crate::mpqp::entries(v.len()),
                });
            }
        }
        if self.initial.lambda.len() != self.initial.active_set.len() {
            return Err(ProblemError::DimensionMismatch {
                field: "initial.lambda".into(),
                expected: format!(
                    "{} entries (one per active row)",
                    self.initial.active_set.len()
                ),
                got: crate::mpqp::entries(self.initial.lambda.len()),
            });
        }
        let mut last = 0.0;
        for (k, s) in self.steps.iter().enumerate() {
            let ok = s.tau_from.is_finite()
                && s.tau_to.is_finite()
                && (0.0..=1.0).contains(&s.tau_from)
                && (0.0..=1.0).contains(&s.tau_to)
                && s.tau_from <= s.tau_to
                && s.tau_from >= last;
            if !ok {
                return Err(ProblemError::Invalid {
                    field: format!("steps[{k}]"),
                    reason: format!(
                        "tau_from = {}, tau_to = {}: taus must be in [0, 1] and nondecreasing (previous end {last})",
                        s.tau_from, s.tau_to
                    ),
                });
            }
            if s.z.len() != n {
                return Err(ProblemError::DimensionMismatch {
                    field: format!("steps[{k}].z"),
                    expected: crate::mpqp::entries(n),
                    got: crate::mpqp::entries(s.z.len()),
                });
            }
            if s.lambda.len() != s.active_set.len() {
                return Err(ProblemError::DimensionMismatch {
                    field: format!("steps[{k}].lambda"),
                    expected: format!("{} entries (one per active row)", s.active_set.len()),
                    got: crate::mpqp::entries(s.lambda.len()),
                });
            }
            last = s.tau_to;
        }
        Ok(())
    }

    /// Reads a trace file (validation against a problem is the caller's).
    pub fn read(path: impl AsRef<Path>) -> Result<Self, ProblemError> {
        Self::read_with_warnings(path).map(|(trace, _)| trace)
    }

    /// Parses the JSON text of a trace: duplicate keys are an error, and a
    /// file of another format is named by its `format` before any field of
    /// the trace is looked for. Unknown keys are ignored (see
    /// [`Trace::from_json_str_with_warnings`]).
    pub fn from_json_str(text: &str) -> Result<Self, ProblemError> {
        Self::from_json_str_with_warnings(text).map(|(trace, _)| trace)
    }

    /// Reads a trace file with the warnings of [`Trace::from_json_str_with_warnings`].
    pub fn read_with_warnings(path: impl AsRef<Path>) -> Result<(Self, Vec<String>), ProblemError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ProblemError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_json_str_with_warnings(&text).map_err(|e| match e {
            ProblemError::Parse { what, reason } => ProblemError::Parse {
                what: format!("{}: {what}", path.display()),
                reason,
            },
            other => other,
        })
    }

    /// As [`Trace::from_json_str`], with a warning per unknown key (at the
    /// top level, in `initial` and in the steps; a key repeated over many
    /// steps is one warning), worded like the problem file's.
    pub fn from_json_str_with_warnings(text: &str) -> Result<(Self, Vec<String>), ProblemError> {
        let value = crate::mpqp_file::parse_json_lenient(text)?;
        let warnings = unknown_keys(&value);
        match value.get("format") {
            Some(serde_json::Value::String(s)) if s == TRACE_FORMAT => {}
            Some(other) => {
                return Err(ProblemError::Invalid {
                    field: "format".into(),
                    reason: format!("expected \"{TRACE_FORMAT}\", found {other}"),
                })
            }
            None => {
                return Err(ProblemError::Invalid {
                    field: "format".into(),
                    reason: format!("missing (expected \"{TRACE_FORMAT}\")"),
                })
            }
        }
        let trace = serde_json::from_value(value).map_err(|e| ProblemError::Parse {
            what: TRACE_FORMAT.into(),
            reason: crate::mpqp_file::describe_value_error(&e.to_string()),
        })?;
        Ok((trace, warnings))
    }

    /// Writes the trace as pretty JSON.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), ProblemError> {
        let path = path.as_ref();
        let text = serde_json::to_string_pretty(self).map_err(|e| ProblemError::Parse {
            what: TRACE_FORMAT.into(),
            reason: e.to_string(),
        })?;
        std::fs::write(path, text + "\n").map_err(|e| ProblemError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }
}

/// Keys of a trace, of its `initial` point and of a step.
const TRACE_KEYS: [&str; 7] = [
    "format",
    "solver",
    "problem",
    "theta_from",
    "theta_to",
    "initial",
    "steps",
];
const POINT_KEYS: [&str; 3] = ["active_set", "z", "lambda"];
const STEP_KEYS: [&str; 6] = ["tau_from", "tau_to", "active_set", "z", "lambda", "event"];

/// One warning per unknown key of the document (see
/// [`Trace::from_json_str_with_warnings`]).
fn unknown_keys(value: &serde_json::Value) -> Vec<String> {
    let unknown = |v: Option<&serde_json::Value>, known: &[&str]| -> Vec<String> {
        v.and_then(serde_json::Value::as_object)
            .map(|o| {
                o.keys()
                    .filter(|k| !known.contains(&k.as_str()))
                    .cloned()
                    .collect()
            })
            .unwrap_or_default()
    };
    let mut warnings: Vec<String> = unknown(Some(value), &TRACE_KEYS)
        .into_iter()
        .map(|k| format!("unknown top-level key `{k}` ignored (a typo?)"))
        .collect();
    warnings.extend(
        unknown(value.get("initial"), &POINT_KEYS)
            .into_iter()
            .map(|k| format!("unknown key `{k}` in `initial` ignored (a typo?)")),
    );
    // Per key, the steps that carry it.
    let mut in_steps: std::collections::BTreeMap<String, Vec<usize>> = Default::default();
    let steps = value.get("steps").and_then(serde_json::Value::as_array);
    for (k, step) in steps.into_iter().flatten().enumerate() {
        for key in unknown(Some(step), &STEP_KEYS) {
            in_steps.entry(key).or_default().push(k);
        }
    }
    for (key, at) in in_steps {
        let place = match at.as_slice() {
            [one] => format!("`steps[{one}]`"),
            [first, ..] => format!("`steps[{first}]` and {} more steps", at.len() - 1),
            [] => continue,
        };
        warnings.push(format!("unknown key `{key}` in {place} ignored (a typo?)"));
    }
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Trace {
        Trace {
            format: TRACE_FORMAT.into(),
            solver: "test".into(),
            problem: "p".into(),
            theta_from: DVector::from_vec(vec![0.0]),
            theta_to: DVector::from_vec(vec![1.0]),
            initial: TracePoint {
                active_set: ActiveSet::empty(),
                z: DVector::from_vec(vec![0.0, 0.0]),
                lambda: DVector::zeros(0),
            },
            steps: vec![
                TraceStep {
                    tau_from: 0.0,
                    tau_to: 0.5,
                    active_set: ActiveSet::empty(),
                    z: DVector::from_vec(vec![0.5, 0.0]),
                    lambda: DVector::zeros(0),
                    event: TraceEvent::Added { row: 3 },
                },
                TraceStep {
                    tau_from: 0.5,
                    tau_to: 1.0,
                    active_set: ActiveSet::from_rows([3]),
                    z: DVector::from_vec(vec![0.5, 0.0]),
                    lambda: DVector::from_vec(vec![0.5]),
                    event: TraceEvent::Reached,
                },
            ],
        }
    }

    #[test]
    fn json_shape_is_stable() {
        let t = sample();
        let text = serde_json::to_string(&t).unwrap();
        assert!(
            text.contains(r#""event":{"kind":"added","row":3}"#),
            "{text}"
        );
        assert!(text.contains(r#""active_set":[3]"#));
        let back: Trace = serde_json::from_str(&text).unwrap();
        assert_eq!(back, t);
        back.validate(2, 1).unwrap();
    }

    #[test]
    fn unknown_keys_are_warned_about_not_rejected() {
        let mut v = serde_json::to_value(sample()).unwrap();
        v["colour"] = serde_json::json!("blue");
        v["initial"]["note"] = serde_json::json!(1);
        v["steps"][0]["why"] = serde_json::json!("x");
        v["steps"][1]["why"] = serde_json::json!("y");
        let (trace, warnings) = Trace::from_json_str_with_warnings(&v.to_string()).unwrap();
        assert_eq!(trace, sample());
        assert_eq!(
            warnings,
            vec![
                "unknown top-level key `colour` ignored (a typo?)",
                "unknown key `note` in `initial` ignored (a typo?)",
                "unknown key `why` in `steps[0]` and 1 more steps ignored (a typo?)",
            ]
        );
        let (_, none) =
            Trace::from_json_str_with_warnings(&serde_json::to_string(&sample()).unwrap()).unwrap();
        assert!(none.is_empty());
    }

    #[test]
    fn decreasing_tau_is_rejected() {
        let mut t = sample();
        t.steps[1].tau_from = 0.2;
        assert!(
            matches!(t.validate(2, 1), Err(ProblemError::Invalid { ref field, .. }) if field == "steps[1]")
        );
        let mut t = sample();
        t.steps[0].lambda = DVector::zeros(1);
        assert!(t.validate(2, 1).is_err());
    }
}
