//! One SOS program of a certificate checked against the program rebuilt
//! from the model: the independent and the library checkers, the
//! multipliers and their bases, the constraint polynomial, `m^T Q m`, PSD.

use super::{Checks, Step};
use num_traits::One;
use rasp_poly::{Poly, Q, monomials};
use rasp_sos::{CertValue, Certificate};
use serde_json::Value;

/// `m^T G m`, exactly.
fn gram_poly(nvars: usize, basis: &[Vec<u32>], g: &[Vec<Q>]) -> Poly {
    let terms = basis.iter().enumerate().flat_map(|(i, mi)| {
        basis.iter().enumerate().map(move |(j, mj)| {
            let e: Vec<u32> = mi.iter().zip(mj).map(|(a, b)| a + b).collect();
            (e, g[i][j].clone())
        })
    });
    Poly::from_terms(nvars, terms)
}

fn values(c: &Certificate) -> Vec<Q> {
    // Indices were checked by rasp-check before this runs.
    c.variables
        .iter()
        .map(|v| match &v.value {
            CertValue::Free(q) => q.clone(),
            CertValue::Gram { gram, i, j } => c.sos_variables[*gram].gram[*i][*j].clone(),
        })
        .collect()
}

pub(super) fn first_difference(a: &Poly, b: &Poly) -> Option<Vec<u32>> {
    (a - b).terms().next().map(|(e, _)| e.to_vec())
}

/// One SOS program of the certificate: its JSON, the multipliers the rule
/// asks for, and the constraint polynomial without the multiplier terms.
pub(super) struct Program<'a> {
    /// `k1` or `containment`, for the check names and sentences.
    pub label: &'a str,
    /// The certificate object as read from `certificate.json`.
    pub json: &'a Value,
    /// The name of its one SOS constraint.
    pub constraint: &'a str,
    /// What the constraint is rebuilt from, for the failure sentence.
    pub from: &'a str,
    /// Name, the polynomial multiplied, and degree of each multiplier.
    pub multipliers: Vec<(String, &'a Poly, u32)>,
    /// The constraint polynomial before the multiplier terms are subtracted.
    pub base: Poly,
}

/// Checks one certificate against the program rebuilt from the model;
/// returns the certificate for further checks.
pub(super) fn check_program(c: &mut Checks, p: Program<'_>) -> Option<Certificate> {
    let l = p.label;
    c.run(
        &format!("{l}: independent checker (rasp-check)"),
        rasp_check::check_value(p.json)
            .map(|_| ())
            .map_err(|e| format!("the {l} certificate fails the independent checker: {e}")),
    )?;
    let cert: Certificate = c.run(
        &format!("{l}: readable"),
        serde_json::from_value(p.json.clone())
            .map_err(|e| format!("the {l} certificate cannot be read: {e}")),
    )?;
    c.run(
        &format!("{l}: library checker (rasp_sos::verify)"),
        rasp_sos::verify(&cert)
            .map_err(|e| format!("the {l} certificate fails rasp_sos::verify: {e}")),
    );
    let m = p.base.nvars();
    c.run(
        &format!("{l}: number of variables"),
        (cert.nvars == m).then_some(()).ok_or_else(|| {
            format!(
                "the {l} certificate is in {} variables, the model has {m} outputs",
                cert.nvars
            )
        }),
    )?;
    let names: Vec<&str> = p.multipliers.iter().map(|(n, _, _)| n.as_str()).collect();
    let extra = cert
        .sos_variables
        .iter()
        .find(|g| !names.contains(&g.name.as_str()));
    c.run(
        &format!("{l}: no unexpected multiplier"),
        extra.map_or(Ok(()), |g| {
            Err(format!(
                "the {l} certificate has a multiplier {} that its program does not have",
                g.name
            ))
        }),
    );
    let mut rebuilt = p.base.clone();
    let mut complete = true;
    for (name, g, degree) in &p.multipliers {
        let found = cert
            .sos_variables
            .iter()
            .filter(|s| &s.name == name)
            .collect::<Vec<_>>();
        let step = match found.as_slice() {
            [s] => {
                let want = monomials(m, 0, degree / 2);
                if s.basis == want {
                    Ok(gram_poly(m, &s.basis, &s.gram))
                } else {
                    Err(format!(
                        "the basis of the {l} multiplier {name} is not the program's (all monomials of degree at most {})",
                        degree / 2
                    ))
                }
            }
            [] => Err(format!(
                "the S-procedure multiplier {name} is missing from the {l} certificate"
            )),
            _ => Err(format!(
                "the {l} certificate has the multiplier {name} twice"
            )),
        };
        match c.run(&format!("{l}: multiplier {name} and its basis"), step) {
            Some(s) => rebuilt -= &s * *g,
            None => complete = false,
        }
    }
    if !complete {
        return None;
    }
    let [sos] = cert.sos_constraints.as_slice() else {
        c.run::<()>(
            &format!("{l}: one SOS constraint"),
            Err(format!(
                "the {l} certificate has {} SOS constraints, its program has exactly one ({})",
                cert.sos_constraints.len(),
                p.constraint
            )),
        );
        return None;
    };
    c.run(
        &format!("{l}: constraint name and no other constraints"),
        if sos.name != p.constraint {
            Err(format!(
                "the {l} certificate's SOS constraint is {:?}, not {:?}",
                sos.name, p.constraint
            ))
        } else if !cert.poly_equalities.is_empty() {
            Err(format!(
                "the {l} certificate has polynomial equalities its program does not have"
            ))
        } else {
            Ok(())
        },
    )?;
    let vals = values(&cert);
    let mut stated = sos.p.known.clone();
    for (v, q) in &sos.p.terms {
        stated += q.scale(&vals[*v]);
    }
    c.run(
        &format!("{l}: constraint {} equals the one rebuilt from the model", p.constraint),
        match first_difference(&stated, &rebuilt) {
            None => Ok(()),
            Some(e) => Err(format!(
                "the {l} constraint {} in the certificate differs from the one rebuilt from {} at monomial {e:?}",
                p.constraint, p.from
            )),
        },
    );
    c.run(
        &format!("{l}: rebuilt {} == m^T Q m", p.constraint),
        match first_difference(&rebuilt, &gram_poly(m, &sos.basis, &sos.gram)) {
            None => Ok(()),
            Some(e) => Err(format!(
                "the {l} constraint {} rebuilt from the model is not m^T Q m with the certificate's Gram matrix (monomial {e:?})",
                p.constraint
            )),
        },
    );
    let psd = cert
        .sos_variables
        .iter()
        .map(|g| (g.name.as_str(), &g.gram))
        .chain([(sos.name.as_str(), &sos.gram)])
        .try_for_each(|(name, g)| {
            rasp_sos::ldl::check_psd(g).map(|_| ()).map_err(|e| {
                format!("the {l} Gram matrix of {name} is not positive semidefinite: {e}")
            })
        });
    c.run(&format!("{l}: every Gram matrix PSD (exact LDL^T)"), psd);
    Some(cert)
}

/// The `k_z` of the certificate, by the program's variable names `k<i>[e]`.
pub(super) fn k_scaled(cert: &Certificate, m: usize, degree: u32) -> Step<Vec<Poly>> {
    (1..=m)
        .map(|i| {
            let terms = monomials(m, 0, degree).into_iter().map(|e| {
                let name = format!("k{i}{e:?}");
                match cert.value_of(&name) {
                    Some(q) => Ok((e, q.clone())),
                    None => Err(format!("the k1 certificate has no coefficient {name}")),
                }
            });
            Ok(Poly::from_terms(m, terms.collect::<Step<Vec<_>>>()?))
        })
        .collect()
}

/// The coefficient bound stated by the scalar constraints: exactly
/// `bound - c >= 0` and `c + bound >= 0` for every coefficient `c` of `k_z`.
pub(super) fn coefficient_bound(cert: &Certificate, m: usize, degree: u32) -> Step<Q> {
    let mut vars = Vec::new();
    for i in 1..=m {
        for e in monomials(m, 0, degree) {
            let name = format!("k{i}{e:?}");
            vars.extend(cert.variables.iter().position(|v| v.name == name));
        }
    }
    let s = &cert.scalar_constraints;
    let bound = s
        .first()
        .map(|c| c.expr.constant.clone())
        .ok_or("the k1 certificate bounds no coefficient of k1")?;
    let expected = vars.len() * 2;
    let ok = s.len() == expected
        && vars.iter().zip(s.chunks(2)).all(|(v, pair)| {
            pair.iter().zip([-Q::one(), Q::one()]).all(|(c, sign)| {
                c.kind == rasp_sos::ScalarKind::NonNeg
                    && c.expr.constant == bound
                    && c.expr.terms.len() == 1
                    && c.expr.terms[0].var == *v
                    && c.expr.terms[0].coeff == sign
            })
        });
    if ok {
        Ok(bound)
    } else {
        Err(format!(
            "the k1 certificate's scalar constraints are not the program's coefficient bounds (two per coefficient of k1, {expected} in all, one bound)"
        ))
    }
}
