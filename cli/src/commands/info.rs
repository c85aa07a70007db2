//! `empc info FILE`: dimensions, conditioning and parameter sets of an mpQP.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use empc::mpqp::SUMMARY_RADIUS_CAP;
use empc::{RowKind, Tolerances};
use serde::Serialize;

use crate::errors::{self, plural};
use crate::output::{print_json, CliError};
use crate::progress::Progress;

#[derive(Args)]
pub struct InfoArgs {
    /// An mpqp-v1 file (problem or sequence).
    pub file: PathBuf,
    /// Print a JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// The exact condition number of H from a symmetric eigensolver (O(n^3)
    /// with a large constant); by default H above 200 x 200 gets an
    /// estimate from its Cholesky factor.
    #[arg(long)]
    pub exact_condition: bool,
}

#[derive(Serialize)]
struct Info {
    name: String,
    n: usize,
    m: usize,
    p: usize,
    q: usize,
    equalities: usize,
    parameter_only_rows: Vec<usize>,
    always_true_rows: Vec<usize>,
    condition_number_h: f64,
    /// False when `condition_number_h` is an estimate (a lower bound).
    condition_number_exact: bool,
    parameter_set: SetInfo,
    feasible_parameter_set: SetInfo,
    thetas: Option<usize>,
    warnings: Vec<String>,
}

#[derive(Serialize)]
struct SetInfo {
    empty: bool,
    bounded: Option<bool>,
    chebyshev_center: Option<Vec<f64>>,
    chebyshev_radius: Option<f64>,
}

pub fn run(args: InfoArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    let file = errors::read_problem(&args.file, &tol)?;
    let qp = &file.problem;
    // The condition estimate and the lifted LP of the feasible parameter set
    // take seconds to minutes on large problems (a dense LP of m + q rows).
    let progress = Progress::new("info", None);
    progress.message("condition number of H");
    let (condition, exact) = if args.exact_condition {
        (qp.condition_number(), true)
    } else {
        qp.condition_number_estimate()
    };
    let set_info = |s: Option<empc::mpqp::ParameterSetSummary>| match s {
        Some(s) => SetInfo {
            empty: false,
            bounded: Some(s.bounded),
            chebyshev_center: Some(s.center),
            chebyshev_radius: Some(s.radius),
        },
        None => SetInfo {
            empty: true,
            bounded: None,
            chebyshev_center: None,
            chebyshev_radius: None,
        },
    };
    let info = Info {
        name: file.name.clone(),
        n: qp.n(),
        m: qp.m(),
        p: qp.p(),
        q: qp.q(),
        equalities: qp
            .row_kinds()
            .iter()
            .filter(|k| **k == RowKind::Equality)
            .count(),
        parameter_only_rows: qp.parameter_only_rows().collect(),
        always_true_rows: qp.always_true_rows().collect(),
        condition_number_h: condition,
        condition_number_exact: exact,
        parameter_set: set_info(qp.parameter_set_summary(SUMMARY_RADIUS_CAP, &tol)),
        feasible_parameter_set: {
            progress.message(format!(
                "feasible parameter set (an LP of {} rows, {} columns)",
                qp.m() + qp.q(),
                qp.n() + qp.p() + 1
            ));
            set_info(qp.feasible_parameter_summary(SUMMARY_RADIUS_CAP, &tol))
        },
        thetas: file.thetas.as_ref().map(|t| t.len()),
        warnings: file.warnings.clone(),
    };
    progress.finish();
    // Same rule as every command: a problem infeasible for every theta is
    // bad input, after the description is printed.
    let verdict = if info.feasible_parameter_set.empty {
        Err(errors::empty_feasible_set(&args.file))
    } else {
        Ok(ExitCode::SUCCESS)
    };
    if args.json {
        print_json(&info)?;
        return verdict;
    }
    println!(
        "problem          {}",
        if info.name.is_empty() {
            "(unnamed)"
        } else {
            &info.name
        }
    );
    println!("variables n      {}", info.n);
    println!(
        "constraints m    {} ({} equalities)",
        info.m, info.equalities
    );
    println!("parameters p     {}", info.p);
    println!("parameter rows q {}", info.q);
    println!(
        "cond(H)          {:.3e}{}",
        info.condition_number_h,
        if info.condition_number_exact {
            ""
        } else {
            " (estimate, a lower bound; --exact-condition for the exact value)"
        }
    );
    if !info.parameter_only_rows.is_empty() {
        println!(
            "parameter-only rows of G (zero rows, moved to the feasible parameter set): {:?}",
            info.parameter_only_rows
        );
    }
    if !info.always_true_rows.is_empty() {
        println!(
            "always-true rows of G (zero rows, ignored): {:?}",
            info.always_true_rows
        );
    }
    for (label, s) in [
        ("parameter set        ", &info.parameter_set),
        ("feasible param. set  ", &info.feasible_parameter_set),
    ] {
        if s.empty {
            println!("{label}empty");
        } else {
            println!(
                "{label}nonempty, {}, Chebyshev radius {:.4}{} at {:?}",
                if s.bounded == Some(true) {
                    "bounded"
                } else {
                    "unbounded"
                },
                s.chebyshev_radius.unwrap_or(0.0),
                if label.starts_with("feasible") {
                    " (lower bound)"
                } else {
                    ""
                },
                s.chebyshev_center
                    .as_deref()
                    .unwrap_or(&[])
                    .iter()
                    .map(|x| (x * 1e4).round() / 1e4)
                    .collect::<Vec<_>>()
            );
        }
    }
    if let Some(k) = info.thetas {
        println!(
            "sequence         {}",
            plural(k, "parameter vector", "parameter vectors")
        );
    }
    verdict
}
