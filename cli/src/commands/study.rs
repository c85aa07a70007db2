//! `empc study formulations`: the paper's 2D example under every reading of
//! the formulation grid of `empc::traffic::formulations` (N, P, R scale,
//! cycle row, state steps, e, hard or soft), each enumerated by the graph
//! exploration of `empc_regions`, in parallel over the grid (rayon, one
//! exploration per thread). Prints every formulation's region count and
//! marks those equal to the target (the paper's Fig. 4 shows 44 regions).
//! An exploration that fails or leaves facets unresolved is reported in the
//! table and makes the exit code 1.

use std::process::ExitCode;

use clap::{Args, Subcommand};
use empc::mpc::condense;
use empc::traffic::formulations::{grid, Formulation};
use empc_regions::{explore, ExploreOptions, RegionsError};
use rayon::prelude::*;
use serde::Serialize;

use crate::output::{bad_input, print_json, CliError, EXIT_CHECK_FAILED};

#[derive(Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub study: StudyCommand,
}

#[derive(Subcommand)]
pub enum StudyCommand {
    /// Region counts of the paper's 2D example over the formulation grid.
    Formulations(FormulationsArgs),
}

#[derive(Args)]
pub struct FormulationsArgs {
    /// The region count to look for (the paper's Fig. 4 has 44 cells).
    #[arg(long, default_value_t = 44)]
    pub target: usize,
    /// Only these horizons of the grid (comma-separated); all when absent.
    #[arg(long, value_delimiter = ',')]
    pub horizons: Vec<usize>,
    /// Print the study as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// How one formulation's enumeration ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// Every facet resolved: `regions` is the partition's size.
    Complete,
    /// No x(0) in the box gives a feasible QP (0 regions).
    EmptyFeasibleSet,
    /// Some facets could not be crossed: `regions` is a lower bound.
    Incomplete { unresolved_facets: usize },
    /// The condensing or the enumeration failed.
    Failed { error: String },
}

#[derive(Debug, Clone, Serialize)]
pub struct FormulationRow {
    #[serde(flatten)]
    pub formulation: Formulation,
    pub regions: usize,
    pub outcome: Outcome,
    pub equals_target: bool,
}

#[derive(Debug, Serialize)]
pub struct FormulationStudy {
    pub target: usize,
    pub formulations: usize,
    pub rows: Vec<FormulationRow>,
    /// Indices (into `rows`) of the complete enumerations equal to the target.
    pub matches: Vec<usize>,
    /// When nothing matches: the complete enumerations nearest the target.
    pub nearest: Vec<usize>,
}

pub fn run(args: StudyArgs) -> Result<ExitCode, CliError> {
    match args.study {
        StudyCommand::Formulations(args) => formulations(args),
    }
}

fn formulations(args: FormulationsArgs) -> Result<ExitCode, CliError> {
    let all = grid();
    for &h in &args.horizons {
        if !all.iter().any(|f| f.horizon == h) {
            return Err(bad_input(anyhow::anyhow!(
                "--horizons: {h} is not a horizon of the grid (2, 3, 4, 5)"
            )));
        }
    }
    let chosen: Vec<Formulation> = all
        .into_iter()
        .filter(|f| args.horizons.is_empty() || args.horizons.contains(&f.horizon))
        .collect();
    let rows: Vec<FormulationRow> = chosen
        .par_iter()
        .map(|f| count_regions(f, args.target))
        .collect();
    let matches: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].equals_target).collect();
    let nearest = if matches.is_empty() {
        nearest_rows(&rows, args.target)
    } else {
        Vec::new()
    };
    let study = FormulationStudy {
        target: args.target,
        formulations: rows.len(),
        rows,
        matches,
        nearest,
    };
    if args.json {
        print_json(&study)?;
    } else {
        print!("{}", markdown(&study));
    }
    let all_complete = study
        .rows
        .iter()
        .all(|r| matches!(r.outcome, Outcome::Complete | Outcome::EmptyFeasibleSet));
    Ok(if all_complete {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_CHECK_FAILED)
    })
}

/// Condenses and enumerates one formulation (one thread).
fn count_regions(f: &Formulation, target: usize) -> FormulationRow {
    let result = f
        .spec()
        .and_then(|spec| condense(&spec))
        .map_err(RegionsError::from)
        .and_then(|qp| explore(&qp, &ExploreOptions::default()));
    let (regions, outcome) = match result {
        Ok(p) if p.stats.unresolved_facets == 0 => (p.regions.len(), Outcome::Complete),
        Ok(p) => (
            p.regions.len(),
            Outcome::Incomplete {
                unresolved_facets: p.stats.unresolved_facets,
            },
        ),
        Err(RegionsError::EmptyFeasibleSet) => (0, Outcome::EmptyFeasibleSet),
        Err(e) => (
            0,
            Outcome::Failed {
                error: e.to_string(),
            },
        ),
    };
    FormulationRow {
        formulation: *f,
        regions,
        equals_target: outcome == Outcome::Complete && regions == target,
        outcome,
    }
}

/// The complete enumerations at the smallest distance from the target.
fn nearest_rows(rows: &[FormulationRow], target: usize) -> Vec<usize> {
    let distance = |r: &FormulationRow| r.regions.abs_diff(target);
    let complete = || {
        (0..rows.len())
            .filter(move |&i| rows[i].outcome == Outcome::Complete && rows[i].regions > 0)
    };
    let Some(best) = complete().map(|i| distance(&rows[i])).min() else {
        return Vec::new();
    };
    complete().filter(|&i| distance(&rows[i]) == best).collect()
}

fn markdown(study: &FormulationStudy) -> String {
    let mut md = format!(
        "# Formulation study: the paper's 2D example, {} formulations, target {} regions\n\n",
        study.formulations, study.target
    );
    md.push_str("| N | P | R scale | cycle row | state steps | e | constraints | regions | |\n");
    md.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for r in &study.rows {
        let f = &r.formulation;
        let count = match &r.outcome {
            Outcome::Complete => r.regions.to_string(),
            Outcome::EmptyFeasibleSet => "0 (empty)".into(),
            Outcome::Incomplete { unresolved_facets } => {
                format!(">= {} ({unresolved_facets} facets unresolved)", r.regions)
            }
            Outcome::Failed { error } => format!("failed: {error}"),
        };
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            f.horizon,
            f.terminal.name(),
            f.r_scale,
            if f.cycle_equality { "=" } else { "<=" },
            f.state_steps.name(),
            f.e,
            if f.soft { "soft" } else { "hard" },
            count,
            if r.equals_target { "= target" } else { "" }
        ));
    }
    md.push('\n');
    if study.matches.is_empty() {
        md.push_str(&format!(
            "No formulation gives exactly {} regions. Nearest:\n\n",
            study.target
        ));
        for &i in &study.nearest {
            let r = &study.rows[i];
            md.push_str(&format!("- {} : {} regions\n", r.formulation, r.regions));
        }
    } else {
        md.push_str(&format!(
            "{} formulation(s) give exactly {} regions:\n\n",
            study.matches.len(),
            study.target
        ));
        for &i in &study.matches {
            md.push_str(&format!("- {}\n", study.rows[i].formulation));
        }
    }
    md
}
