//! `empc export c PARTITION -o mpc_law.h`: the explicit law as a
//! header-only C99 evaluator (see `empc_regions::export_c`);
//! `empc export tree PARTITION -o OUT.json`: the partition with its search
//! tree stored (`search_tree`, docs/formats.md).
//!
//! Both build the search tree when the partition file has none and print its
//! size: hyperplanes, nodes, depth and the worst-case comparisons of one
//! evaluation.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Subcommand};
use empc::Tolerances;
use empc_regions::export_c::{c_header, valid_prefix, CExport};
use empc_regions::{Partition, TreeStats};
use serde::Serialize;

use crate::output::{bad_input, failed, print_json, CliError};

#[derive(Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    pub target: ExportTarget,
}

#[derive(Subcommand)]
pub enum ExportTarget {
    /// A header-only C99 evaluator of the law: the search tree plus the affine laws.
    C(ExportCArgs),
    /// The partition file with its point-location search tree stored.
    Tree(ExportTreeArgs),
}

#[derive(Args)]
pub struct ExportCArgs {
    /// A partition file (empc-partition-v1).
    pub partition: PathBuf,
    /// The header to write.
    #[arg(short, long, default_value = "mpc_law.h")]
    pub output: PathBuf,
    /// Use `float` instead of `double`.
    #[arg(long)]
    pub float: bool,
    /// Prefix of every C identifier.
    #[arg(long, default_value = "mpc_law")]
    pub prefix: String,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct ExportTreeArgs {
    /// A partition file (empc-partition-v1).
    pub partition: PathBuf,
    /// The partition file to write (may be the input).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Summary {
    output: String,
    bytes: usize,
    regions: usize,
    tree: TreeStats,
}

pub fn run(args: ExportArgs) -> Result<ExitCode, CliError> {
    match args.target {
        ExportTarget::C(a) => export_c(a),
        ExportTarget::Tree(a) => export_tree(a),
    }
}

/// The partition with its tree (read, or built now).
fn with_tree(path: &Path, tol: &Tolerances) -> Result<Partition, CliError> {
    let mut partition = Partition::read(path).map_err(bad_input)?;
    if partition.tree.is_none() {
        partition.build_tree(tol);
    }
    Ok(partition)
}

fn report(summary: &Summary, json: bool) -> Result<ExitCode, CliError> {
    if json {
        print_json(summary)?;
    } else {
        let t = &summary.tree;
        println!("wrote {} ({} bytes)", summary.output, summary.bytes);
        println!(
            "search tree: {} regions, {} hyperplanes, {} nodes ({} leaves, at most {} regions a leaf), depth {}",
            summary.regions, t.hyperplanes, t.nodes, t.leaves, t.max_leaf_regions, t.depth
        );
        println!(
            "worst case {} comparisons per evaluation; built with {} LPs in {:.3} s",
            t.worst_case_comparisons, t.lps, t.build_seconds
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn export_c(args: ExportCArgs) -> Result<ExitCode, CliError> {
    if !valid_prefix(&args.prefix) {
        return Err(bad_input(anyhow::anyhow!(
            "--prefix: `{}` is not a C identifier (an ASCII letter, then letters, digits or _)",
            args.prefix
        )));
    }
    let tol = Tolerances::default();
    let partition = with_tree(&args.partition, &tol)?;
    let tree = partition.tree.as_ref().expect("built above");
    let options = CExport {
        float: args.float,
        prefix: args.prefix.clone(),
    };
    let header = c_header(&partition, tree, &options, &tol);
    std::fs::write(&args.output, &header)
        .map_err(|e| failed(anyhow::anyhow!("{}: {e}", args.output.display())))?;
    report(
        &Summary {
            output: args.output.display().to_string(),
            bytes: header.len(),
            regions: partition.regions.len(),
            tree: tree.stats().clone(),
        },
        args.json,
    )
}

fn export_tree(args: ExportTreeArgs) -> Result<ExitCode, CliError> {
    let tol = Tolerances::default();
    let partition = with_tree(&args.partition, &tol)?;
    let text = partition.to_json() + "\n";
    std::fs::write(&args.output, &text)
        .map_err(|e| failed(anyhow::anyhow!("{}: {e}", args.output.display())))?;
    report(
        &Summary {
            output: args.output.display().to_string(),
            bytes: text.len(),
            regions: partition.regions.len(),
            tree: partition
                .tree
                .as_ref()
                .expect("built above")
                .stats()
                .clone(),
        },
        args.json,
    )
}
