//! The SOS program: decision variables, constraints and objective.

use crate::cone::{GramCone, Shape};
use crate::error::SosError;
use crate::expr::{LinExpr, LinPoly, Var};
use crate::newton::newton_basis;
use crate::psd;
use num_traits::One;
use rasp_poly::{Poly, Q, monomials};

/// What a scalar decision variable is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum VarKind {
    /// A free scalar (also the unknown coefficients of polynomial variables).
    Free,
    /// Entry `(i, j)`, `i <= j`, of the Gram matrix of SOS variable `gram`.
    Gram { gram: usize, i: usize, j: usize },
}

#[derive(Clone, Debug)]
pub(crate) struct VarInfo {
    pub name: String,
    pub kind: VarKind,
}

/// An SOS polynomial variable `m^T G m` with its Gram entries as variables.
#[derive(Clone, Debug)]
pub(crate) struct GramVar {
    pub name: String,
    pub basis: Vec<Vec<u32>>,
    /// Entry variables in packed order (see [`psd`]).
    pub entries: Vec<Var>,
    pub shape: Shape,
}

/// "`p` is SOS", with the basis of its (internal) Gram matrix.
#[derive(Clone, Debug)]
pub(crate) struct SosConstraint {
    pub name: String,
    pub p: LinPoly,
    pub basis: Vec<Vec<u32>>,
    pub shape: Shape,
    /// The exact `V` of a face `Q = V W V^T` ([`crate::face`]).
    pub face: Option<std::sync::Arc<Vec<Vec<Q>>>>,
}

/// Kind of a scalar constraint.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ScalarKind {
    /// `expr >= 0`.
    #[serde(rename = ">=0")]
    NonNeg,
    /// `expr == 0`.
    #[serde(rename = "==0")]
    Zero,
}

#[derive(Clone, Debug)]
pub(crate) struct ScalarConstraint {
    pub expr: LinExpr,
    pub kind: ScalarKind,
}

/// Handle of an SOS constraint, to read its Gram matrix from a solution.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug)]
pub struct SosId(pub(crate) usize);

impl SosId {
    /// Position of the constraint (in [`crate::Solution::sos_grams`] and the certificate).
    pub fn index(self) -> usize {
        self.0
    }
}

/// Handle of an SOS variable's Gram matrix.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug)]
pub struct GramId(pub(crate) usize);

/// A polynomial with unknown coefficients.
#[derive(Clone, Debug)]
pub struct PolyVar {
    /// The polynomial as an affine expression: `sum c_k x^{e_k}`.
    pub poly: LinPoly,
    /// Each monomial with its coefficient variable.
    pub coeffs: Vec<(Vec<u32>, Var)>,
}

/// An SOS polynomial variable `m^T G m`, `G` positive semidefinite.
#[derive(Clone, Debug)]
pub struct SosVar {
    /// The polynomial as an affine expression in the Gram entries.
    pub poly: LinPoly,
    /// Handle of the Gram matrix.
    pub gram: GramId,
    /// The monomial basis `m`.
    pub basis: Vec<Vec<u32>>,
}

/// Direction of the objective.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Sense {
    /// Minimise.
    Minimize,
    /// Maximise.
    Maximize,
}

/// A sum-of-squares program over polynomials in a fixed number of variables.
#[derive(Clone, Debug)]
pub struct SosProgram {
    pub(crate) nvars: usize,
    pub(crate) vars: Vec<VarInfo>,
    pub(crate) grams: Vec<GramVar>,
    pub(crate) sos: Vec<SosConstraint>,
    pub(crate) poly_eqs: Vec<(String, LinPoly)>,
    pub(crate) scalars: Vec<ScalarConstraint>,
    pub(crate) objective: Option<(Sense, LinExpr)>,
}

impl SosProgram {
    /// An empty program over polynomials in `nvars` variables.
    pub fn new(nvars: usize) -> SosProgram {
        SosProgram {
            nvars,
            vars: Vec::new(),
            grams: Vec::new(),
            sos: Vec::new(),
            poly_eqs: Vec::new(),
            scalars: Vec::new(),
            objective: None,
        }
    }

    /// Number of polynomial variables.
    pub fn nvars(&self) -> usize {
        self.nvars
    }

    /// Number of scalar decision variables (free ones and Gram entries).
    pub fn num_vars(&self) -> usize {
        self.vars.len()
    }

    /// Name of a decision variable.
    pub fn var_name(&self, v: Var) -> Option<&str> {
        self.vars.get(v.0).map(|i| i.name.as_str())
    }

    fn push_var(&mut self, name: String, kind: VarKind) -> Var {
        self.vars.push(VarInfo { name, kind });
        Var(self.vars.len() - 1)
    }

    /// A free scalar decision variable.
    pub fn new_scalar(&mut self, name: &str) -> Var {
        self.push_var(name.to_string(), VarKind::Free)
    }

    /// A polynomial with one unknown coefficient per given monomial.
    pub fn new_poly(&mut self, name: &str, monos: &[Vec<u32>]) -> Result<PolyVar, SosError> {
        self.check_monomials(monos)?;
        Ok(self.push_poly(name, monos))
    }

    fn check_monomials(&self, monos: &[Vec<u32>]) -> Result<(), SosError> {
        let mut seen = std::collections::HashSet::new();
        for m in monos {
            self.check_exps(m)?;
            if !seen.insert(m.as_slice()) {
                return Err(SosError::DuplicateMonomial(format!("{m:?}")));
            }
        }
        Ok(())
    }

    pub(crate) fn push_poly(&mut self, name: &str, monos: &[Vec<u32>]) -> PolyVar {
        let mut poly = LinPoly::zero(self.nvars);
        let mut coeffs = Vec::with_capacity(monos.len());
        for m in monos {
            let v = self.push_var(format!("{name}{m:?}"), VarKind::Free);
            poly += LinPoly::term(v, Poly::monomial(Q::one(), m));
            coeffs.push((m.clone(), v));
        }
        PolyVar { poly, coeffs }
    }

    /// A polynomial with unknown coefficients on all monomials of degree `lo..=hi`.
    pub fn new_poly_deg(&mut self, name: &str, lo: u32, hi: u32) -> PolyVar {
        let monos = monomials(self.nvars, lo, hi);
        self.push_poly(name, &monos)
    }

    /// An SOS polynomial `m^T G m` over the given basis, `G` a PSD variable.
    pub fn new_sos(&mut self, name: &str, basis: &[Vec<u32>]) -> Result<SosVar, SosError> {
        self.check_monomials(basis)?;
        Ok(self.push_gram(name, basis))
    }

    fn push_gram(&mut self, name: &str, basis: &[Vec<u32>]) -> SosVar {
        let g = self.grams.len();
        let mut entries = Vec::with_capacity(psd::packed_len(basis.len()));
        let mut poly = LinPoly::zero(self.nvars);
        for (i, j) in psd::packed_entries(basis.len()) {
            let v = self.push_var(format!("{name}[{i},{j}]"), VarKind::Gram { gram: g, i, j });
            let e: Vec<u32> = basis[i].iter().zip(&basis[j]).map(|(a, b)| a + b).collect();
            let c = if i == j {
                Q::one()
            } else {
                Q::from_integer(2.into())
            };
            poly += LinPoly::term(v, Poly::monomial(c, &e));
            entries.push(v);
        }
        self.grams.push(GramVar {
            name: name.to_string(),
            basis: basis.to_vec(),
            entries,
            shape: Shape::Cone(GramCone::Psd),
        });
        SosVar {
            poly,
            gram: GramId(g),
            basis: basis.to_vec(),
        }
    }

    /// An SOS polynomial of degree at most `degree` (basis: all monomials of
    /// degree `0..=degree/2`).
    pub fn new_sos_deg(&mut self, name: &str, degree: u32) -> SosVar {
        let basis = monomials(self.nvars, 0, degree / 2);
        self.push_gram(name, &basis)
    }

    fn check_exps(&self, m: &[u32]) -> Result<(), SosError> {
        if m.len() != self.nvars {
            return Err(SosError::WrongNvars {
                expected: self.nvars,
                found: m.len(),
            });
        }
        Ok(())
    }

    pub(crate) fn check_linpoly(&self, p: &LinPoly) -> Result<(), SosError> {
        if p.nvars() != self.nvars {
            return Err(SosError::WrongNvars {
                expected: self.nvars,
                found: p.nvars(),
            });
        }
        for (v, q) in p.terms() {
            if v.0 >= self.vars.len() {
                return Err(SosError::UnknownVar(v.0));
            }
            if q.nvars() != self.nvars {
                return Err(SosError::WrongNvars {
                    expected: self.nvars,
                    found: q.nvars(),
                });
            }
        }
        Ok(())
    }

    fn check_expr(&self, e: &LinExpr) -> Result<(), SosError> {
        match e.terms().find(|(v, _)| v.0 >= self.vars.len()) {
            Some((v, _)) => Err(SosError::UnknownVar(v.0)),
            None => Ok(()),
        }
    }

    /// Requires `p` to be SOS, with a Newton-polytope basis (half the Newton
    /// polytope of every monomial `p` can have).
    pub fn add_sos(&mut self, name: &str, p: LinPoly) -> Result<SosId, SosError> {
        self.check_linpoly(&p)?;
        let basis = newton_basis(self.nvars, &p.support());
        self.push_sos(name, p, basis)
    }

    /// Requires `p` to be SOS over a basis chosen by the caller.
    pub fn add_sos_with_basis(
        &mut self,
        name: &str,
        p: LinPoly,
        basis: &[Vec<u32>],
    ) -> Result<SosId, SosError> {
        self.check_linpoly(&p)?;
        self.check_monomials(basis)?;
        self.push_sos(name, p, basis.to_vec())
    }

    pub(crate) fn push_sos(
        &mut self,
        name: &str,
        p: LinPoly,
        basis: Vec<Vec<u32>>,
    ) -> Result<SosId, SosError> {
        self.sos.push(SosConstraint {
            name: name.to_string(),
            p,
            basis,
            shape: Shape::Cone(GramCone::Psd),
            face: None,
        });
        Ok(SosId(self.sos.len() - 1))
    }

    /// Keeps an SOS constraint's Gram matrix in `cone` (DSOS and SDSOS are
    /// inner approximations: a solution still proves the polynomial SOS).
    pub fn set_cone(&mut self, id: SosId, cone: GramCone) -> Result<(), SosError> {
        let c = self
            .sos
            .get_mut(id.0)
            .ok_or_else(|| SosError::Invalid(format!("no SOS constraint #{}", id.0)))?;
        c.shape = Shape::Cone(cone);
        c.face = None;
        Ok(())
    }

    /// Keeps an SOS variable's Gram matrix in `cone`.
    pub fn set_var_cone(&mut self, id: GramId, cone: GramCone) -> Result<(), SosError> {
        let g = self
            .grams
            .get_mut(id.0)
            .ok_or_else(|| SosError::Invalid(format!("no SOS variable #{}", id.0)))?;
        g.shape = Shape::Cone(cone);
        Ok(())
    }

    /// The cone of an SOS constraint's Gram matrix (`None` when restricted to a face).
    pub fn cone(&self, id: SosId) -> Option<GramCone> {
        match self.sos.get(id.0)?.shape {
            Shape::Cone(c) => Some(c),
            Shape::Face(_) => None,
        }
    }

    /// Requires `p == q` coefficient by coefficient.
    pub fn add_poly_eq(&mut self, name: &str, p: &LinPoly, q: &LinPoly) -> Result<(), SosError> {
        self.check_linpoly(p)?;
        self.check_linpoly(q)?;
        self.poly_eqs.push((name.to_string(), p - q));
        Ok(())
    }

    /// Requires `a >= b`.
    pub fn add_ge(&mut self, a: impl Into<LinExpr>, b: impl Into<LinExpr>) -> Result<(), SosError> {
        let e = a.into() - b.into();
        self.check_expr(&e)?;
        self.scalars.push(ScalarConstraint {
            expr: e,
            kind: ScalarKind::NonNeg,
        });
        Ok(())
    }

    /// Requires `a == b`.
    pub fn add_eq(&mut self, a: impl Into<LinExpr>, b: impl Into<LinExpr>) -> Result<(), SosError> {
        let e = a.into() - b.into();
        self.check_expr(&e)?;
        self.scalars.push(ScalarConstraint {
            expr: e,
            kind: ScalarKind::Zero,
        });
        Ok(())
    }

    /// Requires `-bound <= v <= bound`.
    pub fn add_bound(&mut self, v: Var, bound: Q) -> Result<(), SosError> {
        self.add_ge(LinExpr::constant(bound.clone()), v)?;
        self.add_ge(v, LinExpr::constant(-bound))
    }

    /// Sets the objective to minimising `e`.
    pub fn minimize(&mut self, e: impl Into<LinExpr>) -> Result<(), SosError> {
        let e = e.into();
        self.check_expr(&e)?;
        self.objective = Some((Sense::Minimize, e));
        Ok(())
    }

    /// Sets the objective to maximising `e`.
    pub fn maximize(&mut self, e: impl Into<LinExpr>) -> Result<(), SosError> {
        let e = e.into();
        self.check_expr(&e)?;
        self.objective = Some((Sense::Maximize, e));
        Ok(())
    }

    /// Basis of an SOS constraint's Gram matrix.
    pub fn sos_basis(&self, id: SosId) -> Option<&[Vec<u32>]> {
        self.sos.get(id.0).map(|c| c.basis.as_slice())
    }

    /// Basis of an SOS variable's Gram matrix.
    pub fn gram_basis(&self, id: GramId) -> Option<&[Vec<u32>]> {
        self.grams.get(id.0).map(|g| g.basis.as_slice())
    }

    /// Basis size of every Gram matrix: SOS variables first, then constraints.
    pub fn basis_sizes(&self) -> Vec<(String, usize)> {
        self.grams
            .iter()
            .map(|g| (g.name.clone(), g.basis.len()))
            .chain(self.sos.iter().map(|c| (c.name.clone(), c.basis.len())))
            .collect()
    }
}
