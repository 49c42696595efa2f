//! Deployable certificates through the binary: declared input limits give
//! a proven level of Psi, its bounds in the report and the generated code,
//! simulations from that level within the limits; limits no level meets
//! end with exit 3 and the factor by which they are missed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn rasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rasp"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("rasp runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn declared_limits_give_a_proven_level_in_the_report_and_the_code() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("di");
    let o = rasp(&[
        "synth",
        "tests/systems/double_integrator_limits.rasp",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("deployment: level c = "), "{}", text(&o));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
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

#[test]
fn limits_no_level_meets_end_with_exit_3_and_the_miss() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("tight");
    let o = rasp(&[
        "synth",
        "tests/systems/double_integrator_tight.rasp",
        "-o",
        dir.to_str().unwrap(),
    ]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(3), "{t}");
    assert!(
        t.contains("the input limits hold on no level of Psi"),
        "{t}"
    );
    assert!(t.contains("by a factor of"), "{t}");
    assert!(!dir.exists(), "a failed run writes nothing");
}
