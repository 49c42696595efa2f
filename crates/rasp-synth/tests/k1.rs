//! Step one on the paper's Example 1 (where psi guides) and on the racetrack
//! (where it cannot, so the margin form must not certify).

use rasp_poly::{Poly, Q, q_parse};
use rasp_synth::k1::{K1Form, K1Options, K1Problem, K1Verdict, solve_k1};
use rasp_synth::scaling::Scaling;

fn q(s: &str) -> Q {
    q_parse(s).unwrap()
}

fn c(s: &str) -> Poly {
    Poly::constant(2, q(s))
}

fn y(i: usize) -> Poly {
    Poly::var(2, i)
}

fn poly4() -> K1Problem {
    let psi = c("1") - y(0).pow(2) - y(1).pow(2);
    // 2 ((y2 - 0.1)/2)^2 + 3 ((y1 + 0.4)/3)^4 + (3 y1 + 0.3)^2 (4 y2 + 0.2)^2 - 0.01
    let phi = (y(1) - c("1/10")).pow(2).scale(&q("1/2"))
        + (y(0) + c("2/5")).pow(4).scale(&q("1/27"))
        + (y(0).scale(&q("3")) + c("3/10")).pow(2) * (y(1).scale(&q("4")) + c("1/5")).pow(2)
        - c("1/100");
    K1Problem {
        psi,
        phi,
        domain: vec![],
        scaling: Scaling::from_box(&[q("-1"), q("-1")], &[q("1"), q("1")]),
        k1_degree: 3,
        multiplier_degree: None,
    }
}

#[test]
fn poly4_certifies_exactly() {
    let p = poly4();
    let r = solve_k1(&p, &K1Options::default()).unwrap();
    eprintln!("lambda {} stats {:?}", r.lambda, r.stats);
    let K1Verdict::Certified(cert) = &r.verdict else {
        panic!("{:?}", r.verdict)
    };
    rasp_sos::verify(cert).unwrap();
}

#[test]
fn racetrack_does_not_certify() {
    let psi = (c("7/2") - y(1)).pow(2).scale(&q("2"))
        - y(0).scale(&q("3/2"))
        - (y(0).pow(4) + y(1).pow(4) - c("49/4")).pow(2);
    let phi = (y(0) + c("1/2")).pow(2) + (y(1) + c("19/10")).pow(2).scale(&q("4")) - c("1");
    let p = K1Problem {
        psi,
        phi,
        domain: vec![],
        scaling: Scaling::from_box(&[q("-5/2"), q("-5/2")], &[q("5/2"), q("5/2")]),
        k1_degree: 3,
        multiplier_degree: None,
    };
    let r = solve_k1(&p, &K1Options::default()).unwrap();
    assert!(
        !matches!(r.verdict, K1Verdict::Certified(_)),
        "{:?}",
        r.stats
    );
    let paper = solve_k1(
        &p,
        &K1Options {
            form: K1Form::Paper,
            ..K1Options::default()
        },
    )
    .unwrap();
    eprintln!("paper delta {:?}", paper.stats.delta);
    assert!(matches!(paper.verdict, K1Verdict::NumericalOnly(_)));
}
