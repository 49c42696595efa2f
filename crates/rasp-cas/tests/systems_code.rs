//! Systems with known answers, built in code through the text reader.

mod common;

use common::expr;
use rasp_cas::{Cas, CasWarning, ControlSystem, analyse_system};

/// What a system must give.
#[derive(Debug)]
enum Expect {
    /// Relative degree, the singular set's left-hand side up to a constant
    /// factor (checked by the zero test), internal dimension.
    Ok {
        gamma: Vec<u32>,
        singular: Option<&'static str>,
        internal: usize,
    },
    /// The error kind, by a fragment of its message.
    Err(&'static str),
}

fn system(
    cas: &mut Cas,
    states: &[&str],
    inputs: &[&str],
    xdot: &[&str],
    outputs: &[&str],
) -> ControlSystem {
    ControlSystem {
        states: states.iter().map(|s| cas.symbol(s)).collect(),
        inputs: inputs.iter().map(|s| cas.symbol(s)).collect(),
        disturbances: Vec::new(),
        xdot: xdot.iter().map(|e| expr(cas, e)).collect(),
        output_names: (1..=outputs.len()).map(|k| format!("y{k}")).collect(),
        h: outputs.iter().map(|e| expr(cas, e)).collect(),
        xdot_spans: vec![None; states.len()],
        output_spans: vec![None; outputs.len()],
    }
}

fn check(
    states: &[&str],
    inputs: &[&str],
    xdot: &[&str],
    outputs: &[&str],
    expect: Expect,
) -> (Cas, Option<rasp_cas::SystemAnalysis>) {
    let mut cas = Cas::new();
    let sys = system(&mut cas, states, inputs, xdot, outputs);
    let res = analyse_system(&mut cas, &sys);
    match (res, expect) {
        (
            Ok(a),
            Expect::Ok {
                gamma,
                singular,
                internal,
            },
        ) => {
            assert_eq!(a.gamma, gamma);
            assert_eq!(a.internal_dynamics_dim, internal);
            let eq = a.warnings.iter().find_map(|w| match w {
                CasWarning::Singular { equation, .. } => Some(equation.as_str()),
                _ => None,
            });
            match (eq, singular) {
                (None, None) => {}
                (Some(eq), Some(lhs)) => {
                    let got = expr(&mut cas, eq.strip_suffix(" = 0").expect("equation"));
                    let want = expr(&mut cas, lhs);
                    assert!(
                        cas.equal(got, want).is_zero(),
                        "singular set {eq}, expected {lhs} = 0"
                    );
                }
                (eq, lhs) => panic!(
                    "singular set {eq:?}, expected {lhs:?}; det A = {}",
                    a.det_a_text
                ),
            }
            let has_internal = a
                .warnings
                .iter()
                .any(|w| matches!(w, CasWarning::InternalDynamics { .. }));
            assert_eq!(has_internal, internal > 0);
            (cas, Some(a))
        }
        (Err(e), Expect::Err(frag)) => {
            let text: Vec<String> = e.iter().map(|x| x.to_string()).collect();
            assert!(
                text.iter().any(|t| t.contains(frag)),
                "{text:?} lacks {frag:?}"
            );
            (cas, None)
        }
        (r, x) => panic!(
            "expected {x:?}, got {:?}",
            r.map(|a| (a.gamma, a.det_a_text))
                .map_err(|e| e.iter().map(|x| x.to_string()).collect::<Vec<_>>())
        ),
    }
}

#[test]
fn dubins_car() {
    let (_, a) = check(
        &["x1", "x2", "theta", "v"],
        &["w", "a"],
        &["v*cos(theta)", "v*sin(theta)", "w", "a"],
        &["x1", "x2"],
        Expect::Ok {
            gamma: vec![2, 2],
            singular: Some("v"),
            internal: 0,
        },
    );
    assert_eq!(a.unwrap().det_a_text, "-v");
}

#[test]
fn two_link_arm() {
    let mut cas = Cas::new();
    let m11 = expr(&mut cas, "24.04 + 16*cos(q2)");
    let m12 = expr(&mut cas, "4.02 + 8*cos(q2)");
    let m22 = expr(&mut cas, "4.02");
    let d = {
        let a = cas.mul(m11, m22);
        let b = cas.mul(m12, m12);
        cas.sub(a, b)
    };
    let rhs1 = expr(
        &mut cas,
        "tau1 + 8*sin(q2)*dq2*dq1 + 8*sin(q2)*(dq1 + dq2)*dq2 - 58.86*cos(q1) - 19.62*cos(q1 + q2)",
    );
    let rhs2 = expr(&mut cas, "tau2 - 8*sin(q2)*dq1*dq1 - 19.62*cos(q1 + q2)");
    let qdd1 = {
        let a = cas.mul(m22, rhs1);
        let b = cas.mul(m12, rhs2);
        let n = cas.sub(a, b);
        cas.div(n, d)
    };
    let qdd2 = {
        let a = cas.mul(m11, rhs2);
        let b = cas.mul(m12, rhs1);
        let n = cas.sub(a, b);
        cas.div(n, d)
    };
    let states: Vec<_> = ["q1", "q2", "dq1", "dq2"]
        .iter()
        .map(|s| cas.symbol(s))
        .collect();
    let sys = ControlSystem {
        inputs: vec![cas.symbol("tau1"), cas.symbol("tau2")],
        disturbances: Vec::new(),
        xdot: vec![states[2], states[3], qdd1, qdd2],
        states,
        output_names: vec!["y1".into(), "y2".into()],
        h: vec![
            expr(&mut cas, "4*cos(q1) + 4*cos(q1 + q2)"),
            expr(&mut cas, "4*sin(q1) + 4*sin(q1 + q2)"),
        ],
        xdot_spans: vec![None; 4],
        output_spans: vec![None; 2],
    };
    let a = analyse_system(&mut cas, &sys).expect("arm analyses");
    assert_eq!(a.gamma, vec![2, 2]);
    let eq = a.warnings.iter().find_map(|w| match w {
        CasWarning::Singular { equation, .. } => Some(equation.clone()),
        _ => None,
    });
    assert_eq!(
        eq.as_deref(),
        Some("sin(q2) = 0"),
        "det A = {}",
        a.det_a_text
    );
    // det A = det J / det M with det J = 16 sin(q2).
    let det_m = cas.to_text(d);
    let expected = expr(&mut cas, &format!("16*sin(q2)/({det_m})"));
    assert!(
        cas.equal(a.det_a, expected).is_zero(),
        "det A = {}",
        a.det_a_text
    );
}

#[test]
fn paper_polynomial_example() {
    check(
        &["x1", "x2", "x3", "x4"],
        &["u1", "u2"],
        &[
            "x2",
            "-x2^2 + x3^3 + x4 - 5*x1 + (2*x2^2 + 5*x3*x4 - 9*x1)*u1 + (3*x2^3 + 2*x3*x4 - 10*x1)*u2",
            "x4",
            "2*x2*x3 + 2*x3*x4 - 7*x1 + (2*x2*x3^3 + 2*x3*x4 + 7*x2)*u1 + (7*x2^2*x3 + 2*x3*x4)*u2",
        ],
        &["x1", "x3"],
        Expect::Ok {
            gamma: vec![2, 2],
            singular: Some(
                "((2*x2^2+5*x3*x4-9*x1)*(7*x2^2*x3+2*x3*x4) - (3*x2^3+2*x3*x4-10*x1)*(2*x2*x3^3+2*x3*x4+7*x2))/(-6)",
            ),
            internal: 0,
        },
    );
}

#[test]
fn table_of_systems() {
    // Mixed relative degree {1, 3}; det A = 1 + x2^2 never vanishes.
    check(
        &["x1", "x2", "x3", "x4"],
        &["u1", "u2"],
        &["x4 + (1 + x2^2)*u1", "x3", "x4", "x1^2 + u2 + x3*u1"],
        &["x1", "x2"],
        Expect::Ok {
            gamma: vec![1, 3],
            singular: None,
            internal: 0,
        },
    );
    // Three outputs, det A = x2*x3.
    check(
        &["x1", "x2", "x3"],
        &["u1", "u2", "u3"],
        &["x2*u1 + u2", "u2", "sin(x1) + u3*x3"],
        &["x1", "x2", "x3"],
        Expect::Ok {
            gamma: vec![1, 1, 1],
            singular: Some("x2*x3"),
            internal: 0,
        },
    );
    // SISO of relative degree 3 through a trigonometric chain.
    check(
        &["x1", "x2", "x3"],
        &["u"],
        &["sin(x2)", "x3", "-x1 + (2 + x1^2)*u"],
        &["x1"],
        Expect::Ok {
            gamma: vec![3],
            singular: Some("cos(x2)*(2 + x1^2)"),
            internal: 0,
        },
    );
    // Internal dynamics of dimension one.
    check(
        &["x1", "x2", "x3"],
        &["u"],
        &["x2", "u", "-x3 + x1"],
        &["x1"],
        Expect::Ok {
            gamma: vec![2],
            singular: None,
            internal: 1,
        },
    );
    // A(x) singular everywhere.
    check(
        &["x1", "x2"],
        &["u1", "u2"],
        &["u1 + x2*u2", "x2*u1 + x2^2*u2"],
        &["x1", "x2"],
        Expect::Err("relative degree not defined"),
    );
    // Not affine in the input.
    check(
        &["x1"],
        &["u"],
        &["x1 + u^2"],
        &["x1"],
        Expect::Err("der(x1) is not affine in the inputs"),
    );
    check(
        &["x1"],
        &["u"],
        &["x1 + sin(u)"],
        &["x1"],
        Expect::Err("not affine"),
    );
    // The input never reaches the output.
    check(
        &["x1", "x2"],
        &["u"],
        &["x1", "u"],
        &["x1"],
        Expect::Err("relative degree of output y1 not reached"),
    );
    // A division by zero in the dynamics.
    check(
        &["x1"],
        &["u"],
        &["u/(x1 - x1)"],
        &["x1"],
        Expect::Err("is undefined"),
    );
}
