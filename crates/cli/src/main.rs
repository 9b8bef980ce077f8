//! `pathlab`: the headless front end of the pathlab renderer.

mod args;
mod bench;
mod bench_rays;
mod mis1d;
mod plot;
mod render;
mod report;

use clap::{Parser, Subcommand};

/// Monte Carlo path tracing on the CPU, to compare sampling strategies and MIS heuristics with
/// measured noise.
#[derive(Parser, Debug)]
#[command(name = "pathlab", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene to EXR or PNG, with the film's variance and statistics.
    Render(render::RenderArgs),
    /// Error against run time for several estimators, against a reference, as CSV, Markdown and a plot.
    Report(report::ReportArgs),
    /// The lecture's one-dimensional MIS example: a normal density against a uniform one, exactly.
    Mis1d(mis1d::Mis1dArgs),
    /// Measure samples and rays per second on a scene.
    Bench(bench::BenchArgs),
    /// Measure closest-hit and occlusion rays per second on deterministic rays (optionally dumped
    /// for bench/compare_embree.py).
    BenchRays(bench_rays::BenchRaysArgs),
    /// Time loading an OBJ: parse, scene assembly, BVH build.
    BenchLoad(bench_rays::BenchLoadArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let outcome = match &cli.command {
        Command::Render(args) => render::run(args),
        Command::Report(args) => report::run(args),
        Command::Mis1d(args) => mis1d::run(args),
        Command::Bench(args) => bench::run(args),
        Command::BenchRays(args) => bench_rays::run(args),
        Command::BenchLoad(args) => bench_rays::run_load(args),
    };
    match outcome {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {}", error_message(&error));
            std::process::ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line, each cause once: the renderer's errors already end
/// with the text of their source (an I/O error's "No such file or directory"), which a plain
/// `{:#}` would print a second time.
fn error_message(error: &anyhow::Error) -> String {
    let mut message = error.to_string();
    for cause in error.chain().skip(1) {
        let text = cause.to_string();
        if !message.ends_with(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
    }
    message
}
