//! `rasp check --json` reports what the CAS finds: the paper's examples and a
//! table of systems with known relative degrees, internal dynamics and errors.

use std::process::Command;

fn check(file: &str) -> (i32, serde_json::Value) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = Command::new(env!("CARGO_BIN_EXE_rasp"))
        .args(["check", "--json", file])
        .current_dir(root)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        serde_json::from_slice(&out.stdout).unwrap(),
    )
}

#[test]
fn relative_degrees_and_internal_dynamics() {
    for (file, gamma, internal) in [
        ("examples/poly4.rasp", &[2u64, 2][..], 0u64),
        ("examples/dubins.rasp", &[2, 2], 0),
        ("examples/arm2.rasp", &[2, 2], 0),
        ("examples/mixed13.rasp", &[1, 3], 0),
        ("examples/pointmass3.rasp", &[2, 2, 2], 0),
        ("tests/systems/mixed13.rasp", &[1, 3], 0),
        ("tests/systems/three_outputs.rasp", &[1, 1, 1], 0),
        ("tests/systems/siso3.rasp", &[3], 0),
        ("tests/systems/internal.rasp", &[2], 1),
    ] {
        let (code, v) = check(file);
        assert_eq!(code, 0, "{file}: {v}");
        let got: Vec<u64> = v["relative_degree"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g.as_u64().unwrap())
            .collect();
        assert_eq!(got, gamma, "{file}");
        assert_eq!(v["internal_dynamics_dim"], internal, "{file}");
        assert!(v["decoupling_det"].is_string(), "{file}");
        if internal > 0 {
            assert!(
                v["warnings"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|w| w.as_str().unwrap().contains("internal")),
                "{file}"
            );
        }
    }
}

#[test]
fn decoupling_determinants_of_the_paper_systems() {
    let (_, dubins) = check("examples/dubins.rasp");
    assert_eq!(dubins["decoupling_det"], "-v");
    assert_eq!(dubins["singular_set"], "v = 0");
    let (_, arm) = check("examples/arm2.rasp");
    let det = arm["decoupling_det"].as_str().unwrap();
    assert!(det.contains("sin(q2)") && det.contains('/'), "{det}");
    assert_eq!(arm["singular_set"], "sin(q2) = 0");
}

#[test]
fn undefined_relative_degree_and_non_affine_inputs_are_errors() {
    for (file, needle) in [
        ("tests/systems/singular_everywhere.rasp", "relative degree"),
        ("tests/systems/not_affine.rasp", "not affine"),
    ] {
        let (code, v) = check(file);
        assert_eq!(code, 1, "{file}");
        assert_eq!(v["valid"], false);
        let errors = v["errors"].as_array().unwrap();
        assert!(
            errors
                .iter()
                .any(|e| e["message"].as_str().unwrap().contains(needle)),
            "{file}: {v}"
        );
        assert!(
            errors
                .iter()
                .all(|e| e["line"].as_u64().unwrap() >= 1 && e["column"].as_u64().unwrap() >= 1)
        );
    }
}
