//! The shipped examples end to end through the `rasp` binary: which certify,
//! which end with the obstruction report, what the output directory holds,
//! and snapshots of the generated controller source.

mod common;

use std::path::Path;

fn rasp(args: &[&str]) -> (i32, String, String) {
    let out = common::rasp(args);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn read_json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// Synthesises `example` and returns the exit status and the output directory.
fn synth(example: &str, extra: &[&str]) -> (i32, tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let file = format!("examples/{example}.rasp");
    let mut args = vec![
        "synth",
        file.as_str(),
        "-o",
        out.to_str().unwrap(),
        "--samples",
        "20",
    ];
    args.extend_from_slice(extra);
    let (code, stdout, stderr) = rasp(&args);
    (code, dir, format!("{stdout}{stderr}"))
}

#[test]
fn certified_examples_write_a_complete_directory() {
    for example in [
        "poly4",
        "arm2-guided",
        "arm2-searched",
        "dubins-guided",
        "mixed13",
        "pointmass3",
    ] {
        let (code, dir, text) = synth(example, &[]);
        assert_eq!(code, 0, "{example}: {text}");
        assert!(
            text.contains("CERTIFIED: exact rational certificate"),
            "{text}"
        );
        let out = dir.path().join("out");
        let report = read_json(&out.join("report.json"));
        assert_eq!(report["certified"], true, "{example}");
        assert_eq!(report["sos"]["status"], "certified");
        assert!(
            report["identity_check"]
                .as_str()
                .unwrap()
                .starts_with("passed")
        );
        for stage in [
            "parse",
            "cas",
            "sos_setup",
            "sos_solve",
            "certification",
            "backstepping",
        ] {
            assert!(report["times_ms"][stage].is_number(), "{example}: {stage}");
        }
        let sim = &report["simulation"];
        assert_eq!(sim["left_safe_set"], 0, "{example}: {sim}");
        assert_eq!(sim["certificate_violations"], 0, "{example}: {sim}");
        let k1 = read_json(&out.join("k1.json"));
        assert_eq!(
            k1["k1"].as_array().unwrap().len(),
            k1["outputs"].as_array().unwrap().len()
        );
        assert!(
            k1["lambda"]
                .as_str()
                .unwrap()
                .chars()
                .all(|c| c.is_ascii_digit() || c == '/')
        );
        let cert = read_json(&out.join("certificate.json"));
        let sos: rasp_sos::Certificate = serde_json::from_value(cert["k1_sos"].clone()).unwrap();
        rasp_sos::verify(&sos)
            .unwrap_or_else(|e| panic!("{example}: stored certificate does not verify: {e}"));
        let name = report["model"].as_str().unwrap();
        for ext in ["h", "c", "rs"] {
            assert!(
                out.join(format!("{name}_controller.{ext}")).exists(),
                "{example}: {ext}"
            );
        }
    }
}

#[test]
fn guided_arm_reports_its_coverage() {
    let (code, dir, _) = synth("arm2-guided", &["--no-simulate"]);
    assert_eq!(code, 0);
    let report = read_json(&dir.path().join("out/report.json"));
    let c = report["coverage"].as_f64().unwrap();
    assert!(c > 0.1 && c < 1.0, "{c}");
    assert_eq!(report["guide_containment"]["certified"], true);
    assert!(read_json(&dir.path().join("out/k1.json"))["guide"].is_string());
}

#[test]
fn paper_racetrack_and_arm_end_with_the_obstruction() {
    for (example, point) in [("dubins", "(1.0938, 1.8076)"), ("arm2", "exactly (2, 0)")] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let file = format!("examples/{example}.rasp");
        let (code, stdout, stderr) = rasp(&["synth", &file, "-o", out.to_str().unwrap(), "--json"]);
        assert_eq!(code, 3, "{example}: {stderr}");
        assert!(stdout.contains(point), "{example}: {stdout}");
        let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        assert_eq!(report["certified"], false);
        assert!(
            report["coverage"].is_null(),
            "no coverage without a certificate"
        );
        assert!(
            report.get("sos").is_none(),
            "no SDP runs before the obstruction is reported"
        );
        assert!(!out.exists(), "an uncertified run writes nothing");
        let (_, _, text) = synth(example, &[]);
        assert!(text.contains("NOT CERTIFIED"), "{text}");
        // The paper's controller can still be produced, marked everywhere.
        let (code, dir, _) = synth(example, &["--allow-uncertified", "--no-simulate"]);
        assert_eq!(code, 3);
        let out = dir.path().join("out");
        assert_eq!(read_json(&out.join("k1.json"))["certified"], false);
        assert_eq!(
            read_json(&out.join("report.json"))["sos"]["status"],
            "numerical_only"
        );
        let c = std::fs::read_to_string(out.join(format!("{example}_controller.h"))).unwrap();
        assert!(c.contains("NOT certified"), "{example}");
    }
}

#[test]
fn generated_sources_of_the_shipped_examples() {
    for example in [
        "poly4",
        "arm2-guided",
        "arm2-searched",
        "dubins-guided",
        "mixed13",
        "pointmass3",
    ] {
        for lang in ["c", "rust"] {
            let dir = tempfile::tempdir().unwrap();
            let file = format!("examples/{example}.rasp");
            let (code, _, err) = rasp(&[
                "emit",
                &file,
                "--lang",
                lang,
                "-o",
                dir.path().to_str().unwrap(),
            ]);
            assert_eq!(code, 0, "{err}");
            let mut names: Vec<_> = std::fs::read_dir(dir.path())
                .unwrap()
                .map(|e| e.unwrap().file_name().into_string().unwrap())
                .collect();
            names.sort();
            for name in names {
                let text = std::fs::read_to_string(dir.path().join(&name)).unwrap();
                insta::with_settings!({ snapshot_path => "../snapshots/examples", prepend_module_to_snapshot => false }, {
                    insta::assert_snapshot!(name.clone(), text);
                });
            }
        }
    }
}

#[test]
fn simulate_prints_the_summary_as_json() {
    let (code, stdout, err) = rasp(&[
        "simulate",
        "examples/mixed13.rasp",
        "--samples",
        "30",
        "--seed",
        "7",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in [
        "samples",
        "reached",
        "left_safe_set",
        "singular",
        "timed_out",
        "min_psi_margin",
        "max_abs_u",
        "acceptance_rate",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    assert_eq!(v["samples"], 30);
    assert_eq!(v["reached"], 30);
    assert_eq!(v["seed"], 7);
    assert!(v.get("plots").is_none(), "no plots without -o");
}

#[test]
fn simulate_with_an_output_directory_writes_the_plots_it_lists() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim");
    let (code, stdout, err) = rasp(&[
        "simulate",
        "examples/mixed13.rasp",
        "--samples",
        "20",
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let plots = v["plots"].as_array().expect("plots listed");
    assert_eq!(plots.len(), 6, "{plots:?}");
    for p in plots {
        let path = out.join(p.as_str().unwrap());
        assert!(std::fs::metadata(&path).unwrap().len() > 0, "{path:?}");
    }
    assert!(out.join("simulation.json").exists());
}

#[test]
fn bad_input_is_reported_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.rasp");
    std::fs::write(&bad, "state x\ninput u\nder(x) = u*u\noutput y = x\nsafe psi = 1 - y^2\ntarget phi = y^2 - 1/4\n").unwrap();
    let out = dir.path().join("out");
    let (code, _, err) = rasp(&["synth", bad.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not affine"), "{err}");
    assert!(!out.exists(), "nothing half-written");
    assert!(
        std::fs::read_dir(dir.path()).unwrap().count() == 1,
        "no staging directory left behind"
    );
}

#[test]
fn synth_json_prints_the_errors_of_an_invalid_model_as_check_does() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.rasp");
    std::fs::write(&bad, "state x\ninput u\nder(x) = u*u\noutput y = x\nsafe psi = 1 - y^2\ntarget phi = y^2 - 1/4\n").unwrap();
    let bad = bad.to_str().unwrap();
    let (code, synth_out, _) = rasp(&[
        "synth",
        bad,
        "--json",
        "-o",
        dir.path().join("o").to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    let s: serde_json::Value = serde_json::from_str(&synth_out).expect("errors as JSON");
    let (_, check_out, _) = rasp(&["check", bad, "--json"]);
    let c: serde_json::Value = serde_json::from_str(&check_out).unwrap();
    assert_eq!(s["valid"], false);
    assert_eq!(s["errors"], c["errors"]);
    assert_eq!(s["errors"][0]["line"], 3, "{s}");
}

#[test]
fn simulate_reports_the_range_of_states_outside_the_chains() {
    let (code, stdout, err) = rasp(&[
        "simulate",
        "tests/systems/internal_certified.rasp",
        "--samples",
        "20",
    ]);
    assert_eq!(code, 0, "{err}");
    let line = stdout
        .lines()
        .find(|l| l.contains("range of x3 (outside the chains)"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.contains('['), "{line}");
}
