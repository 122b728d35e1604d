//! The command line: clap structs holding the raw arguments, one file per command turning
//! them into the library's options, making one library call and printing its answer.

mod analyze;
mod build;
mod compare;
mod describe;
mod hull;
mod info;
mod library;
mod output;
mod query_motion;
mod query_path;
mod separation;
mod serve;
mod shards;
mod synth;
mod synth_6r;
mod verify;

use std::io::Write;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// Task-centred mechanism design: match a task path or motion against a library of
/// mechanically realizable constraint curves.
#[derive(Parser)]
#[command(name = "kinatlas", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a path's four Fourier descriptors and its amplitude and phase spectra.
    ///
    /// Example: kinatlas describe library/examples/table6.2-closed.csv --json
    Describe(describe::DescribeArgs),
    /// Build a library from a preset (written atomically: an interrupted build leaves any
    /// previous library at the destination intact), one shard of it, or a shard set; or
    /// count the yield table that lets a shard generate only its own range.
    ///
    /// Example: kinatlas build --preset tiny --out tiny.sqlite
    ///
    /// Example: kinatlas build --preset tiny --shards 4 --out tiny-set.toml
    ///
    /// Example: kinatlas build --preset tiny --count-yields all --out tiny.yields.json
    Build(build::BuildArgs),
    /// Shard sets: write a manifest of shard files built one by one.
    #[command(subcommand)]
    Shards(shards::ShardsCommand),
    /// Show what a library holds: format version, families and counts, descriptor kinds,
    /// build parameters.
    ///
    /// Example: kinatlas info --library tiny.sqlite --json
    Info(info::InfoArgs),
    /// Check a library in full: SQLite integrity, schema, entry counts per family, every
    /// tree's checksum, and a seeded sample of entries regenerated and re-described against
    /// their stored descriptors and trees. A library that passes shows as verified in
    /// `info`; a damaged one exits with status 1.
    ///
    /// Example: kinatlas verify --library tiny.sqlite
    Verify(verify::VerifyArgs),
    /// Query the library with a task.
    #[command(subcommand)]
    Query(QueryCommand),
    /// Synthesize a mechanism for a task.
    #[command(subcommand)]
    Synth(SynthCommand),
    /// Compare the four descriptor kinds by measurement (chapter 9): a seeded, labelled
    /// benchmark of perturbed constraint curves matched against a reference set per
    /// descriptor and harmonic count (top-1 and top-10 family accuracy, parameter error,
    /// contrast, accuracy against noise, query time); optionally retrieval through a
    /// library's k-d trees, and the descriptor error maps of Figs. 9.9–9.12.
    ///
    /// Example: kinatlas compare --cases 10 --plot accuracy.svg --maps maps --motion library/examples/table9.1-control-positions.csv
    Compare(compare::CompareArgs),
    /// Serve the JSON API and the web app (path, motion, synthesis and library pages) on a
    /// local port; every API answer is the document the CLI prints with --json.
    ///
    /// Example: kinatlas serve --library tiny.sqlite --addr 127.0.0.1:7878
    Serve(serve::ServeArgs),
    /// The extreme displacements of a set of poses: the vertices of their convex hull in
    /// the image space (chapter 4.2).
    ///
    /// Example: kinatlas hull library/examples/table8.2-control-positions.csv --json
    Hull(hull::HullArgs),
    /// The pose of a Bézier or B-spline motion nearest to a fixed displacement, by convex
    /// hulls and subdivision (chapter 4.4), with the estimate after each level.
    ///
    /// Example: kinatlas separation library/examples/ch4.4-bezier-gripper.csv --obstacle 2.5,1.8,0.9 --plot separation.png
    Separation(separation::SeparationArgs),
    /// A mechanism over its circuit at a constant input speed: the traced point's
    /// position, velocity and acceleration, the timing of a task's points, every loop's
    /// transmission angle, the input torque and link forces holding a static load, and the
    /// tolerance band (how far the path moves when every dimension is made within ±D).
    ///
    /// Example: kinatlas analyze library/examples/crank-rocker-mechanism.json --load 0,-10 --tolerance 0.01 --plot analysis.svg
    Analyze(analyze::AnalyzeArgs),
}

#[derive(Subcommand)]
enum QueryCommand {
    /// Mechanisms whose point traces a path: ranked, with real dimensions, placed in the
    /// path's coordinates.
    ///
    /// Example: kinatlas query path library/examples/table6.2-closed.csv --svg fit.svg
    Path(query_path::QueryPathArgs),
    /// Mechanisms whose coupler follows a motion: error maps of the body's points against
    /// every constraint family, the best points refined by least squares, pairs of them
    /// assembled into 1-dof mechanisms and verified through the motion.
    ///
    /// With --lines, also the body lines that stay tangent to a circle or an ellipse or
    /// pass through a fixed point (chapter 10), and cranks paired with those lines.
    ///
    /// Example: kinatlas query motion library/examples/table8.2-control-positions.csv --bspline 100
    ///
    /// Example: kinatlas query motion library/examples/ch10.6-tangent-lines-motion.csv --lines
    Motion(query_motion::QueryMotionArgs),
}

#[derive(Subcommand)]
enum SynthCommand {
    /// Four-bars whose coupler point follows a time-prescribed path (chapter 6): the
    /// points are at equal steps of the input angle over the input range.
    ///
    /// Example: kinatlas synth fourbar library/examples/table6.2-closed.csv --json
    Fourbar(synth::FourbarArgs),
    /// Planar 6R closed chains for a motion (chapter 5): each of its two 3R chains has a
    /// constraint manifold (a pair of sheared hyperboloids) that must contain the motion's
    /// image curve; the tightest ones are found, ranked and verified by inverse kinematics.
    ///
    /// Example: kinatlas synth 6r library/examples/ch5-table5.2-positions.csv --plot plots
    #[command(name = "6r")]
    SixR(synth_6r::SixRArgs),
}

/// Runs the command, printing its answer to `out`.
pub fn run(cli: &Cli, out: &mut impl Write) -> Result<()> {
    match &cli.command {
        Command::Describe(args) => describe::run(args, out),
        Command::Build(args) => build::run(args, out),
        Command::Shards(command) => shards::run(command, out),
        Command::Info(args) => info::run(args, out),
        Command::Verify(args) => verify::run(args, out),
        Command::Query(QueryCommand::Path(args)) => query_path::run(args, out),
        Command::Query(QueryCommand::Motion(args)) => query_motion::run(args, out),
        Command::Synth(SynthCommand::Fourbar(args)) => synth::run_fourbar(args, out),
        Command::Synth(SynthCommand::SixR(args)) => synth_6r::run(args, out),
        Command::Compare(args) => compare::run(args, out),
        Command::Serve(args) => serve::run(args, out),
        Command::Hull(args) => hull::run(args, out),
        Command::Separation(args) => separation::run(args, out),
        Command::Analyze(args) => analyze::run(args, out),
    }
}
