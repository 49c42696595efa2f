//! The paper's sets: the racetrack's saddle, the arm's degenerate point and
//! unbounded band, and Example 1, where `psi` guides.

use rasp_poly::{Poly, Q, q_parse};
use rasp_synth::obstruction::{CriticalKind, OutputBox, find_obstructions};

fn q(s: &str) -> Q {
    q_parse(s).unwrap()
}

fn c(s: &str) -> Poly {
    Poly::constant(2, q(s))
}

fn y(i: usize) -> Poly {
    Poly::var(2, i)
}

fn region(lo: f64, hi: f64) -> OutputBox {
    OutputBox {
        lo: vec![lo; 2],
        hi: vec![hi; 2],
    }
}

#[test]
fn racetrack_has_a_saddle_outside_the_target() {
    // psi = 2 (3.5 - y2)^2 - 1.5 y1 - (y1^4 + y2^4 - 3.5^2)^2
    let psi = (c("7/2") - y(1)).pow(2).scale(&q("2"))
        - y(0).scale(&q("3/2"))
        - (y(0).pow(4) + y(1).pow(4) - c("49/4")).pow(2);
    let phi = (y(0) + c("1/2")).pow(2) + (y(1) + c("19/10")).pow(2).scale(&q("4")) - c("1");
    let obs = find_obstructions(&psi, &phi, &[], &region(-2.6, 2.6));
    assert!(obs.blocks());
    let saddle = obs
        .critical_points
        .iter()
        .find(|p| p.kind == CriticalKind::Saddle)
        .expect("a saddle");
    assert!(
        (saddle.y[0] - 1.0938).abs() < 1e-3 && (saddle.y[1] - 1.8076).abs() < 1e-3,
        "{saddle:?}"
    );
    assert!((saddle.psi - 4.067).abs() < 1e-2, "{saddle:?}");
    assert!(obs.unbounded.is_none());
}

#[test]
fn arm_band_has_a_degenerate_point_and_is_unbounded() {
    // psi = -(4 (y1 - 2) - 2 y2^3)^2 + 0.8 y2^3 + 10
    let psi = -(((y(0) - c("2")).scale(&q("4")) - y(1).pow(3).scale(&q("2"))).pow(2))
        + y(1).pow(3).scale(&q("4/5"))
        + c("10");
    let phi = (y(0) - c("29/5")).pow(2).scale(&(q("1") / q("36/25")))
        + (y(1) - c("19/10")).pow(2).scale(&(q("1") / q("4/25")))
        - c("1");
    let reach = c("64") - y(0).pow(2) - y(1).pow(2);
    let obs = find_obstructions(&psi, &phi, &[reach], &region(-8.0, 8.0));
    assert!(obs.blocks());
    let p = obs
        .critical_points
        .iter()
        .find(|p| p.exact.is_some())
        .expect("an exact critical point");
    assert_eq!(
        p.exact.as_deref(),
        Some(&["2".to_string(), "0".to_string()][..])
    );
    assert_eq!(p.psi, 10.0);
    assert_eq!(p.kind, CriticalKind::Degenerate);
    let u = obs.unbounded.expect("the band is unbounded");
    assert!(!u.within_domain, "the reach bounds it");
}

#[test]
fn unit_disk_guides_when_the_target_holds_its_maximum() {
    let psi = c("1") - y(0).pow(2) - y(1).pow(2);
    let phi = y(0).pow(2) + y(1).pow(2) - c("1/100");
    let obs = find_obstructions(&psi, &phi, &[], &region(-1.1, 1.1));
    assert!(!obs.blocks(), "{obs:?}");
    // Shifted target: the maximiser (0, 0) is now outside it.
    let phi = (y(0) - c("1/2")).pow(2) + y(1).pow(2) - c("1/100");
    let obs = find_obstructions(&psi, &phi, &[], &region(-1.1, 1.1));
    assert_eq!(obs.critical_points.len(), 1);
    assert_eq!(obs.critical_points[0].kind, CriticalKind::Maximum);
}
