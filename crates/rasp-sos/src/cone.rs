//! The cone a Gram matrix is kept in, and how its entries are made of the
//! solver's variables.
//!
//! - [`GramCone::Psd`] (SOS): the packed matrix itself, one PSD cone.
//! - [`GramCone::Dd`] (DSOS): `Q = sum a_i e_i e_i^T + sum_{i<j} (b+_ij
//!   (e_i + e_j)(e_i + e_j)^T + b-_ij (e_i - e_j)(e_i - e_j)^T)` with every
//!   `a`, `b` nonnegative, which is exactly the cone of diagonally dominant
//!   matrices with a nonnegative diagonal (its extreme rays); an LP.
//! - [`GramCone::Sdd`] (SDSOS): `Q = sum a_i e_i e_i^T + sum_{i<j} M_ij`
//!   with each `M_ij` a 2 by 2 PSD matrix on rows `i, j`, written
//!   `[[s0 + s2, s1], [s1, s0 - s2]]` with `(s0, s1, s2)` in the
//!   second-order cone `s0 >= |(s1, s2)|`; an SOCP.
//! - A face ([`Shape::Face`]): `Q = V W V^T` with `V` fixed and `W` PSD
//!   (facial reduction).
//!
//! Every kind writes each Gram entry as a combination of its slots in the
//! solver's vector, so the rest of the standard form does not care which.

use crate::psd;
use std::sync::Arc;

/// Which cone an SOS constraint's or SOS variable's Gram matrix must lie in.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum GramCone {
    /// Positive semidefinite (SOS, an SDP block).
    #[default]
    Psd,
    /// Scaled diagonally dominant (SDSOS: 2 by 2 PSD blocks, second-order cones).
    Sdd,
    /// Diagonally dominant with a nonnegative diagonal (DSOS, linear constraints).
    Dd,
}

/// How one Gram block is represented in the solver's vector.
#[derive(Clone, Debug)]
pub(crate) enum Shape {
    /// One of the three cones on the full matrix.
    Cone(GramCone),
    /// `Q = V W V^T`, `V` given by rows (`side` by `k`), `W` PSD of side `k`.
    Face(Arc<Vec<Vec<f64>>>),
}

/// Index of the pair `(i, j)`, `i < j`, among all pairs of an `n` by `n` matrix.
fn pair_index(i: usize, j: usize) -> usize {
    let (r, c) = if i < j { (i, j) } else { (j, i) };
    c * (c - 1) / 2 + r
}

fn pairs(n: usize) -> usize {
    n * n.saturating_sub(1) / 2
}

impl Shape {
    /// Number of solver slots of a block of side `n`.
    pub fn slots(&self, n: usize) -> usize {
        match self {
            Shape::Cone(GramCone::Psd) => psd::packed_len(n),
            Shape::Cone(GramCone::Dd) => n + 2 * pairs(n),
            Shape::Cone(GramCone::Sdd) => n + 3 * pairs(n),
            Shape::Face(v) => psd::packed_len(face_dim(v)),
        }
    }

    /// Entry `(i, j)` of a block of side `n` at offset `off`, as slot combinations;
    /// `t` is the margin's slot (the margin shifts the cone's own matrix by `t I`).
    pub fn entry(
        &self,
        off: usize,
        n: usize,
        i: usize,
        j: usize,
        t: Option<usize>,
        out: &mut Vec<(usize, f64)>,
    ) {
        match self {
            Shape::Cone(GramCone::Psd) => {
                out.push((off + psd::packed_index(i, j), 1.0 / psd::packed_scale(i, j)));
            }
            Shape::Cone(GramCone::Dd) => {
                let b = off + n;
                if i == j {
                    out.push((off + i, 1.0));
                    for k in (0..n).filter(|&k| k != i) {
                        let p = pair_index(i, k);
                        out.push((b + 2 * p, 1.0));
                        out.push((b + 2 * p + 1, 1.0));
                    }
                } else {
                    let p = pair_index(i, j);
                    out.push((b + 2 * p, 1.0));
                    out.push((b + 2 * p + 1, -1.0));
                }
            }
            Shape::Cone(GramCone::Sdd) => {
                let b = off + n;
                if i == j {
                    out.push((off + i, 1.0));
                    for k in (0..n).filter(|&k| k != i) {
                        let p = b + 3 * pair_index(i, k);
                        out.push((p, 1.0));
                        out.push((p + 2, if i < k { 1.0 } else { -1.0 }));
                    }
                } else {
                    out.push((b + 3 * pair_index(i, j) + 1, 1.0));
                }
            }
            Shape::Face(v) => {
                let k = face_dim(v);
                for (a, c) in psd::packed_entries(k) {
                    let x = if a == c {
                        v[i][a] * v[j][a]
                    } else {
                        (v[i][a] * v[j][c] + v[i][c] * v[j][a]) / psd::packed_scale(a, c)
                    };
                    if x != 0.0 {
                        out.push((off + psd::packed_index(a, c), x));
                    }
                }
                if let Some(t) = t {
                    let x: f64 = (0..k).map(|a| v[i][a] * v[j][a]).sum();
                    if x != 0.0 {
                        out.push((t, x));
                    }
                }
                return;
            }
        }
        if let (Some(t), true) = (t, i == j) {
            out.push((t, 1.0));
        }
    }

    /// The solver cones of a block of side `n`, in slot order.
    pub fn cones(&self, n: usize, out: &mut Vec<clarabel::solver::SupportedConeT<f64>>) {
        use clarabel::solver::{NonnegativeConeT, PSDTriangleConeT, SecondOrderConeT};
        match self {
            Shape::Cone(GramCone::Psd) if n > 0 => out.push(PSDTriangleConeT(n)),
            Shape::Cone(GramCone::Dd) if n > 0 => out.push(NonnegativeConeT(self.slots(n))),
            Shape::Cone(GramCone::Sdd) if n > 0 => {
                out.push(NonnegativeConeT(n));
                out.extend((0..pairs(n)).map(|_| SecondOrderConeT(3)));
            }
            Shape::Face(v) if face_dim(v) > 0 => out.push(PSDTriangleConeT(face_dim(v))),
            _ => {}
        }
    }

    /// Side of the largest PSD cone it hands the solver.
    pub fn psd_side(&self, n: usize) -> usize {
        match self {
            Shape::Cone(GramCone::Psd) => n,
            Shape::Cone(_) => 0,
            Shape::Face(v) => face_dim(v),
        }
    }
}

fn face_dim(v: &[Vec<f64>]) -> usize {
    v.first().map_or(0, |r| r.len())
}
