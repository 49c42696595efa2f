//! DSOS and SDSOS relaxations of a global lower bound: for
//! `p = (x^2 + y^2 - 1)^2 + (x + y)^2`, whose minimum is 0 (at
//! `(1, -1)/sqrt 2` and its negative), the SOS bound is 0 and the DSOS
//! (an LP) and SDSOS (an SOCP) bounds are valid, with
//! `DSOS <= SDSOS <= SOS <= 0`, and certified exactly like any other.

mod common;

use common::{check_certificate, poly};
use num_traits::Signed;
use rasp_poly::Poly;
use rasp_sos::{
    CertifyOptions, FaceOptions, GramCone, LinPoly, SdpForm, SolveOptions, SosProgram, Status,
};

fn data() -> Poly {
    poly(
        2,
        &[
            ("1", &[4, 0]),
            ("2", &[2, 2]),
            ("1", &[0, 4]),
            ("-1", &[2, 0]),
            ("-1", &[0, 2]),
            ("2", &[1, 1]),
            ("1", &[0, 0]),
        ],
    )
}

fn true_minimum() -> f64 {
    0.0
}

/// The bound in `cone`; a relaxed bound is also certified and checked <= the minimum.
fn bound(cone: GramCone, form: SdpForm) -> f64 {
    let p = data();
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert!(p.eval_f64(&[s, -s]).abs() < 1e-12);
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    let id = prog
        .add_sos("p - gamma", LinPoly::known(p) - gamma * &Poly::one(2))
        .unwrap();
    prog.set_cone(id, cone).unwrap();
    assert_eq!(prog.cone(id), Some(cone));
    prog.maximize(gamma).unwrap();
    let opts = SolveOptions {
        form,
        retry: false,
        ..SolveOptions::default()
    };
    let sol = prog.solve(&opts).unwrap();
    assert_eq!(sol.status, Status::Solved, "{cone:?}: {:?}", sol.attempts);
    let b = sol.objective.unwrap();
    if cone != GramCone::Psd {
        // The relaxed optimum is certified like any other (SDSOS reaches the
        // tight SOS bound 0 here, so it may need a face).
        let cert = prog
            .certify_on_faces(
                &sol,
                &opts,
                &FaceOptions::default(),
                &CertifyOptions::default(),
            )
            .unwrap_or_else(|e| panic!("{cone:?} {form:?}: {e}"))
            .certificate;
        check_certificate(&cert);
        let g = cert.value_of("gamma").unwrap();
        assert!(
            !g.is_positive(),
            "{cone:?}: certified {g} above the minimum"
        );
    }
    b
}

#[test]
fn dsos_below_sdsos_below_sos() {
    let sos = bound(GramCone::Psd, SdpForm::Image);
    let sdsos = bound(GramCone::Sdd, SdpForm::Image);
    let dsos = bound(GramCone::Dd, SdpForm::Image);
    // Both embeddings pose the same cones.
    for (cone, b) in [(GramCone::Sdd, sdsos), (GramCone::Dd, dsos)] {
        let k = bound(cone, SdpForm::Kernel);
        assert!((k - b).abs() < 1e-6, "{cone:?}: kernel {k}, image {b}");
    }
    eprintln!("DSOS {dsos}, SDSOS {sdsos}, SOS {sos}");
    assert!((sos - true_minimum()).abs() < 1e-6, "{sos}");
    assert!(
        dsos <= sdsos + 1e-7 && sdsos <= sos + 1e-7,
        "{dsos} {sdsos} {sos}"
    );
    assert!(dsos <= true_minimum(), "{dsos}");
    // Strictly weaker here: the cross term 2xy needs an off-diagonal entry
    // as large as the diagonal it sits between.
    assert!(dsos < sos - 1e-3, "{dsos} {sos}");
}

/// DSOS multipliers in the S-procedure (`set_var_cone`): `min x^2 y` on
/// `[-1, 1]^2` is -1; with diagonally dominant multipliers of degree 2 the
/// bound is still valid (at most -1) and certified.
#[test]
fn dsos_multipliers_give_a_valid_bound() {
    let obj = poly(2, &[("1", &[2, 1])]);
    let gs = vec![
        poly(2, &[("1", &[0, 0]), ("-1", &[2, 0])]),
        poly(2, &[("1", &[0, 0]), ("-1", &[0, 2])]),
    ];
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    let p = LinPoly::known(obj) - gamma * &Poly::one(2);
    let sp = prog.add_nonneg_on("box", p, &gs, 2).unwrap();
    for s in &sp.multipliers {
        prog.set_var_cone(s.gram, GramCone::Dd).unwrap();
    }
    prog.maximize(gamma).unwrap();
    let opts = SolveOptions::default();
    let sol = prog.solve(&opts).unwrap();
    assert!(sol.status.is_solved(), "{:?}", sol.attempts);
    let b = sol.objective.unwrap();
    assert!(b <= -1.0 + 1e-7, "{b}");
    let cert = prog
        .certify_on_faces(
            &sol,
            &opts,
            &FaceOptions::default(),
            &CertifyOptions::default(),
        )
        .unwrap()
        .certificate;
    check_certificate(&cert);
    assert!(cert.value_of("gamma").unwrap() <= &rasp_sos::Q::from_integer((-1).into()));
}
