//! `rasp verify` through the binary: fresh syntheses and the stored
//! certificates under `tests/certificates/` verify, and every class of
//! tampering is rejected (exit 3) with a sentence naming what failed.

mod common;

use common::root;
use rasp_sos::{CertValue, Certificate};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The certified shipped examples, each stored under `tests/certificates/`.
const CERTIFIED: [&str; 6] = [
    "poly4",
    "arm2-guided",
    "arm2-searched",
    "dubins-guided",
    "mixed13",
    "pointmass3",
];

fn rasp(args: &[&str]) -> (i32, String) {
    let out = common::rasp(args);
    (out.status.code().unwrap_or(-1), common::text(&out))
}

fn verify(model: &str, dir: &Path) -> (i32, String) {
    rasp(&["verify", model, dir.to_str().unwrap()])
}

fn stored(name: &str) -> PathBuf {
    root().join("tests/certificates").join(name)
}

/// A scratch copy of a stored certificate directory.
fn copy_of(name: &str) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join(name);
    std::fs::create_dir(&dir).unwrap();
    for entry in std::fs::read_dir(stored(name)).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), dir.join(entry.file_name())).unwrap();
    }
    (tmp, dir)
}

fn edit_json(dir: &Path, file: &str, f: impl FnOnce(&mut Value)) {
    let path = dir.join(file);
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

fn edit_text(dir: &Path, file: &str, f: impl FnOnce(String) -> String) {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, f(text)).unwrap();
}

fn add(q: &Value, delta: i64) -> Value {
    let q =
        rasp_poly::q_parse(q.as_str().unwrap()).unwrap() + rasp_poly::Q::from_integer(delta.into());
    Value::from(rasp_poly::q_to_string(&q))
}

/// Index of monomial `e` in a basis.
fn position(basis: &Value, e: &[u32]) -> usize {
    let want = serde_json::json!(e);
    basis
        .as_array()
        .unwrap()
        .iter()
        .position(|m| *m == want)
        .unwrap()
}

/// Removes multiplier `name` and folds its terms into the constraint's known
/// part, so the forged certificate is consistent with itself.
fn drop_multiplier(v: &mut Value, name: &str) {
    let mut c: Certificate = serde_json::from_value(v.clone()).unwrap();
    let g = c.sos_variables.iter().position(|s| s.name == name).unwrap();
    let gone = |x: &CertValue| matches!(x, CertValue::Gram { gram, .. } if *gram == g);
    let values: Vec<rasp_poly::Q> = c
        .variables
        .iter()
        .map(|x| match &x.value {
            CertValue::Free(q) => q.clone(),
            CertValue::Gram { gram, i, j } => c.sos_variables[*gram].gram[*i][*j].clone(),
        })
        .collect();
    let mut renumber = Vec::new();
    let mut kept = Vec::new();
    for x in &c.variables {
        renumber.push((!gone(&x.value)).then_some(kept.len()));
        if !gone(&x.value) {
            let mut x = x.clone();
            if let CertValue::Gram { gram, .. } = &mut x.value {
                *gram -= usize::from(*gram > g);
            }
            kept.push(x);
        }
    }
    for s in &mut c.sos_constraints {
        let mut terms = Vec::new();
        for (var, p) in &s.p.terms {
            match renumber[*var] {
                Some(k) => terms.push((k, p.clone())),
                None => s.p.known += p.scale(&values[*var]),
            }
        }
        s.p.terms = terms;
    }
    c.variables = kept;
    c.sos_variables.remove(g);
    *v = serde_json::to_value(&c).unwrap();
}

#[test]
fn fresh_syntheses_of_the_certified_examples_verify() {
    for example in CERTIFIED {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let model = format!("examples/{example}.rasp");
        let (code, text) = rasp(&[
            "synth",
            &model,
            "-o",
            out.to_str().unwrap(),
            "--no-simulate",
        ]);
        assert_eq!(code, 0, "{example}: {text}");
        let (code, text) = verify(&model, &out);
        assert_eq!(code, 0, "{example}: {text}");
        assert!(text.starts_with("VALID: "), "{text}");
    }
}

#[test]
fn the_stored_certificates_verify() {
    for example in CERTIFIED {
        let (code, text) = verify(&format!("examples/{example}.rasp"), &stored(example));
        assert_eq!(code, 0, "{example}: {text}");
    }
}

#[test]
fn json_lists_every_check_with_its_result() {
    let (code, text) = rasp(&[
        "verify",
        "examples/arm2-guided.rasp",
        stored("arm2-guided").to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{text}");
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["valid"], true);
    let names: Vec<&str> = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            assert_eq!(c["ok"], true, "{c}");
            c["name"].as_str().unwrap()
        })
        .collect();
    for part in [
        "model digest",
        "k1: independent checker (rasp-check)",
        "k1: library checker (rasp_sos::verify)",
        "k1: multiplier s_domain1 and its basis",
        "containment: rebuilt containment == m^T Q m",
        "identity D Psi - lambda Psi (method section 4)",
        "arm2_guided_controller.c regenerated byte for byte",
    ] {
        assert!(names.contains(&part), "{part} missing from {names:?}");
    }
}

#[test]
fn layout_and_comments_do_not_change_the_digest_but_a_coefficient_does() {
    let tmp = tempfile::tempdir().unwrap();
    let source = std::fs::read_to_string(root().join("examples/poly4.rasp")).unwrap();
    let relaid = tmp.path().join("relaid.rasp");
    std::fs::write(
        &relaid,
        format!("// a new comment\n\n{}", source.replace(" + ", "  +  ")),
    )
    .unwrap();
    let (code, text) = verify(relaid.to_str().unwrap(), &stored("poly4"));
    assert_eq!(code, 0, "{text}");
    let changed = tmp.path().join("changed.rasp");
    std::fs::write(&changed, source.replace("- 5*x1", "- 6*x1")).unwrap();
    let (code, text) = verify(changed.to_str().unwrap(), &stored("poly4"));
    assert_eq!(code, 3, "{text}");
    assert!(text.contains("model digest"), "{text}");
}

#[test]
fn a_model_that_leaves_the_degree_of_k1_open_verifies() {
    let tmp = tempfile::tempdir().unwrap();
    let source = std::fs::read_to_string(root().join("examples/mixed13.rasp")).unwrap();
    let model = tmp.path().join("open.rasp");
    std::fs::write(&model, source.replace("k1_degree = 3", "")).unwrap();
    let (model, out) = (model.to_str().unwrap(), tmp.path().join("out"));
    let (code, text) = rasp(&["synth", model, "-o", out.to_str().unwrap(), "--no-simulate"]);
    assert_eq!(code, 0, "{text}");
    let (code, text) = verify(model, &out);
    assert_eq!(code, 0, "{text}");
}

/// `k1_scale = 1/2`: the files keep the certified `k1` and rate, the law
/// runs at half of both, and `verify` rebuilds the scaled design from the
/// model (its backstepping identity at the halved rate included).
#[test]
fn a_scaled_k1_verifies_at_the_scaled_rate() {
    let tmp = tempfile::tempdir().unwrap();
    let source = std::fs::read_to_string(root().join("examples/mixed13.rasp")).unwrap();
    let scaled = source.replace("k1_degree = 3", "k1_degree = 3\n  k1_scale = 1/2");
    assert_ne!(scaled, source);
    let model = tmp.path().join("scaled.rasp");
    std::fs::write(&model, scaled).unwrap();
    let (model, out) = (model.to_str().unwrap(), tmp.path().join("out"));
    let (code, text) = rasp(&["synth", model, "-o", out.to_str().unwrap(), "--no-simulate"]);
    assert_eq!(code, 0, "{text}");
    let read = |f: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(f)).unwrap()).unwrap()
    };
    let (report, k1) = (read("report.json"), read("k1.json"));
    let q = |v: &Value| rasp_poly::q_parse(v.as_str().unwrap()).unwrap();
    let certified = q(&report["sos"]["lambda"]);
    assert_eq!(q(&k1["lambda"]), certified);
    assert_eq!(
        q(&report["backstepping"]["lambda"]) * rasp_poly::Q::from_integer(2.into()),
        certified
    );
    assert_eq!(report["backstepping"]["k1_scale"], "1/2");
    let (code, text) = verify(model, &out);
    assert_eq!(code, 0, "{text}");
}

/// Each class of forgery, applied to a copy of the stored certificate of
/// `example`; `expect` is part of the sentence that must name the failure.
struct Tamper {
    class: &'static str,
    example: &'static str,
    model: &'static str,
    edit: fn(&Path),
    expect: &'static str,
}

fn sigma(v: &mut Value) -> &mut Value {
    &mut v["k1_sos"]["sos_constraints"][0]
}

fn tampers() -> Vec<Tamper> {
    vec![
        Tamper {
            class: "constant and matching Gram entry changed together",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    let s = sigma(v);
                    let k = position(&s["basis"], &[0, 0]);
                    for t in s["p"]["known"]["terms"].as_array_mut().unwrap() {
                        if t[0] == serde_json::json!([0, 0]) {
                            t[1] = add(&t[1], 1);
                        }
                    }
                    s["gram"][k][k] = add(&s["gram"][k][k], 1);
                })
            },
            expect: "differs from the one rebuilt from the model",
        },
        Tamper {
            class: "Psi edited",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    v["Psi"] = Value::from(format!("{} + 1", v["Psi"].as_str().unwrap()))
                })
            },
            expect: "Psi(x) in the file differs",
        },
        Tamper {
            class: "every constraint deleted",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    for k in ["sos_constraints", "poly_equalities", "scalar_constraints"] {
                        v["k1_sos"][k] = serde_json::json!([]);
                    }
                })
            },
            expect: "has 0 SOS constraints, its program has exactly one",
        },
        Tamper {
            class: "k1 coefficient bound loosened from 1 to 100",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    for s in v["k1_sos"]["scalar_constraints"].as_array_mut().unwrap() {
                        s["expr"]["constant"] = Value::from("100");
                    }
                })
            },
            expect: "coefficient bound is 100",
        },
        Tamper {
            class: "multiplier basis changed to an unrelated monomial",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    v["k1_sos"]["sos_variables"][0]["basis"][0] = serde_json::json!([7, 3])
                })
            },
            expect: "basis of the k1 multiplier s0 is not the program's",
        },
        Tamper {
            class: "swapped model",
            example: "poly4",
            model: "mixed13",
            edit: |_| {},
            expect: "the model digest in the file differs",
        },
        Tamper {
            class: "lambda changed in k1.json",
            example: "poly4",
            model: "poly4",
            edit: |d| edit_json(d, "k1.json", |v| v["lambda"] = Value::from("1/10")),
            expect: "lambda in k1.json differs from certificate.json's",
        },
        Tamper {
            class: "lambda changed in both files",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "k1.json", |v| v["lambda"] = Value::from("1/10"));
                edit_json(d, "certificate.json", |v| v["lambda"] = Value::from("1/10"));
            },
            expect: "the k1 constraint sigma in the certificate differs from the one rebuilt",
        },
        Tamper {
            class: "mu changed in k1.json",
            example: "poly4",
            model: "poly4",
            edit: |d| edit_json(d, "k1.json", |v| v["mu"][0][0] = Value::from("2")),
            expect: "mu in the file differs from the one recomputed from the model at [0][0]",
        },
        Tamper {
            class: "kappa changed in k1.json",
            example: "poly4",
            model: "poly4",
            edit: |d| edit_json(d, "k1.json", |v| v["kappa"][1][0] = Value::from("-1")),
            expect: "kappa in k1.json is neither",
        },
        Tamper {
            class: "k1 changed in k1.json",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "k1.json", |v| {
                    v["k1"][0] = Value::from(format!("{} + y2", v["k1"][0].as_str().unwrap()))
                })
            },
            expect: "k1 of k1.json in the file differs from the one recomputed from the model at [0]",
        },
        Tamper {
            class: "generated C edited",
            example: "poly4",
            model: "poly4",
            edit: |d| edit_text(d, "poly4_controller.c", |t| t.replacen("0.5", "0.6", 1)),
            expect: "poly4_controller.c differs from the one regenerated",
        },
        Tamper {
            class: "generated Rust edited",
            example: "poly4",
            model: "poly4",
            edit: |d| edit_text(d, "poly4_controller.rs", |t| format!("{t}\n")),
            expect: "poly4_controller.rs differs",
        },
        Tamper {
            class: "symmetric Gram matrix that is not PSD (same polynomial)",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    // 1 * y1y2 and y1 * y2 give the same monomial: moving weight
                    // between them keeps m^T Q m and breaks PSD.
                    let s = sigma(v);
                    let (one, xy) = (
                        position(&s["basis"], &[0, 0]),
                        position(&s["basis"], &[1, 1]),
                    );
                    let (x, y) = (
                        position(&s["basis"], &[1, 0]),
                        position(&s["basis"], &[0, 1]),
                    );
                    for (i, j, t) in [
                        (one, xy, 1000),
                        (xy, one, 1000),
                        (x, y, -1000),
                        (y, x, -1000),
                    ] {
                        s["gram"][i][j] = add(&s["gram"][i][j], t);
                    }
                })
            },
            expect: "is not positive semidefinite",
        },
        Tamper {
            class: "S-procedure multiplier dropped (consistently)",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    drop_multiplier(&mut v["k1_sos"], "s1")
                })
            },
            expect: "the S-procedure multiplier s1 is missing",
        },
        Tamper {
            class: "domain multiplier dropped from the containment",
            example: "arm2-guided",
            model: "arm2-guided",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    drop_multiplier(&mut v["containment_sos"], "s_domain1")
                })
            },
            expect: "the S-procedure multiplier s_domain1 is missing from the containment certificate",
        },
        Tamper {
            class: "constraint basis reordered",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    sigma(v)["basis"].as_array_mut().unwrap().swap(0, 1)
                })
            },
            expect: "sigma is not m^T Q m",
        },
        Tamper {
            class: "multiplier basis reordered",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    v["k1_sos"]["sos_variables"][0]["basis"]
                        .as_array_mut()
                        .unwrap()
                        .swap(0, 1)
                })
            },
            expect: "basis of the k1 multiplier s0 is not the program's",
        },
        Tamper {
            class: "1/0 entry",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    sigma(v)["gram"][0][0] = Value::from("1/0")
                })
            },
            expect: "zero denominator",
        },
        Tamper {
            class: "non-number entry",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    sigma(v)["gram"][0][1] = Value::from("zero")
                })
            },
            expect: "not a rational number",
        },
        Tamper {
            class: "truncated certificate",
            example: "poly4",
            model: "poly4",
            edit: |d| edit_text(d, "certificate.json", |t| t[..t.len() / 2].to_string()),
            expect: "certificate.json is not valid JSON",
        },
        Tamper {
            class: "truncated k1.json",
            example: "poly4",
            model: "poly4",
            edit: |d| edit_text(d, "k1.json", |t| t[..t.len() - 3].to_string()),
            expect: "k1.json is not valid JSON",
        },
        Tamper {
            class: "containment margin changed",
            example: "arm2-guided",
            model: "arm2-guided",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    v["containment_eps"] = Value::from("1/1000")
                })
            },
            expect: "the containment constraint containment in the certificate differs",
        },
        Tamper {
            class: "virtual control edited",
            example: "mixed13",
            model: "mixed13",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    let k = &mut v["backstepping"]["virtual_controls"][1][1];
                    *k = Value::from(format!("{} + 1", k.as_str().unwrap()));
                })
            },
            expect: "the backstepping in the file differs from the one recomputed from the model at virtual_controls[1][1]",
        },
        Tamper {
            class: "certified flag cleared",
            example: "poly4",
            model: "poly4",
            edit: |d| {
                edit_json(d, "certificate.json", |v| {
                    v["certified"] = Value::Bool(false)
                })
            },
            expect: "does not say the synthesis was certified",
        },
    ]
}

#[test]
fn every_class_of_tampering_is_rejected_with_a_sentence() {
    let list = tampers();
    assert!(list.len() >= 15);
    for t in list {
        let (_tmp, dir) = copy_of(t.example);
        (t.edit)(&dir);
        let (code, text) = verify(&format!("examples/{}.rasp", t.model), &dir);
        assert_eq!(code, 3, "{}: {text}", t.class);
        assert!(text.starts_with("INVALID: "), "{}: {text}", t.class);
        assert!(
            text.contains(t.expect),
            "{}: expected {:?} in {text}",
            t.class,
            t.expect
        );
        assert!(!text.contains("panicked"), "{}: {text}", t.class);
        eprintln!("{}: {}", t.class, text.trim_end());
    }
}

#[test]
fn usage_and_model_errors_have_their_own_exit_codes() {
    let (code, text) = verify("examples/poly4.rasp", Path::new("/nonexistent/dir"));
    assert_eq!(code, 2, "{text}");
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.rasp");
    std::fs::write(&bad, "model bad\nstate x\n").unwrap();
    let (code, text) = verify(bad.to_str().unwrap(), &stored("poly4"));
    assert_eq!(code, 1, "{text}");
}
