//! Deployable certificates through the binary: declared input limits give
//! a proven level of Psi, its bounds in the report and the generated code,
//! simulations from that level within the limits; limits no level meets
//! end with exit 3 and the factor by which they are missed; the shipped
//! examples with a certified level keep their proven bounds at a million
//! sampled states of it.

mod common;

use common::{rasp, text};

/// A `rasp synth` run into a fresh directory, which lives as long as it.
struct Synth {
    out: std::process::Output,
    dir: std::path::PathBuf,
    _tmp: tempfile::TempDir,
}

impl Synth {
    /// Runs `rasp synth ARGS -o DIR`, `DIR` named `name` in a fresh
    /// temporary directory.
    fn run(name: &str, args: &[&str]) -> Synth {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join(name);
        let mut all = vec!["synth"];
        all.extend_from_slice(args);
        all.extend(["-o", dir.to_str().unwrap()]);
        Synth {
            out: rasp(&all),
            dir,
            _tmp: tmp,
        }
    }

    /// The run's `report.json`.
    fn report(&self) -> serde_json::Value {
        let text = std::fs::read_to_string(self.dir.join("report.json")).unwrap();
        serde_json::from_str(&text).unwrap()
    }
}

#[test]
fn declared_limits_give_a_proven_level_in_the_report_and_the_code() {
    let run = Synth::run("di", &["tests/systems/double_integrator_limits.rasp"]);
    let (o, dir) = (&run.out, &run.dir);
    assert_eq!(o.status.code(), Some(0), "{}", text(o));
    assert!(text(o).contains("deployment: level c = "), "{}", text(o));
    let report = run.report();
    assert_eq!(report["certified"], true);
    let d = &report["deployment"];
    assert_eq!(d["limits_met"], true);
    let level = d["level_f64"].as_f64().unwrap();
    assert!(level > 0.0 && level < 1.0, "{d}");
    let b = &d["input_bounds"][0];
    let (bound, sampled) = (
        b["bound"].as_f64().unwrap(),
        b["sampled_max"].as_f64().unwrap(),
    );
    assert!(
        bound <= 2.0 && sampled <= bound && sampled > 0.9 * bound,
        "{b}"
    );
    assert!(d["reach_time_bound"].as_f64().unwrap() > 0.0);
    assert!(
        d["singularity_clearance"]["proven_lower_bound"]
            .as_f64()
            .unwrap()
            >= 1.0 - 1e-12
    );
    let share = d["coverage_of_c_psi"]["share"].as_f64().unwrap();
    assert!(share > 0.0 && share < 1.0);
    // The best level of this law is where sup |a| over S_c reaches 2 (the
    // proven bound is within 0.1% of it, the bisection within 1%): the
    // local search finds a state breaking the limit just below the
    // certified level, never at or above it, and the ceiling keeps at
    // least the certified share.
    assert_eq!(d["decision_boxes"], 200_000, "the default with limits");
    let ceiling = &d["coverage_of_c_psi"]["ceiling"];
    let refuted = ceiling["refuted_level"].as_f64().unwrap();
    assert!(
        refuted < level && refuted > 0.97 * level,
        "{ceiling} {level}"
    );
    assert!(ceiling["share"].as_f64().unwrap() >= share, "{ceiling}");
    // Simulated from S_c: every trajectory within the limit and at the target.
    let sim = &report["simulation"];
    assert_eq!(sim["limit_violations"], 0, "{sim}");
    assert_eq!(sim["reached"], sim["samples"]);
    // The generated code states the level and returns status 3 below it.
    let h = std::fs::read_to_string(dir.join("double_integrator_limits_controller.h")).unwrap();
    assert!(h.contains("double_integrator_limits_LEVEL"), "{h}");
    let c = std::fs::read_to_string(dir.join("double_integrator_limits_controller.c")).unwrap();
    assert!(c.contains("return 3"), "{c}");
}

/// A model no level of which is proven clear of the singular set (the
/// searched arm: every level set of its `Psi` meets `sin q2 = 0`), run
/// with the fewest boxes per decision allowed: the certificate stands,
/// the terminal says no level is proven, and the report says why, with
/// the boxes each decision was given.
#[test]
fn a_model_with_no_clear_level_says_why_with_the_boxes_it_was_given() {
    let run = Synth::run(
        "few",
        &[
            "examples/arm2-searched.rasp",
            "--deploy",
            "--no-simulate",
            "--decision-boxes",
            "1000",
        ],
    );
    let t = text(&run.out);
    assert_eq!(run.out.status.code(), Some(0), "{t}");
    assert!(t.contains("deployment: no level proven"), "{t}");
    let report = run.report();
    let d = &report["deployment"];
    assert_eq!(d["decision_boxes"], 1000, "{d}");
    assert!(d["error"].as_str().unwrap().contains("singular set"), "{d}");
}

/// At the 90th percentiles of its inputs over `C_Psi` (0.92 and 0.78,
/// reported as `abs_u_p90`), the deployable racetrack's law itself breaks
/// a limit at a state just below the certified level, so its ceiling is
/// the share it keeps, under 1% of `C_Psi`: no proof could keep half, as
/// issue 13 hoped. The refuting state lies below the level, never in
/// `S_c` (which would withdraw the certificate).
#[test]
fn the_racetrack_at_its_90th_percentiles_is_capped_by_its_law() {
    let out = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string(common::root().join("examples/dubins-deploy.rasp")).unwrap();
    let line = "input omega in [-5/2, 5/2], a in [-3, 3]";
    assert!(src.contains(line));
    let model = out.path().join("dubins_p90.rasp");
    let p90 = "input omega in [-23/25, 23/25], a in [-79/100, 79/100]";
    std::fs::write(&model, src.replace(line, p90)).unwrap();
    let run = Synth::run("p90", &[model.to_str().unwrap(), "--no-simulate"]);
    assert_eq!(run.out.status.code(), Some(0), "{}", text(&run.out));
    let report = run.report();
    let d = &report["deployment"];
    let cov = &d["coverage_of_c_psi"];
    let p90: Vec<f64> = cov["abs_u_p90"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        (p90[0] - 0.92).abs() < 0.01 && (p90[1] - 0.79).abs() < 0.015,
        "{cov}"
    );
    let (share, ceiling) = (
        cov["share"].as_f64().unwrap(),
        cov["ceiling"]["share"].as_f64().unwrap(),
    );
    assert!(share <= ceiling && ceiling < 0.01, "{cov}");
    let (level, refuted) = (
        d["level_f64"].as_f64().unwrap(),
        cov["ceiling"]["refuted_level"].as_f64().unwrap(),
    );
    assert!(
        refuted < level && refuted > 0.98 * level,
        "{refuted} {level}"
    );
}

#[test]
fn limits_no_level_meets_end_with_exit_3_and_the_miss() {
    let run = Synth::run("tight", &["tests/systems/double_integrator_tight.rasp"]);
    let t = text(&run.out);
    assert_eq!(run.out.status.code(), Some(3), "{t}");
    assert!(t.contains("the input limits"), "{t}");
    assert!(
        t.contains("on any level of Psi") || t.contains("on no level of Psi"),
        "{t}"
    );
    assert!(t.contains("times the limits"), "{t}");
    assert!(!run.dir.exists(), "a failed run writes nothing");
}

/// `simulate --deploy` on a model without limits starts every trajectory in
/// the proven level set, as declared limits do.
#[test]
fn simulate_deploy_starts_in_the_level_set_without_limits() {
    let o = rasp(&[
        "simulate",
        "tests/systems/unicycle_disc.rasp",
        "--deploy",
        "--samples",
        "50",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let sim: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        sim["initial_states"],
        "sampled uniformly from the certified level set S_c outside the target",
        "{sim}"
    );
    assert_eq!(sim["reached"], 50, "{sim}");
    let o = rasp(&[
        "simulate",
        "tests/systems/unicycle_disc.rasp",
        "--samples",
        "50",
        "--json",
    ]);
    let sim: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_ne!(
        sim["initial_states"],
        "sampled uniformly from the certified level set S_c outside the target",
        "{sim}"
    );
}

/// Synthesises `examples/NAME.rasp` with a deployment checked at a million
/// states of `S_c` and asserts, from the report, that the generated law
/// (the same arithmetic as the C) never exceeds a proven bound there, and
/// that each bound is at most 1.5 times the largest value found (the
/// ratios are printed: 1.02 to 1.40 on 2026-12-22).
fn a_million_states_stay_within_the_proven_bounds(name: &str) {
    let file = format!("examples/{name}.rasp");
    let args = [
        &file,
        "--deploy",
        "--no-simulate",
        "--deploy-samples",
        "1000000",
    ];
    let run = Synth::run(name, &args);
    // A sampled input above its bound would have withdrawn the certificate.
    assert_eq!(run.out.status.code(), Some(0), "{}", text(&run.out));
    let report = run.report();
    let d = &report["deployment"];
    assert_eq!(d["sampled_states"], 1_000_000, "{d}");
    for b in d["input_bounds"].as_array().unwrap() {
        let (bound, sampled) = (
            b["bound"].as_f64().unwrap(),
            b["sampled_max"].as_f64().unwrap(),
        );
        assert!(sampled > 0.0 && sampled <= bound, "{name}: {b}");
        assert!(bound <= 1.5 * sampled, "{name}: a loose bound {b}");
        eprintln!(
            "{name}: |{}| proven {bound:.4e}, largest of 10^6 states {sampled:.4e}, ratio {:.3}",
            b["input"].as_str().unwrap(),
            bound / sampled
        );
    }
}

#[test]
fn mixed13_keeps_its_bounds_at_a_million_states() {
    a_million_states_stay_within_the_proven_bounds("mixed13");
}

#[test]
fn pointmass3_keeps_its_bounds_at_a_million_states() {
    a_million_states_stay_within_the_proven_bounds("pointmass3");
}

#[test]
fn the_guided_racetrack_keeps_its_bounds_at_a_million_states() {
    a_million_states_stay_within_the_proven_bounds("dubins-guided");
}

/// Its level set is a thin tube about `v = |k1(y)|`: the sampling refines
/// its cover first (0.15% of draws landed inside, now 6%).
#[test]
fn the_deployable_racetrack_keeps_its_bounds_at_a_million_states() {
    a_million_states_stay_within_the_proven_bounds("dubins-deploy");
}

#[test]
fn the_guided_arm_keeps_its_bounds_at_a_million_states() {
    a_million_states_stay_within_the_proven_bounds("arm2-guided");
}

#[test]
fn the_arm_kept_inside_its_reach_keeps_its_bounds_at_a_million_states() {
    a_million_states_stay_within_the_proven_bounds("arm2-reach");
}
