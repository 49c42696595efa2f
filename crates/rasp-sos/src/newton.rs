//! Monomial bases for Gram matrices from the Newton polytope.
//!
//! If `p = sum q_k^2`, every monomial of every `q_k` lies in half the Newton
//! polytope of `p` (Reznick). Candidates are the lattice points of the
//! halved bounding box and degree range; a candidate whose double is not a
//! monomial of the support is tested for membership in the convex hull by
//! a small LP. The LP is only allowed to *remove* a candidate when Clarabel
//! proves infeasibility, so numerical doubt keeps a monomial (a larger basis
//! is still correct). A final exact pass drops monomials whose diagonal
//! Gram entry is forced to zero.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use std::collections::{HashMap, HashSet};

/// Half the Newton polytope of a support set, as monomials in graded order.
pub fn newton_basis(nvars: usize, support: &[Vec<u32>]) -> Vec<Vec<u32>> {
    if support.is_empty() {
        return Vec::new();
    }
    let set: HashSet<&[u32]> = support.iter().map(|e| e.as_slice()).collect();
    let mut lo = vec![u32::MAX; nvars];
    let mut hi = vec![0u32; nvars];
    let (mut dlo, mut dhi) = (u32::MAX, 0u32);
    for e in support {
        for i in 0..nvars {
            lo[i] = lo[i].min(e[i]);
            hi[i] = hi[i].max(e[i]);
        }
        let d: u32 = e.iter().sum();
        dlo = dlo.min(d);
        dhi = dhi.max(d);
    }
    let candidates: Vec<Vec<u32>> = rasp_poly::monomials(nvars, dlo.div_ceil(2), dhi / 2)
        .into_iter()
        .filter(|m| (0..nvars).all(|i| 2 * m[i] >= lo[i] && 2 * m[i] <= hi[i]))
        .collect();
    let hull = HullTester::new(nvars, support);
    let mut basis: Vec<Vec<u32>> = candidates
        .into_iter()
        .filter(|m| {
            let double: Vec<u32> = m.iter().map(|x| 2 * x).collect();
            set.contains(double.as_slice()) || hull.may_contain(&double)
        })
        .collect();
    prune_diagonal(&mut basis, &set);
    basis
}

/// Drops monomials `m` whose square `m^2` is neither in the support nor a
/// product of two other basis monomials: their diagonal Gram entry must be
/// zero, hence their whole row. Repeats until nothing changes.
pub fn prune_diagonal(basis: &mut Vec<Vec<u32>>, support: &HashSet<&[u32]>) {
    loop {
        let mut cross: HashMap<Vec<u32>, usize> = HashMap::new();
        for a in 0..basis.len() {
            for b in a + 1..basis.len() {
                let s: Vec<u32> = basis[a].iter().zip(&basis[b]).map(|(x, y)| x + y).collect();
                *cross.entry(s).or_insert(0) += 1;
            }
        }
        let before = basis.len();
        basis.retain(|m| {
            let double: Vec<u32> = m.iter().map(|x| 2 * x).collect();
            support.contains(double.as_slice()) || cross.contains_key(&double)
        });
        if basis.len() == before {
            return;
        }
    }
}

/// Convex-hull membership of lattice points, by LP feasibility.
struct HullTester {
    nvars: usize,
    points: Vec<Vec<f64>>,
}

impl HullTester {
    fn new(nvars: usize, support: &[Vec<u32>]) -> HullTester {
        HullTester {
            nvars,
            points: support
                .iter()
                .map(|e| e.iter().map(|&x| x as f64).collect())
                .collect(),
        }
    }

    /// False only when Clarabel certifies that `q` is outside the hull.
    fn may_contain(&self, q: &[u32]) -> bool {
        let k = self.points.len();
        let n = self.nvars;
        // Rows 0..n: sum_k lambda_k p_k = q; row n: sum lambda = 1; then -lambda <= 0.
        let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
        for (c, p) in self.points.iter().enumerate() {
            for (r, &x) in p.iter().enumerate() {
                if x != 0.0 {
                    rows.push(r);
                    cols.push(c);
                    vals.push(x);
                }
            }
            rows.push(n);
            cols.push(c);
            vals.push(1.0);
            rows.push(n + 1 + c);
            cols.push(c);
            vals.push(-1.0);
        }
        let a = CscMatrix::new_from_triplets(n + 1 + k, k, rows, cols, vals);
        let mut b: Vec<f64> = q.iter().map(|&x| x as f64).collect();
        b.push(1.0);
        b.extend(std::iter::repeat_n(0.0, k));
        let p = CscMatrix::zeros((k, k));
        let c = vec![0.0; k];
        let cones = [ZeroConeT(n + 1), NonnegativeConeT(k)];
        let Ok(settings) = DefaultSettingsBuilder::default().verbose(false).build() else {
            return true;
        };
        match DefaultSolver::new(&p, &c, &a, &b, &cones, settings) {
            Ok(mut solver) => {
                solver.solve();
                solver.solution.status != SolverStatus::PrimalInfeasible
            }
            Err(_) => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(nvars: usize, support: &[&[u32]], expect: &[&[u32]]) {
        let support: Vec<Vec<u32>> = support.iter().map(|e| e.to_vec()).collect();
        let mut got = newton_basis(nvars, &support);
        got.sort();
        let mut want: Vec<Vec<u32>> = expect.iter().map(|e| e.to_vec()).collect();
        want.sort();
        assert_eq!(got, want);
    }

    #[test]
    fn motzkin_basis() {
        check(
            2,
            &[&[4, 2], &[2, 4], &[2, 2], &[0, 0]],
            &[&[0, 0], &[1, 1], &[2, 1], &[1, 2]],
        );
    }

    #[test]
    fn homogeneous_quartic() {
        // 2x^4 + 2x^3y - x^2y^2 + 5y^4: only the quadratic monomials.
        check(
            2,
            &[&[4, 0], &[3, 1], &[2, 2], &[0, 4]],
            &[&[2, 0], &[1, 1], &[0, 2]],
        );
    }

    #[test]
    fn six_hump_camel() {
        check(
            2,
            &[
                &[0, 0],
                &[2, 0],
                &[4, 0],
                &[6, 0],
                &[1, 1],
                &[0, 2],
                &[0, 4],
            ],
            &[
                &[0, 0],
                &[1, 0],
                &[0, 1],
                &[2, 0],
                &[1, 1],
                &[0, 2],
                &[3, 0],
            ],
        );
    }

    #[test]
    fn odd_vertex_gives_no_square() {
        // x^3 alone: no monomial m with 2m = (3).
        check(1, &[&[3]], &[]);
        check(1, &[], &[]);
    }
}
