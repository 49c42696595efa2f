//! Monte Carlo runs on hand-written loops with known behaviour.

mod common;

use common::DoubleIntegrator;
use rasp_sim::{
    ClosedLoop, Outcome, SimConfig, SimError, Summary, admissible, sample_initial_states, simulate,
    simulate_from,
};

fn cfg(samples: usize, seed: u64) -> SimConfig {
    SimConfig {
        samples,
        seed,
        horizon: 60.0,
        stored_paths: 10,
        progress: false,
        ..SimConfig::new(DoubleIntegrator::bounds())
    }
}

// Runs the loop and compares the outcome counts with `expect`
// (reached, left_safe_set, singular, timed_out).
fn check(loop_: &dyn ClosedLoop, cfg: &SimConfig, expect: [usize; 4]) -> Summary {
    let result = simulate(loop_, cfg).expect("valid setup");
    let s = result.summary.clone();
    assert_eq!(
        [s.reached, s.left_safe_set, s.singular, s.timed_out],
        expect,
        "{s}"
    );
    assert_eq!(result.trajectories.len(), s.samples);
    let stored = result
        .trajectories
        .iter()
        .filter(|t| t.path.is_some())
        .count();
    assert_eq!(stored, cfg.stored_paths.min(s.samples));
    s
}

#[test]
fn certified_loop_brings_every_sample_to_the_target_safely() {
    let s = check(&DoubleIntegrator::certified(), &cfg(200, 7), [200, 0, 0, 0]);
    assert_eq!(s.samples, 200);
    assert_eq!(s.certificate_violations, 0);
    let margin = s.min_psi_margin.expect("margins checked");
    assert!(margin >= -1e-6, "min margin {margin}");
    assert!(s.acceptance_rate > 0.0 && s.acceptance_rate < 1.0);
    let mean = s.mean_time_to_target.expect("some reached");
    let max = s.max_time_to_target.expect("some reached");
    assert!(0.0 < mean && mean <= max && max < 60.0);
    assert!(s.max_abs_u > 0.0);
    assert!(s.all_reached());
}

#[test]
fn destabilising_controller_leaves_the_safe_set() {
    // u = +y pushes states outwards; those heading inwards cross the target first.
    let result = simulate(&DoubleIntegrator::bad(), &cfg(50, 3)).expect("valid");
    let s = &result.summary;
    assert_eq!(s.reached + s.left_safe_set, 50, "{s}");
    assert!(s.left_safe_set > 25, "{s}");
    assert!(!s.all_reached());
    // Had the certificate held, no trajectory could have left: each that
    // left must be reported as a certificate violation too.
    for t in result
        .trajectories
        .iter()
        .filter(|t| t.outcome == Outcome::LeftSafeSet)
    {
        let tv = t.certificate_violation.expect("violation recorded");
        assert!(
            tv < t.t_end,
            "violation at {tv} before leaving at {}",
            t.t_end
        );
        assert!(t.min_psi_margin.expect("checked") < -1e-6);
        let r = t.x_end[0].hypot(t.x_end[2]);
        assert!(
            (r - 1.0).abs() < 1e-7,
            "left through the unit circle, |y| = {r}"
        );
    }
}

#[test]
fn singular_controller_is_counted() {
    // Singular wherever x1 > 2: never met inside the unit disk, so all reach.
    check(
        &DoubleIntegrator::singular_above(2.0),
        &cfg(30, 1),
        [30, 0, 0, 0],
    );
    // Singular on the right half plane: states starting there stop at once.
    let loop_ = DoubleIntegrator::singular_above(0.0);
    let result = simulate(&loop_, &cfg(60, 1)).expect("valid");
    for t in &result.trajectories {
        if t.x0[0] > 0.0 {
            assert_eq!(t.outcome, Outcome::Singular);
            assert_eq!(t.t_end, 0.0);
        } else if t.outcome == Outcome::Singular {
            // Crossed x1 = 0 later: stopped at the crossing.
            assert!(t.x_end[0].abs() < 1e-6, "stopped at x1 = {}", t.x_end[0]);
        }
    }
    let s = &result.summary;
    assert!(s.singular >= result.trajectories.iter().filter(|t| t.x0[0] > 0.0).count());
    assert_eq!(s.reached + s.singular, s.samples, "{s}");
}

#[test]
fn same_seed_same_summary_on_one_and_two_threads() {
    let loop_ = DoubleIntegrator::certified();
    let run = |threads, seed| {
        let c = SimConfig {
            threads: Some(threads),
            ..cfg(40, seed)
        };
        simulate(&loop_, &c).expect("valid")
    };
    let (a, b) = (run(1, 11), run(2, 11));
    assert_eq!(a.summary, b.summary);
    assert_eq!(a.trajectories, b.trajectories);
    let c = run(2, 12);
    assert_ne!(
        a.trajectories[0].x0, c.trajectories[0].x0,
        "the seed matters"
    );
    let json = serde_json::to_value(&a.summary).expect("serialises");
    for key in [
        "samples",
        "reached",
        "left_safe_set",
        "singular",
        "timed_out",
        "non_finite",
        "certificate_violations",
        "min_psi_margin",
        "max_abs_u",
        "acceptance_rate",
        "seed",
        "mean_time_to_target",
        "max_time_to_target",
    ] {
        assert!(json.get(key).is_some(), "summary JSON lacks {key}");
    }
}

#[test]
fn sampling_respects_the_set_and_the_attempt_cap() {
    let loop_ = DoubleIntegrator::certified();
    let s = sample_initial_states(&loop_, &DoubleIntegrator::bounds(), 100, 5, 1_000_000);
    assert_eq!(s.states.len(), 100);
    assert!(s.states.iter().all(|x| admissible(&loop_, x)));
    for x in &s.states {
        assert!(x.iter().all(|v| (-1.0..1.0).contains(v)));
    }
    let capped = sample_initial_states(&loop_, &DoubleIntegrator::bounds(), 100, 5, 20);
    assert!(capped.states.len() < 100);
    assert_eq!(capped.attempts, 20);
    let result = simulate(
        &loop_,
        &SimConfig {
            max_attempts: 20,
            ..cfg(100, 5)
        },
    )
    .expect("valid");
    assert_eq!(result.summary.requested, 100);
    assert_eq!(result.summary.samples, capped.states.len());
    // A box outside the safe set admits nothing.
    let empty = sample_initial_states(&loop_, &[(2.0, 3.0); 4], 10, 0, 500);
    assert!(empty.states.is_empty());
    assert_eq!(empty.acceptance_rate(), 0.0);
}

#[test]
fn invalid_configurations_are_errors() {
    let loop_ = DoubleIntegrator::certified();
    let wrong_box = SimConfig::new(vec![(-1.0, 1.0); 3]);
    assert_eq!(
        simulate(&loop_, &wrong_box).map(|_| ()),
        Err(SimError::BoundsDimension {
            expected: 4,
            got: 3
        })
    );
    let mut reversed = cfg(10, 0);
    reversed.bounds[2] = (1.0, -1.0);
    assert!(matches!(
        simulate(&loop_, &reversed),
        Err(SimError::InvalidBound { index: 2, .. })
    ));
    let no_threads = SimConfig {
        threads: Some(0),
        ..cfg(10, 0)
    };
    assert!(simulate(&loop_, &no_threads).is_err());
}

#[test]
fn summary_display_is_readable() {
    let result = simulate(&DoubleIntegrator::certified(), &cfg(20, 2)).expect("valid");
    let text = result.summary.to_string();
    for needle in [
        "20 trajectories",
        "seed 2",
        "reached the target",
        "certificate violations",
    ] {
        assert!(text.contains(needle), "{needle:?} missing from:\n{text}");
    }
}

#[test]
fn states_drawn_beforehand_give_the_same_run() {
    let loop_ = DoubleIntegrator::certified();
    let c = cfg(30, 7);
    let drawn = sample_initial_states(&loop_, &c.bounds, c.samples, c.seed, c.max_attempts);
    let mut short = drawn.clone();
    assert_eq!(
        simulate_from(&loop_, &c, drawn).expect("valid"),
        simulate(&loop_, &c).expect("valid")
    );
    short.states[3].pop();
    assert!(matches!(
        simulate_from(&loop_, &c, short),
        Err(SimError::InvalidConfig(_))
    ));
}
