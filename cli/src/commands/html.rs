//! `empc html partition.json [--trace trace.json ...] [--ns K] -o oass.html`:
//! the teaching page (see `empc_plot::html`): the 2D partition, point queries,
//! straight homotopy paths with their facet crossings, saved OASS traces
//! with the verifier's verdict, and the real-time variant's sample
//! intervals. The file is self-contained and opens from disk.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use empc::Tolerances;
use empc_plot::html::{self, PageError, PageOptions, View, MAX_NS};

use crate::atomic;
use crate::errors::{self, plural};
use crate::output::{bad_input, bounded, failed, parse_vector, CliError, EXIT_CHECK_FAILED};

#[derive(Args)]
pub struct HtmlArgs {
    /// A partition file (empc-partition-v1, from `empc regions -o`).
    pub partition: PathBuf,
    /// A saved homotopy trace (empc-trace-v1) to draw and verify; repeat
    /// the flag for several (one value per flag, as in `plot`). A trace that
    /// fails verification is shown with its verdict and makes the exit 1.
    #[arg(long = "trace", value_name = "TRACE")]
    pub traces: Vec<PathBuf>,
    /// Sample intervals of the real-time variant the page starts with
    /// (1 = the plain OASS step; the page lets the reader change it).
    #[arg(long, default_value_t = 1, value_parser = bounded::<1, MAX_NS>)]
    pub ns: usize,
    /// For p > 2: the two coordinates to draw, `i,j` (counted from 0).
    #[arg(long, requires = "at")]
    pub slice: Option<String>,
    /// For p > 2: the point whose other coordinates fix the plane.
    #[arg(long, requires = "slice", allow_hyphen_values = true)]
    pub at: Option<String>,
    /// The page's title (default: the problem's name).
    #[arg(long)]
    pub title: Option<String>,
    /// Where to write the page.
    #[arg(short, long)]
    pub output: PathBuf,
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into(),
    )
}

/// The plane to draw: all of it for p = 2 (unless --slice picks the axes),
/// a slice through --at for p > 2.
fn view(args: &HtmlArgs, p: usize) -> Result<View, CliError> {
    let Some(slice) = &args.slice else {
        if p == 2 {
            return Ok(View {
                axes: [0, 1],
                at: None,
            });
        }
        return Err(bad_input(anyhow::anyhow!(
            "the parameter has p = {p} coordinates: the page draws a plane; choose two coordinates and a point to slice through (--slice i,j --at theta)"
        )));
    };
    let axes: Vec<usize> = slice
        .split(',')
        .map(|s| s.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad_input(anyhow::anyhow!("--slice: expected `i,j`, got `{slice}`")))?;
    if axes.len() != 2 || axes[0] == axes[1] || axes.iter().any(|&a| a >= p) {
        return Err(bad_input(anyhow::anyhow!(
            "--slice: two different coordinates below p = {p} (counted from 0), got `{slice}`"
        )));
    }
    let at = parse_vector("--at", args.at.as_deref().unwrap_or_default())?;
    if at.len() != p {
        return Err(bad_input(anyhow::anyhow!(
            "--at: {p} entries expected, got {}",
            at.len()
        )));
    }
    Ok(View {
        axes: [axes[0], axes[1]],
        at: Some(at.iter().copied().collect()),
    })
}

pub fn run(args: HtmlArgs) -> Result<ExitCode, CliError> {
    atomic::refuse_overwriting_inputs(
        "-o",
        &args.output,
        std::iter::once(args.partition.as_path()).chain(args.traces.iter().map(PathBuf::as_path)),
    )?;
    let partition = errors::read_partition(&args.partition)?;
    let p = partition.problem.problem.p();
    let view = view(&args, p)?;
    let mut traces = Vec::with_capacity(args.traces.len());
    for path in &args.traces {
        traces.push((file_name(path), errors::read_trace(path)?));
    }
    let options = PageOptions {
        title: args.title.clone(),
        ns: args.ns,
        view: Some(view),
        tolerances: Tolerances::default(),
    };
    let page = html::build_page(&partition, traces, &options).map_err(|e| {
        // Name the file the user gave, not only the name the page lists.
        let message = match &e {
            PageError::NoRegions => format!("{}: {e}", args.partition.display()),
            _ => e.to_string(),
        };
        if e.is_bad_input() {
            bad_input(anyhow::anyhow!(errors::one_line(&message)))
        } else {
            failed(anyhow::anyhow!(errors::one_line(&message)))
        }
    })?;
    for t in &page.traces {
        println!("{}: {}", t.name, t.verdict.summary);
    }
    let text = html::render(&page);
    atomic::write_bytes(&args.output, text)?;
    println!(
        "page written to {} ({}, {})",
        args.output.display(),
        plural(partition.regions.len(), "region", "regions"),
        plural(page.traces.len(), "trace", "traces")
    );
    let failing: Vec<&str> = page
        .traces
        .iter()
        .filter(|t| !t.verdict.ok)
        .map(|t| t.name.as_str())
        .collect();
    if failing.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    eprintln!(
        "error: {} failed verification: {} (the page shows the verdict)",
        plural(failing.len(), "trace", "traces"),
        failing.join(", ")
    );
    Ok(ExitCode::from(EXIT_CHECK_FAILED))
}
