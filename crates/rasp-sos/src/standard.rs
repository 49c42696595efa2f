//! The program in conic standard form: find `w` in
//! `R^free x R^nonneg_+ x PSD_1 x ... x PSD_k` with `F w = g`, minimising
//! `c^T w`. Both SDP embeddings ([`crate::solve`]) start from this.
//!
//! PSD blocks hold packed matrices (see [`crate::psd`]): first the Gram
//! matrices of SOS variables, then those of SOS constraints. With a margin,
//! a block holds `G - t I`, and `t` is the last free entry.

use crate::cone::{GramCone, Shape};
use crate::error::SosError;
use crate::expr::{LinExpr, Var, q_to_f64};
use crate::program::{ScalarKind, Sense, SosProgram, VarKind};
use crate::psd;
use std::collections::HashMap;

/// One Gram block: where its slots start in `w`, its side and its shape.
#[derive(Clone, Debug)]
pub(crate) struct Block {
    pub off: usize,
    pub side: usize,
    pub shape: Shape,
}

/// Where each part of the program lives in `w`.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub n_free: usize,
    pub free_slot: Vec<usize>,
    pub t_slot: Option<usize>,
    pub n_nonneg: usize,
    /// Every Gram block: SOS variables first, then SOS constraints.
    pub blocks: Vec<Block>,
    pub dim: usize,
}

impl Layout {
    fn new(prog: &SosProgram, margin: bool) -> Layout {
        let mut free_slot = vec![usize::MAX; prog.vars.len()];
        let mut n_free = 0;
        for (k, v) in prog.vars.iter().enumerate() {
            if v.kind == VarKind::Free {
                free_slot[k] = n_free;
                n_free += 1;
            }
        }
        let t_slot = margin.then(|| {
            n_free += 1;
            n_free - 1
        });
        let n_nonneg = prog
            .scalars
            .iter()
            .filter(|s| s.kind == ScalarKind::NonNeg)
            .count()
            + usize::from(margin);
        let mut off = n_free + n_nonneg;
        let mut blocks = Vec::new();
        for (side, shape) in prog
            .grams
            .iter()
            .map(|g| (g.basis.len(), &g.shape))
            .chain(prog.sos.iter().map(|c| (c.basis.len(), &c.shape)))
        {
            blocks.push(Block {
                off,
                side,
                shape: shape.clone(),
            });
            off += shape.slots(side);
        }
        Layout {
            n_free,
            free_slot,
            t_slot,
            n_nonneg,
            blocks,
            dim: off,
        }
    }

    /// Entry `(i, j)` of Gram block `b` as a combination of `w`.
    pub fn gram_entry(&self, b: usize, i: usize, j: usize, out: &mut Vec<(usize, f64)>) {
        let blk = &self.blocks[b];
        blk.shape.entry(blk.off, blk.side, i, j, self.t_slot, out);
    }

    /// A decision variable as a combination of `w`.
    pub fn var_cols(&self, prog: &SosProgram, v: Var, out: &mut Vec<(usize, f64)>) {
        match prog.vars[v.0].kind {
            VarKind::Free => out.push((self.free_slot[v.0], 1.0)),
            VarKind::Gram { gram, i, j } => self.gram_entry(gram, i, j, out),
        }
    }

    /// Value of a decision variable at `w`.
    pub fn var_value(&self, prog: &SosProgram, v: Var, w: &[f64]) -> f64 {
        let mut cols = Vec::with_capacity(2);
        self.var_cols(prog, v, &mut cols);
        cols.iter().map(|&(k, a)| a * w[k]).sum()
    }

    /// The matrix `W` of a block restricted to a face `Q = V W V^T` (margin included).
    pub fn face_matrix(&self, b: usize, w: &[f64]) -> Option<Vec<Vec<f64>>> {
        let blk = &self.blocks[b];
        let Shape::Face(_) = blk.shape else {
            return None;
        };
        let len = blk.shape.slots(blk.side);
        let mut m = psd::unpack(&w[blk.off..blk.off + len]).unwrap_or_default();
        if let Some(t) = self.t_slot {
            for (i, row) in m.iter_mut().enumerate() {
                row[i] += w[t];
            }
        }
        Some(m)
    }

    /// The full Gram matrix of block `b` (shift by the margin included).
    pub fn block_matrix(&self, b: usize, w: &[f64]) -> Vec<Vec<f64>> {
        let blk = &self.blocks[b];
        let n = blk.side;
        if let Shape::Cone(GramCone::Psd) = blk.shape {
            let mut m = psd::unpack(&w[blk.off..blk.off + psd::packed_len(n)]).unwrap_or_default();
            if let Some(t) = self.t_slot {
                for (i, row) in m.iter_mut().enumerate() {
                    row[i] += w[t];
                }
            }
            return m;
        }
        let mut m = vec![vec![0.0; n]; n];
        let mut cols = Vec::new();
        for (i, j) in psd::packed_entries(n) {
            cols.clear();
            self.gram_entry(b, i, j, &mut cols);
            let x: f64 = cols.iter().map(|&(k, a)| a * w[k]).sum();
            m[i][j] = x;
            m[j][i] = x;
        }
        m
    }
}

/// `F w = g`, `w` in the cones of [`Layout`], minimise `c^T w + c0`.
#[derive(Clone, Debug)]
pub(crate) struct StandardForm {
    pub layout: Layout,
    /// Rows of `F` as sorted, duplicate-free `(column, value)` lists.
    pub rows: Vec<Vec<(usize, f64)>>,
    pub rhs: Vec<f64>,
    pub c: Vec<f64>,
    /// Set when some row reads `0 = g` with `g != 0`.
    pub trivially_infeasible: Option<String>,
    /// Per SOS constraint: the row of each monomial's coefficient matching.
    pub sos_rows: Vec<HashMap<Vec<u32>, usize>>,
}

struct Builder {
    rows: Vec<Vec<(usize, f64)>>,
    rhs: Vec<f64>,
    scratch: Vec<(usize, f64)>,
}

impl Builder {
    fn new_row(&mut self) -> usize {
        self.rows.push(Vec::new());
        self.rhs.push(0.0);
        self.rows.len() - 1
    }
}

fn finite(x: f64, what: &dyn Fn() -> String) -> Result<f64, SosError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(SosError::NonFinite(what()))
    }
}

/// Adds `coef * e` to row `r`, with `e`'s constant moved to the right-hand side.
fn add_expr(
    bld: &mut Builder,
    prog: &SosProgram,
    lay: &Layout,
    r: usize,
    e: &LinExpr,
) -> Result<(), SosError> {
    bld.rhs[r] -= finite(q_to_f64(&e.constant), &|| e.constant.to_string())?;
    for (v, c) in &e.terms {
        let a = finite(q_to_f64(c), &|| c.to_string())?;
        bld.scratch.clear();
        lay.var_cols(prog, *v, &mut bld.scratch);
        for &(k, s) in &bld.scratch {
            bld.rows[r].push((k, a * s));
        }
    }
    Ok(())
}

impl StandardForm {
    /// Assembles the standard form; `margin_cap` turns on the margin objective.
    pub fn build(prog: &SosProgram, margin_cap: Option<f64>) -> Result<StandardForm, SosError> {
        let lay = Layout::new(prog, margin_cap.is_some());
        let mut bld = Builder {
            rows: Vec::new(),
            rhs: Vec::new(),
            scratch: Vec::new(),
        };
        let mut slack = lay.n_free;
        let mut sos_rows = Vec::with_capacity(prog.sos.len());

        for (k, con) in prog.sos.iter().enumerate() {
            let b = prog.grams.len() + k;
            let mut row_of: HashMap<Vec<u32>, usize> = HashMap::new();
            let mut row = |bld: &mut Builder, e: &[u32]| -> usize {
                *row_of.entry(e.to_vec()).or_insert_with(|| bld.new_row())
            };
            for (e, c) in con.p.constant.terms() {
                let r = row(&mut bld, e);
                bld.rhs[r] -= finite(q_to_f64(c), &|| c.to_string())?;
            }
            for (v, p) in &con.p.terms {
                bld.scratch.clear();
                lay.var_cols(prog, *v, &mut bld.scratch);
                let cols = std::mem::take(&mut bld.scratch);
                for (e, c) in p.terms() {
                    let a = finite(q_to_f64(c), &|| c.to_string())?;
                    let r = row(&mut bld, e);
                    bld.rows[r].extend(cols.iter().map(|&(k, s)| (k, a * s)));
                }
                bld.scratch = cols;
            }
            let basis = &con.basis;
            let mut cols = Vec::with_capacity(2);
            let mut e = vec![0u32; prog.nvars];
            for (i, j) in psd::packed_entries(basis.len()) {
                for (x, (a, bb)) in e.iter_mut().zip(basis[i].iter().zip(&basis[j])) {
                    *x = a + bb;
                }
                let r = row(&mut bld, &e);
                let mult = if i == j { 1.0 } else { 2.0 };
                cols.clear();
                lay.gram_entry(b, i, j, &mut cols);
                bld.rows[r].extend(cols.iter().map(|&(k, s)| (k, -mult * s)));
            }
            sos_rows.push(row_of);
        }

        for (_, p) in &prog.poly_eqs {
            for e in p.support() {
                let r = bld.new_row();
                add_expr(&mut bld, prog, &lay, r, &p.coeff(&e))?;
            }
        }

        for s in &prog.scalars {
            let r = bld.new_row();
            add_expr(&mut bld, prog, &lay, r, &s.expr)?;
            if s.kind == ScalarKind::NonNeg {
                bld.rows[r].push((slack, -1.0));
                slack += 1;
            }
        }

        let mut c = vec![0.0; lay.dim];
        if let (Some(cap), Some(t)) = (margin_cap, lay.t_slot) {
            let r = bld.new_row();
            bld.rows[r].push((t, 1.0));
            bld.rows[r].push((slack, 1.0));
            bld.rhs[r] = finite(cap, &|| cap.to_string())?;
            c[t] = -1.0;
        } else if let Some((sense, e)) = &prog.objective {
            let sign = if *sense == Sense::Minimize { 1.0 } else { -1.0 };
            let mut cols = Vec::with_capacity(2);
            for (v, a) in &e.terms {
                let a = finite(q_to_f64(a), &|| a.to_string())?;
                cols.clear();
                lay.var_cols(prog, *v, &mut cols);
                for &(k, s) in &cols {
                    c[k] += sign * a * s;
                }
            }
        }

        // Merge duplicate columns, drop empty rows, spot `0 = g`.
        let mut rows = Vec::with_capacity(bld.rows.len());
        let mut rhs = Vec::with_capacity(bld.rows.len());
        let mut trivially_infeasible = None;
        let mut kept = Vec::with_capacity(bld.rows.len());
        for (mut r, g) in bld.rows.into_iter().zip(bld.rhs) {
            kept.push(rows.len());
            r.sort_by_key(|&(k, _)| k);
            let mut merged: Vec<(usize, f64)> = Vec::with_capacity(r.len());
            for (k, a) in r {
                match merged.last_mut() {
                    Some((kk, aa)) if *kk == k => *aa += a,
                    _ => merged.push((k, a)),
                }
            }
            merged.retain(|&(_, a)| a != 0.0);
            if merged.is_empty() {
                if let Some(k) = kept.last_mut() {
                    *k = usize::MAX;
                }
                if g != 0.0 && trivially_infeasible.is_none() {
                    trivially_infeasible = Some(format!("an equality reads 0 = {g}"));
                }
                continue;
            }
            rows.push(merged);
            rhs.push(g);
        }
        for map in &mut sos_rows {
            map.retain(|_, r| {
                *r = kept[*r];
                *r != usize::MAX
            });
        }
        Ok(StandardForm {
            layout: lay,
            rows,
            rhs,
            c,
            trivially_infeasible,
            sos_rows,
        })
    }
}
