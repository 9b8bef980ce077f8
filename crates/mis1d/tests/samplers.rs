//! The laboratory's stratified and Sobol samples against the exact value and against independent
//! sampling: unbiased, better where the theory says so, and with an error estimate from
//! replicas that is as large as the error it estimates.
//!
//! Every test has a fixed seed and a stated family-wise significance α over its comparisons
//! (Šidák-corrected per comparison), so it cannot flake, and each says what it would catch.
//! The test statistics treat the replica means as normal; they are means of hundreds of
//! samples, or of many independent stratified sets.

use pathlab_mis1d::{Estimator, EstimatorRun, Mis1dProblem, SampleSource};
use pathlab_render::sampler::Sampler;
use pathlab_testkit::stats::{chi_square_survival, regularized_beta, sidak_alpha, student_t_survival};

/// The two cases of the lecture and one where neither strategy dominates everywhere.
const NARROW_INTERVAL: (f64, f64, f64) = (1.0, 1.9, 2.0);
const NARROW_NORMAL: (f64, f64, f64) = (0.05, -3.0, 3.0);
const MIXED: (f64, f64, f64) = (1.0, -0.5, 3.0);
const CASES: [(f64, f64, f64); 3] = [NARROW_INTERVAL, NARROW_NORMAL, MIXED];
const CORRELATED: [Sampler; 2] = [Sampler::Stratified, Sampler::Sobol];
/// Family-wise significance of each test.
const ALPHA: f64 = 1e-3;
const SEED: u64 = 20_261_217;

fn estimators() -> [Estimator; 7] {
    Estimator::all(2.0, 0.1)
}

fn estimator(name: &str) -> Estimator {
    estimators().into_iter().find(|estimator| estimator.name() == name).expect("a known estimator")
}

fn run(case: (f64, f64, f64), estimator: Estimator, source: SampleSource, per_replica: u64) -> EstimatorRun {
    let (sigma, a, b) = case;
    let problem = Mis1dProblem::new(sigma, a, b).expect("valid parameters");
    problem.run(estimator, u64::from(source.replicas) * per_replica, &source).expect("valid run")
}

/// (relative MSE of the estimate from its replicas against the exact I, K).
fn replica_mse(run: &EstimatorRun) -> (f64, f64) {
    let error = run.replica_error.expect("two or more replicas");
    (error.relative_rmse.powi(2), f64::from(error.replicas))
}

/// P(F ≤ x) for the F distribution with (d1, d2) degrees of freedom.
fn f_cdf(x: f64, d1: f64, d2: f64) -> f64 {
    regularized_beta(d1 * x / (d1 * x + d2), 0.5 * d1, 0.5 * d2)
}

/// The estimators whose integrand, as a function of the two uniform numbers, is smooth on
/// the case: g-sampling everywhere; the maximum and cutoff heuristics on the narrow interval,
/// where f/g < α everywhere and they are g-sampling; the heuristics with continuous weights on
/// the narrow normal, where every f draw lands inside [a, b]. The others have steps: the
/// indicator of [a, b] under the f draw, the jumps of the maximum and cutoff weights.
fn smooth(case: (f64, f64, f64), name: &str) -> bool {
    match name {
        "g" => true,
        "mis-maximum" | "mis-cutoff" => case == NARROW_INTERVAL,
        "mis-constant" | "mis-balance" | "mis-power" => case == NARROW_NORMAL,
        _ => false,
    }
}

#[test]
fn stratified_and_sobol_estimates_are_unbiased() {
    // Every estimator: a z-test of the estimate against the exact I with the standard error of
    // independent samples, sqrt(Var F / N). That bounds the true one: both samplers are
    // stratified sampling with proportional allocation here (full sets of 16; a scrambled
    // (0, m, 1)-net has one point in each elementary interval of width 2^-m), whose variance
    // never exceeds it. It holds whatever the distribution of the replica means, which with a
    // step is far from normal (the error is carried by the few replicas whose point falls on
    // the rare side of the step in the elementary interval holding it).
    //
    // Smooth integrands, whose replica means are normal: also a t-test with the replicas'
    // own standard error (K - 1 degrees of freedom), hundreds of times smaller. The last
    // two, 2^16 Sobol points per replica of g on [1.9, 2.0], have a standard error of about
    // 1e-9 of I, where the bias of the renderer's 23-bit numbers, 1.2e-8 of I, is a t of
    // about 14.
    //
    // What it catches: a biased draw (numbers that are not uniform, x1 and x2 sharing a
    // dimension, precision lost in the conversion to f64), a replica interleaving that drops
    // or repeats samples.
    let (replicas, per_replica) = (32, 1024);
    let mut t_tests: Vec<_> = CASES
        .into_iter()
        .flat_map(|case| CORRELATED.map(|sampler| (case, sampler)))
        .flat_map(|(case, sampler)| {
            estimators()
                .into_iter()
                .filter(move |e| smooth(case, e.name()))
                .map(move |e| (case, sampler, e, per_replica))
        })
        .collect();
    let z_tests = CASES.len() * CORRELATED.len() * 7;
    for name in ["g", "mis-maximum"] {
        t_tests.push((NARROW_INTERVAL, Sampler::Sobol, estimator(name), 1 << 16));
    }
    let per_comparison = sidak_alpha(ALPHA, z_tests + t_tests.len());
    let z_threshold = -pathlab_testkit::stats::normal_quantile(0.5 * per_comparison);
    for case in CASES {
        for sampler in CORRELATED {
            for estimator in estimators() {
                let source = SampleSource { sampler, replicas, seed: SEED };
                let run = run(case, estimator, source, per_replica);
                let bound = run.independent_relative_rmse();
                let label = format!(
                    "{case:?} {} {}: error {:e}, bound {bound:e}",
                    sampler.name(),
                    run.name,
                    run.relative_error
                );
                if bound == 0.0 {
                    // f on the narrow normal: every sample is exactly I.
                    assert!(run.relative_error < 1e-15, "{label}");
                } else {
                    assert!(run.relative_error < z_threshold * bound, "{label}: z above {z_threshold:.2}");
                }
            }
        }
    }
    for (case, sampler, estimator, per_replica) in t_tests {
        let replicas = 16;
        let source = SampleSource { sampler, replicas, seed: SEED };
        let run = run(case, estimator, source, per_replica);
        let error = run.replica_error.expect("replicas");
        let t = run.relative_error / error.relative_std_error;
        let p = 2.0 * student_t_survival(t, f64::from(replicas - 1));
        let label = format!("{case:?} {} {} at {per_replica} a replica", sampler.name(), run.name);
        assert!(p > per_comparison, "{label}: |t| = {t:.2}, p = {p:e} < {per_comparison:e}");
    }
}

#[test]
fn stratified_samples_are_never_worse_and_far_better_for_integrands_smooth_on_a_stratum() {
    // The stratified sampler cuts each dimension of each set of 16 samples into 16 strata. By
    // proportional allocation its variance is never above that of independent samples, and for
    // an integrand that is nearly linear within a stratum of width 1/16 it is about 1/256 of
    // it: g on the narrow interval (and mis-maximum, mis-cutoff, mis-power there, which are g
    // with a negligible f part) and g on the mixed case. Where the integrand is a spike or a
    // step narrower than a stratum (f on [1.9, 2.0] is a step of width 0.006 in u; the narrow
    // normal a spike of width 0.008) the theory promises nothing more, and we claim nothing.
    //
    // Statistic: K M / T ~ χ²_K for the replica MSE M of the estimate and its true MSE T. The
    // claim "T ≤ T_independent / 16" holds if P(χ²_K ≤ K M / (T_independent / 16)) < α (a
    // one-sided rejection of "16 times or less better"); "never worse" holds if M is not
    // significantly above T_independent. What it catches: a stratification that is not one
    // (dimensions not stratified, a broken permutation), and one that correlates replicas or
    // sets so that the error grows.
    let replicas = 32;
    let per_replica = 1024;
    let smooth_on_a_stratum = [
        (NARROW_INTERVAL, "g"),
        (NARROW_INTERVAL, "mis-power"),
        (NARROW_INTERVAL, "mis-maximum"),
        (NARROW_INTERVAL, "mis-cutoff"),
        (MIXED, "g"),
    ];
    let per_comparison = sidak_alpha(ALPHA, CASES.len() * 7 + smooth_on_a_stratum.len());
    let source = SampleSource { sampler: Sampler::Stratified, replicas, seed: SEED };
    for case in CASES {
        for estimator in estimators() {
            let run = run(case, estimator, source, per_replica);
            let independent_mse = run.independent_relative_rmse().powi(2);
            let (mse, k) = replica_mse(&run);
            let label = format!("{case:?} {}: MSE {mse:e} against independent {independent_mse:e}", run.name);
            if independent_mse == 0.0 {
                assert_eq!(mse, 0.0, "{label}");
                continue;
            }
            let worse = chi_square_survival(k * mse / independent_mse, k);
            assert!(worse > per_comparison, "{label}: significantly worse, p = {worse:e}");
            if smooth_on_a_stratum.contains(&(case, run.name)) {
                let p = 1.0 - chi_square_survival(k * mse / (independent_mse / 16.0), k);
                assert!(p < per_comparison, "{label}: not 16 times better, p = {p:e}");
            }
        }
    }
}

#[test]
fn sobol_errors_of_smooth_integrands_decay_faster_than_independent_ones() {
    // Owen-scrambled Sobol points in one dimension are a (0, 1)-sequence with a nested uniform
    // scramble: the variance of the mean of n of them is O(n^-3) for a smooth integrand
    // (Owen 1997, "Scrambled net variance for integrals of smooth functions"), against n^-1
    // for independent samples. Claim, from n1 = 512 to n2 = 8192 samples per replica (16
    // times more): the MSE of each smooth estimator falls at least 256 times, i.e. its RMSE at
    // least as N^-1, twice the rate of independent samples; theory says 4096 times. (With a
    // step the variance is O(n^-2) but depends on where the step falls in the grid of
    // elementary intervals of each n, and the replica means are far from normal: the
    // documentation's table shows those, no claim is made here.) Statistic: the ratio of the
    // two replica MSEs over the true ratio is F(K, K); the claim "true ratio ≤ 1/256" holds if
    // P(F ≤ observed × 256) < α. What it catches: Sobol points that are not stratified in the
    // dimensions the laboratory uses, and numbers whose precision stops the decay (the
    // renderer's 23 bits would at about 1e-8 of I on the narrow interval).
    let replicas = 32;
    let (n1, n2) = (512, 8192);
    let comparisons: Vec<_> = CASES
        .into_iter()
        .flat_map(|case| estimators().into_iter().filter(move |e| smooth(case, e.name())).map(move |e| (case, e)))
        .collect();
    let per_comparison = sidak_alpha(ALPHA, comparisons.len());
    let source = SampleSource { sampler: Sampler::Sobol, replicas, seed: SEED };
    for (case, estimator) in comparisons {
        let (coarse, k) = replica_mse(&run(case, estimator, source, n1));
        let (fine, _) = replica_mse(&run(case, estimator, source, n2));
        let label = format!("{case:?} {}: MSE {coarse:e} at {n1}, {fine:e} at {n2}", estimator.name());
        let p = f_cdf(fine / coarse * 256.0, k, k);
        assert!(p < per_comparison, "{label}: ratio {:e} not below 1/256, p = {p:e}", fine / coarse);
    }
}

#[test]
fn replica_error_estimates_are_calibrated() {
    // Over R runs with independent seeds, the replicas' estimated variance of the mean SE² and
    // the squared error against the exact I, err², have the same expectation. With normal
    // replica means Σ SE² / Σ err² is F(R (K - 1), R); it must lie inside the two-sided
    // interval of level α. Integrands smooth enough for normal replica means only. What it
    // catches: replicas that share their randomisation (SE² far below err²), a wrong divisor
    // of K, or the sample variance over N used as the error of the mean, which the last
    // assertion shows to overstate it by far.
    let (runs, replicas, per_replica) = (200u64, 8u32, 256u64);
    let comparisons = [
        (Sampler::Stratified, NARROW_INTERVAL, "g"),
        (Sampler::Stratified, NARROW_INTERVAL, "mis-power"),
        (Sampler::Stratified, MIXED, "g"),
        (Sampler::Sobol, NARROW_INTERVAL, "g"),
        (Sampler::Sobol, NARROW_INTERVAL, "mis-power"),
        (Sampler::Sobol, MIXED, "g"),
        (Sampler::Sobol, NARROW_NORMAL, "mis-power"),
    ];
    let per_comparison = sidak_alpha(ALPHA, comparisons.len());
    let (d1, d2) = (runs as f64 * f64::from(replicas - 1), runs as f64);
    for (sampler, (sigma, a, b), name) in comparisons {
        let case = (sigma, a, b);
        let problem = Mis1dProblem::new(sigma, a, b).expect("valid parameters");
        let moments = problem.exact_moments(estimator(name));
        let (mut estimated, mut actual, mut sample_variance) = (0.0, 0.0, 0.0);
        for seed in 0..runs {
            let source = SampleSource { sampler, replicas, seed: SEED + seed };
            let samples = u64::from(replicas) * per_replica;
            let run = problem.run_with_moments(estimator(name), samples, &source, &moments).expect("valid run");
            estimated += run.replica_error.expect("replicas").relative_std_error.powi(2);
            actual += run.relative_error.powi(2);
            sample_variance += run.relative_variance / run.samples as f64;
        }
        let ratio = estimated / actual;
        let below = f_cdf(ratio, d1, d2);
        let p = 2.0 * below.min(1.0 - below);
        let label = format!("{} {case:?} {name}: estimated / actual squared error {ratio:.3}", sampler.name());
        assert!(p > per_comparison, "{label}, p = {p:e}");
        // The sample variance over N measures an independent sampler's error, here many times
        // the true one.
        assert!(sample_variance / actual > 10.0, "{label}; sample variance / N gives {:.1}", sample_variance / actual);
    }
}
