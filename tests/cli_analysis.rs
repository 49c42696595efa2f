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

#[test]
fn a_determinant_of_one_plus_squares_is_proven_nonsingular_and_dubins_still_warns() {
    let (code, v) = check("tests/corpus/analysis/det_one_plus_squares.rasp");
    assert_eq!(code, 0, "{v}");
    assert!(v["singular_set"].is_null(), "{v}");
    assert!(
        v["nonsingular"]
            .as_str()
            .unwrap()
            .contains("positive definite"),
        "{v}"
    );
    assert!(
        v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .all(|w| !w.as_str().unwrap().contains("singular")),
        "{v}"
    );
    let (_, dubins) = check("examples/dubins.rasp");
    assert!(dubins["nonsingular"].is_null(), "{dubins}");
    let located = dubins["located_warnings"].as_array().unwrap();
    let singular = located
        .iter()
        .find(|w| {
            w["message"]
                .as_str()
                .unwrap()
                .contains("singular where v = 0")
        })
        .unwrap_or_else(|| panic!("dubins warns about v = 0: {dubins}"));
    // `output y1 = x1, y2 = x2` on line 15, from column 13.
    assert_eq!(
        (singular["line"].as_u64(), singular["column"].as_u64()),
        (Some(15), Some(13))
    );
}

#[test]
fn analysis_errors_point_at_the_equation_that_causes_them() {
    for (file, needle, line, column) in [
        ("tests/systems/not_affine.rasp", "not affine", 6, 11),
        ("tests/corpus/analysis/log_of_zero.rasp", "logarithm", 4, 11),
        (
            "tests/corpus/analysis/tan_at_pole.rasp",
            "division by zero",
            5,
            11,
        ),
        (
            "tests/systems/singular_everywhere.rasp",
            "singular everywhere",
            8,
            13,
        ),
        ("tests/corpus/analysis/exponent_limit.rasp", "1048576", 5, 5),
    ] {
        let (code, v) = check(file);
        assert_eq!(code, 1, "{file}: {v}");
        let e = &v["errors"][0];
        assert!(
            e["message"].as_str().unwrap().contains(needle),
            "{file}: {v}"
        );
        assert_eq!(
            (e["line"].as_u64(), e["column"].as_u64()),
            (Some(line), Some(column)),
            "{file}: {v}"
        );
    }
}
