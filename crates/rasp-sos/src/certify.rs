//! From a numerical solution to an exact certificate: round, project, check.
//!
//! Rounding uses a fixed denominator `N` (`round(x N) / N`), which keeps the
//! numbers short; best rational approximations would not. Only the Gram
//! matrices of SOS *constraints* are projected, since their polynomial is
//! determined once everything else is rounded; the projection onto
//! `{Q : m^T Q m = p}` is orthogonal and splits by monomial, so it spreads
//! each coefficient residual evenly over the entries that produce it.
//! The candidate is then handed to [`verify`], so nothing is called
//! certified that the verifier has not re-derived.
//!
//! A monomial of an SOS constraint's polynomial that no pair of basis
//! monomials produces (outside the Newton polytope's reach: `z` in
//! `x^2 + 3 z - 7 lambda z`) must have coefficient zero, which the solver
//! meets only to its tolerance; after rounding it is a small nonzero
//! residual that no Gram matrix of the constraint can absorb. Such
//! residuals are moved into the multipliers: the smallest (least-squares)
//! exact correction of the free variables and of the SOS *variables'* Gram
//! entries that zeroes every such coefficient and keeps every equality
//! ([`repair_unreachable`]).

use crate::certificate::{
    CertExpr, CertGram, CertLinPoly, CertPolyEq, CertScalar, CertSos, CertTerm, CertValue, CertVar,
    Certificate, FORMAT, VerifyError, verify,
};
use crate::expr::{LinExpr, LinPoly};
use crate::program::{SosProgram, VarKind};
use crate::psd;
use crate::solution::{Solution, Status};
use num_traits::Zero;
use rasp_poly::{Q, q_from_f64_rounded};
use std::collections::HashMap;
use thiserror::Error;

/// Options of [`SosProgram::certify`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CertifyOptions {
    /// Rounding denominators, tried in order (smallest certificate first).
    pub denominators: Vec<u64>,
}

impl Default for CertifyOptions {
    fn default() -> CertifyOptions {
        CertifyOptions {
            denominators: vec![10_000, 100_000, 1_000_000, 10_000_000, 100_000_000],
        }
    }
}

/// Why one rounding attempt failed.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum AttemptError {
    /// A value is NaN or infinite.
    #[error("variable {0} has no finite value")]
    NonFinite(String),
    /// A monomial of an SOS constraint that no pair of basis monomials produces.
    #[error(
        "SOS constraint {what}: coefficient {coeff} of {monomial:?} cannot come from the basis"
    )]
    Unrepresentable {
        /// Which constraint.
        what: String,
        /// The monomial.
        monomial: Vec<u32>,
        /// Its nonzero coefficient.
        coeff: Q,
    },
    /// No Gram matrix on the constraint's face represents its polynomial
    /// (the face is too small for the rounded values).
    #[error("{0}: no Gram matrix on its face represents the polynomial")]
    NotOnFace(String),
    /// The exact check of the rounded, projected candidate failed.
    #[error("{0}")]
    Verify(VerifyError),
}

/// The solution could not be certified exactly: a numerical answer only.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum NumericalOnly {
    /// The solver's status admits no certificate.
    #[error("numerical only: solver status {0:?} has no feasible point to round")]
    NotSolved(Status),
    /// The solution belongs to another program.
    #[error("numerical only: the solution does not belong to this program")]
    Mismatch,
    /// Facial reduction found no face to restrict to, or could not re-solve on it.
    #[error("numerical only: {0}")]
    Face(String),
    /// Every rounding denominator failed; the reason of each.
    #[error("numerical only: {}", .0.iter().map(|(n, e)| format!("N={n}: {e}")).collect::<Vec<_>>().join("; "))]
    Failed(Vec<(u64, AttemptError)>),
}

fn cert_expr(e: &LinExpr) -> CertExpr {
    CertExpr {
        constant: e.constant.clone(),
        terms: e
            .terms
            .iter()
            .map(|(v, c)| CertTerm {
                var: v.0,
                coeff: c.clone(),
            })
            .collect(),
    }
}

fn cert_linpoly(p: &LinPoly) -> CertLinPoly {
    CertLinPoly {
        known: p.constant.clone(),
        terms: p.terms.iter().map(|(v, q)| (v.0, q.clone())).collect(),
    }
}

fn round_matrix(m: &[Vec<f64>], n: u64) -> Option<Vec<Vec<Q>>> {
    let side = m.len();
    let mut out = vec![vec![Q::zero(); side]; side];
    for (i, j) in psd::packed_entries(side) {
        let q = q_from_f64_rounded(m[i][j], n)?;
        out[j][i] = q.clone();
        out[i][j] = q;
    }
    Some(out)
}

/// Moves `q` to the nearest (Frobenius) matrix with `m^T q m == p`.
fn project(
    what: &str,
    basis: &[Vec<u32>],
    q: &mut [Vec<Q>],
    p: &rasp_poly::Poly,
) -> Result<(), AttemptError> {
    let mut classes: HashMap<Vec<u32>, Vec<(usize, usize)>> = HashMap::new();
    for (i, j) in psd::packed_entries(basis.len()) {
        let e: Vec<u32> = basis[i].iter().zip(&basis[j]).map(|(a, b)| a + b).collect();
        classes.entry(e).or_default().push((i, j));
    }
    for (e, c) in p.terms() {
        if !classes.contains_key(e) && !c.is_zero() {
            return Err(AttemptError::Unrepresentable {
                what: what.to_string(),
                monomial: e.to_vec(),
                coeff: c.clone(),
            });
        }
    }
    for (e, entries) in &classes {
        let mut sum = Q::zero();
        let mut count = 0i64;
        for &(i, j) in entries {
            let k = if i == j { 1 } else { 2 };
            sum += &q[i][j] * Q::from_integer(k.into());
            count += k;
        }
        let delta = (p.coeff(e) - sum) / Q::from_integer(count.into());
        if delta.is_zero() {
            continue;
        }
        for &(i, j) in entries {
            q[i][j] += &delta;
            if i != j {
                q[j][i] += &delta;
            }
        }
    }
    Ok(())
}

/// On a face `Q = V W V^T`: rounds `W`, moves it to the nearest (Frobenius,
/// in packed coordinates) `W` with `m^T V W V^T m == p` exactly, and returns
/// `Q`. The coefficient classes no longer split by monomial, so this is one
/// exact least-norm solve.
#[allow(clippy::too_many_arguments)]
fn project_face(
    what: &str,
    basis: &[Vec<u32>],
    v: &[Vec<Q>],
    w: &[Vec<f64>],
    n: u64,
    p: &rasp_poly::Poly,
    movable: &[(usize, &rasp_poly::Poly)],
    values: &mut [Q],
) -> Result<Vec<Vec<Q>>, AttemptError> {
    let k = w.len();
    let pk = psd::packed_len(k);
    let mut w0 = round_matrix(w, n).ok_or_else(|| AttemptError::NonFinite(what.to_string()))?;
    let mut rows: HashMap<Vec<u32>, crate::exact::Row> = HashMap::new();
    let live: Vec<usize> = (0..basis.len())
        .filter(|&i| v[i].iter().any(|x| !x.is_zero()))
        .collect();
    for &i in &live {
        for &j in &live {
            let e: Vec<u32> = basis[i].iter().zip(&basis[j]).map(|(a, b)| a + b).collect();
            let row = rows.entry(e).or_default();
            for (a, b) in psd::packed_entries(k) {
                let x = if a == b {
                    &v[i][a] * &v[j][a]
                } else {
                    &v[i][a] * &v[j][b] + &v[i][b] * &v[j][a]
                };
                if !x.is_zero() {
                    *row.entry(psd::packed_index(a, b)).or_insert_with(Q::zero) += x;
                }
            }
        }
    }
    // Multiplier entries used nowhere else move with W (column pk + t,
    // coefficient -P_v: the polynomial moves as W's side does).
    for (t, (_, pv)) in movable.iter().enumerate() {
        for (e, c) in pv.terms() {
            rows.entry(e.to_vec())
                .or_default()
                .insert(pk + t, -c.clone());
        }
    }
    for (e, c) in p.terms() {
        if !rows.contains_key(e) && !c.is_zero() {
            return Err(AttemptError::Unrepresentable {
                what: what.to_string(),
                monomial: e.to_vec(),
                coeff: c.clone(),
            });
        }
    }
    let entries: Vec<(usize, usize)> = psd::packed_entries(k).collect();
    let (mut a, mut b) = (
        Vec::with_capacity(rows.len()),
        Vec::with_capacity(rows.len()),
    );
    for (e, row) in rows {
        let mut r = p.coeff(&e);
        for (&col, x) in row.range(..pk) {
            let (i, j) = entries[col];
            r -= x * &w0[i][j];
        }
        a.push(row);
        b.push(r);
    }
    let d = crate::exact::least_norm(&a, &b, pk + movable.len())
        .ok_or_else(|| AttemptError::NotOnFace(what.to_string()))?;
    for (t, &(var, _)) in movable.iter().enumerate() {
        values[var] += &d[pk + t];
    }
    for (&(i, j), dx) in entries.iter().zip(d) {
        w0[i][j] += &dx;
        if i != j {
            w0[j][i] = w0[i][j].clone();
        }
    }
    // Q = V W V^T.
    let vw: Vec<Vec<Q>> = v
        .iter()
        .map(|row| {
            (0..k)
                .map(|c| {
                    row.iter()
                        .zip(&w0)
                        .filter(|(x, _)| !x.is_zero())
                        .fold(Q::zero(), |s, (x, wr)| s + x * &wr[c])
                })
                .collect()
        })
        .collect();
    Ok(vw
        .iter()
        .map(|r| {
            v.iter()
                .map(|vr| r.iter().zip(vr).fold(Q::zero(), |s, (x, y)| s + x * y))
                .collect()
        })
        .collect())
}

/// Moves the rounded free variables so that every equality constraint
/// holds exactly: a basic solution of `A d = residual` (Gauss-Jordan over Q
/// on the free columns). Gram entries are held fixed; an equality that no
/// free variable can repair is left for the verifier to report.
fn repair_equalities(prog: &SosProgram, values: &mut [Q]) {
    let mut rows: Vec<LinExpr> = prog
        .scalars
        .iter()
        .filter(|s| s.kind == crate::program::ScalarKind::Zero)
        .map(|s| s.expr.clone())
        .collect();
    for (_, p) in &prog.poly_eqs {
        rows.extend(p.support().iter().map(|e| p.coeff(e)));
    }
    let is_free = |v: &crate::expr::Var| prog.vars[v.0].kind == VarKind::Free;
    let mut cols: Vec<usize> = rows
        .iter()
        .flat_map(|r| r.terms.keys().filter(|v| is_free(v)).map(|v| v.0))
        .collect();
    cols.sort_unstable();
    cols.dedup();
    if cols.is_empty() {
        return;
    }
    let col_of: HashMap<usize, usize> = cols.iter().enumerate().map(|(k, &v)| (v, k)).collect();
    // Augmented matrix [A | residual], residual = -(value of the row).
    let mut m: Vec<Vec<Q>> = Vec::with_capacity(rows.len());
    for r in &rows {
        let Some(val) = r.eval(values) else { return };
        let mut line = vec![Q::zero(); cols.len() + 1];
        for (v, c) in &r.terms {
            if let Some(&k) = col_of.get(&v.0) {
                line[k] = c.clone();
            }
        }
        line[cols.len()] = -val;
        m.push(line);
    }
    let mut pivots = Vec::new();
    let mut top = 0;
    for k in 0..cols.len() {
        let Some(p) = (top..m.len()).find(|&i| !m[i][k].is_zero()) else {
            continue;
        };
        m.swap(top, p);
        let piv = m[top][k].clone();
        for x in m[top].iter_mut() {
            *x /= &piv;
        }
        let pivot_row = m[top].clone();
        for (i, row) in m.iter_mut().enumerate() {
            if i != top && !row[k].is_zero() {
                let f = row[k].clone();
                for (x, y) in row.iter_mut().zip(&pivot_row) {
                    *x -= &f * y;
                }
            }
        }
        pivots.push((top, k));
        top += 1;
    }
    for (r, k) in pivots {
        values[cols[k]] += &m[r][cols.len()];
    }
}

/// Zeroes, exactly, the coefficients of SOS-constraint monomials that no
/// pair of basis monomials produces, by the least-norm correction of the
/// free variables and SOS-variable Gram entries (keeping every equality
/// constraint exact). Does nothing when those coefficients are already zero,
/// and leaves an inconsistent system for the verifier to report.
fn repair_unreachable(prog: &SosProgram, values: &mut [Q]) {
    let mut rows: Vec<LinExpr> = Vec::new();
    for c in &prog.sos {
        let reach: std::collections::HashSet<Vec<u32>> = psd::packed_entries(c.basis.len())
            .map(|(i, j)| {
                c.basis[i]
                    .iter()
                    .zip(&c.basis[j])
                    .map(|(a, b)| a + b)
                    .collect()
            })
            .collect();
        rows.extend(
            c.p.support()
                .into_iter()
                .filter(|e| !reach.contains(e))
                .map(|e| c.p.coeff(&e)),
        );
    }
    let broken = rows
        .iter()
        .any(|r| r.eval(values).is_some_and(|v| !v.is_zero()));
    if !broken {
        return;
    }
    rows.extend(
        prog.scalars
            .iter()
            .filter(|s| s.kind == crate::program::ScalarKind::Zero)
            .map(|s| s.expr.clone()),
    );
    for (_, p) in &prog.poly_eqs {
        rows.extend(p.support().iter().map(|e| p.coeff(e)));
    }
    // Only variables are corrected; constants stay in the residual.
    let mut residual = Vec::with_capacity(rows.len());
    for r in &rows {
        let Some(v) = r.eval(values) else { return };
        residual.push(-v);
    }
    let sparse: Vec<crate::exact::Row> = rows
        .iter()
        .map(|r| r.terms.iter().map(|(v, c)| (v.0, c.clone())).collect())
        .collect();
    let Some(d) = crate::exact::least_norm(&sparse, &residual, values.len()) else {
        return;
    };
    for (x, dx) in values.iter_mut().zip(d) {
        *x += dx;
    }
}

impl SosProgram {
    /// Tries to turn a numerical solution into an exact, verified certificate.
    pub fn certify(
        &self,
        sol: &Solution,
        opts: &CertifyOptions,
    ) -> Result<Certificate, NumericalOnly> {
        if matches!(
            sol.status,
            Status::PrimalInfeasible { .. }
                | Status::DualInfeasible { .. }
                | Status::NoStrictSolution
        ) {
            return Err(NumericalOnly::NotSolved(sol.status));
        }
        if sol.values.len() != self.vars.len()
            || sol.sos_grams.len() != self.sos.len()
            || sol.var_grams.len() != self.grams.len()
        {
            return Err(NumericalOnly::Mismatch);
        }
        let mut failures = Vec::new();
        for &n in &opts.denominators {
            match self.attempt(sol, n.max(1)) {
                Ok(c) => return Ok(c),
                Err(e) => failures.push((n, e)),
            }
        }
        Err(NumericalOnly::Failed(failures))
    }

    /// How many constraints (SOS, polynomial and scalar) each variable occurs in.
    fn uses(&self) -> Vec<usize> {
        let mut uses = vec![0usize; self.vars.len()];
        let mut count = |vs: Vec<crate::expr::Var>| {
            let mut vs = vs;
            vs.sort();
            vs.dedup();
            for v in vs {
                uses[v.0] += 1;
            }
        };
        for c in &self.sos {
            count(c.p.vars().collect());
        }
        for (_, p) in &self.poly_eqs {
            count(p.vars().collect());
        }
        for sc in &self.scalars {
            count(sc.expr.terms.keys().copied().collect());
        }
        uses
    }

    fn attempt(&self, sol: &Solution, n: u64) -> Result<Certificate, AttemptError> {
        let mut values = Vec::with_capacity(self.vars.len());
        for (k, v) in self.vars.iter().enumerate() {
            let q = q_from_f64_rounded(sol.values[k], n)
                .ok_or_else(|| AttemptError::NonFinite(v.name.clone()))?;
            values.push(q);
        }
        repair_equalities(self, &mut values);
        repair_unreachable(self, &mut values);
        let uses = self.uses();
        let mut sos_constraints = Vec::with_capacity(self.sos.len());
        for (k, (c, g)) in self.sos.iter().zip(&sol.sos_grams).enumerate() {
            let what = format!("SOS constraint {}", c.name);
            let p =
                c.p.eval(&values)
                    .ok_or(AttemptError::NonFinite(what.clone()))?;
            let q = match (&c.face, sol.face_grams.get(k).and_then(|w| w.as_ref())) {
                (Some(v), Some(w)) => {
                    let movable: Vec<(usize, &rasp_poly::Poly)> = c
                        .p
                        .terms()
                        .filter(|(x, _)| {
                            matches!(self.vars[x.0].kind, VarKind::Gram { .. }) && uses[x.0] == 1
                        })
                        .map(|(x, q)| (x.0, q))
                        .collect();
                    project_face(&what, &c.basis, v, w, n, &p, &movable, &mut values)?
                }
                _ => {
                    let mut q =
                        round_matrix(g, n).ok_or_else(|| AttemptError::NonFinite(what.clone()))?;
                    project(&what, &c.basis, &mut q, &p)?;
                    q
                }
            };
            sos_constraints.push(CertSos {
                name: c.name.clone(),
                p: cert_linpoly(&c.p),
                basis: c.basis.clone(),
                gram: q,
            });
        }
        let mut sos_variables = Vec::with_capacity(self.grams.len());
        for g in &self.grams {
            let side = g.basis.len();
            let mut m = vec![vec![Q::zero(); side]; side];
            for (k, (i, j)) in psd::packed_entries(side).enumerate() {
                let x = values[g.entries[k].0].clone();
                m[j][i] = x.clone();
                m[i][j] = x;
            }
            sos_variables.push(CertGram {
                name: g.name.clone(),
                basis: g.basis.clone(),
                gram: m,
            });
        }
        let variables = self
            .vars
            .iter()
            .zip(values)
            .map(|(v, q)| CertVar {
                name: v.name.clone(),
                value: match v.kind {
                    VarKind::Free => CertValue::Free(q),
                    VarKind::Gram { gram, i, j } => CertValue::Gram { gram, i, j },
                },
            })
            .collect();
        let cert = Certificate {
            format: FORMAT.to_string(),
            nvars: self.nvars,
            denominator: n,
            variables,
            sos_variables,
            sos_constraints,
            poly_equalities: self
                .poly_eqs
                .iter()
                .map(|(name, p)| CertPolyEq {
                    name: name.clone(),
                    p: cert_linpoly(p),
                })
                .collect(),
            scalar_constraints: self
                .scalars
                .iter()
                .map(|s| CertScalar {
                    expr: cert_expr(&s.expr),
                    kind: s.kind,
                })
                .collect(),
        };
        verify(&cert).map_err(AttemptError::Verify)?;
        Ok(cert)
    }
}
