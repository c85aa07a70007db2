//! `empc plot partition.json -o fig.svg|fig.png`: draws a partition
//! (empc-partition-v1) with its regions filled and labelled, the parameter
//! set's outline, the infeasible part hatched, and OASS traces
//! (empc-trace-v1) over it: `--trace` for one homotopy per control cycle,
//! `--interval-trace` for the sample intervals of one cycle in the paper's
//! real-time variant. For p > 2 it draws the slice through `--at` spanned by
//! the `--slice` coordinates.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use empc::trace::Trace;
use empc_plot::overlay::sample_interval_paths;
use empc_plot::{
    output_kind, path_from_trace, render_file, ColorBy, LabelMode, OutputKind, PartitionScene,
    PlotError, PlotOptions, SceneOptions, Slice, TraceOverlayOptions,
};
use empc_regions::{Partition, RegionsError};

use crate::output::{bad_input, failed, parse_vector, CliError};

#[derive(Clone, Copy, ValueEnum)]
pub enum LabelArg {
    Id,
    ActiveSet,
    None,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ColorArg {
    /// A palette colour per region; neighbours differ.
    Region,
    /// The optimal cost inside each region.
    Cost,
    /// The first entry of the optimal z (the first input).
    U0,
    /// The number of active constraints.
    ActiveCount,
}

#[derive(Args)]
pub struct PlotArgs {
    /// A partition file (empc-partition-v1, as `empc regions -o` writes).
    pub partition: PathBuf,
    /// The picture to write: .svg or .png.
    #[arg(short, long)]
    pub output: PathBuf,
    /// What to write inside each region.
    #[arg(long, value_enum, default_value = "id")]
    pub label: LabelArg,
    /// How to fill the regions.
    #[arg(long, value_enum, default_value = "region")]
    pub color: ColorArg,
    /// An OASS trace (empc-trace-v1) drawn as a solid path; repeat for
    /// consecutive control cycles.
    #[arg(long = "trace", value_name = "TRACE")]
    pub traces: Vec<PathBuf>,
    /// A trace of one sample interval of the real-time variant, drawn
    /// dotted; repeat, in order, for the intervals of one cycle.
    #[arg(long = "interval-trace", value_name = "TRACE")]
    pub interval_traces: Vec<PathBuf>,
    /// The control cycle the interval traces belong to (for the labels
    /// x(i|t)).
    #[arg(long, default_value_t = 1)]
    pub cycle: usize,
    /// The two parameter coordinates to draw (0-based), e.g. `0,2`.
    #[arg(long, value_name = "I,J")]
    pub slice: Option<String>,
    /// The point the slice goes through (all p coordinates).
    #[arg(long, value_name = "THETA", allow_hyphen_values = true)]
    pub at: Option<String>,
    /// Picture width in pixels.
    #[arg(long, default_value_t = 1200)]
    pub width: u32,
    /// Picture height in pixels.
    #[arg(long, default_value_t = 900)]
    pub height: u32,
    /// Title (default: the problem's name and the region count).
    #[arg(long)]
    pub title: Option<String>,
    /// Leave out the legend panel.
    #[arg(long)]
    pub no_legend: bool,
}

/// Pictures smaller than this are not legible.
const MIN_SIZE: (u32, u32) = (200, 150);
/// Larger than this is almost surely a typo (and a huge allocation).
const MAX_SIDE: u32 = 10_000;

pub fn run(args: PlotArgs) -> Result<ExitCode, CliError> {
    // 1. Arguments that need no file.
    output_kind(&args.output).map_err(bad_input)?;
    if args.width < MIN_SIZE.0
        || args.height < MIN_SIZE.1
        || args.width > MAX_SIDE
        || args.height > MAX_SIDE
    {
        return Err(bad_input(anyhow::anyhow!(
            "--width/--height: {}x{} is outside {}x{} .. {MAX_SIDE}x{MAX_SIDE}",
            args.width,
            args.height,
            MIN_SIZE.0,
            MIN_SIZE.1
        )));
    }
    let partition = Partition::read(&args.partition).map_err(|e| match e {
        RegionsError::Io { .. } | RegionsError::Format { .. } | RegionsError::Problem(_) => {
            bad_input(e)
        }
        other => failed(other),
    })?;
    if let Some(warning) = partition.incomplete_warning() {
        eprintln!("{warning}");
    }
    let qp = &partition.problem.problem;
    let slice = parse_slice(args.slice.as_deref(), args.at.as_deref(), qp.p())?;
    let axes = slice.as_ref().map_or((0, 1), |s| s.axes);

    // 2. The scene, then the traces over it.
    let options = SceneOptions {
        label: match args.label {
            LabelArg::Id => LabelMode::Id,
            LabelArg::ActiveSet => LabelMode::ActiveSet,
            LabelArg::None => LabelMode::None,
        },
        color: match args.color {
            ColorArg::Region => ColorBy::Region,
            ColorArg::Cost => ColorBy::Cost,
            ColorArg::U0 => ColorBy::Input(0),
            ColorArg::ActiveCount => ColorBy::ActiveCount,
        },
        slice,
        title: args.title.clone(),
    };
    let mut scene = PartitionScene::from_partition(&partition, &options).map_err(plot_error)?;
    let read_trace = |path: &PathBuf| -> Result<Trace, CliError> {
        let trace = Trace::read(path).map_err(bad_input)?;
        trace
            .validate(qp.n(), qp.p())
            .map_err(|e| bad_input(anyhow::anyhow!("{}: {e}", path.display())))?;
        Ok(trace)
    };
    let count = args.traces.len();
    for (k, path) in args.traces.iter().enumerate() {
        let trace = read_trace(path)?;
        let overlay = TraceOverlayOptions {
            axes,
            name: "OASS homotopy (one per control cycle)".into(),
            start_label: Some(if count == 1 {
                "x(t)".to_string()
            } else {
                format!("x({})", k + 1)
            }),
            end_label: (k + 1 == count).then(|| {
                if count == 1 {
                    "x(t+1)".to_string()
                } else {
                    format!("x({})", k + 2)
                }
            }),
            ..Default::default()
        };
        scene
            .paths
            .push(path_from_trace(&trace, &overlay).map_err(plot_error)?);
    }
    if !args.interval_traces.is_empty() {
        let traces = args
            .interval_traces
            .iter()
            .map(read_trace)
            .collect::<Result<Vec<_>, _>>()?;
        let name = format!("sample intervals of cycle {}", args.cycle);
        scene.paths.extend(
            sample_interval_paths(&traces, args.cycle, axes, &name, 6).map_err(plot_error)?,
        );
    }

    // 3. Draw.
    let plot = PlotOptions {
        color: options.color_mode(&partition.problem),
        width: args.width,
        height: args.height,
        legend: !args.no_legend,
        ..Default::default()
    };
    render_file(&scene, &plot, &args.output).map_err(plot_error)?;
    let kind = match output_kind(&args.output).map_err(bad_input)? {
        OutputKind::Svg => "SVG",
        OutputKind::Png => "PNG",
    };
    println!(
        "wrote {} ({kind}, {}x{}): {} regions, {} paths",
        args.output.display(),
        args.width,
        args.height,
        scene.cells.len(),
        scene.paths.len()
    );
    Ok(ExitCode::SUCCESS)
}

/// Scene problems are the user's input; drawing and writing failures are not.
fn plot_error(e: PlotError) -> CliError {
    match e {
        PlotError::InvalidScene { .. } => bad_input(e),
        other => failed(other),
    }
}

/// `--slice i,j` with `--at theta`: required together for p > 2, optional
/// for p = 2.
fn parse_slice(slice: Option<&str>, at: Option<&str>, p: usize) -> Result<Option<Slice>, CliError> {
    match (slice, at) {
        _ if p < 2 => Err(bad_input(anyhow::anyhow!(
            "the parameter has {p} coordinate: its partition is a set of intervals, and `empc plot` needs p >= 2"
        ))),
        (None, None) if p == 2 => Ok(None),
        (None, None) => Err(bad_input(anyhow::anyhow!(
            "the parameter has {p} coordinates: pass --slice I,J (two of 0..{}) and --at THETA ({p} numbers)",
            p.saturating_sub(1)
        ))),
        (Some(_), None) | (None, Some(_)) => Err(bad_input(anyhow::anyhow!("--slice and --at go together"))),
        (Some(s), Some(a)) => {
            let parts: Vec<Result<usize, _>> = s.split(',').map(|x| x.trim().parse::<usize>()).collect();
            let axes = match parts.as_slice() {
                [Ok(i), Ok(j)] if *i < p && *j < p && i != j => (*i, *j),
                _ => {
                    return Err(bad_input(anyhow::anyhow!(
                        "--slice: expected two different coordinates below p = {p}, like `0,1`, got `{s}`"
                    )))
                }
            };
            let at = parse_vector("--at", a)?;
            if at.len() != p {
                return Err(bad_input(anyhow::anyhow!("--at: expected {p} numbers, got {}", at.len())));
            }
            Ok(Some(Slice { axes, at }))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slice_arguments() {
        assert!(parse_slice(None, None, 2).unwrap().is_none());
        assert!(matches!(
            parse_slice(None, None, 1),
            Err(CliError::BadInput(_))
        ));
        assert!(matches!(
            parse_slice(None, None, 3),
            Err(CliError::BadInput(_))
        ));
        assert!(matches!(
            parse_slice(Some("0,1"), None, 3),
            Err(CliError::BadInput(_))
        ));
        assert!(matches!(
            parse_slice(Some("0,0"), Some("1,2,3"), 3),
            Err(CliError::BadInput(_))
        ));
        assert!(matches!(
            parse_slice(Some("0,3"), Some("1,2,3"), 3),
            Err(CliError::BadInput(_))
        ));
        assert!(matches!(
            parse_slice(Some("0,2"), Some("1,2"), 3),
            Err(CliError::BadInput(_))
        ));
        let s = parse_slice(Some("0, 2"), Some("1,-2,3"), 3)
            .unwrap()
            .unwrap();
        assert_eq!(s.axes, (0, 2));
        assert_eq!(s.at.as_slice(), &[1.0, -2.0, 3.0]);
    }
}
