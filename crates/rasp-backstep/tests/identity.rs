//! The certificate identity on systems with uniform and mixed relative degrees,
//! and the paper's own-chain recursion caught by it.

use rasp_backstep::{BackstepError, Chains, DerivativeScope, Design, backstep, backstep_with};
use rasp_poly::{Poly, Q, q_parse};

fn q(s: &str) -> Q {
    q_parse(s).unwrap()
}

/// A design over `m` outputs with a `k1` that couples the outputs.
fn design(gamma: &[usize], kappa: &str) -> Design {
    let m = gamma.len();
    let y = |i| Poly::var(m, i);
    let psi = (0..m).fold(Poly::one(m), |acc, i| acc - y(i).pow(2));
    // k1_i = -y_i + (product of the other outputs) / 3: couples every chain.
    let k1 = (0..m)
        .map(|i| {
            let others = (0..m)
                .filter(|&j| j != i)
                .fold(Poly::one(m), |acc, j| acc * y(j));
            -y(i) + others.scale(&q("1/3"))
        })
        .collect();
    // mu grows with the level so that the ratios mu_l / mu_{l-1} are not all one.
    let mu = gamma
        .iter()
        .map(|&g| {
            (1..g)
                .map(|l| q("2") * Q::from_integer((l as i64).into()))
                .collect()
        })
        .collect();
    let kappa = gamma
        .iter()
        .map(|&g| (1..g).map(|_| q(kappa)).collect())
        .collect();
    Design {
        chains: Chains::new(gamma),
        psi,
        k1,
        lambda: q("1/10"),
        mu,
        kappa,
    }
}

fn check(gamma: &[usize], kappa: &str, scope: DerivativeScope, expect_ok: bool) {
    let d = design(gamma, kappa);
    let result = backstep_with(&d, scope);
    match (&result, expect_ok) {
        (Ok(b), true) => {
            assert_eq!(b.v.len(), gamma.len());
            for (i, &g) in gamma.iter().enumerate() {
                assert_eq!(b.errors[i].len(), g - 1);
            }
        }
        (Err(BackstepError::IdentityFailed { terms, .. }), false) => assert!(*terms > 0),
        _ => panic!("gamma {gamma:?}, kappa {kappa}, {scope:?}: unexpected {result:?}"),
    }
}

#[test]
fn identity_holds_for_the_corrected_recursion() {
    for gamma in [
        &[1usize][..],
        &[2],
        &[3],
        &[2, 2],
        &[1, 2],
        &[1, 3],
        &[3, 1],
        &[2, 1, 3],
        &[4, 2],
    ] {
        for kappa in ["1/20", "0", "-1/2"] {
            check(gamma, kappa, DerivativeScope::Total, true);
        }
    }
}

#[test]
fn own_chain_recursion_breaks_the_identity_when_k1_couples_outputs() {
    for gamma in [&[2usize, 2][..], &[1, 3], &[3, 3]] {
        check(gamma, "1/20", DerivativeScope::OwnChain, false);
    }
    // With one output the two scopes coincide.
    check(&[3], "1/20", DerivativeScope::OwnChain, true);
}

#[test]
fn gains_are_validated() {
    let mut d = design(&[2, 2], "1/20");
    d.kappa[0][0] = q("1/10");
    assert!(matches!(backstep(&d), Err(BackstepError::Design(_))));
    let mut d = design(&[2, 2], "1/20");
    d.mu[1][0] = q("0");
    assert!(matches!(backstep(&d), Err(BackstepError::Design(_))));
    let mut d = design(&[2, 2], "1/20");
    d.mu[1].push(q("1"));
    assert!(matches!(backstep(&d), Err(BackstepError::Design(_))));
}

#[test]
fn double_integrator_matches_hand_computation() {
    // gamma = 2, psi = 1 - y^2, k1 = -y: k_2 = D k1 + mu psi' + kappa e1
    //   = -eta2 + mu (-2 y) + kappa (eta2 + y).
    let d = Design {
        chains: Chains::new(&[2]),
        psi: Poly::one(1) - Poly::var(1, 0).pow(2),
        k1: vec![-Poly::var(1, 0)],
        lambda: q("1"),
        mu: vec![vec![q("3")]],
        kappa: vec![vec![q("-1/2")]],
    };
    let b = backstep(&d).unwrap();
    let (y, e2) = (Poly::var(2, 0), Poly::var(2, 1));
    let want = -&e2 + y.scale(&q("-6")) + (&e2 + &y).scale(&q("-1/2"));
    assert_eq!(b.v[0], want);
    let e = &e2 + &y;
    assert_eq!(
        b.certificate,
        Poly::one(2) - y.pow(2) - (&e * &e).scale(&q("1/6"))
    );
}
