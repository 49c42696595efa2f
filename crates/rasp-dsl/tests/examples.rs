//! The paper's three systems parse with the right shapes and exact values.

use num_rational::BigRational;
use rasp_dsl::{Expr, Model};

fn load(name: &str) -> Model {
    let path = format!("{}/../../examples/{name}.rasp", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&path).expect("example is readable");
    match rasp_dsl::parse_model(&source, &path) {
        Ok(model) => model,
        Err(d) => panic!("{name} should parse:\n{}", d.render(&source, &path, false)),
    }
}

fn q(n: i64, d: i64) -> BigRational {
    BigRational::new(n.into(), d.into())
}

/// Shapes of a model: name, states, inputs, outputs.
struct Shape<'a> {
    name: &'a str,
    states: &'a [&'a str],
    inputs: &'a [&'a str],
    outputs: &'a [&'a str],
}

fn check(model: &Model, expect: Shape<'_>) {
    let names = model.names();
    assert_eq!(model.name, expect.name);
    assert_eq!(names.states, expect.states);
    assert_eq!(names.inputs, expect.inputs);
    assert_eq!(names.outputs, expect.outputs);
    assert_eq!(model.dynamics.len(), model.states.len());
}

#[test]
fn poly4_has_the_corrected_safe_set() {
    let m = load("poly4");
    check(
        &m,
        Shape {
            name: "poly4",
            states: &["x1", "x2", "x3", "x4"],
            inputs: &["u1", "u2"],
            outputs: &["y1", "y2"],
        },
    );
    assert_eq!(m.display(&m.safe.expr), "1 - y1^2 - y2^2");
    assert_eq!(m.outputs[0].1, Expr::State(0));
    assert_eq!(m.outputs[1].1, Expr::State(2));
    // lambda is left to the synthesis (the best rate under k1's normalisation).
    assert_eq!(m.synthesis.lambda, None);
    assert_eq!(m.synthesis.k1_degree, Some(3));
}

#[test]
fn dubins_uses_the_papers_sets() {
    let m = load("dubins");
    check(
        &m,
        Shape {
            name: "dubins",
            states: &["x1", "x2", "theta", "v"],
            inputs: &["omega", "a"],
            outputs: &["y1", "y2"],
        },
    );
    assert_eq!(
        m.display(&m.safe.expr),
        "2*(7/2 - y2)^2 - (3/2)*y1 - (y1^4 + y2^4 - 49/4)^2"
    );
    assert_eq!(
        m.display(&m.target.expr),
        "(y1 + 1/2)^2 + 4*(y2 + 19/10)^2 - 1"
    );
    let plot = m
        .synthesis
        .simulation
        .output_box
        .expect("dubins has an output box");
    assert_eq!(plot, vec![(q(-13, 5), q(13, 5)), (q(-13, 5), q(13, 5))]);
}

#[test]
fn arm2_has_exact_parameters_and_shared_slots() {
    let m = load("arm2");
    check(
        &m,
        Shape {
            name: "arm2",
            states: &["q1", "q2", "dq1", "dq2"],
            inputs: &["tau1", "tau2"],
            outputs: &["y1", "y2"],
        },
    );
    let params: Vec<(&str, BigRational)> = m
        .params
        .iter()
        .map(|p| (p.name.as_str(), p.value.clone()))
        .collect();
    assert_eq!(
        params,
        vec![
            ("m1", q(1, 1)),
            ("m2", q(1, 1)),
            ("l1", q(4, 1)),
            ("l2", q(4, 1)),
            ("lc1", q(2, 1)),
            ("lc2", q(2, 1)),
            ("I1", q(1, 50)),
            ("I2", q(1, 50)),
            ("g", q(981, 100)),
        ]
    );
    // der(dq1), der(dq2) are the slots of qdd, which read the slots of inv(M).
    let slot = |e: &Expr| match e {
        Expr::Let(i) => m.lets[*i].name.clone(),
        other => panic!("expected a slot, got {other:?}"),
    };
    assert_eq!(slot(&m.dynamics[2]), "qdd[1]");
    assert_eq!(slot(&m.dynamics[3]), "qdd[2]");
    let qdd1 = m.display(
        &m.lets
            .iter()
            .find(|l| l.name == "qdd[1]")
            .expect("slot")
            .expr,
    );
    assert!(
        qdd1.contains("{inv(M)[1,1]}") && qdd1.contains("{inv(M)[1,2]}"),
        "{qdd1}"
    );
    let inv11 = &m
        .lets
        .iter()
        .find(|l| l.name == "inv(M)[1,1]")
        .expect("slot")
        .expr;
    assert!(
        m.display(inv11).ends_with("/{det(M)}"),
        "{}",
        m.display(inv11)
    );
    assert_eq!(m.domain.len(), 1);
    assert_eq!(m.display(&m.domain[0].expr), "64 - y1^2 - y2^2");
    assert_eq!(
        m.display(&m.safe.expr),
        "-(4*(y1 - 2) - 2*y2^3)^2 + (4/5)*y2^3 + 10"
    );
}
