//! `empc html partition.json [--trace trace.json ...] [--ns K] -o oass.html`:
//! the teaching page (see `crate::html`): the 2D partition, point queries,
//! straight homotopy paths with their facet crossings, saved OASS traces
//! with the verifier's verdict, and the real-time variant's sample
//! intervals. The file is self-contained and opens from disk.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use empc::trace::Trace;
use empc::Tolerances;
use empc_regions::Partition;
use empc_verify::VerifyError;

use crate::html::data::View;
use crate::html::{self, colors, data, PageData};
use crate::output::{bad_input, failed, parse_vector, CliError};

#[derive(Args)]
pub struct HtmlArgs {
    /// A partition file (empc-partition-v1, from `empc regions -o`).
    pub partition: PathBuf,
    /// Saved homotopy traces (empc-trace-v1) to draw and verify.
    #[arg(long = "trace", num_args = 1..)]
    pub traces: Vec<PathBuf>,
    /// Sample intervals of the real-time variant the page starts with
    /// (1 = the plain OASS step; the page lets the reader change it).
    #[arg(long, default_value_t = 1)]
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
    let tol = Tolerances::default();
    if args.ns == 0 {
        return Err(bad_input(anyhow::anyhow!(
            "--ns: at least one sample interval"
        )));
    }
    let partition = Partition::read(&args.partition).map_err(bad_input)?;
    if let Some(warning) = partition.incomplete_warning() {
        eprintln!("{warning}");
    }
    let p = partition.problem.problem.p();
    let view = view(&args, p)?;
    if partition.regions.is_empty() {
        return Err(bad_input(anyhow::anyhow!(
            "{}: the partition has no regions",
            args.partition.display()
        )));
    }
    let mut traces = Vec::with_capacity(args.traces.len());
    for path in &args.traces {
        let trace = Trace::read(path).map_err(bad_input)?;
        let name = file_name(path);
        if trace.theta_from.len() == p
            && trace.theta_to.len() == p
            && !(view.contains(&trace.theta_from, &tol) && view.contains(&trace.theta_to, &tol))
        {
            return Err(bad_input(anyhow::anyhow!(
                "{}: the trace's path leaves the plane of --slice/--at (its fixed coordinates differ from --at)",
                path.display()
            )));
        }
        let entry =
            data::trace_data(&partition, trace, &name, args.ns, &tol).map_err(|e| match e {
                VerifyError::Problem(_) => bad_input(anyhow::Error::new(e).context(format!(
                    "{}: the trace does not fit the partition's problem",
                    path.display()
                ))),
                other => failed(other),
            })?;
        println!("{name}: {}", entry.verdict.summary);
        traces.push(entry);
    }
    let title = args.title.clone().unwrap_or_else(|| {
        let name = &partition.problem.name;
        if name.is_empty() {
            "OASS across the critical regions".to_string()
        } else {
            format!("OASS across the critical regions of {name}")
        }
    });
    let page = PageData {
        title,
        partition: partition.to_value(),
        colors: colors::region_colors(&partition),
        ns: args.ns,
        traces,
        view,
    };
    let text = html::render(&page);
    std::fs::write(&args.output, text)
        .map_err(|e| failed(anyhow::anyhow!("{}: {e}", args.output.display())))?;
    println!(
        "page written to {} ({} regions, {} traces)",
        args.output.display(),
        partition.regions.len(),
        page.traces.len()
    );
    Ok(ExitCode::SUCCESS)
}
