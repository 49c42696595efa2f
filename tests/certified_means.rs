//! "Certified" is true in the corners: a model undefined on part of its
//! certified set is not certified, a certified one evaluates finitely in
//! the generated C on its whole certified set, and internal dynamics are
//! stated (and proven bounded where rasp can).

mod common;

use std::path::Path;
use std::process::Command;

use common::{rasp, root, text};

fn system(name: &str) -> String {
    root()
        .join("tests/systems")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// Runs `rasp synth` on a test system without simulating; (exit code, stdout).
fn synth(name: &str, extra: &[&str]) -> (i32, String) {
    let file = system(name);
    let mut args = vec!["synth", file.as_str(), "--no-simulate"];
    args.extend_from_slice(extra);
    let o = rasp(&args);
    (o.status.code().unwrap_or(-1), text(&o))
}

/// `rasp synth` on `name` ends in exit 3 and its output says each of `said`.
fn refused(name: &str, said: &[&str]) {
    let (code, out) = synth(name, &[]);
    assert_eq!(code, 3, "{out}");
    for s in said {
        assert!(out.contains(s), "{s:?} not in:\n{out}");
    }
}

#[test]
fn sqrt_of_a_state_the_safe_set_lets_go_negative_is_not_certified() {
    refused(
        "tanks_open.rasp",
        &[
            "NOT CERTIFIED: sqrt in der(h1) needs 981*h1/50 >= 0",
            "inside the certified set) it is",
            "so the model is undefined there",
        ],
    );
}

#[test]
fn division_by_zero_inside_the_safe_set_is_not_certified() {
    refused(
        "pole.rasp",
        &[
            "NOT CERTIFIED: division in der(x2) needs x2 - 1/2 != 0",
            "x2 = 0.5000",
        ],
    );
}

#[test]
fn log_of_a_negative_argument_inside_the_safe_set_is_not_certified() {
    refused(
        "logs.rasp",
        &[
            "NOT CERTIFIED: log in der(x2) needs x2 + 1/2 > 0",
            "inside the certified set) it is",
        ],
    );
}

#[test]
fn check_lists_the_conditions_of_partial_operations() {
    let file = system("tanks_open.rasp");
    let o = rasp(&["check", file.as_str()]);
    let out = text(&o);
    assert!(
        out.contains("defined where 981*h1/50 >= 0 (sqrt in der(h1)): synthesis must prove it on the certified set"),
        "{out}"
    );
    let o = rasp(&["check", file.as_str(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(
        v["defined_where"][1]["condition"].as_str(),
        Some("981*h2/50 >= 0"),
        "{v}"
    );
}

/// A C driver that draws states uniformly in a box, keeps those of the
/// certified set outside the target (`Psi > 0`, `phi >= 0` with the
/// tanks' target), and counts the statuses of the control function.
const DRIVER: &str = r#"#include <stdio.h>
#include <stdint.h>
#include "tanks_controller.h"

static uint64_t s = 0x9E3779B97F4A7C15ull;
static double unit(void)
{
    s ^= s << 13; s ^= s >> 7; s ^= s << 17;
    return (double)(s >> 11) / 9007199254740992.0;
}

int main(void)
{
    long kept = 0, status[4] = {0, 0, 0, 0};
    while (kept < 100000) {
        double x[tanks_NX], u[tanks_NU];
        x[0] = -0.2 + 1.2 * unit();
        x[1] = -0.2 + 1.2 * unit();
        double phi = (x[0] - 0.4) * (x[0] - 0.4) + (x[1] - 0.4) * (x[1] - 0.4) - 0.01;
        if (!(tanks_certificate(x) > 0.0) || phi < 0.0) {
            continue;
        }
        kept++;
        status[tanks_control(x, u)]++;
    }
    printf("%ld %ld %ld %ld %ld\n", kept, status[0], status[1], status[2], status[3]);
    return 0;
}
"#;

#[test]
fn certified_tanks_evaluate_finitely_on_their_whole_certified_set() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out_dir = dir.path().join("out");
    let (code, out) = synth("tanks.rasp", &["-o", out_dir.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "{out}");
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("report.json")).expect("report"),
    )
    .expect("json");
    let conds = report["domain_of_definition"]
        .as_array()
        .expect("conditions");
    assert_eq!(conds.len(), 2, "{report}");
    assert!(conds.iter().all(|c| c["proven"] == true), "{report}");
    std::fs::write(out_dir.join("driver.c"), DRIVER).expect("driver");
    let exe = out_dir.join("driver");
    let cc = Command::new("cc")
        .current_dir(&out_dir)
        .args([
            "-std=c99",
            "-O2",
            "driver.c",
            "tanks_controller.c",
            "-lm",
            "-o",
        ])
        .arg(&exe)
        .output()
        .expect("cc runs");
    assert!(
        cc.status.success(),
        "{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let run = Command::new(Path::new(&exe)).output().expect("driver runs");
    let counts: Vec<i64> = String::from_utf8_lossy(&run.stdout)
        .split_whitespace()
        .map(|w| w.parse().expect("count"))
        .collect();
    // 100,000 states of the certified set: none non-finite (status 2).
    assert_eq!(counts[0], 100_000);
    assert_eq!(counts[3], 0, "statuses {counts:?}");
    assert_eq!(counts[1], 100_000, "statuses {counts:?}");
}

#[test]
fn unsteered_internal_dynamics_are_stated_in_the_result_report_and_header() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out_dir = dir.path().join("out");
    let (code, out) = synth("pvtol.rasp", &["-o", out_dir.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("CERTIFIED for the outputs only: exact rational certificate; the certificate covers the outputs' chains only: the internal dynamics (theta, dtheta) are not certified (an input enters der(dtheta))"),
        "{out}"
    );
    let md = std::fs::read_to_string(out_dir.join("report.md")).expect("report.md");
    assert!(md.contains("**CERTIFIED for the outputs only**"), "{md}");
    assert!(
        md.contains("the internal dynamics (theta, dtheta) are not certified"),
        "{md}"
    );
    let header = std::fs::read_to_string(out_dir.join("pvtol_controller.h")).expect("header");
    // The note is wrapped into the header's comment lines.
    let note = header.replace("\n * ", " ");
    assert!(
        note.contains("the internal dynamics (theta, dtheta) are not certified"),
        "{header}"
    );
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("report.json")).expect("report"),
    )
    .expect("json");
    assert_eq!(report["internal_dynamics"]["certified"], false);
}

#[test]
fn stable_internal_dynamics_are_proven_bounded() {
    let (code, out) = synth("internal_certified.rasp", &[]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("CERTIFIED: exact rational certificate; the internal dynamics (x3) are proven bounded: der(x3) = x1 - x3 is linear in them with a Hurwitz matrix (characteristic polynomial s + 1"),
        "{out}"
    );
}

#[test]
fn limits_no_level_meets_are_told_with_the_factors_the_report_holds() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = system("double_integrator_tight.rasp");
    let o = rasp(&[
        "synth",
        file.as_str(),
        "--json",
        "-o",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let d = &r["deployment"];
    assert_eq!(d["limits_met"], false, "{d}");
    // The proven factor is the one the bounds and limits give.
    let proven = d["limits_miss"]["proven_factor"].as_f64().expect("factor");
    let from_bounds = d["input_bounds"]
        .as_array()
        .expect("bounds")
        .iter()
        .map(|b| b["bound"].as_f64().unwrap() / b["limit"][1].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(
        (proven - from_bounds).abs() <= 1e-9 * from_bounds,
        "{proven} {from_bounds}"
    );
    let reason = r["reason"].as_str().expect("reason");
    assert!(reason.contains("the input limits"), "{reason}");
    assert!(
        reason.contains(&format!("{proven:.3} times the limits")),
        "{reason}"
    );
    assert!(!reason.contains("no state of S_c was found"), "{reason}");
    let o = rasp(&["synth", file.as_str()]);
    let t = text(&o);
    assert!(
        t.contains("deployment: no level proven: the input limits are not met"),
        "{t}"
    );
    assert!(!t.contains("NaN"), "{t}");
}

/// The text of the one C header in `dir`.
fn header_in(dir: &Path) -> String {
    let header = std::fs::read_dir(dir)
        .expect("the output folder")
        .map(|e| e.expect("an entry").path())
        .find(|p| p.extension().is_some_and(|x| x == "h"))
        .expect("a header");
    std::fs::read_to_string(header).expect("readable")
}

#[test]
fn emit_carries_the_deployment_of_input_limits_or_drops_it_on_purpose() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = system("double_integrator_limits.rasp");
    let with = dir.path().join("with");
    let o = rasp(&[
        "emit",
        file.as_str(),
        "--lang",
        "c",
        "-o",
        with.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let h = header_in(&with);
    assert!(h.contains("_LEVEL "), "{h}");
    let without = dir.path().join("without");
    let o = rasp(&[
        "emit",
        file.as_str(),
        "--lang",
        "c",
        "--ignore-limits",
        "-o",
        without.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("--ignore-limits: the emitted law carries no deployment"));
    assert!(!header_in(&without).contains("_LEVEL "));
}

#[test]
fn a_target_outside_the_safe_set_is_named_and_no_guide_is_suggested() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = std::fs::read_to_string(root().join("examples/poly4.rasp")).expect("poly4");
    // poly4's target spans two lines, up to its constant `- 0.01`.
    let start = src.find("target phi").expect("a target");
    let end = start + src[start..].find("- 0.01").expect("its end") + "- 0.01".len();
    let moved = format!(
        "{}target phi = (y1 - 3)^2 + y2^2 - 1/100{}",
        &src[..start],
        &src[end..]
    );
    let file = dir.path().join("far_target.rasp");
    std::fs::write(&file, moved).unwrap();
    let o = rasp(&["synth", file.to_str().unwrap(), "--no-simulate"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(3), "{t}");
    assert!(
        t.contains("NOT CERTIFIED: the target set does not meet the safe set"),
        "{t}"
    );
    assert!(t.contains("apart in the outputs"), "{t}");
    assert!(!t.contains("Add a guide"), "{t}");
}

#[test]
fn the_guide_search_starts_from_a_bowl_when_the_peak_of_psi_is_outside_the_target() {
    let file = system("offcentre.rasp");
    let o = rasp(&["synth", file.as_str(), "--no-simulate", "--json"]);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    // Without the search: the maximum of psi is the obstruction.
    assert_eq!(o.status.code(), Some(3), "{r}");
    assert!(
        r["reason"].as_str().unwrap().contains("psi has a maximum"),
        "{r}"
    );
    let dir = tempfile::tempdir().expect("tempdir");
    let o = rasp(&[
        "synth",
        file.as_str(),
        "--search-guide",
        "--no-simulate",
        "--json",
        "-o",
        dir.path().to_str().unwrap(),
    ]);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(o.status.code(), Some(0), "{r}");
    let search = &r["guide_search"];
    assert_eq!(search["certified"], true, "{search}");
    assert!(
        !search["iterations"].as_array().unwrap().is_empty(),
        "{search}"
    );
    assert!(r["coverage"].as_f64().unwrap() > 0.01, "{r}");
}

#[test]
fn the_proven_reach_time_stands_beside_the_simulated_one() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = system("double_integrator_limits.rasp");
    let o = rasp(&["synth", file.as_str(), "-o", dir.path().to_str().unwrap()]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    let line = t
        .lines()
        .find(|l| l.starts_with("simulation: "))
        .expect("a simulation line");
    assert!(
        line.contains("0 trajectories broke an input limit"),
        "{line}"
    );
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("report.json")).expect("report"),
    )
    .expect("json");
    let bound = report["deployment"]["reach_time_bound"]
        .as_f64()
        .expect("bound");
    let longest = report["simulation"]["max_time_to_target"]
        .as_f64()
        .expect("longest");
    assert!(longest <= bound, "{longest} {bound}");
    assert!(
        line.contains(&format!(
            "longest time to the target {longest:.4e}, proven at most {bound:.4e} from S_c"
        )),
        "{line}"
    );
}

#[test]
fn verify_re_proves_a_deployed_folder_and_rejects_an_edited_claim() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let file = system("double_integrator_limits.rasp");
    let o = rasp(&["synth", file.as_str(), "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let verify = |d: &Path| rasp(&["verify", file.as_str(), d.to_str().unwrap()]);
    // The untouched folder, with its level in the code, verifies.
    let o = verify(&out);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).starts_with("VALID"), "{}", text(&o));
    // A lowered bound in report.json is caught and named.
    let report_path = out.join("report.json");
    let report = std::fs::read_to_string(&report_path).unwrap();
    let mut r: serde_json::Value = serde_json::from_str(&report).unwrap();
    let bound = r["deployment"]["input_bounds"][0]["bound"]
        .as_f64()
        .unwrap();
    r["deployment"]["input_bounds"][0]["bound"] = serde_json::json!(bound / 2.0);
    std::fs::write(&report_path, serde_json::to_string_pretty(&r).unwrap()).unwrap();
    let o = verify(&out);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(
        text(&o).contains("INVALID: the report claims the input bounds"),
        "{}",
        text(&o)
    );
    // A changed level in the header is caught too.
    std::fs::write(&report_path, report).unwrap();
    let header = out.join("double_integrator_limits_controller.h");
    let h = std::fs::read_to_string(&header).unwrap();
    let line = h
        .lines()
        .find(|l| l.contains("_LEVEL "))
        .expect("a level")
        .to_string();
    std::fs::write(
        &header,
        h.replace(&line, &line.replace("_LEVEL ", "_LEVEL 0.5 + ")),
    )
    .unwrap();
    let o = verify(&out);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(
        text(&o).contains("differs from the one regenerated, with its deployment"),
        "{}",
        text(&o)
    );
}
