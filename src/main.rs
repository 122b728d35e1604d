//! The `kinatlas` command line: a thin layer over the library.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};

use indicatif::{ProgressBar, ProgressStyle};
use kinatlas::atlas::{default_library_path, Atlas};
use kinatlas::build::{build, BuildEvent, BuildSummary};
use kinatlas::compare::CompareOptions;
use kinatlas::describe::{describe, Closure};
use kinatlas::descriptor::DescriptorOptions;
use kinatlas::input::read_path;
use kinatlas::preset::Preset;
use kinatlas::synth::{synthesize, Start, SynthOptions, Timing};

/// Task-centred mechanism design: match a task path or motion against a library of
/// mechanically realizable constraint curves.
#[derive(Parser)]
#[command(name = "kinatlas", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a path's four Fourier descriptors and its amplitude and phase spectra.
    ///
    /// Example: kinatlas describe library/examples/table6.2-closed.csv --json
    Describe(DescribeArgs),
    /// Build a library from a preset (written atomically: an interrupted build leaves any
    /// previous library at the destination intact).
    ///
    /// Example: kinatlas build --preset tiny --out tiny.sqlite
    Build(BuildArgs),
    /// Show what a library holds: format version, families and counts, descriptor kinds,
    /// build parameters.
    ///
    /// Example: kinatlas info --library tiny.sqlite --json
    Info(InfoArgs),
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
    Compare(CompareArgs),
}

#[derive(Args)]
struct CompareArgs {
    /// Also measure retrieval through this library's k-d trees (at its harmonic count).
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// Benchmark cases per family and noise level.
    #[arg(long, value_name = "N", default_value_t = CompareOptions::default().cases)]
    cases: usize,
    /// Seed of the benchmark and the reference set; the same seed gives the same numbers.
    #[arg(long, value_name = "S", default_value_t = CompareOptions::default().seed)]
    seed: u64,
    /// Harmonic counts to measure, comma separated.
    #[arg(long, value_name = "LIST", default_value = "3,5,8")]
    harmonics: String,
    /// Reference entries per family (circle and line have one).
    #[arg(long, value_name = "N", default_value_t = CompareOptions::default().references)]
    references: usize,
    /// Noise levels, percent of the RMS radius, comma separated.
    #[arg(long, value_name = "LIST", default_value = "0,0.5,1,2,5")]
    noise: String,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Write an SVG chart of top-1 accuracy against noise per descriptor to this file.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Write the 4 x 4 descriptor error maps (constraints by rows, descriptors by columns)
    /// of the --motion into this folder as descriptor-maps.png.
    #[arg(long, value_name = "DIR", requires = "motion")]
    maps: Option<PathBuf>,
    /// Motion of the maps: control positions of a periodic B-spline motion (chapter 9.7
    /// uses library/examples/table9.1-control-positions.csv).
    #[arg(long, value_name = "FILE")]
    motion: Option<PathBuf>,
    /// Poses the B-spline motion is sampled at.
    #[arg(long, value_name = "N", default_value_t = 100)]
    bspline: usize,
    /// Body region of the maps.
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        value_delimiter = ',',
        allow_negative_numbers = true,
        default_value = "-6,-3,6,3"
    )]
    region: Vec<f64>,
    /// Grid points per side of the maps.
    #[arg(long, default_value_t = 100)]
    grid: usize,
    /// Harmonics of the maps' descriptors (chapter 9.7: the three lowest).
    #[arg(long, value_name = "H", default_value_t = 3)]
    map_harmonics: usize,
}

#[derive(Subcommand)]
enum QueryCommand {
    /// Mechanisms whose point traces a path: ranked, with real dimensions, placed in the
    /// path's coordinates.
    ///
    /// Example: kinatlas query path library/examples/table6.2-closed.csv --svg fit.svg
    Path(QueryPathArgs),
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
    Motion(QueryMotionArgs),
}

#[derive(Args)]
struct QueryMotionArgs {
    /// Motion file: CSV `x,y,theta` (`theta_deg` in the header for degrees) or JSON
    /// {"poses": [[x, y, theta], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Library file [default: $KINATLAS_LIBRARY or the default library path, built on first use].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Treat the poses as control positions of a uniform rational cubic B-spline motion
    /// (chapter 2.4; periodic unless --open) sampled at N poses.
    #[arg(long, value_name = "N")]
    bspline: Option<usize>,
    /// Treat the motion as open, overriding detection (B-spline motions: not periodic).
    #[arg(long, conflicts_with = "closed")]
    open: bool,
    /// Treat the motion as closed (periodic), overriding detection.
    #[arg(long)]
    closed: bool,
    /// Body region of the error maps, moving frame [default: a square of half-side 3 x
    /// the motion size about the frame origin].
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    region: Option<Vec<f64>>,
    /// Grid points per side of the error maps.
    #[arg(long, default_value_t = 100)]
    grid: usize,
    /// Descriptor whose k-d tree gives each body point's candidates.
    #[arg(long, default_value = "position", value_parser = ["position", "centroid-distance", "curvature", "cumulative-angle"])]
    descriptor: String,
    /// Number of mechanisms.
    #[arg(short = 'k', default_value_t = 10)]
    k: usize,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Write the error maps (one PNG per family) and a picture of the best points'
    /// trajectories and spectra into this folder (with --lines, the line maps too).
    #[arg(long, value_name = "DIR")]
    maps: Option<PathBuf>,
    /// Also identify line constraints: body lines tangent to circles or ellipses, or
    /// through fixed points, by error map, explicit and implicit least squares.
    #[arg(long)]
    lines: bool,
}

#[derive(Args)]
struct QueryPathArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Library file [default: $KINATLAS_LIBRARY or the default library path, built on first use].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Treat the path as open (a portion to follow), overriding detection.
    #[arg(long, conflicts_with = "closed")]
    open: bool,
    /// Treat the path as closed, overriding detection.
    #[arg(long)]
    closed: bool,
    /// Descriptor whose k-d tree gives the candidates.
    #[arg(long, default_value = "position", value_parser = ["position", "centroid-distance", "curvature", "cumulative-angle"])]
    descriptor: String,
    /// Number of results.
    #[arg(short = 'k', default_value_t = 5)]
    k: usize,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    json: bool,
    /// Also draw the task and the results into this SVG file.
    #[arg(long)]
    svg: Option<PathBuf>,
}

#[derive(Args)]
struct BuildArgs {
    /// Preset: tiny (seconds; what tests use), default (1,000,000 four-bar curves), large
    /// (10,000,000); see library/presets/.
    #[arg(long, default_value = "default")]
    preset: String,
    /// Library file to write [default: the default library path for `default`, the same
    /// folder with the preset's name otherwise].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Print the summary as one JSON document.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct InfoArgs {
    /// Library file [default: $KINATLAS_LIBRARY or the default library path].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Print one JSON document.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum SynthCommand {
    /// Four-bars whose coupler point follows a time-prescribed path (chapter 6): the
    /// points are at equal steps of the input angle over the input range.
    ///
    /// Example: kinatlas synth fourbar library/examples/table6.2-closed.csv --json
    Fourbar(FourbarArgs),
}

#[derive(Args)]
struct FourbarArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Treat the path as open, overriding detection.
    #[arg(long, conflicts_with = "closed")]
    open: bool,
    /// Treat the path as closed (input range 2π), overriding detection.
    #[arg(long)]
    closed: bool,
    /// How the points are timed: at equal input-angle steps as given, or re-spaced at
    /// equal arc-length steps (when the timing is unknown).
    #[arg(long, value_enum, default_value_t = TimingArg::InputAngle)]
    timing: TimingArg,
    /// Input range of an open path, radians (default π; a closed path spans 2π).
    #[arg(long, value_name = "RAD")]
    range: Option<f64>,
    /// Harmonic order of the Fourier fits.
    #[arg(long, value_name = "P", default_value_t = SynthOptions::default().harmonics)]
    harmonics: usize,
    /// Largest ratio between any two links.
    #[arg(long, value_name = "K", default_value_t = SynthOptions::default().kmax)]
    kmax: f64,
    /// Search start: annealing, the direct grid search, or library candidates.
    #[arg(long, value_enum, default_value_t = MethodArg::Anneal)]
    method: MethodArg,
    /// Number of distinct designs to report.
    #[arg(short = 'k', value_name = "N", default_value_t = SynthOptions::default().results)]
    k: usize,
    /// Seed of the annealing generator.
    #[arg(long, default_value_t = SynthOptions::default().seed)]
    seed: u64,
    /// Library for --method library [default: $KINATLAS_LIBRARY or the default library,
    /// built on first use].
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Also draw the best design and the task to this SVG file.
    #[arg(long, value_name = "OUT")]
    svg: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum TimingArg {
    InputAngle,
    ArcLength,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    Anneal,
    Grid,
    Library,
}

#[derive(Args)]
struct DescribeArgs {
    /// Path file: CSV `x,y` (header optional) or JSON {"points": [[x, y], ...]}; `-` reads stdin.
    file: PathBuf,
    /// Treat the path as open (double traced), overriding detection.
    #[arg(long, conflicts_with = "closed")]
    open: bool,
    /// Treat the path as closed, overriding detection.
    #[arg(long)]
    closed: bool,
    /// Arc-length samples of the closed curve (even).
    #[arg(long, default_value_t = DescriptorOptions::default().samples)]
    samples: usize,
    /// Harmonics per descriptor.
    #[arg(long, default_value_t = DescriptorOptions::default().harmonics)]
    harmonics: usize,
    /// Print one JSON document instead of tables.
    #[arg(long)]
    json: bool,
}

fn closure_flag(open: bool, closed: bool) -> Option<bool> {
    match (open, closed) {
        (true, _) => Some(false),
        (_, true) => Some(true),
        _ => None,
    }
}

fn run_describe(args: &DescribeArgs, out: &mut impl Write) -> Result<()> {
    let points = read_path(&args.file)?;
    let options = DescriptorOptions {
        samples: args.samples,
        harmonics: args.harmonics,
    };
    let closure = Closure::of(&points, closure_flag(args.open, args.closed));
    let description = describe(&points, closure, &options)
        .with_context(|| format!("cannot describe {}", args.file.display()))?;
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &description)?;
        writeln!(out)?;
    } else {
        write!(out, "{}", description.to_table())?;
    }
    Ok(())
}

/// Where a preset's library goes by default.
fn preset_path(preset: &str) -> PathBuf {
    let default = default_library_path();
    if preset == "default" {
        default
    } else {
        default.with_file_name(format!(
            "{preset}-v{}.sqlite",
            kinatlas::store::FORMAT_VERSION
        ))
    }
}

/// Builds `preset` into `out` with a progress bar on stderr.
fn build_with_progress(
    preset: &Preset,
    out: &std::path::Path,
    threads: Option<usize>,
) -> Result<BuildSummary> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:>24} [{bar:32}] {human_pos}/{human_len} {per_sec} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let on_event = |event: BuildEvent<'_>| match event {
        BuildEvent::Family { name, expected } => {
            bar.reset();
            bar.set_length(expected.unwrap_or(0) as u64);
            bar.set_message(name.to_string());
        }
        BuildEvent::Entries(n) => bar.set_position(n as u64),
        BuildEvent::Indexing(kind) => {
            bar.set_length(0);
            bar.set_message(format!("indexing {kind}"));
        }
    };
    let summary = pool
        .install(|| build(preset, out, &on_event))
        .with_context(|| format!("cannot build {}", out.display()))?;
    bar.finish_and_clear();
    Ok(summary)
}

fn run_build(args: &BuildArgs, out: &mut impl Write) -> Result<()> {
    if args.threads == Some(0) {
        anyhow::bail!("--threads must be at least 1");
    }
    let preset = Preset::named(&args.preset)?;
    let file = args
        .out
        .clone()
        .unwrap_or_else(|| preset_path(&args.preset));
    let summary = build_with_progress(&preset, &file, args.threads)?;
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &summary)?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "built {} (preset {}) in {:.1} s on {} threads: {} entries, {:.1} MB",
            summary.file.display(),
            summary.preset,
            summary.seconds,
            summary.threads,
            summary.entries,
            summary.bytes as f64 / 1e6
        )?;
        for f in &summary.families {
            writeln!(out, "  {:<12} {:>10}", f.name, f.entries)?;
        }
    }
    Ok(())
}

/// Opens a library; the default one is built first (with a progress bar) if it does not exist.
fn open_library(given: &Option<PathBuf>) -> Result<Atlas> {
    let file = given.clone().unwrap_or_else(default_library_path);
    if given.is_none() && !file.exists() {
        eprintln!(
            "kinatlas: no library at {} yet; building the default library once (about a minute)",
            file.display()
        );
        build_with_progress(&Preset::named("default")?, &file, None)?;
    }
    Ok(Atlas::open(&file)?)
}

fn run_query_path(args: &QueryPathArgs, out: &mut impl Write) -> Result<()> {
    if args.k == 0 {
        anyhow::bail!("-k must be at least 1");
    }
    let points = read_path(&args.file)?;
    let atlas = open_library(&args.library)?;
    let options = kinatlas::query::PathQueryOptions {
        closed: closure_flag(args.open, args.closed),
        descriptor: args.descriptor.parse()?,
        results: args.k,
        ..Default::default()
    };
    let report = kinatlas::query::query_path(&atlas, &points, &options)
        .with_context(|| format!("cannot query with {}", args.file.display()))?;
    if let Some(svg) = &args.svg {
        let drawn: Vec<(String, kinatlas::mechanism::Mechanism)> = report
            .results
            .iter()
            .take(3)
            .map(|r| {
                (
                    format!(
                        "{} {} fit {:.3}%",
                        r.rank,
                        r.mechanism.type_name(),
                        100.0 * r.fit_error
                    ),
                    r.mechanism.clone(),
                )
            })
            .collect();
        std::fs::write(
            svg,
            kinatlas::svg::path_svg(&points, report.query.closed, &drawn),
        )
        .with_context(|| format!("cannot write {}", svg.display()))?;
    }
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &report)?;
        writeln!(out)?;
    } else {
        write!(out, "{}", report.to_table())?;
    }
    Ok(())
}

/// The task motion of `query motion`: the poses as given, or the B-spline motion they
/// control sampled at `--bspline N` poses.
fn read_motion(args: &QueryMotionArgs) -> Result<kinatlas::motion::Motion> {
    use kinatlas::motion::{BSplineMotion, Motion};
    let poses = kinatlas::input::read_poses(&args.file)?;
    let flag = closure_flag(args.open, args.closed);
    let name = args.file.display();
    match args.bspline {
        Some(n) => {
            let spline = if flag.unwrap_or(true) {
                BSplineMotion::periodic(&poses)
            } else {
                BSplineMotion::open(&poses)
            }
            .with_context(|| format!("{name}: not the control positions of a B-spline motion"))?;
            Ok(spline
                .sample(n)
                .with_context(|| format!("{name}: cannot sample {n} poses"))?)
        }
        None => {
            let origins: Vec<_> = poses
                .iter()
                .map(|p| kinatlas::geom::Point::new(p.x, p.y))
                .collect();
            let closed = Closure::of(&origins, flag).closed;
            Ok(Motion::new(poses, closed).with_context(|| format!("{name}: not a motion"))?)
        }
    }
}

fn run_query_motion(args: &QueryMotionArgs, out: &mut impl Write) -> Result<()> {
    if args.k == 0 {
        anyhow::bail!("-k must be at least 1");
    }
    let region = match args.region.as_deref() {
        None => None,
        Some(&[x0, y0, x1, y1]) => Some([x0, y0, x1, y1]),
        Some(r) => anyhow::bail!("--region takes four numbers X0,Y0,X1,Y1, got {}", r.len()),
    };
    let motion = read_motion(args)?;
    let atlas = open_library(&args.library)?;
    let options = kinatlas::query::MotionQueryOptions {
        region,
        grid: args.grid,
        descriptor: args.descriptor.parse()?,
        results: args.k,
        lines: args.lines,
        ..Default::default()
    };
    let report = kinatlas::query::query_motion(&atlas, &motion, &options)
        .with_context(|| format!("cannot query with {}", args.file.display()))?;
    if let Some(dir) = &args.maps {
        let files = kinatlas::query::write_maps(&report, &motion, dir)
            .with_context(|| format!("cannot write the maps into {}", dir.display()))?;
        eprintln!(
            "kinatlas: wrote {} pictures into {}",
            files.len(),
            dir.display()
        );
    }
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &report)?;
        writeln!(out)?;
    } else {
        write!(out, "{}", report.to_table())?;
    }
    Ok(())
}

fn run_info(args: &InfoArgs, out: &mut impl Write) -> Result<()> {
    let file = args.library.clone().unwrap_or_else(default_library_path);
    let atlas = Atlas::open(&file)?;
    let info = atlas.info();
    if args.json {
        serde_json::to_writer_pretty(&mut *out, info)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "library      {}", info.file.display())?;
    writeln!(
        out,
        "format       v{} (kinatlas {})",
        info.format_version, info.kinatlas_version
    )?;
    writeln!(
        out,
        "size         {:.1} MB, built in {:.1} s",
        info.bytes as f64 / 1e6,
        info.build_seconds
    )?;
    let preset = info.preset["name"].as_str().unwrap_or("?");
    writeln!(
        out,
        "preset       {preset}: {}",
        info.preset["description"].as_str().unwrap_or("")
    )?;
    writeln!(
        out,
        "descriptors  {} samples, {} harmonics:",
        info.samples, info.harmonics
    )?;
    for d in &info.descriptors {
        writeln!(out, "  {:<18} v{}  {} dims", d.name, d.version, d.dims)?;
    }
    writeln!(out, "entries      {}", info.entries)?;
    for f in &info.families {
        writeln!(
            out,
            "  {:<12} {:>10}  {} v{}",
            f.name, f.entries, f.mechanism, f.version
        )?;
    }
    Ok(())
}

fn run_synth_fourbar(args: &FourbarArgs, out: &mut impl Write) -> Result<()> {
    let points = read_path(&args.file)?;
    let closed = closure_flag(args.open, args.closed);
    let start = match args.method {
        MethodArg::Anneal => Start::Anneal,
        MethodArg::Grid => Start::Grid,
        MethodArg::Library => {
            let atlas = open_library(&args.library)?;
            let closed = kinatlas::describe::Closure::of(&points, closed).closed;
            let seeds = kinatlas::synth::library_seeds(
                &atlas,
                &points,
                closed,
                kinatlas::synth::LIBRARY_RESULTS,
            )
            .with_context(|| {
                format!(
                    "cannot seed the synthesis from the library {}",
                    atlas.path().display()
                )
            })?;
            Start::Seeds(seeds)
        }
    };
    let options = SynthOptions {
        closed,
        timing: match args.timing {
            TimingArg::InputAngle => Timing::InputAngle,
            TimingArg::ArcLength => Timing::ArcLength,
        },
        input_range: args.range,
        harmonics: args.harmonics,
        kmax: args.kmax,
        start,
        results: args.k,
        seed: args.seed,
    };
    let synthesis = synthesize(&points, &options)
        .with_context(|| format!("cannot synthesize a four-bar for {}", args.file.display()))?;
    if let Some(svg) = &args.svg {
        std::fs::write(svg, synthesis.to_svg())
            .with_context(|| format!("cannot write {}", svg.display()))?;
    }
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &synthesis)?;
        writeln!(out)?;
    } else {
        write!(out, "{}", synthesis.to_table())?;
    }
    Ok(())
}

/// A comma-separated list of numbers, e.g. `3,5,8`.
fn parse_list<T: std::str::FromStr>(text: &str, what: &str) -> Result<Vec<T>> {
    text.split(',')
        .map(|t| {
            t.trim().parse().map_err(|_| {
                anyhow::anyhow!(
                    "{what}: `{t}` is not a number (expected a list such as {text:?} without it)"
                )
            })
        })
        .collect()
}

fn run_compare(args: &CompareArgs, out: &mut impl Write) -> Result<()> {
    let harmonics: Vec<usize> = parse_list(&args.harmonics, "--harmonics")?;
    if let Some(h) = harmonics.iter().find(|h| **h == 0) {
        anyhow::bail!("--harmonics: every harmonic count is at least 1, got {h}");
    }
    let noise: Vec<f64> = parse_list::<f64>(&args.noise, "--noise")?
        .into_iter()
        .map(|p| p / 100.0)
        .collect();
    let options = CompareOptions {
        cases: args.cases,
        seed: args.seed,
        harmonics,
        references: args.references,
        noise,
        ..Default::default()
    };
    options.validate()?;
    let region = match args.region.as_slice() {
        &[x0, y0, x1, y1] => [x0, y0, x1, y1],
        r => anyhow::bail!("--region takes four numbers X0,Y0,X1,Y1, got {}", r.len()),
    };
    let atlas = args
        .library
        .as_ref()
        .map(|f| Atlas::open(f).with_context(|| format!("cannot open {}", f.display())))
        .transpose()?;
    let report = kinatlas::compare::compare(&options, atlas.as_ref())?;
    if let Some(plot) = &args.plot {
        std::fs::write(plot, report.accuracy_svg())
            .with_context(|| format!("cannot write {}", plot.display()))?;
    }
    let mut maps_json = serde_json::Value::Null;
    let mut maps_table = String::new();
    if let (Some(dir), Some(file)) = (&args.maps, &args.motion) {
        let poses = kinatlas::input::read_poses(file)?;
        let motion = kinatlas::motion::BSplineMotion::periodic(&poses)
            .with_context(|| {
                format!(
                    "{}: not the control positions of a B-spline motion",
                    file.display()
                )
            })?
            .sample(args.bspline)
            .with_context(|| format!("{}: cannot sample {} poses", file.display(), args.bspline))?;
        let maps =
            kinatlas::compare::descriptor_maps(&motion, region, args.grid, args.map_harmonics)?;
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let png = dir.join("descriptor-maps.png");
        kinatlas::compare::write_maps_png(&png, &maps, region, args.grid)
            .with_context(|| format!("cannot write {}", png.display()))?;
        eprintln!("kinatlas: wrote {}", png.display());
        maps_json = serde_json::to_value(&maps)?;
        {
            use std::fmt::Write as _;
            writeln!(
                maps_table,
                "\ndescriptor maps of {} ({} harmonics): best point, its distance, the median distance\nand the contrast (median - best) / (median + best)",
                file.display(),
                args.map_harmonics
            )?;
            for m in &maps {
                match m.best {
                    Some((p, d)) => writeln!(
                        maps_table,
                        "  {:<8} {:<18} ({:>6.2}, {:>6.2})  {:.4}  {:.4}  {:.3}",
                        m.constraint.name(),
                        m.descriptor.name(),
                        p[0],
                        p[1],
                        d,
                        m.median.unwrap_or(f64::NAN),
                        m.contrast.unwrap_or(f64::NAN)
                    )?,
                    None => writeln!(
                        maps_table,
                        "  {:<8} {:<18} -",
                        m.constraint.name(),
                        m.descriptor.name()
                    )?,
                }
            }
        }
    }
    if args.json {
        let mut doc = serde_json::to_value(&report)?;
        if !maps_json.is_null() {
            doc["maps"] = maps_json;
        }
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
    } else {
        write!(out, "{}{maps_table}", report.to_table())?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let result = match &cli.command {
        Command::Describe(args) => run_describe(args, &mut out),
        Command::Build(args) => run_build(args, &mut out),
        Command::Info(args) => run_info(args, &mut out),
        Command::Query(QueryCommand::Path(args)) => run_query_path(args, &mut out),
        Command::Query(QueryCommand::Motion(args)) => run_query_motion(args, &mut out),
        Command::Synth(SynthCommand::Fourbar(args)) => run_synth_fourbar(args, &mut out),
        Command::Compare(args) => run_compare(args, &mut out),
    }
    .and_then(|()| out.flush().map_err(Into::into));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
