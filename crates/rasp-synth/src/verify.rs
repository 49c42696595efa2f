//! `rasp verify`'s library side: everything a synthesis directory claims,
//! re-derived from the model and checked against `certificate.json` and
//! `k1.json`.
//!
//! Nothing in the files is trusted that can be recomputed: the model's CAS
//! analysis, its sets, the scaling, every SOS constraint polynomial (rebuilt
//! from `k1`, `lambda`, the multipliers' Gram matrices and the scaling), the
//! multiplier bases, the coefficient bound, the gains and the backstepping.
//! The files supply only what the solver found: the rational values of `k1`,
//! `lambda`, the Gram matrices and `eps`. Each certificate is also run
//! through [`rasp_sos::verify`] and the independent [`rasp_check`].

use crate::guide::containment_multipliers;
use crate::k1::{K1Problem, ScaledSets, multipliers, scale_sets};
use crate::pipeline::{
    DEFAULT_K1_DEGREE, DEFAULT_MU, build_controller, gains, kappa_of, region_of, scaled_k1,
};
use crate::report::{
    backstepping_json, model_digest, poly_text, scaling_json, sets_json, system_json,
};
use crate::scaling::{Scaling, normalise};
use num_traits::{One, Signed};
use rasp_backstep::{Backstepping, Chains, Design, backstep};
use rasp_cas::{Analysis, Cas, CasError};
use rasp_dsl::Model;
use rasp_poly::{Poly, Q, q_to_string};
use rasp_sos::{CertValue, Certificate};
use serde::Serialize;
use serde_json::Value;

/// One named check and its outcome.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// What was checked, in a few words.
    pub name: String,
    /// Whether it held.
    pub ok: bool,
    /// On failure, one sentence naming what failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// What the model and the files rebuild, for the code comparison.
pub struct Rebuilt {
    /// The arena of the analysis.
    pub cas: Cas,
    /// The model's analysis.
    pub analysis: Analysis,
    /// The backstepping redone from the certificate's `k1`.
    pub backstep: Backstepping,
    /// The path the generated code's header names.
    pub source: String,
    /// The internal dynamics, re-decided from the model.
    pub internal: Option<crate::internal::InternalDynamics>,
}

/// The checks in order, and what was rebuilt when far enough.
pub struct Verification {
    /// Every check run.
    pub checks: Vec<Check>,
    /// Present when the backstepping could be redone.
    pub rebuilt: Option<Rebuilt>,
}

impl Verification {
    /// The first failed check's sentence, if any failed.
    pub fn first_failure(&self) -> Option<&str> {
        self.checks.iter().find_map(|c| c.failure.as_deref())
    }
}

/// Why verification cannot start: the model itself is invalid.
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The CAS rejected the model.
    #[error("the model cannot be analysed")]
    Cas(Vec<CasError>),
}

/// The texts of a synthesis directory's files.
pub struct Files<'a> {
    /// `certificate.json`.
    pub certificate: &'a str,
    /// `k1.json`.
    pub k1: &'a str,
}

mod compare;
mod sos;

use compare::{is_round, json, rational, same};
use sos::{Program, check_program, coefficient_bound, first_difference, k_scaled};

type Step<T> = Result<T, String>;

struct Checks(Vec<Check>);

impl Checks {
    /// Records a check; returns its value when it held.
    fn run<T>(&mut self, name: &str, r: Step<T>) -> Option<T> {
        let (ok, failure, value) = match r {
            Ok(v) => (true, None, Some(v)),
            Err(e) => (false, Some(e), None),
        };
        self.0.push(Check {
            name: name.into(),
            ok,
            failure,
        });
        value
    }
}

fn texts(l: &[Poly], names: &[String]) -> Value {
    Value::from(l.iter().map(|p| poly_text(p, names)).collect::<Vec<_>>())
}

/// Verifies a synthesis directory's files against the model.
pub fn verify(model: &Model, files: &Files<'_>) -> Result<Verification, VerifyError> {
    let mut cas = Cas::new();
    let analysis = rasp_cas::analyse(model, &mut cas).map_err(VerifyError::Cas)?;
    let mut c = Checks(Vec::new());
    let rebuilt = run(&mut c, model, files, cas, analysis);
    Ok(Verification {
        checks: c.0,
        rebuilt,
    })
}

/// What the files and the model agree on once the binding holds.
struct Bound {
    cert: Value,
    k1_file: Value,
    guiding: Poly,
    scaling: Scaling,
    scaled: ScaledSets,
}

fn run(
    c: &mut Checks,
    model: &Model,
    files: &Files<'_>,
    cas: Cas,
    analysis: Analysis,
) -> Option<Rebuilt> {
    let bound = binding(c, model, files, &cas, &analysis)?;
    let (lambda, k1) = step_one(c, model, &analysis, &bound)?;
    if let Some(g) = &analysis.guide {
        containment(c, &analysis, g, &bound)?;
    }
    step_two(c, model, (cas, analysis), &bound, lambda, k1)
}

/// The model digest, the CAS analysis, the sets, the guide and the scaling.
fn binding(
    c: &mut Checks,
    model: &Model,
    files: &Files<'_>,
    cas: &Cas,
    analysis: &Analysis,
) -> Option<Bound> {
    let cert = c.run(
        "certificate.json is JSON",
        json("certificate.json", files.certificate),
    )?;
    let k1_file = c.run("k1.json is JSON", json("k1.json", files.k1))?;
    c.run(
        "certificate says certified",
        (cert["certified"] == Value::Bool(true))
            .then_some(())
            .ok_or_else(|| "certificate.json does not say the synthesis was certified".to_string())
            .and_then(|_| {
                (k1_file["certified"] == Value::Bool(true))
                    .then_some(())
                    .ok_or_else(|| "k1.json does not say its k1 is certified".to_string())
            }),
    )?;
    c.run(
        "model digest",
        same(
            "the model digest",
            &cert["model"]["digest"],
            &Value::from(model_digest(model)),
        )
        .map_err(|e| format!("{e}: the certificate was made for another model or an edited one")),
    )?;
    let outputs = analysis.system.output_names.clone();
    let m = outputs.len();
    c.run(
        "relative degree, chain coordinates, A(x), alpha(x)",
        same(
            "the CAS analysis",
            &cert["system"],
            &system_json(cas, &analysis.system),
        ),
    );
    let a = analysis;
    c.run(
        "psi, phi and the domain facts",
        same("the sets", &cert["sets"], &sets_json(a)),
    );
    c.run(
        "outputs",
        same(
            "the outputs",
            &cert["outputs"],
            &Value::from(outputs.clone()),
        )
        .and_then(|_| {
            same(
                "the outputs of k1.json",
                &k1_file["outputs"],
                &cert["outputs"],
            )
        }),
    );
    let guiding = a.guide.clone().unwrap_or_else(|| a.psi.clone());
    let guide = a
        .guide
        .as_ref()
        .map_or(Value::Null, |g| Value::from(poly_text(g, &outputs)));
    c.run(
        "guide",
        same("the guide", &cert["guide"], &guide)
            .and_then(|_| same("the guide of k1.json", &k1_file["guide"], &guide)),
    )?;
    let (_, lo, hi) = region_of(model, m);
    let scaling = Scaling::from_box(&lo, &hi);
    // The scaling does not depend on the degree of k1.
    let problem = K1Problem {
        psi: guiding.clone(),
        phi: a.phi.clone(),
        domain: a.domain.clone(),
        scaling: scaling.clone(),
        k1_degree: DEFAULT_K1_DEGREE,
        multiplier_degree: model.synthesis.multiplier_degree,
    };
    let scaled: ScaledSets = scale_sets(&problem);
    c.run(
        "scaling",
        same(
            "the scaling",
            &cert["scaling"],
            &scaling_json(&scaling, &scaled),
        ),
    );
    Some(Bound {
        cert,
        k1_file,
        guiding,
        scaling,
        scaled,
    })
}

/// The degree of `k1`: the model's, or (when the model leaves it open) the
/// one of `1..=DEFAULT_K1_DEGREE` whose coefficients the certificate has,
/// the highest monomial present and the next one absent.
fn k1_degree(cert: &Certificate, m: usize, given: Option<u32>) -> Step<u32> {
    let top = |d: u32| {
        let mut e = vec![0; m];
        e[0] = d;
        cert.value_of(&format!("k1{e:?}")).is_some()
    };
    let candidates: Vec<u32> = given.map_or_else(|| (1..=DEFAULT_K1_DEGREE).collect(), |d| vec![d]);
    candidates
        .iter()
        .copied()
        .find(|&d| top(d) && !top(d + 1))
        .ok_or_else(|| {
            format!(
                "the k1 certificate's coefficients are not those of a k1 of degree {candidates:?}"
            )
        })
}

/// Step one: `lambda` and `k1` from the files, the program from the model;
/// returns `lambda` and `k1(y)`.
fn step_one(c: &mut Checks, model: &Model, a: &Analysis, b: &Bound) -> Option<(Q, Vec<Poly>)> {
    let (cert, k1_file, scaled) = (&b.cert, &b.k1_file, &b.scaled);
    let outputs = &a.system.output_names;
    let m = outputs.len();
    let lambda = c.run(
        "lambda in k1.json",
        rational(&k1_file["lambda"], "lambda in k1.json"),
    )?;
    c.run(
        "lambda agrees between the files",
        (cert["lambda"] == k1_file["lambda"])
            .then_some(())
            .ok_or_else(|| "lambda in k1.json differs from certificate.json's".to_string()),
    );
    c.run(
        "lambda follows the program's rule",
        match &model.synthesis.lambda {
            Some(given) if *given != lambda => Err(format!(
                "lambda is {}, but the model fixes it to {}",
                q_to_string(&lambda),
                q_to_string(given)
            )),
            _ if !lambda.is_positive() => Err(format!("lambda is {}, not positive", q_to_string(&lambda))),
            None if !is_round(&lambda) => Err(format!(
                "lambda is {}, not one significant digit below the solver's rate as the program picks it",
                q_to_string(&lambda)
            )),
            _ => Ok(()),
        },
    )?;
    let k1_json = &cert["k1_sos"];
    // k_z enters sigma as grad psi_s . k_z; its coefficients come from the file.
    let (kz, k1_degree) = match serde_json::from_value::<Certificate>(k1_json.clone()) {
        Ok(k) if rasp_check::check_value(k1_json).is_ok() => c.run(
            "k1 degree and coefficients in the certificate",
            k1_degree(&k, m, model.synthesis.k1_degree).and_then(|d| Ok((k_scaled(&k, m, d)?, d))),
        )?,
        // check_program reports why the certificate cannot be used.
        _ => (vec![Poly::zero(m); m], 0),
    };
    let mut base_k1 = -scaled.psi.scale(&lambda);
    for (g, k) in scaled.psi.gradient().iter().zip(&kz) {
        base_k1 += g * k;
    }
    let k1_cert = check_program(
        c,
        Program {
            label: "k1",
            json: k1_json,
            constraint: "sigma",
            from: "the model, k1, lambda and the multipliers",
            multipliers: multipliers(scaled, k1_degree, model.synthesis.multiplier_degree),
            base: base_k1,
        },
    );
    let k1_cert = k1_cert?;
    c.run(
        "k1 coefficient bound follows the program's rule",
        coefficient_bound(&k1_cert, m, k1_degree).and_then(|bound| {
            let over = k1_cert
                .variables
                .iter()
                .filter(|v| v.name.starts_with('k'))
                .filter_map(|v| match &v.value {
                    CertValue::Free(q) => Some(q),
                    CertValue::Gram { .. } => None,
                })
                .any(|q| q.abs() > bound);
            match &model.synthesis.lambda {
                None if bound != Q::one() => Err(format!(
                    "the k1 coefficient bound is {}, but the program bounds the coefficients of k1 by 1 when the model leaves lambda to rasp",
                    q_to_string(&bound)
                )),
                Some(_) if !(bound.is_integer() && bound >= Q::one()) => Err(format!(
                    "the k1 coefficient bound is {}, not a whole multiple of 1 as the program scales it",
                    q_to_string(&bound)
                )),
                _ if over => Err("a coefficient of k1 exceeds the bound".into()),
                _ => Ok(()),
            }
        }),
    );
    let k1 = b.scaling.field_from_scaled(&kz);
    let k1_text = texts(&k1, outputs);
    c.run(
        "k1.json's k1 is the certificate's",
        same("k1 of k1.json", &k1_file["k1"], &k1_text),
    );
    c.run(
        "certificate.json's k1 is the certificate's",
        same("k1 of certificate.json", &cert["k1"], &k1_text),
    );

    Some((lambda, k1))
}

/// The guide's containment in the safe set, and that it meets the target.
fn containment(c: &mut Checks, a: &Analysis, g: &Poly, b: &Bound) -> Option<()> {
    let (cert, scaling) = (&b.cert, &b.scaling);
    let m = a.psi.nvars();
    let (psi_s, _) = normalise(&scaling.to_scaled(&a.psi));
    let (g_s, _) = normalise(&scaling.to_scaled(g));
    let dom_s: Vec<Poly> = a
        .domain
        .iter()
        .map(|d| normalise(&scaling.to_scaled(d)).0)
        .collect();
    let eps = c.run(
        "containment eps",
        rational(&cert["containment_eps"], "containment eps").and_then(|e| {
            if e.is_positive() && is_round(&e) {
                Ok(e)
            } else {
                Err(format!(
                    "the containment margin eps = {} is not a positive round number",
                    q_to_string(&e)
                ))
            }
        }),
    )?;
    check_program(
        c,
        Program {
            label: "containment",
            json: &cert["containment_sos"],
            constraint: "containment",
            from: "the model, eps and the multipliers",
            multipliers: containment_multipliers(&psi_s, &g_s, &dom_s),
            base: &psi_s - &Poly::constant(m, eps),
        },
    )?;
    let point: Step<Vec<Q>> = cert["guide_meets_target_at"]
        .as_array()
        .ok_or_else(|| {
            "certificate.json gives no point where the guide meets the target".to_string()
        })
        .and_then(|p| p.iter().map(|q| rational(q, "the target point")).collect());
    c.run(
        "guide meets the target",
        point.and_then(|p| {
            (p.len() == m && g.eval(&p).is_positive() && a.phi.eval(&p).is_negative())
                .then_some(())
                .ok_or_else(|| "the stated point does not have psi_g > 0 and phi < 0: the guide is not shown to meet the target".to_string())
        }),
    );
    Some(())
}

/// Step two: the backstepping redone with the model's gains, its identity,
/// `Psi` and the virtual controls.
fn step_two(
    c: &mut Checks,
    model: &Model,
    (mut cas, analysis): (Cas, Analysis),
    bound: &Bound,
    lambda: Q,
    k1: Vec<Poly>,
) -> Option<Rebuilt> {
    let (cert, k1_file) = (&bound.cert, &bound.k1_file);
    let a = &analysis;
    let gamma = &a.system.gamma;
    let (lambda, k1) = scaled_k1(model, &lambda, &k1);
    let mu = c.run(
        "mu",
        gains(model.synthesis.mu.as_ref(), DEFAULT_MU, gamma, "mu").map_err(|e| e.to_string()),
    )?;
    let kappa = [false, true]
        .iter()
        .filter_map(|&paper| kappa_of(model, gamma, &lambda, paper).ok())
        .find(|k| crate::report::qs(k) == k1_file["kappa"])
        .ok_or_else(|| {
            "kappa in k1.json is neither the model's (or the default) nor the paper's lambda/2"
                .to_string()
        });
    c.run(
        "mu in k1.json",
        same("mu", &k1_file["mu"], &crate::report::qs(&mu)),
    );
    let kappa = c.run("kappa in k1.json", kappa)?;
    let design = Design {
        chains: Chains::new(&gamma.iter().map(|&g| g as usize).collect::<Vec<_>>()),
        psi: bound.guiding.clone(),
        k1,
        lambda: lambda.clone(),
        mu,
        kappa,
    };
    let b = c.run(
        "backstepping",
        backstep(&design).map_err(|e| format!("the backstepping fails: {e}")),
    )?;
    c.run(
        "identity D Psi - lambda Psi (method section 4)",
        identity(&design, &b),
    );
    c.run(
        "virtual controls, v and Psi in eta",
        same(
            "the backstepping",
            &cert["backstepping"],
            &backstepping_json(&design, &b),
        ),
    );
    let controller = build_controller(&mut cas, &analysis, &b);
    c.run(
        "Psi(x)",
        same(
            "Psi(x)",
            &cert["Psi"],
            &Value::from(cas.to_text(controller.certificate)),
        ),
    );
    // The identity is formal: every sqrt, log and division must be proven
    // defined on the certified set, as the synthesis proved it.
    let domain = crate::domain::check_domain(
        &mut cas,
        model,
        &analysis,
        &bound.guiding,
        controller.certificate,
    );
    let states = analysis.system.states.clone();
    c.run(
        "domain of definition",
        match crate::domain::failure(&domain, &cas, &states, analysis.guide.is_some()) {
            None => Ok(()),
            Some(why) => Err(why),
        },
    );
    let internal = crate::internal::internal_dynamics(&mut cas, &analysis, &bound.guiding);
    let source = cert["model"]["source"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    Some(Rebuilt {
        cas,
        analysis,
        backstep: b,
        source,
        internal,
    })
}

/// `D Psi - lambda Psi = (grad psi . k1 - lambda psi) + sum (lambda/2 - kappa) e^2 / mu`
/// as polynomials in eta. `D` is applied here (not taken from the
/// backstepping): `D eta^i_l = eta^i_{l+1}`, `D eta^i_gamma = v_i`, with the
/// errors `e^i_l = eta^i_{l+1} - k^i_l` rebuilt from the virtual controls.
fn identity(d: &Design, b: &Backstepping) -> Step<()> {
    let chains = &d.chains;
    let n = chains.nvars();
    let eta = |i: usize, l: usize| Poly::var(n, chains.var(i, l));
    let total_derivative = |p: &Poly| {
        let mut out = Poly::zero(n);
        for i in 0..chains.len() {
            let g = chains.gamma(i);
            for l in 1..=g {
                let next = if l < g { eta(i, l + 1) } else { b.v[i].clone() };
                out += &p.deriv(chains.var(i, l)) * &next;
            }
        }
        out
    };
    let lhs = total_derivative(&b.certificate) - b.certificate.scale(&d.lambda);
    let outputs = chains.output_vars();
    let lift = |p: &Poly| p.remap(n, &outputs);
    let mut rhs = -lift(&d.psi).scale(&d.lambda);
    for (g, k) in d.psi.gradient().iter().zip(&d.k1) {
        rhs += &lift(g) * &lift(k);
    }
    let half = &d.lambda / Q::from_integer(2.into());
    for (i, ks) in b.k.iter().enumerate() {
        for (l, k) in ks.iter().enumerate() {
            let e = eta(i, l + 2) - k;
            let w = (&half - &d.kappa[i][l]) / &d.mu[i][l];
            rhs += (&e * &e).scale(&w);
        }
    }
    match first_difference(&lhs, &rhs) {
        None if !d.kappa.iter().flatten().any(|k| *k > half) => Ok(()),
        None => Err(
            "a kappa exceeds lambda/2, so the certificate's extra term is not nonnegative".into(),
        ),
        Some(e) => Err(format!(
            "the certificate identity of method section 4 fails at eta monomial {e:?}"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rasp_poly::q_parse;

    fn design() -> Design {
        let q = |s| q_parse(s).unwrap();
        let y = Poly::var(1, 0);
        Design {
            chains: Chains::new(&[3]),
            psi: Poly::one(1) - y.pow(2),
            k1: vec![-y.pow(3)],
            lambda: q("1/5"),
            mu: vec![vec![q("1"), q("2")]],
            kappa: vec![vec![q("-1/2"), q("1/10")]],
        }
    }

    #[test]
    fn the_identity_holds_for_a_backstepped_design_and_fails_for_an_edited_one() {
        let d = design();
        let mut b = backstep(&d).unwrap();
        assert_eq!(identity(&d, &b), Ok(()));
        b.v[0] += Poly::var(3, 0);
        let e = identity(&d, &b).unwrap_err();
        assert!(e.contains("identity of method section 4 fails"), "{e}");
    }

    #[test]
    fn the_identity_check_sees_a_changed_kappa() {
        let mut d = design();
        let b = backstep(&d).unwrap();
        // The same polynomials with a larger kappa: the extra term's weight changes.
        d.kappa[0][1] = q_parse("1/5").unwrap();
        assert!(identity(&d, &b).is_err());
    }
}
