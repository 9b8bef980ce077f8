//! `pathlab mis1d`: the one-dimensional MIS example of Zhao's CS295 lecture "Monte Carlo Path
//! Tracing II" (UC Irvine, 2017). I = ∫ f(x) g(x) dx with f the
//! normal density N(0, sigma) and g the uniform density on [a, b], estimated by sampling f, by
//! sampling g, and by one sample of each combined with every MIS heuristic; each estimator's
//! measured variance is printed next to its exact variance. `--sampler` draws the samples with
//! the renderer's independent, stratified or Sobol numbers; for the last two the error of the
//! mean comes from `--replicas` independently randomised replicas.
//!
//! With `--sweep-out DIR` every estimator is also run progressively up to `--samples` under
//! every sampler, and the error against N and against time is written to `mis1d_<case>.csv`
//! and, drawn by [`crate::plot`], to `mis1d_<case>.svg`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use pathlab_mis1d::{
    checkpoints_up_to, run_lab, ConvergencePoint, EstimatorRun, Mis1dConfig, Mis1dProblem, Mis1dReport, SampleSource,
};
use pathlab_render::film::ErrorEstimate;
use pathlab_render::sampler::Sampler;
use pathlab_render::settings::DEFAULT_REPLICAS;

use crate::plot::{write_svg, Axes, Curve, Figure, LegendPlace, Panel, Stroke};
use crate::table::{Column, Table};

/// Arguments of `pathlab mis1d`.
#[derive(Args, Debug)]
#[command(after_help = "\
The estimators: 'f' samples x ~ N(0, sigma) and scores g(x); 'g' samples x ~ U[a, b] and scores \
f(x); 'mis-<heuristic>' draws one x1 from f and one x2 from g and scores \
w_f(x1) g(x1) + w_g(x2) f(x2). 'variance' is the sample variance of one sample, 'exact var' its exact value (closed form or \
adaptive quadrature), and the '/ I^2' columns the same relative to I, which stay meaningful where \
I^2 underflows (a far in the tail).

Samplers: with 'independent' (the default) 'std error' is sqrt(variance / N). With 'stratified' \
or 'sobol' each sample is still distributed as one independent sample (so 'variance' still \
measures one sample's variance), but the samples are correlated and sqrt(variance / N) \
overstates the error of their mean. The N samples are then drawn as --replicas K independently \
randomised replicas (sample i in replica i mod K; N must be a multiple of K): 'std error' is the \
standard error of the mean from the spread of the K replica means, 'rmse' the distance of the \
replica means from the exact I (sqrt(sum (m_k - I)^2) / K), both from K numbers, so rough for \
small K; 'iid rmse' is sqrt(exact var / N), the error N independent samples have. With K = 1 \
the error is not estimated. Where 'rmse' is far above 'std error', every replica missed a rare \
outcome (a step in the integrand under Sobol points): 'rmse', which knows I, is the truer figure.

Examples (the two cases of Zhao's CS295 lecture, Monte Carlo Path Tracing II):
  pathlab mis1d --sigma 1 --a 1.9 --b 2.0 --samples 100000
  pathlab mis1d --sigma 1 --a 1.9 --b 2.0 --samples 100000 --sampler sobol --replicas 16
  pathlab mis1d --sigma 0.05 --a -3 --b 3 --samples 100000 --sampler stratified --json
  pathlab mis1d --sigma 1 --a 1.9 --b 2.0 --samples 1000000 --replicas 16 --sweep-out docs --case narrow-interval")]
pub struct Mis1dArgs {
    /// Standard deviation of the normal density f = N(0, sigma); must be positive.
    #[arg(long, allow_negative_numbers = true)]
    sigma: f64,
    /// Left end of the interval [a, b] of the uniform density g.
    #[arg(long, allow_negative_numbers = true)]
    a: f64,
    /// Right end of the interval [a, b]; must exceed a.
    #[arg(long, allow_negative_numbers = true)]
    b: f64,
    /// Samples per estimator (an MIS sample is one draw from each strategy).
    #[arg(long)]
    samples: u64,
    /// Seed of the randomisation (with independent samples, sample i of estimator k uses
    /// stream (seed, k, i)).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// How each estimator's numbers are placed: independent, jittered strata (sets of 16 per
    /// replica) or Owen-scrambled Sobol points, the renderer's samplers [default: independent].
    #[arg(long, value_enum)]
    sampler: Option<Sampler>,
    /// Independently randomised replicas for stratified and Sobol samples (in the run and in
    /// the sweep): the error of the mean is estimated from their spread; 1 leaves it
    /// unestimated. --samples must be a multiple of it [default: 4].
    #[arg(long)]
    replicas: Option<u32>,
    /// Exponent of the power heuristic.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    beta: f32,
    /// Threshold of the cutoff heuristic, relative to the larger pdf, in [0, 1].
    #[arg(long, default_value_t = 0.1)]
    cutoff_alpha: f32,
    /// Print the result as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also run every estimator progressively to --samples (N = 10, 30, 100, ...) under every
    /// sampler and write mis1d_<case>.csv and mis1d_<case>.svg into this directory.
    #[arg(long, value_name = "DIR")]
    sweep_out: Option<PathBuf>,
    /// The <case> in the sweep's file names; by default built from sigma, a and b.
    #[arg(long, value_name = "NAME")]
    case: Option<String>,
}

impl Mis1dArgs {
    /// The library's configuration of this run.
    fn config(&self) -> Mis1dConfig {
        Mis1dConfig {
            sigma: self.sigma,
            a: self.a,
            b: self.b,
            samples: self.samples,
            seed: self.seed,
            beta: self.beta,
            cutoff_alpha: self.cutoff_alpha,
            sampler: self.sampler.unwrap_or_default(),
            replicas: self.replicas.unwrap_or(DEFAULT_REPLICAS),
        }
    }

    /// What the user should know before the numbers: replicas that nothing uses, and Sobol
    /// replicas longer than the sequence (in the run, or in the sweep, which runs every
    /// sampler with these replicas).
    fn notes(&self, config: &Mis1dConfig) -> Vec<String> {
        let sweeps = self.sweep_out.is_some();
        let mut notes = Vec::new();
        if let (Some(replicas), true, false) = (self.replicas, config.sampler.samples_are_independent(), sweeps) {
            notes.push(format!(
                "note: replicas={replicas} does not apply to sampler=independent: independent samples measure their own error"
            ));
        }
        let per_replica = config.samples / u64::from(config.replicas.max(1));
        for sampler in Sampler::ALL.into_iter().filter(|&sampler| sweeps || sampler == config.sampler) {
            if let Some(length) = sampler.stratified_samples_per_replica().filter(|&length| per_replica > length) {
                notes.push(format!(
                    "warning: sampler={}: {per_replica} samples per replica exceed the {length} points of a scrambled \
                     sequence; the samples past them are independent (unbiased, no longer stratified): use more replicas",
                    sampler.name()
                ));
            }
        }
        notes
    }

    /// The case name of the sweep files: `--case`, or `sigma<S>_a<A>_b<B>`.
    fn case_name(&self) -> String {
        let name = self.case.clone().unwrap_or_else(|| format!("sigma{}_a{}_b{}", self.sigma, self.a, self.b));
        // Keep file names portable whatever the user typed.
        name.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect()
    }
}

/// Runs `pathlab mis1d`.
pub fn run(args: &Mis1dArgs) -> Result<()> {
    let config = args.config();
    let report = run_lab(&config)?;
    for note in args.notes(&config) {
        eprintln!("{note}");
    }
    let text = if args.json { report_json(&config, &report)? + "\n" } else { report_table(&config, &report) };
    print_to_stdout(&text)?;
    if let Some(directory) = &args.sweep_out {
        let (csv, svg) = write_sweep(&config, &args.case_name(), directory)?;
        match svg {
            Ok(svg) => eprintln!("wrote {} and {}", csv.display(), svg.display()),
            // As `pathlab report` does: the numbers are written, a missing font only costs the plot.
            Err(error) => eprintln!("wrote {}\nwarning: no plot written: {error:#}", csv.display()),
        }
    }
    Ok(())
}

/// Writes to standard output; a closed pipe (`| head`) ends the output quietly instead of
/// panicking as `print!` would.
fn print_to_stdout(text: &str) -> Result<()> {
    use std::io::Write as _;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(error) if error.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(error).context("writing to standard output")
        }
        _ => Ok(()),
    }
}

/// The JSON report, keys in this order.
#[derive(serde::Serialize)]
struct JsonReport {
    exact: f64,
    sampler: Sampler,
    /// `null` for independent samples, which take none.
    replicas: Option<u32>,
    /// Where each `std_error` comes from: "sample variance", "K replicas" or "not estimated".
    error_estimate: String,
    estimators: Vec<JsonEstimator>,
}

/// One estimator in the JSON report; `seconds` is per sample, and a figure that is not
/// estimated (the variance for N = 1, the error with one replica, `rmse` without replicas) is
/// written as null.
#[derive(serde::Serialize)]
struct JsonEstimator {
    name: &'static str,
    estimate: f64,
    std_error: Option<f64>,
    rmse: Option<f64>,
    variance: f64,
    exact_variance: f64,
    seconds: f64,
}

/// The replicas' RMSE of `run` against the exact I, in the units of I.
fn replica_rmse(run: &EstimatorRun, exact: f64) -> Option<f64> {
    run.replica_error.map(|error| error.relative_rmse * exact)
}

/// `{"exact": I, "sampler", "replicas", "error_estimate", "estimators": [{"name", "estimate",
/// "std_error", "rmse", "variance", "exact_variance", "seconds"}, ...]}`, pretty-printed.
fn report_json(config: &Mis1dConfig, report: &Mis1dReport) -> Result<String> {
    let json = JsonReport {
        exact: report.exact,
        sampler: report.sampler,
        replicas: (!report.sampler.samples_are_independent()).then_some(config.replicas),
        error_estimate: report.error_estimate.describe(),
        estimators: report
            .estimators
            .iter()
            .map(|run| JsonEstimator {
                name: run.name,
                estimate: run.estimate,
                std_error: run.std_error,
                rmse: replica_rmse(run, report.exact),
                variance: run.variance,
                exact_variance: run.exact_variance,
                seconds: run.seconds_per_sample,
            })
            .collect(),
    };
    Ok(serde_json::to_string_pretty(&json)?)
}

/// An error figure, or "not estimated".
fn error_cell(value: Option<f64>) -> String {
    value.map_or_else(|| "not estimated".to_string(), |value| format!("{value:.4e}"))
}

/// The human-readable report: the exact value, then one aligned row per estimator; for
/// stratified and Sobol samples with the replicas' error and the error independent samples
/// would have.
fn report_table(config: &Mis1dConfig, report: &Mis1dReport) -> String {
    let mut text = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(
        text,
        "I = integral of N(0, {})(x) U[{}, {}](x) dx; {} samples per estimator, seed {}",
        config.sigma, config.a, config.b, config.samples, config.seed
    );
    let independent = report.sampler.samples_are_independent();
    if !independent {
        let per_replica = config.samples / u64::from(config.replicas);
        let source = match report.error_estimate {
            ErrorEstimate::Replicas(replicas) => format!(
                "'std error' from the spread of the {replicas} replica means, 'rmse' from their distance to the exact I"
            ),
            ErrorEstimate::SampleVariance | ErrorEstimate::NotEstimated => {
                "one replica: the error of the mean is not estimated".to_string()
            }
        };
        let replicas = match config.replicas {
            1 => "1 replica".to_string(),
            replicas => format!("{replicas} replicas"),
        };
        let _ = writeln!(
            text,
            "sampler {}, {replicas} of {per_replica} samples: {source}; 'iid rmse' = sqrt(exact var / N), the error of N independent samples",
            report.sampler.name(),
        );
    }
    let _ = writeln!(text, "exact I = {:.16e}  (ln I = {:.15})\n", report.exact, report.log_exact);
    let mut columns = vec![Column::left("estimator", 13), Column::right("estimate", 23)];
    if independent {
        columns.push(Column::right("std error", 11));
    } else {
        columns.extend([Column::right("std error", 13), Column::right("rmse", 13), Column::right("iid rmse", 11)]);
    }
    columns.extend([
        Column::right("variance", 11),
        Column::right("exact var", 11),
        Column::right("var / I^2", 11),
        Column::right("exact / I^2", 11),
        Column::right("s / sample", 11),
    ]);
    let mut table = Table::new(columns);
    for run in &report.estimators {
        let mut row = vec![run.name.to_string(), format!("{:.16e}", run.estimate)];
        if independent {
            row.push(format!("{:.4e}", run.std_error.unwrap_or(f64::NAN)));
        } else {
            row.extend([
                error_cell(run.std_error),
                error_cell(replica_rmse(run, report.exact)),
                format!("{:.4e}", run.independent_relative_rmse() * report.exact),
            ]);
        }
        row.extend([
            format!("{:.4e}", run.variance),
            format!("{:.4e}", run.exact_variance),
            format!("{:.4e}", run.relative_variance),
            format!("{:.4e}", run.exact_relative_variance),
            format!("{:.3e}", run.seconds_per_sample),
        ]);
        table.push(row);
    }
    text + &table.aligned()
}

/// One estimator's progressive run under one sampler.
struct Series {
    sampler: Sampler,
    name: &'static str,
    points: Vec<ConvergencePoint>,
}

/// The problem and one progressive run of every estimator under every sampler (stratified and
/// Sobol with the run's replicas), to `config.samples` samples, sampler by sampler.
fn progressive_runs(config: &Mis1dConfig) -> Result<(Mis1dProblem, Vec<Series>)> {
    let (problem, estimators) = config.validate()?;
    let checkpoints = checkpoints_up_to(config.samples);
    let mut series = Vec::new();
    for sampler in Sampler::ALL {
        let source = SampleSource { sampler, ..config.source() };
        for &estimator in &estimators {
            let points = problem.convergence(estimator, &checkpoints, &source)?;
            series.push(Series { sampler, name: estimator.name(), points });
        }
    }
    Ok((problem, series))
}

/// Runs every estimator progressively and writes `mis1d_<case>.csv` and `.svg` into
/// `directory`; returns the CSV's path and the SVG's, or why the plot could not be drawn.
fn write_sweep(config: &Mis1dConfig, case: &str, directory: &Path) -> Result<(PathBuf, Result<PathBuf>)> {
    let (problem, series) = progressive_runs(config)?;
    std::fs::create_dir_all(directory).with_context(|| format!("creating {}", directory.display()))?;
    let csv_path = directory.join(format!("mis1d_{case}.csv"));
    let svg_path = directory.join(format!("mis1d_{case}.svg"));
    std::fs::write(&csv_path, sweep_csv(&series)).with_context(|| format!("writing {}", csv_path.display()))?;
    let title = format!(
        "f = N(0, {}), g = U[{}, {}], I = {:.6e}, seed {}",
        config.sigma,
        config.a,
        config.b,
        problem.exact(),
        config.seed
    );
    let svg = write_svg(&svg_path, &sweep_figure(title, config, &series))
        .with_context(|| format!("writing {}", svg_path.display()))
        .map(|()| svg_path);
    Ok((csv_path, svg))
}

/// A number of the CSV, or an empty cell where it is not estimated.
fn csv_cell(value: Option<f64>) -> String {
    value.map_or_else(String::new, |value| format!("{value:e}"))
}

/// One row per sampler, estimator and checkpoint. `std_error` is the sample variance's for
/// independent samples and the replicas' otherwise (empty where not estimated: one replica, or
/// a checkpoint that is not a multiple of the replicas); `replica_relative_rmse` the replicas'
/// distance from I.
fn sweep_csv(series: &[Series]) -> String {
    let mut table = Table::new(
        [
            "sampler",
            "estimator",
            "samples",
            "estimate",
            "std_error",
            "relative_error",
            "independent_relative_rmse",
            "replica_relative_rmse",
            "seconds",
        ]
        .map(Column::named)
        .to_vec(),
    );
    for one in series {
        for point in &one.points {
            table.push(vec![
                one.sampler.name().to_string(),
                one.name.to_string(),
                point.samples.to_string(),
                format!("{:e}", point.estimate),
                csv_cell(point.std_error),
                format!("{:e}", point.relative_error),
                format!("{:e}", point.independent_relative_rmse),
                csv_cell(point.replica_error.map(|error| error.relative_rmse)),
                format!("{:e}", point.seconds),
            ]);
        }
    }
    table.csv()
}

/// Log-log panels sharing the error axis: relative error against samples, one panel per
/// sampler (solid with markers: measured |estimate - I| / I of one progressive run; dashed:
/// the exact RMS error of independent samples sqrt(Var / N) / I, the same in every panel), and
/// the measured error against seconds under the run's sampler; one colour per estimator.
fn sweep_figure(title: String, config: &Mis1dConfig, series: &[Series]) -> Figure {
    let estimators = series.iter().filter(|one| one.sampler == Sampler::ALL[0]).count();
    let curve = |colour, stroke, points| Curve { colour, stroke, markers: stroke == Stroke::Solid, points };
    let measured = |one: &Series, colour, x_of: fn(&ConvergencePoint) -> f64| {
        curve(colour, Stroke::Solid, one.points.iter().map(|point| (x_of(point), point.relative_error)).collect())
    };
    // Estimator i of each sampler has colour i.
    let of_sampler = |sampler| series.iter().filter(move |one| one.sampler == sampler).enumerate();
    let mut panels: Vec<Panel> = Sampler::ALL
        .iter()
        .map(|&sampler| {
            let expected = of_sampler(sampler).map(|(colour, one)| {
                let points =
                    one.points.iter().map(|point| (point.samples as f64, point.independent_relative_rmse)).collect();
                curve(colour, Stroke::Dashed, points)
            });
            let replicas = if sampler.samples_are_independent() {
                String::new()
            } else {
                format!(", {} replicas", config.replicas)
            };
            Panel {
                x_label: format!("samples N ({}{replicas})", sampler.name()),
                y_label: "relative error".to_string(),
                curves: of_sampler(sampler)
                    .map(|(colour, one)| measured(one, colour, |point| point.samples as f64))
                    .chain(expected)
                    .collect(),
            }
        })
        .collect();
    panels.push(Panel {
        x_label: format!("seconds ({})", config.sampler.name()),
        y_label: "relative error".to_string(),
        curves: of_sampler(config.sampler).map(|(colour, one)| measured(one, colour, |point| point.seconds)).collect(),
    });
    Figure {
        title,
        note: Some(
            "solid: measured |estimate - I| / I of one progressive run; dashed: exact RMS error of independent \
             samples sqrt(Var/N) / I; an error of exactly 0 sits on the bottom axis"
                .to_string(),
        ),
        size: (1600, 600),
        axes: Axes::Decades,
        panels,
        legend: series.iter().take(estimators).map(|one| one.name.to_string()).collect(),
        legend_place: LegendPlace::Below,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    /// A stand-alone parser around the arguments, as the subcommand sees them.
    #[derive(Parser, Debug)]
    struct Harness {
        #[command(flatten)]
        args: Mis1dArgs,
    }

    /// How the SVG writes curve `index`'s colour.
    fn svg_colour(index: usize) -> String {
        use plotters::style::Color as _;
        let (red, green, blue) = crate::plot::colour(index).rgb();
        format!("#{red:02X}{green:02X}{blue:02X}")
    }

    fn parse(line: &[&str]) -> Result<Mis1dArgs, clap::Error> {
        Harness::try_parse_from(std::iter::once("mis1d").chain(line.iter().copied())).map(|harness| harness.args)
    }

    #[test]
    fn negative_numbers_parse_as_values() {
        let args = parse(&["--sigma", "0.05", "--a", "-3", "--b", "3", "--samples", "10"]).expect("valid arguments");
        assert_eq!((args.sigma, args.a, args.b, args.samples), (0.05, -3.0, 3.0, 10));
        assert_eq!((args.seed, args.beta, args.cutoff_alpha), (1, 2.0, 0.1));
        let args = parse(&["--sigma", "1", "--a", "-1e12", "--b", "-5", "--samples", "1"]).expect("valid arguments");
        assert_eq!((args.a, args.b), (-1e12, -5.0));
        assert!(parse(&["--sigma", "1", "--a", "0"]).is_err(), "--b and --samples are required");
    }

    #[test]
    fn json_has_exactly_the_documented_keys() {
        let args = parse(&["--sigma", "1", "--a", "1.9", "--b", "2.0", "--samples", "1"]).expect("valid arguments");
        let config = args.config();
        let report = run_lab(&config).expect("valid config");
        let text = report_json(&config, &report).expect("serialisable");
        assert!(text.starts_with("{\n  \"exact\": "), "{text}");
        let json: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
        let object = json.as_object().expect("an object");
        assert_eq!(object.keys().collect::<Vec<_>>(), ["error_estimate", "estimators", "exact", "replicas", "sampler"]);
        assert_eq!((&json["sampler"], &json["error_estimate"]), (&"independent".into(), &"sample variance".into()));
        assert!(json["replicas"].is_null(), "independent samples take no replicas");
        let estimators = json["estimators"].as_array().expect("an array");
        assert_eq!(estimators.len(), 7);
        for estimator in estimators {
            let mut keys: Vec<_> = estimator.as_object().expect("an object").keys().cloned().collect();
            keys.sort();
            assert_eq!(keys, ["estimate", "exact_variance", "name", "rmse", "seconds", "std_error", "variance"]);
            assert!(estimator["estimate"].as_f64().is_some_and(f64::is_finite));
            // One sample has no sample variance: null, not a number that is not a number.
            assert!(estimator["variance"].is_null() && estimator["std_error"].is_null());
            assert!(estimator["rmse"].is_null(), "no replicas, no replica RMSE");
        }
        assert_eq!(json["estimators"][1]["name"], "g");
        let exact = json["exact"].as_f64().unwrap_or(0.0);
        assert!((exact - 5.966_427_867_822_593e-2).abs() < 1e-15);
    }

    #[test]
    fn stratified_and_sobol_runs_say_where_their_error_comes_from() {
        let line = |sampler: &str, replicas: &str| {
            let args = parse(&[
                "--sigma",
                "1",
                "--a",
                "1.9",
                "--b",
                "2.0",
                "--samples",
                "4096",
                "--sampler",
                sampler,
                "--replicas",
                replicas,
            ])
            .expect("valid arguments");
            let config = args.config();
            (args, config)
        };
        for sampler in ["stratified", "sobol"] {
            // K replicas: both error figures, as numbers, and the sampler named.
            let (_, config) = line(sampler, "8");
            assert_eq!(config.sampler.name(), sampler);
            let report = run_lab(&config).expect("valid config");
            let json: serde_json::Value =
                serde_json::from_str(&report_json(&config, &report).expect("serialisable")).expect("valid JSON");
            assert_eq!((&json["sampler"], &json["error_estimate"]), (&sampler.into(), &"8 replicas".into()));
            assert_eq!(json["replicas"], 8);
            for estimator in json["estimators"].as_array().expect("an array") {
                assert!(estimator["std_error"].as_f64().is_some_and(|value| value >= 0.0), "{estimator}");
                assert!(estimator["rmse"].as_f64().is_some_and(|value| value >= 0.0), "{estimator}");
            }
            let table = report_table(&config, &report);
            assert!(table.contains(&format!("sampler {sampler}, 8 replicas of 512 samples")), "{table}");
            assert!(table.contains("iid rmse") && !table.contains("not estimated"), "{table}");

            // One replica: the estimate, but the error "not estimated", never a figure.
            let (_, config) = line(sampler, "1");
            let report = run_lab(&config).expect("one replica runs");
            let json: serde_json::Value =
                serde_json::from_str(&report_json(&config, &report).expect("serialisable")).expect("valid JSON");
            assert_eq!(json["error_estimate"], "not estimated");
            for estimator in json["estimators"].as_array().expect("an array") {
                assert!(estimator["std_error"].is_null() && estimator["rmse"].is_null(), "{estimator}");
                assert!(estimator["estimate"].as_f64().is_some_and(f64::is_finite));
            }
            let table = report_table(&config, &report);
            assert_eq!(table.matches("not estimated").count(), 1 + 2 * 7, "{table}");

            // Samples that the replicas do not divide: refused, naming both.
            let (args, _) = line(sampler, "3");
            let message = run(&args).expect_err("4096 samples in 3 replicas").to_string();
            assert!(message.contains("samples 4096") && message.contains("replicas 3"), "{message}");
            let (args, _) = line(sampler, "0");
            assert!(run(&args).expect_err("no replicas").to_string().contains("replicas must be at least 1"));
        }
        assert!(parse(&["--sigma", "1", "--a", "0", "--b", "1", "--samples", "8", "--sampler", "halton"]).is_err());

        // Notes: replicas given to the independent sampler, Sobol replicas past the sequence.
        let (args, config) = line("independent", "8");
        assert_eq!(args.notes(&config).len(), 1);
        assert!(args.notes(&config)[0].contains("does not apply to sampler=independent"));
        let base = ["--sigma", "1", "--a", "0", "--b", "1", "--samples", "1000000", "--replicas", "4"];
        let without = parse(&base).expect("valid arguments");
        let with = parse(&[&base[..], &["--sweep-out", "x"]].concat()).expect("valid arguments");
        assert_eq!(without.notes(&without.config()).len(), 1, "replicas unused without a sweep");
        let notes = with.notes(&with.config());
        assert!(notes.len() == 1 && notes[0].contains("sampler=sobol: 250000 samples per replica"), "{notes:?}");
        let args = parse(&["--sigma", "1", "--a", "0", "--b", "1", "--samples", "262148", "--sampler", "sobol"])
            .expect("valid arguments");
        let notes = args.notes(&args.config());
        assert!(
            notes.len() == 1 && notes[0].contains("65537 samples per replica exceed the 65536 points"),
            "{notes:?}"
        );
        let args = parse(&["--sigma", "1", "--a", "0", "--b", "1", "--samples", "262144", "--sampler", "sobol"])
            .expect("valid arguments");
        assert!(args.notes(&args.config()).is_empty(), "4 x 65536 samples: every one on the sequence");
    }

    #[test]
    fn invalid_input_is_an_error_not_a_panic() {
        let args = parse(&["--sigma", "1", "--a", "2", "--b", "1", "--samples", "10"]).expect("parses");
        let error = run(&args).expect_err("a >= b");
        assert!(error.to_string().contains("a < b"), "{error}");
        let args = parse(&["--sigma", "-1", "--a", "0", "--b", "1", "--samples", "10"]).expect("parses");
        assert!(run(&args).is_err());
        let args = parse(&["--sigma", "1", "--a", "0", "--b", "1", "--samples", "0"]).expect("parses");
        assert!(run(&args).is_err());
    }

    #[test]
    fn the_table_lists_every_estimator_and_the_sweep_writes_its_files() {
        let args = parse(&["--sigma", "0.05", "--a", "-3", "--b", "3", "--samples", "300", "--case", "a b/c"])
            .expect("valid arguments");
        assert_eq!(args.case_name(), "a_b_c");
        let config = args.config();
        let report = run_lab(&config).expect("valid config");
        let table = report_table(&config, &report);
        for name in ["f ", "g ", "mis-constant", "mis-balance", "mis-power", "mis-maximum", "mis-cutoff"] {
            assert!(table.contains(name), "{name} missing from\n{table}");
        }
        assert!(!table.contains("sampler") && !table.contains("rmse"), "independent samples: the table as it was");
        let directory = std::env::temp_dir().join(format!("pathlab-mis1d-test-{}", std::process::id()));
        let (csv, svg) = write_sweep(&config, &args.case_name(), &directory).expect("writable");
        let csv_text = std::fs::read_to_string(&csv).expect("written");
        // A header and 3 samplers x 7 estimators at N = 10, 30, 100, 300.
        assert_eq!(csv_text.lines().count(), 1 + 3 * 7 * 4);
        for sampler in Sampler::ALL {
            let rows = csv_text.lines().filter(|line| line.starts_with(&format!("{},", sampler.name()))).count();
            assert_eq!(rows, 7 * 4, "{}", sampler.name());
        }
        // Replica errors (4 replicas) at 100 and 300 samples only, and never for independent rows.
        let replica_cells = |line: &str| line.split(',').nth(7).map(str::to_string).unwrap_or_default();
        for line in csv_text.lines().skip(1) {
            let samples: u64 = line.split(',').nth(2).and_then(|cell| cell.parse().ok()).expect("a count");
            let expected = !line.starts_with("independent") && samples.is_multiple_of(4);
            assert_eq!(!replica_cells(line).is_empty(), expected, "{line}");
        }
        let svg = svg.expect("the plot is drawn (its font is Debian's fonts-dejavu-core)");
        let svg_text = std::fs::read_to_string(&svg).expect("written");
        assert!(svg_text.starts_with("<svg") && svg_text.trim_end().ends_with("</svg>"));
        std::fs::remove_dir_all(&directory).expect("removable");

        // One panel per sampler against N, each estimator measured and expected in its own
        // colour, and one against time for the run's sampler; each estimator named once in the
        // legend.
        let (_, series) = progressive_runs(&config).expect("valid config");
        let figure = sweep_figure(String::new(), &config, &series);
        assert_eq!(figure.legend, series.iter().take(7).map(|one| one.name).collect::<Vec<_>>());
        let [by_sampler @ .., against_time] = &figure.panels[..] else { panic!("panels") };
        assert_eq!(by_sampler.len(), 3);
        assert_eq!(against_time.curves.len(), 7);
        assert!(against_time.x_label.contains("independent"));
        for (panel, sampler) in by_sampler.iter().zip(Sampler::ALL) {
            assert!(panel.x_label.contains(sampler.name()), "{}", panel.x_label);
            assert_eq!(panel.curves.len(), 7 * 2);
            let ones: Vec<_> = series.iter().filter(|one| one.sampler == sampler).collect();
            for (colour, one) in ones.iter().enumerate() {
                let (measured, expected) = (&panel.curves[colour], &panel.curves[7 + colour]);
                for curve in [measured, expected] {
                    assert_eq!(curve.colour, colour);
                    assert_eq!(curve.points.len(), one.points.len());
                }
                assert!(measured.markers && !expected.markers);
                assert_eq!((measured.stroke, expected.stroke), (Stroke::Solid, Stroke::Dashed));
                for ((point, measured), expected) in one.points.iter().zip(&measured.points).zip(&expected.points) {
                    assert_eq!(*measured, (point.samples as f64, point.relative_error));
                    assert_eq!(*expected, (point.samples as f64, point.independent_relative_rmse));
                }
            }
        }
        for (colour, one) in series.iter().take(7).enumerate() {
            let timed = &against_time.curves[colour];
            assert!(timed.markers && timed.stroke == Stroke::Solid && timed.colour == colour);
            for (point, timed) in one.points.iter().zip(&timed.points) {
                assert_eq!(*timed, (point.seconds, point.relative_error));
            }
            // And the SVG draws it: four measured polylines, the legend's and at least one dash.
            let stroke = format!("stroke=\"{}\"", svg_colour(colour));
            let drawn = svg_text.split("<polyline").skip(1).filter(|element| element.contains(&stroke)).count();
            assert!(drawn >= 6, "{}: {drawn} polylines of its colour", one.name);
            assert!(svg_text.contains(&format!(">\n{}\n</text>", one.name)), "{} not in the legend", one.name);
        }
    }
}
