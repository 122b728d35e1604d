//! `kinatlas analyze`: a mechanism's motion, transmission, forces and tolerance band over
//! its circuit.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::{read_bounded, read_path, MAX_TASK_BYTES};
use kinatlas::library::output::OutputKind;
use kinatlas::report::analysis::analysis_svg;
use kinatlas::task::analyze::AnalyzeRequest;
use kinatlas::task::Limits;

use super::output::{check_outputs, print, write_drawing};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct AnalyzeArgs {
    /// Mechanism file (JSON): a linkage in the general form, a mechanism object, or an
    /// answer document (`query path --json`, `synth fourbar --json`, ...).
    file: PathBuf,
    #[command(flatten)]
    request: AnalyzeRequest,
    /// A path task (CSV or JSON) whose points are timed on the circuit [default: the
    /// document's own `points`, if any].
    #[arg(long, value_name = "FILE")]
    task: Option<PathBuf>,
    /// Print one JSON document instead of the summary.
    #[arg(long)]
    json: bool,
    /// Also draw speed, acceleration, transmission angle and torque against the input
    /// angle, and the curve with its tolerance band, to this SVG file.
    #[arg(long, value_name = "OUT")]
    plot: Option<PathBuf>,
}

pub fn run(args: &AnalyzeArgs, out: &mut impl Write) -> Result<()> {
    let mut inputs = vec![args.file.as_path()];
    inputs.extend(args.task.as_deref());
    check_outputs(&[args.plot.as_deref()], OutputKind::Drawing, &inputs)?;
    let bytes = read_bounded(&args.file, MAX_TASK_BYTES, "mechanism file")?;
    let document: serde_json::Value = serde_json::from_slice(&bytes)
        .with_context(|| format!("{}: not a JSON document", args.file.display()))?;
    let task = args.task.as_deref().map(read_path).transpose()?;
    let analysis = args
        .request
        .analyze(&document, &args.file, task, &Limits::cli())
        .with_context(|| format!("cannot analyse {}", args.file.display()))?;
    if let Some(plot) = &args.plot {
        write_drawing(plot, &analysis_svg(&analysis))?;
    }
    print(out, args.json, &analysis, || analysis.to_table())
}
