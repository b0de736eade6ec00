//! `bodymark`: the command-line program. Glue only: parse arguments, call the library crates,
//! print results, pick exit codes. Every command lives in `commands/<name>.rs`.

mod commands;

use clap::{Parser, Subcommand};

/// Find and name anatomical landmarks on 3D human body meshes and scans.
///
/// Reads PLY, OBJ, OFF and STL in any units and orientation. Run `bodymark detect scan.ply`
/// to place the 44 catalog landmarks with the built-in model.
#[derive(Parser, Debug)]
#[command(
    name = "bodymark",
    version,
    propagate_version = true,
    arg_required_else_help = true,
    after_help = commands::output::EXIT_CODES
)]
struct Cli {
    #[command(flatten)]
    global: commands::Global,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print what a mesh holds: size, components, holes, defects, area, volume, units and up-axis guesses.
    Info(commands::info::Args),
    /// Convert between mesh formats, optionally repairing and resampling.
    Convert(commands::convert::Args),
    /// Find landmarks on a mesh (or every mesh of a directory).
    Detect(commands::detect::Args),
    /// Anthropometric measurements (ISO 8559-1 / ISO 7250-1) of a body scan, or of every mesh of a directory.
    Measure(commands::measure::Args),
    /// Fit the body model to a scan: a watertight fitted body, its parameters, landmarks and dense correspondence.
    Fit(commands::fit::Args),
    /// Train a landmarker or the segmentation model on a dataset directory.
    Train(commands::train::Args),
    /// Score predicted landmarks against ground truth and write a report.
    Eval(commands::eval::Args),
    /// Leave-subjects-out cross-validation of a method on a dataset.
    Cv(commands::cv::Args),
    /// Put several evaluation reports in one table and one PCK plot.
    Compare(commands::compare::Args),
    /// Segment a body into the 14 parts.
    Segment(commands::segment::Args),
    /// Move a body into its own body frame (up, front, subject's left).
    Align(commands::align::Args),
    /// Make the landmarks of a capture's frames consistent: no limb trading sides between frames.
    Sequence(commands::sequence::Args),
    /// Make synthetic bodies with exact landmarks and parts.
    Synth(commands::synth::Args),
    /// Draw a shaded picture of a mesh with landmarks and parts.
    Render(commands::render::Args),
    /// Per-vertex descriptors (HKS, SI-HKS, WKS, ADF, curvature, SDF, geodesic circles) as CSV.
    Describe(commands::describe::Args),
    /// Smallest eigenvalues (and eigenvectors) of the Laplace–Beltrami operator.
    Eigen(commands::eigen::Args),
    /// Geodesic distances from a vertex.
    Geodesic(commands::geodesic::Args),
    /// Bending-invariant canonical form (MDS of geodesic distances).
    Canonical(commands::canonical::Args),
    /// Time the core primitives, optionally beside the Python peers.
    Bench(commands::bench::Args),
    /// List the landmarking methods, landmark sets and landmarks.
    Methods(commands::methods::Args),
    /// An interactive 3D viewer and landmark editor in one offline HTML page (or pages for a dataset).
    View(commands::view::Args),
}

fn main() {
    let cli = Cli::parse();
    cli.global.init_logging();
    let g = &cli.global;
    let result = match cli.command {
        Command::Info(a) => commands::info::run(a, g),
        Command::Convert(a) => commands::convert::run(a, g),
        Command::Detect(a) => commands::detect::run(a, g),
        Command::Measure(a) => commands::measure::run(a, g),
        Command::Fit(a) => commands::fit::run(a, g),
        Command::Train(a) => commands::train::run(a, g),
        Command::Eval(a) => commands::eval::run(a, g),
        Command::Cv(a) => commands::cv::run(a, g),
        Command::Compare(a) => commands::compare::run(a, g),
        Command::Segment(a) => commands::segment::run(a, g),
        Command::Align(a) => commands::align::run(a, g),
        Command::Sequence(a) => commands::sequence::run(a, g),
        Command::Synth(a) => commands::synth::run(a, g),
        Command::Render(a) => commands::render::run(a, g),
        Command::Describe(a) => commands::describe::run(a, g),
        Command::Eigen(a) => commands::eigen::run(a, g),
        Command::Geodesic(a) => commands::geodesic::run(a, g),
        Command::Canonical(a) => commands::canonical::run(a, g),
        Command::Bench(a) => commands::bench::run(a, g),
        Command::Methods(a) => commands::methods::run(a, g),
        Command::View(a) => commands::view::run(a, g),
    };
    let result = result.and_then(|()| Ok(commands::output::stdout_flush()?));
    if let Err(e) = result {
        // A closed standard output (`| head`) ends the program quietly, as in ripgrep.
        if commands::output::is_broken_pipe(&e) {
            std::process::exit(0);
        }
        for line in commands::output::error_lines(&e) {
            eprintln!("{line}");
        }
        std::process::exit(commands::exit_code(&e));
    }
}
