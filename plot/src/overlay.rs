//! Homotopy paths as overlays: an `empc-trace-v1` trace becomes the polyline
//! theta(tau) through the end of every step, projected on two parameter
//! coordinates, with a breakpoint wherever the active set changes, annotated
//! with the rows that entered (`+7`) or left (`-3`). Several events at one
//! tau (consecutive steps of zero length) make one breakpoint. A trace that
//! ends early (infeasible QP ahead, change budget spent) ends its path there
//! with a distinct marker.
//!
//! The real-time variant of the paper (its Section 3.2 and Fig. 4) splits
//! one control cycle into sample intervals, each with its own homotopy; its
//! traces become one dotted sub-path each ([`sample_interval_paths`]).

use empc::trace::{Trace, TraceEvent};

use super::{Breakpoint, BreakpointKind, PathOverlay, PathStyle, PlotError};

/// How to turn a trace into an overlay.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceOverlayOptions {
    /// The parameter coordinates drawn as x and y.
    pub axes: (usize, usize),
    pub style: PathStyle,
    /// Legend entry.
    pub name: String,
    pub start_label: Option<String>,
    pub end_label: Option<String>,
}

impl Default for TraceOverlayOptions {
    fn default() -> Self {
        Self {
            axes: (0, 1),
            style: PathStyle::Homotopy,
            name: "OASS homotopy".into(),
            start_label: None,
            end_label: None,
        }
    }
}

/// The overlay of one trace.
pub fn path_from_trace(
    trace: &Trace,
    options: &TraceOverlayOptions,
) -> Result<PathOverlay, PlotError> {
    let p = trace.theta_from.len();
    let (i, j) = options.axes;
    if i >= p || j >= p || trace.theta_to.len() != p {
        return Err(PlotError::invalid(
            "trace",
            format!(
                "axes ({i}, {j}) need a parameter with more than {} entries; theta_from has {p}, theta_to {}",
                i.max(j),
                trace.theta_to.len()
            ),
        ));
    }
    let at = |tau: f64| {
        let theta = trace.theta_at(tau);
        [theta[i], theta[j]]
    };
    let mut points = vec![at(0.0)];
    let mut breakpoints: Vec<Breakpoint> = Vec::new();
    // The tau of the last breakpoint, to merge events at one tau.
    let mut last_tau: Option<f64> = None;
    for step in &trace.steps {
        let here = at(step.tau_to);
        if points.last() != Some(&here) {
            points.push(here);
        }
        let (text, kind, rows) = match &step.event {
            TraceEvent::Added { row } => (format!("+{row}"), BreakpointKind::Change, vec![*row]),
            TraceEvent::Removed { row } => (format!("-{row}"), BreakpointKind::Change, vec![*row]),
            TraceEvent::Infeasible { rows } => {
                let list: Vec<String> = rows.iter().map(|r| r.to_string()).collect();
                let text = match list.len() {
                    0 => "infeasible beyond here".to_string(),
                    1 => format!("infeasible beyond here (row {})", list[0]),
                    _ => format!("infeasible beyond here (rows {})", list.join(", ")),
                };
                (text, BreakpointKind::Infeasible, rows.clone())
            }
            TraceEvent::Interrupted => (
                "stopped (budget spent)".to_string(),
                BreakpointKind::Interrupted,
                Vec::new(),
            ),
            TraceEvent::Reached => continue,
        };
        match (last_tau, breakpoints.last_mut()) {
            (Some(t), Some(bp)) if t == step.tau_to => {
                bp.text = format!("{}, {text}", bp.text);
                bp.rows.extend(rows);
                // An ending outranks a change at the same point.
                if kind != BreakpointKind::Change {
                    bp.kind = kind;
                }
            }
            _ => breakpoints.push(Breakpoint {
                at: here,
                text,
                kind,
                rows,
            }),
        }
        last_tau = Some(step.tau_to);
    }
    // A path that stops early never reaches theta_to: the stop's own label
    // marks where it ends, not the target's.
    let stopped = breakpoints
        .last()
        .is_some_and(|b| b.kind != BreakpointKind::Change);
    Ok(PathOverlay {
        name: options.name.clone(),
        points,
        breakpoints,
        style: options.style,
        start_label: options.start_label.clone(),
        end_label: if stopped {
            None
        } else {
            options.end_label.clone()
        },
    })
}

/// The sub-paths of one control cycle in the real-time variant: trace k is
/// the homotopy of sample interval k + 1. The first sub-path starts at
/// `x(t)`; with at most `label_limit` intervals every interval end is
/// labelled `x(i|t)`, otherwise only the last, as `x(t+1)`.
pub fn sample_interval_paths(
    traces: &[Trace],
    cycle: usize,
    axes: (usize, usize),
    name: &str,
    label_limit: usize,
) -> Result<Vec<PathOverlay>, PlotError> {
    let n = traces.len();
    traces
        .iter()
        .enumerate()
        .map(|(k, trace)| {
            let interval = k + 1;
            let end_label = if n <= label_limit && interval < n {
                Some(format!("x({interval}|{cycle})"))
            } else if interval == n {
                Some(format!("x({})", cycle + 1))
            } else {
                None
            };
            path_from_trace(
                trace,
                &TraceOverlayOptions {
                    axes,
                    style: PathStyle::SampleInterval { cycle, interval },
                    name: name.to_string(),
                    start_label: (k == 0).then(|| format!("x({cycle})")),
                    end_label,
                },
            )
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use empc::trace::{TracePoint, TraceStep, TRACE_FORMAT};
    use empc::ActiveSet;
    use nalgebra::DVector;

    fn step(tau_from: f64, tau_to: f64, event: TraceEvent) -> TraceStep {
        TraceStep {
            tau_from,
            tau_to,
            active_set: ActiveSet::empty(),
            z: DVector::zeros(1),
            lambda: DVector::zeros(0),
            event,
        }
    }

    /// theta from (0, 0) to (10, 20): row 3 enters at 0.25, at 0.5 row 3
    /// leaves and row 5 enters, then the target.
    pub(crate) fn sample_trace() -> Trace {
        Trace {
            format: TRACE_FORMAT.into(),
            solver: "test".into(),
            problem: String::new(),
            theta_from: DVector::from_vec(vec![0.0, 0.0]),
            theta_to: DVector::from_vec(vec![10.0, 20.0]),
            initial: TracePoint {
                active_set: ActiveSet::empty(),
                z: DVector::zeros(1),
                lambda: DVector::zeros(0),
            },
            steps: vec![
                step(0.0, 0.25, TraceEvent::Added { row: 3 }),
                step(0.25, 0.5, TraceEvent::Removed { row: 3 }),
                step(0.5, 0.5, TraceEvent::Added { row: 5 }),
                step(0.5, 1.0, TraceEvent::Reached),
            ],
        }
    }

    #[test]
    fn events_at_one_tau_merge() {
        let path = path_from_trace(&sample_trace(), &TraceOverlayOptions::default()).unwrap();
        assert_eq!(
            path.points,
            vec![[0.0, 0.0], [2.5, 5.0], [5.0, 10.0], [10.0, 20.0]]
        );
        assert_eq!(path.breakpoints.len(), 2);
        assert_eq!(path.breakpoints[0].text, "+3");
        assert_eq!(path.breakpoints[1].text, "-3, +5");
        assert_eq!(path.breakpoints[1].rows, vec![3, 5]);
        assert_eq!(path.breakpoints[1].at, [5.0, 10.0]);
    }

    #[test]
    fn early_end_and_bad_axes() {
        let mut t = sample_trace();
        t.steps.truncate(1);
        t.steps.push(step(
            0.25,
            0.75,
            TraceEvent::Infeasible { rows: vec![1, 2] },
        ));
        let path = path_from_trace(&t, &TraceOverlayOptions::default()).unwrap();
        assert_eq!(path.points.last(), Some(&[7.5, 15.0]));
        assert_eq!(path.breakpoints[1].kind, BreakpointKind::Infeasible);
        assert_eq!(
            path.breakpoints[1].text,
            "infeasible beyond here (rows 1, 2)"
        );
        assert_eq!(path.breakpoints[1].rows, vec![1, 2]);
        // The path stops short of theta_to: no target label at its end.
        let labelled = TraceOverlayOptions {
            end_label: Some("x(t+1)".into()),
            ..Default::default()
        };
        assert_eq!(path_from_trace(&t, &labelled).unwrap().end_label, None);
        let bad = TraceOverlayOptions {
            axes: (0, 2),
            ..Default::default()
        };
        assert!(path_from_trace(&t, &bad).is_err());
    }

    #[test]
    fn sample_intervals_are_labelled() {
        let traces = vec![sample_trace(), sample_trace(), sample_trace()];
        let paths = sample_interval_paths(&traces, 4, (0, 1), "real-time", 5).unwrap();
        assert_eq!(paths.len(), 3);
        assert_eq!(paths[0].start_label.as_deref(), Some("x(4)"));
        assert_eq!(paths[1].end_label.as_deref(), Some("x(2|4)"));
        assert_eq!(paths[2].end_label.as_deref(), Some("x(5)"));
        assert_eq!(
            paths[2].style,
            PathStyle::SampleInterval {
                cycle: 4,
                interval: 3
            }
        );
        let few = sample_interval_paths(&traces, 4, (0, 1), "real-time", 2).unwrap();
        assert_eq!(few[1].end_label, None);
    }
}
