//! Matrix SOS constraints: a symmetric polynomial matrix `P(x)` is SOS
//! (`P = H^T H` for a polynomial matrix `H`) iff `z^T P(x) z` is SOS in
//! `(x, z)` with a Gram basis of monomials `z_k m(x)`, which is an ordinary
//! SOS constraint, so certificates and their checks need nothing new.

use crate::error::SosError;
use crate::expr::LinPoly;
use crate::newton::newton_basis;
use crate::program::{SosId, SosProgram};
use num_traits::One;
use rasp_poly::{Poly, Q};

impl SosProgram {
    /// Requires the symmetric matrix `p` (rows of entries) to be SOS, with
    /// the program's variables `z[k]` as the auxiliary variables (they must
    /// not occur in `p`); the block of `z_k` gets the Newton basis of `p[k][k]`.
    pub fn add_matrix_sos(
        &mut self,
        name: &str,
        p: &[Vec<LinPoly>],
        z: &[usize],
    ) -> Result<SosId, SosError> {
        let r = p.len();
        let invalid = |s: String| Err(SosError::Invalid(format!("matrix SOS {name}: {s}")));
        if z.len() != r || p.iter().any(|row| row.len() != r) {
            return invalid(format!(
                "{r} rows need {r} entries each and {r} variables z"
            ));
        }
        let mut seen = vec![false; self.nvars];
        for &k in z {
            match seen.get_mut(k) {
                Some(s) if !*s => *s = true,
                _ => return invalid(format!("z variable #{k} out of range or repeated")),
            }
        }
        for (k, row) in p.iter().enumerate() {
            for (l, e) in row.iter().enumerate() {
                self.check_linpoly(e)?;
                if e.support().iter().any(|m| z.iter().any(|&v| m[v] != 0)) {
                    return invalid(format!("entry ({k}, {l}) involves a z variable"));
                }
                if !(e - &p[l][k]).support().is_empty() {
                    return invalid(format!("entries ({k}, {l}) and ({l}, {k}) differ"));
                }
            }
        }
        let n = self.nvars;
        let mut form = LinPoly::zero(n);
        let mut basis = Vec::new();
        for k in 0..r {
            for l in 0..r {
                let mut e = vec![0u32; n];
                e[z[k]] += 1;
                e[z[l]] += 1;
                form += p[k][l].mul_poly(&Poly::monomial(Q::one(), &e));
            }
            for mut m in newton_basis(n, &p[k][k].support()) {
                m[z[k]] = 1;
                basis.push(m);
            }
        }
        self.push_sos(name, form, basis)
    }
}
