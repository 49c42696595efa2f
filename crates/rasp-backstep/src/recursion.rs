//! The corrected backstepping recursion and the exact certificate identity.

use crate::{Chains, Design, DesignError};
use rasp_poly::{Poly, Q};

/// Which variables the time derivative `D` runs over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DerivativeScope {
    /// Every chain (method spec, section 4): the correct recursion.
    Total,
    /// The paper's own-chain sums (erratum 3). Wrong whenever `k1` couples
    /// outputs; kept so tests can show that the identity check catches it.
    OwnChain,
}

/// The result of backstepping: the virtual controls, the top values `v`, and `Psi`.
#[derive(Clone, Debug)]
pub struct Backstepping {
    /// The chain layout of the eta variables.
    pub chains: Chains,
    /// `psi` as a polynomial in eta.
    pub psi: Poly,
    /// `k[i][l-1] = k^i_l` for `l = 1..gamma_i - 1` (`k^i_1 = k1^i`), polynomials in eta.
    pub k: Vec<Vec<Poly>>,
    /// `errors[i][l-1] = e^i_l = eta^i_{l+1} - k^i_l`.
    pub errors: Vec<Vec<Poly>>,
    /// `v[i]`: the closed-loop value of the top derivative of chain `i`.
    pub v: Vec<Poly>,
    /// The certificate `Psi = psi - sum |e^i_l|^2 / (2 mu^i_l)` in eta.
    pub certificate: Poly,
    /// `D Psi - lambda Psi` in eta, as computed along the closed loop.
    pub certificate_rate: Poly,
}

/// Why backstepping failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BackstepError {
    /// The design data is inconsistent.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// The certificate identity does not hold: a bug in the recursion, never a
    /// property of the model.
    #[error(
        "the certificate identity D Psi - lambda Psi = (grad psi . k1 - lambda psi) + sum (lambda/2 - kappa) e^2/mu \
         does not hold: the difference has {terms} terms, e.g. {example}"
    )]
    IdentityFailed {
        /// Number of terms of the nonzero difference.
        terms: usize,
        /// The leading terms of the difference, printed.
        example: String,
    },
}

/// Backsteps `design` with the correct (total) derivative and checks the identity.
pub fn backstep(design: &Design) -> Result<Backstepping, BackstepError> {
    backstep_with(design, DerivativeScope::Total)
}

/// Backsteps `design` with the given derivative scope; the identity is always
/// checked with the true closed-loop derivative.
pub fn backstep_with(
    design: &Design,
    scope: DerivativeScope,
) -> Result<Backstepping, BackstepError> {
    design.validate()?;
    let chains = &design.chains;
    let n = chains.nvars();
    let m = chains.len();
    let outputs = chains.output_vars();
    let lift = |p: &Poly| p.remap(n, &outputs);
    let psi = lift(&design.psi);
    let grad_psi: Vec<Poly> = design.psi.gradient().iter().map(lift).collect();
    let k1: Vec<Poly> = design.k1.iter().map(lift).collect();
    let eta = |i: usize, l: usize| Poly::var(n, chains.var(i, l));

    let mut k: Vec<Vec<Poly>> = vec![Vec::new(); m];
    let mut errors: Vec<Vec<Poly>> = vec![Vec::new(); m];
    let mut v: Vec<Option<Poly>> = vec![None; m];
    for i in chains.build_order() {
        let gamma = chains.gamma(i);
        // current = k^i_l while it is built, for l = 1..=gamma (k^i_gamma is v_i).
        let mut current = k1[i].clone();
        for l in 1..gamma {
            let e = &eta(i, l + 1) - &current;
            let mut next = derivative(&current, chains, &v, scope, i);
            let mu = &design.mu[i][l - 1];
            if l == 1 {
                next += grad_psi[i].scale(mu);
            } else {
                let ratio = mu / &design.mu[i][l - 2];
                next -= errors[i][l - 2].scale(&ratio);
            }
            next += e.scale(&design.kappa[i][l - 1]);
            k[i].push(current);
            errors[i].push(e);
            current = next;
        }
        v[i] = Some(current);
    }
    let v: Vec<Poly> = v
        .into_iter()
        .map(|p| p.expect("every chain is built"))
        .collect();

    let two = Q::from_integer(2.into());
    let mut certificate = psi.clone();
    let mut expected = grad_psi
        .iter()
        .zip(&k1)
        .fold(psi.scale(&-&design.lambda), |acc, (g, k)| acc + g * k);
    let half_lambda = &design.lambda / &two;
    for ((chain, mus), kappas) in errors.iter().zip(&design.mu).zip(&design.kappa) {
        for ((e, mu), kappa) in chain.iter().zip(mus).zip(kappas) {
            let sq = e * e;
            certificate -= sq.scale(&(Q::from_integer(1.into()) / (&two * mu)));
            expected += sq.scale(&((&half_lambda - kappa) / mu));
        }
    }
    let known: Vec<Option<Poly>> = v.iter().cloned().map(Some).collect();
    let rate = derivative(&certificate, chains, &known, DerivativeScope::Total, 0)
        - certificate.scale(&design.lambda);
    let difference = &rate - &expected;
    if !difference.is_zero() {
        let names = chains.var_names();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let text = difference.display(&names).to_string();
        let example: String = text.chars().take(200).collect();
        return Err(BackstepError::IdentityFailed {
            terms: difference.len(),
            example,
        });
    }
    Ok(Backstepping {
        chains: chains.clone(),
        psi,
        k,
        errors,
        v,
        certificate,
        certificate_rate: rate,
    })
}

/// `D p`: the time derivative of `p(eta)` along the chains, with `v[j]` the
/// top derivative of chain `j` (which must be known wherever `p` depends on
/// the top of chain `j`, guaranteed by building chains by increasing degree).
fn derivative(
    p: &Poly,
    chains: &Chains,
    v: &[Option<Poly>],
    scope: DerivativeScope,
    own: usize,
) -> Poly {
    let n = chains.nvars();
    let mut out = Poly::zero(n);
    for (j, vj) in v.iter().enumerate() {
        if scope == DerivativeScope::OwnChain && j != own {
            continue;
        }
        let gamma = chains.gamma(j);
        for s in 1..=gamma {
            let dp = p.deriv(chains.var(j, s));
            if dp.is_zero() {
                continue;
            }
            let rate = if s < gamma {
                Poly::var(n, chains.var(j, s + 1))
            } else {
                match vj {
                    Some(vj) => vj.clone(),
                    // Building by increasing degree means this is only reached
                    // by the own-chain scope, whose errors the check reports.
                    None => continue,
                }
            };
            out += &dp * &rate;
        }
    }
    out
}
