//! Disturbances and sampled-data control through the binary: a declared
//! bound certified on a level set, one no level tolerates (exit 3 with the
//! largest bound proven), worst-case and random disturbed simulations and
//! the zero-order-hold period search.

mod common;

use common::{rasp, text};

const DISTURBED: &str = "tests/systems/double_integrator_disturbed.rasp";

#[test]
fn a_declared_disturbance_bound_is_certified_and_reported() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("di");
    let o = rasp(&["synth", DISTURBED, "-o", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        text(&o).contains("disturbances: proven tolerated"),
        "{}",
        text(&o)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let t = &report["disturbance_tolerance"];
    assert_eq!(t["declared_certified"], true, "{t}");
    let w = &t["per_disturbance"][0];
    let (proven, sampled) = (
        w["proven"].as_f64().unwrap(),
        w["sampled_min"].as_f64().unwrap(),
    );
    assert!(proven >= 0.1 && proven <= sampled, "{w}");
    assert!(t["rate_kept"].as_f64().unwrap() > 0.0);
    let p = &report["sampled_data"];
    assert!(p["max_period_simulated"].as_f64().unwrap() > 0.0, "{p}");
    assert!(p["note"].as_str().unwrap().contains("not a proof"));
}

#[test]
fn a_bound_no_level_tolerates_ends_with_exit_3_and_the_largest_proven() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("hard");
    let o = rasp(&[
        "synth",
        "tests/systems/double_integrator_pushed_hard.rasp",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(
        text(&o).contains("rasp proves only |w| <= 1.7"),
        "{}",
        text(&o)
    );
    assert!(!dir.exists(), "a failed run writes nothing");
}

#[test]
fn ten_thousand_worst_case_trajectories_stay_safe_and_reach_the_target() {
    for mode in ["worst", "random"] {
        let o = rasp(&[
            "simulate",
            DISTURBED,
            "--samples",
            "10000",
            "--disturbance",
            mode,
            "--json",
        ]);
        assert_eq!(o.status.code(), Some(0), "{mode}: {}", text(&o));
        let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(s["samples"], 10000, "{s}");
        assert_eq!(s["reached"], 10000, "{mode}: {s}");
        assert_eq!(s["left_safe_set"], 0);
        assert_eq!(s["limit_violations"], 0);
        // The certificate keeps half its rate under the certified bound.
        assert_eq!(s["certificate_violations"], 0, "{mode}: {s}");
        let d = s["disturbance"]["bounds"][0].as_f64().unwrap();
        assert!((0.1..0.1 + 1e-15).contains(&d), "{d}");
    }
}

#[test]
fn a_held_input_is_simulated_at_the_period_asked_for() {
    let o = rasp(&["simulate", DISTURBED, "--period", "0.1", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["period"], 0.1);
    assert_eq!(s["left_safe_set"], 0);
    let o = rasp(&["simulate", DISTURBED, "--period", "-1"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}
