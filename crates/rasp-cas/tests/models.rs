//! Model files through `rasp_dsl::parse_model` and the analysis: the paper's
//! examples (`examples/*.rasp`) and the table in `tests/systems/*.rasp`.

use rasp_cas::{Cas, CheckSummary, analyse};

/// Expected outcome of one model file.
enum Expect {
    /// Relative degree, a fragment of the singular-set equation (or none),
    /// internal dynamics dimension.
    Ok(&'static [u32], Option<&'static str>, usize),
    /// A fragment of one error message.
    Err(&'static str),
}

fn check(path: &str, expect: Expect) -> Option<CheckSummary> {
    let full = format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{full}: {e}"));
    let model = match rasp_dsl::parse_model(&source, path) {
        Ok(m) => m,
        Err(d) => panic!("{path} does not parse:\n{}", d.render(&source, path, false)),
    };
    let mut cas = Cas::new();
    match (analyse(&model, &mut cas), expect) {
        (Ok(a), Expect::Ok(gamma, singular, internal)) => {
            let s = CheckSummary::new(&a, &mut cas);
            assert_eq!(s.relative_degree, gamma, "{path}");
            assert_eq!(s.internal_dynamics_dim, internal, "{path}");
            match (&s.singular_set, singular) {
                (None, None) => {}
                (Some(eq), Some(frag)) => assert!(eq.contains(frag), "{path}: {eq} lacks {frag}"),
                (got, want) => panic!("{path}: singular set {got:?}, expected {want:?}"),
            }
            assert_eq!(
                s.warnings.len(),
                usize::from(singular.is_some()) + usize::from(internal > 0),
                "{path}: {:?}",
                s.warnings
            );
            Some(s)
        }
        (Err(e), Expect::Err(frag)) => {
            let text: Vec<String> = e.iter().map(|x| x.to_string()).collect();
            assert!(
                text.iter().any(|t| t.contains(frag)),
                "{path}: {text:?} lacks {frag:?}"
            );
            None
        }
        (Ok(a), Expect::Err(frag)) => {
            panic!(
                "{path}: expected an error with {frag:?}, got {:?}",
                a.system.gamma
            )
        }
        (Err(e), Expect::Ok(..)) => panic!(
            "{path}: {:?}",
            e.iter().map(|x| x.to_string()).collect::<Vec<_>>()
        ),
    }
}

#[test]
fn paper_examples() {
    let d = check(
        "examples/dubins.rasp",
        Expect::Ok(&[2, 2], Some("v = 0"), 0),
    )
    .unwrap();
    assert_eq!(d.decoupling_det, "-v");
    let a = check(
        "examples/arm2.rasp",
        Expect::Ok(&[2, 2], Some("sin(q2) = 0"), 0),
    )
    .unwrap();
    assert!(a.decoupling_det.contains("sin(q2)"), "{}", a.decoupling_det);
    check("examples/poly4.rasp", Expect::Ok(&[2, 2], Some("x2"), 0));
}

#[test]
fn table_of_systems() {
    check("tests/systems/mixed13.rasp", Expect::Ok(&[1, 3], None, 0));
    check(
        "tests/systems/three_outputs.rasp",
        Expect::Ok(&[1, 1, 1], Some("x2*x3 = 0"), 0),
    );
    check(
        "tests/systems/siso3.rasp",
        Expect::Ok(&[3], Some("cos(x2)"), 0),
    );
    check("tests/systems/internal.rasp", Expect::Ok(&[2], None, 1));
    check(
        "tests/systems/singular_everywhere.rasp",
        Expect::Err("relative degree not defined"),
    );
    check(
        "tests/systems/not_affine.rasp",
        Expect::Err("der(x2) is not affine in the inputs"),
    );
}

#[test]
fn summary_serialises_with_the_agreed_keys() {
    let s = check(
        "examples/dubins.rasp",
        Expect::Ok(&[2, 2], Some("v = 0"), 0),
    )
    .unwrap();
    let v = serde_json::to_value(&s).unwrap();
    for key in [
        "relative_degree",
        "decoupling_det",
        "decoupling_matrix",
        "internal_dynamics_dim",
        "warnings",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["relative_degree"], serde_json::json!([2, 2]));
    let text = s.to_string();
    assert!(text.contains("relative degree: {2, 2}"), "{text}");
}

#[test]
fn arm_summary_names_the_singular_set() {
    let s = check(
        "examples/arm2.rasp",
        Expect::Ok(&[2, 2], Some("sin(q2) = 0"), 0),
    )
    .unwrap();
    println!("{s}");
    assert_eq!(s.singular_set.as_deref(), Some("sin(q2) = 0"));
}
