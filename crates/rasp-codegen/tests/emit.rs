//! Snapshots of the generated C and Rust for every example, determinism,
//! and the interpreter against the CAS evaluator.

mod common;

use common::{EXAMPLES, example};
use rasp_codegen::{Lang, LoweredLaw, emit_c, emit_rust, sources, write_sources};

fn settings() -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.set_snapshot_path("../../../snapshots/codegen");
    s.set_prepend_module_to_snapshot(false);
    s
}

#[test]
fn snapshots_of_generated_sources() {
    for (name, _) in EXAMPLES {
        let ex = example(name);
        let law = ex.law();
        let (h, c) = emit_c(&law).expect("emits C");
        let rs = emit_rust(&law).expect("emits Rust");
        settings().bind(|| {
            insta::assert_snapshot!(format!("{name}_controller.h"), h);
            insta::assert_snapshot!(format!("{name}_controller.c"), c);
            insta::assert_snapshot!(format!("{name}_controller.rs"), rs);
        });
    }
}

#[test]
fn emitting_twice_gives_identical_bytes() {
    for (name, _) in EXAMPLES {
        // Two separate pipelines, so hash-map order inside the CAS cannot
        // leak into the output either.
        let (ex1, ex2) = (example(name), example(name));
        let (l1, l2) = (ex1.law(), ex2.law());
        assert_eq!(emit_c(&l1).expect("C"), emit_c(&l2).expect("C"), "{name}");
        assert_eq!(
            emit_rust(&l1).expect("Rust"),
            emit_rust(&l2).expect("Rust"),
            "{name}"
        );
    }
}

#[test]
fn written_files_match_the_emitted_text() {
    let ex = example("poly4");
    let law = ex.law();
    let dir = tempfile::tempdir().expect("temp dir");
    let lowered = LoweredLaw::new(&law).expect("lowers");
    for lang in [Lang::C, Lang::Rust] {
        let paths = write_sources(&law, lang, dir.path()).expect("writes");
        let want = sources(&lowered, lang);
        assert_eq!(paths.len(), want.len());
        for (path, (name, text)) in paths.iter().zip(&want) {
            assert_eq!(
                path.file_name().and_then(|n| n.to_str()),
                Some(name.as_str())
            );
            assert_eq!(&std::fs::read_to_string(path).expect("readable"), text);
        }
    }
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .expect("listable")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "poly4_controller.c",
            "poly4_controller.h",
            "poly4_controller.rs"
        ],
        "no temporary files are left behind"
    );
}

#[test]
fn malformed_laws_are_typed_errors() {
    use rasp_codegen::{CodegenError, Config, ControlLaw};
    use rasp_poly::Poly;
    let ex = example("dubins");
    let good = ex.law();
    let input_symbol = ex.analysis.system.inputs[0];
    type Edit = Box<dyn Fn(&mut ControlLaw)>;
    let cases: Vec<(Edit, CodegenError)> = vec![
        (
            Box::new(|l| {
                l.alpha.pop();
            }),
            CodegenError::Shape {
                what: "alpha".into(),
                got: 1,
                want: 2,
            },
        ),
        (
            Box::new(|l| l.a[1].truncate(1)),
            CodegenError::Shape {
                what: "row 2 of the decoupling matrix".into(),
                got: 1,
                want: 2,
            },
        ),
        (
            Box::new(|l| l.chains = vec![2, 0]),
            CodegenError::ZeroDegree(2),
        ),
        (
            Box::new(|l| l.certificate = Poly::zero(3)),
            CodegenError::PolyVariables {
                what: "the certificate".into(),
                got: 3,
                want: 4,
            },
        ),
        (
            Box::new(move |l| l.a[0][0] = input_symbol),
            CodegenError::UnboundSymbol("omega".into()),
        ),
        (
            Box::new(|l| l.eta[0] = rasp_cas::Id(u32::MAX)),
            CodegenError::UnknownNode(u32::MAX),
        ),
        (Box::new(|l| l.inputs.clear()), CodegenError::Empty("input")),
    ];
    for (edit, want) in cases {
        let mut law = good.clone();
        edit(&mut law);
        assert_eq!(LoweredLaw::new(&law).err(), Some(want.clone()));
        assert_eq!(emit_c(&law).err(), Some(want.clone()));
        assert_eq!(emit_rust(&law).err(), Some(want));
    }
    for tol in [f64::NAN, -1e-3, 1.0] {
        let cfg = Config {
            pivot_tolerance: tol,
            ..Config::default()
        };
        assert!(
            matches!(
                LoweredLaw::with_config(&good, cfg),
                Err(CodegenError::PivotTolerance(_))
            ),
            "{tol}"
        );
    }
}

#[test]
fn interpreter_treats_wrong_lengths_as_non_finite() {
    use rasp_codegen::Status;
    let ex = example("poly4");
    let law = LoweredLaw::new(&ex.law()).expect("lowers");
    let mut u = [1.0, 1.0];
    assert_eq!(law.control(&[0.1, 0.2, 0.3], &mut u), Status::NonFinite);
    assert_eq!(u, [0.0, 0.0]);
    let mut u3 = [1.0; 3];
    assert_eq!(
        law.control(&[0.1, 0.2, 0.3, 0.4], &mut u3),
        Status::NonFinite
    );
    assert!(law.certificate(&[0.1]).is_nan());
    let mut eta = [0.0; 4];
    law.eta(&[0.1; 5], &mut eta);
    assert!(eta.iter().all(|v| v.is_nan()));
    let mut out = [0.0; 1];
    assert!(
        law.eta_program()
            .eval(&[0.0; 4], &mut out, &mut Vec::new())
            .is_err()
    );
    // A regular state works, and the status is Ok.
    let mut u = [0.0; 2];
    assert_eq!(law.control(&[0.1, 0.2, 0.3, 0.4], &mut u), Status::Ok);
    assert!(u.iter().all(|v| v.is_finite() && *v != 0.0));
}

#[test]
fn snapshot_of_a_header_with_a_deployment() {
    use rasp_codegen::{Deployment, InputBound, emit_c_lowered, emit_rust_lowered};
    let ex = example("poly4");
    let mut law = LoweredLaw::new(&ex.law()).expect("lowers");
    let (h_plain, c_plain) = emit_c_lowered(&law);
    law.set_deployment(Some(Deployment {
        level: rasp_poly::Q::new(1.into(), 10.into()),
        reach_time_bound: 115.13,
        input_bounds: vec![
            InputBound {
                input: "u1".into(),
                limit: Some((-4.0, 4.0)),
                bound: 3.25,
            },
            InputBound {
                input: "u2".into(),
                limit: None,
                bound: 12.0,
            },
        ],
        clearance: Some("|det A(x)| >= 0.031".into()),
        det_lower: Some(0.031),
        notes: vec!["Simulated, not proven: a note the header states.".into()],
    }));
    let (h, c) = emit_c_lowered(&law);
    assert!(
        h.contains("Simulated, not proven: a note the header states."),
        "{h}"
    );
    let rs = emit_rust_lowered(&law);
    assert_ne!(h, h_plain);
    assert_ne!(c, c_plain);
    assert!(
        h.contains("#define poly4_LEVEL 0.09999999999999999 "),
        "{h}"
    );
    settings().bind(|| {
        insta::assert_snapshot!("poly4_deployed_controller.h", h);
        insta::assert_snapshot!("poly4_deployed_controller.rs", rs);
    });
    // Clearing it gives back the text of a law that never had one.
    law.set_deployment(None);
    assert_eq!(emit_c_lowered(&law), (h_plain, c_plain));
}

#[test]
fn snapshots_of_single_precision_sources() {
    use rasp_codegen::{Config, Precision, emit_c_lowered, emit_rust_lowered};
    let ex = example("dubins");
    let config = Config {
        precision: Precision::Single,
        ..Config::default()
    };
    let law = LoweredLaw::with_config(&ex.law(), config).expect("lowers");
    let (h, c) = emit_c_lowered(&law);
    let rs = emit_rust_lowered(&law);
    assert!(
        c.contains("sinf(") || c.contains("cosf("),
        "float libm calls"
    );
    assert!(!rs.contains("f64"), "no f64 in single-precision Rust");
    settings().bind(|| {
        insta::assert_snapshot!("dubins_single_controller.h", h);
        insta::assert_snapshot!("dubins_single_controller.c", c);
        insta::assert_snapshot!("dubins_single_controller.rs", rs);
    });
}

/// The CasADi script is valid Python (when `python3` exists) and, when
/// CasADi is installed, computes the interpreter's `u` and `Psi` at
/// sampled states; without them the test says so and checks the text only.
#[test]
fn casadi_script_builds_the_same_law() {
    use std::process::Command;
    let python = Command::new("python3").arg("--version").output();
    if !python.map(|o| o.status.success()).unwrap_or(false) {
        eprintln!("python3 not found: the CasADi script's syntax is not checked");
        return;
    }
    let has_casadi = Command::new("python3")
        .args(["-c", "import casadi"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    for (name, _) in EXAMPLES {
        let ex = example(name);
        let law = ex.law();
        let bx = ex.state_box();
        let script = rasp_codegen::emit_casadi(&law, Some(&bx));
        assert!(script.contains("ca.solve(A, v - alpha)"), "{name}");
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join(format!("{name}_casadi.py"));
        std::fs::write(&path, &script).expect("written");
        let out = Command::new("python3")
            .args(["-c", "import ast, sys; ast.parse(open(sys.argv[1]).read())"])
            .arg(&path)
            .output()
            .expect("python3 runs");
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        if !has_casadi {
            eprintln!("casadi not installed: {name}'s script is checked for syntax only");
            continue;
        }
        let lowered = LoweredLaw::new(&law).expect("lowers");
        // States on a grid of the box, away from its corners.
        let states: Vec<Vec<f64>> = (1..8)
            .map(|k| {
                bx.iter()
                    .enumerate()
                    .map(|(i, &(lo, hi))| lo + (hi - lo) * (((k * (i + 3)) % 8) as f64 + 0.5) / 8.0)
                    .collect()
            })
            .collect();
        let listed: Vec<String> = states
            .iter()
            .map(|x| {
                format!(
                    "[{}]",
                    x.iter()
                        .map(|v| format!("{v:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect();
        let driver = format!(
            "import sys\nsys.path.insert(0, {dir:?})\nimport {name}_casadi as law\ncontrol, certificate, _ = law.functions()\nfor x in [{states}]:\n    u = control(x).full().ravel()\n    print(' '.join(repr(float(v)) for v in u), repr(float(certificate(x))))\n",
            dir = dir.path().display().to_string(),
            states = listed.join(", ")
        );
        let out = Command::new("python3")
            .args(["-c", &driver])
            .output()
            .expect("python3 runs");
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).expect("utf-8");
        let mut compared = 0;
        for (x, line) in states.iter().zip(text.lines()) {
            let vals: Vec<f64> = line
                .split_whitespace()
                .map(|v| v.parse().expect("a number"))
                .collect();
            let mut u = vec![0.0; lowered.nu()];
            let psi = lowered.certificate(x);
            let r = ex.reference(x);
            assert!(
                (vals[lowered.nu()] - psi).abs() <= 1e-9 * r.psi_scale.max(1e-300),
                "{name} Psi at {x:?}: {} vs {psi}",
                vals[lowered.nu()]
            );
            if lowered.control(x, &mut u) == rasp_codegen::Status::Ok && r.cond < 1e6 {
                let norm = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (a, b) in vals.iter().zip(&u) {
                    assert!(
                        (a - b).abs() <= 1e-9 * norm,
                        "{name} u at {x:?}: {a} vs {b}"
                    );
                }
                compared += 1;
            }
        }
        assert!(compared >= 3, "{name}: only {compared} states compared");
    }
}
