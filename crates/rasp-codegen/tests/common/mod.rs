//! Real control laws for the shipped examples, built without the SOS step:
//! the model is parsed and analysed, a simple coupled `k1` toward the
//! target's centre is backstepped, and the result fills a `ControlLaw`.
//! Also an independent reference evaluation through the CAS and nalgebra.

#![allow(
    dead_code,
    reason = "each test file uses a different part of this module"
)]

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector};
use rasp_backstep::{Backstepping, Chains, Design, backstep};
use rasp_cas::{Analysis, Cas, analyse};
use rasp_codegen::{Certification, ControlLaw};
use rasp_dsl::Model;
use rasp_poly::{Poly, Q};

/// The examples, with the centre of their target set (`k1` steers toward it).
pub const EXAMPLES: &[(&str, &[(i64, i64)])] = &[
    ("poly4", &[(-2, 5), (1, 10)]),
    ("dubins", &[(-1, 2), (-19, 10)]),
    ("arm2", &[(29, 5), (19, 10)]),
];

/// Test-only systems in `tests/systems/`, kept apart from `EXAMPLES` so that
/// the snapshot and benchmark loops over the shipped examples do not see them.
pub const TEST_SYSTEMS: &[(&str, &[(i64, i64)])] = &[("coupled3", &[(1, 5), (1, 10), (0, 1)])];

/// A parsed, analysed and backstepped example.
pub struct Example {
    pub name: String,
    /// The model file relative to the repository root, as the generated code cites it.
    pub rel: String,
    pub model: Model,
    pub cas: Cas,
    pub analysis: Analysis,
    pub backstepping: Backstepping,
}

fn q(n: i64, d: i64) -> Q {
    Q::new(n.into(), d.into())
}

/// The repository's `examples/` directory.
pub fn examples_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// The repository's `tests/systems/` directory.
pub fn test_systems_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/systems")
}

/// Which hand-made `k1` to backstep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum K1 {
    /// `k1_i = -(y_i - c_i) + y1 y2 / 10`: small, for the tests.
    Simple,
    /// The simple one plus every monomial of degree 2 and 3 with small
    /// rational coefficients: the size of a cubic `k1` from the SOS step,
    /// for the benchmark.
    DenseCubic,
}

/// Builds the test law of the example `name`.
pub fn example(name: &str) -> Example {
    example_with(name, K1::Simple)
}

/// Builds the law of the example `name` with the given `k1`.
pub fn example_with(name: &str, kind: K1) -> Example {
    let (centre, dir, rel) = match EXAMPLES.iter().find(|e| e.0 == name) {
        Some(e) => (e.1, examples_dir(), format!("examples/{name}.rasp")),
        None => TEST_SYSTEMS
            .iter()
            .find(|e| e.0 == name)
            .map(|e| {
                (
                    e.1,
                    test_systems_dir(),
                    format!("tests/systems/{name}.rasp"),
                )
            })
            .expect("a known example"),
    };
    let source = std::fs::read_to_string(dir.join(format!("{name}.rasp")))
        .expect("example file is readable");
    let model = rasp_dsl::parse_model(&source, &rel).expect("example parses");
    let mut cas = Cas::new();
    let analysis = analyse(&model, &mut cas).expect("example analyses");
    let m = analysis.outputs.len();
    assert!(m >= 2, "the coupling needs at least two outputs");
    assert_eq!(centre.len(), m, "one centre coordinate per output");
    // k1_i = -(y_i - c_i) + y1 y2 / 10: coupled, so the backstepping's total
    // derivative runs over at least two chains.
    let mut y1y2 = vec![0; m];
    y1y2[..2].fill(1);
    let coupling = Poly::monomial(q(1, 10), &y1y2);
    let k1: Vec<Poly> = (0..m)
        .map(|i| {
            let (cn, cd) = centre[i];
            let y = Poly::var(m, i);
            let c = Poly::constant(m, q(cn, cd));
            let simple = &(&c - &y) + &coupling;
            match kind {
                K1::Simple => simple,
                K1::DenseCubic => {
                    let extra =
                        rasp_poly::monomials(m, 2, 3)
                            .into_iter()
                            .enumerate()
                            .map(|(k, e)| {
                                let sign = if (k + i) % 3 == 0 { -1 } else { 1 };
                                (
                                    e,
                                    q(sign * (k as i64 % 5 + 1), 40 + 7 * i as i64 + k as i64),
                                )
                            });
                    &simple + &Poly::from_terms(m, extra)
                }
            }
        })
        .collect();
    let gamma: Vec<usize> = analysis.system.gamma.iter().map(|&g| g as usize).collect();
    let lambda = model.synthesis.lambda.clone().unwrap_or_else(|| q(1, 100));
    let design = Design {
        chains: Chains::new(&gamma),
        psi: analysis.psi.clone(),
        k1,
        lambda,
        mu: gamma.iter().map(|&g| vec![q(1, 1); g - 1]).collect(),
        kappa: gamma.iter().map(|&g| vec![q(-1, 2); g - 1]).collect(),
    };
    let backstepping = backstep(&design).expect("backstepping succeeds");
    Example {
        name: name.to_string(),
        rel,
        model,
        cas,
        analysis,
        backstepping,
    }
}

impl Example {
    /// The control law handed to code generation.
    pub fn law(&self) -> ControlLaw<'_> {
        ControlLaw::from_system(
            &self.cas,
            &self.analysis.system,
            (
                self.backstepping.v.clone(),
                self.backstepping.certificate.clone(),
            ),
            (self.model.name.clone(), self.rel.clone()),
            Certification::NotCertified {
                reason: "test law: k1 was chosen by hand, not synthesised by SOS".into(),
            },
        )
    }

    /// The sampling box of the states, from the model's simulation block.
    pub fn state_box(&self) -> Vec<(f64, f64)> {
        let boxed = self
            .model
            .synthesis
            .simulation
            .initial_box
            .as_ref()
            .expect("the examples give an initial box");
        boxed
            .iter()
            .map(|(lo, hi)| (to_f64(lo), to_f64(hi)))
            .collect()
    }

    /// The reference answer at `x`, computed without rasp-codegen: the CAS
    /// evaluator for eta, A and alpha, `Poly::eval_f64` for v and Psi, and
    /// nalgebra's LU and SVD for the solve and the condition number.
    pub fn reference(&self, x: &[f64]) -> Reference {
        let point: Vec<_> = self
            .analysis
            .system
            .states
            .iter()
            .copied()
            .zip(x.iter().copied())
            .collect();
        let eta_ids: Vec<_> = self.analysis.system.eta.iter().flatten().copied().collect();
        let eta = self.cas.eval_f64(&eta_ids, &point);
        let m = self.analysis.system.alpha.len();
        let a_ids: Vec<_> = self.analysis.system.a.iter().flatten().copied().collect();
        let a = self.cas.eval_f64(&a_ids, &point);
        let alpha = self.cas.eval_f64(&self.analysis.system.alpha, &point);
        let v: Vec<f64> = self
            .backstepping
            .v
            .iter()
            .map(|p| p.eval_f64(&eta))
            .collect();
        let rhs: Vec<f64> = v.iter().zip(&alpha).map(|(v, a)| v - a).collect();
        // Scale of the right-hand side's terms, for a fair error bound when
        // v and alpha nearly cancel.
        let rhs_scale: Vec<f64> = self
            .backstepping
            .v
            .iter()
            .zip(&alpha)
            .map(|(p, a)| abs_eval(p, &eta) + a.abs())
            .collect();
        let am = DMatrix::from_row_slice(m, m, &a);
        let sv = am.singular_values();
        let (smax, smin) = (sv.max(), sv.min());
        let cond = if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        };
        let u = am
            .clone()
            .lu()
            .solve(&DVector::from_vec(rhs))
            .map(|s| s.as_slice().to_vec());
        let psi = self.backstepping.certificate.eval_f64(&eta);
        let psi_scale = abs_eval(&self.backstepping.certificate, &eta);
        let a_inv_norm = am.try_inverse().map(|inv| inv.abs().row_sum().max());
        Reference {
            eta,
            u,
            cond,
            psi,
            psi_scale,
            rhs_scale,
            a_inv_norm,
        }
    }
}

/// What the reference evaluation gives at one state.
#[derive(Clone, Debug)]
pub struct Reference {
    pub eta: Vec<f64>,
    /// `None` where LU finds A exactly singular.
    pub u: Option<Vec<f64>>,
    /// 2-norm condition number of A (infinite if singular).
    pub cond: f64,
    pub psi: f64,
    /// `sum |c| |eta^k|` over the terms of Psi.
    pub psi_scale: f64,
    /// `sum |c| |eta^k| + |alpha_i|` per row.
    pub rhs_scale: Vec<f64>,
    /// Infinity norm of A^-1, where it exists.
    pub a_inv_norm: Option<f64>,
}

/// `sum |c| prod |x_i|^e`: the size of the terms a polynomial adds up.
pub fn abs_eval(p: &Poly, x: &[f64]) -> f64 {
    p.terms()
        .map(|(e, c)| {
            let mut t = rasp_codegen::q_to_f64(c).abs();
            for (xi, &k) in x.iter().zip(e) {
                t *= xi.abs().powi(k as i32);
            }
            t
        })
        .sum()
}

fn to_f64(q: &Q) -> f64 {
    rasp_codegen::q_to_f64(q)
}

/// States on which `A(x)` is exactly singular, per example (erratum 5):
/// poly4 on `x2 = x4 = 0`, Dubins at `v = 0`, the arm at `q2 = 0`, coupled3
/// on `p1 p2 p3 = -1` (only up to rounding, which leaves `A` numerically
/// singular: a pivot near `1e-16` of its scale).
pub fn singular_state(name: &str, mut x: Vec<f64>) -> Vec<f64> {
    match name {
        "poly4" => {
            x[1] = 0.0;
            x[3] = 0.0;
        }
        "dubins" => x[3] = 0.0,
        "arm2" => x[1] = 0.0,
        "coupled3" => {
            // |p1|, |p2| >= 0.8 keeps p3 = -1/(p1 p2) inside the box's +-1.9.
            x[0] = x[0].signum() * x[0].abs().max(0.8);
            x[1] = x[1].signum() * x[1].abs().max(0.8);
            x[2] = -1.0 / (x[0] * x[1]);
        }
        _ => {}
    }
    x
}
