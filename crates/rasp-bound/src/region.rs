//! A box that provably holds `S_c \ Xr`, the level set minus the target.
//!
//! Outputs: `Psi <= psi`, so `S_c` lies in `{psi >= c}` (and in the domain
//! facts), bounded by a radius from the leading form of `psi` or of a domain
//! fact, then tightened by subdivision. Chain coordinates: on `S_c`,
//! `|e^i_l|^2 / (2 mu^i_l) <= psi(y) - c`, so `eta^i_{l+1}` lies in
//! `k^i_l + [-r, r]`. States: a chain coordinate's range, one period for an
//! angle, and for the rest a solve of the affine chain map over a
//! subdivision of the other states.

use rasp_poly::{Poly, Q};
use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::error::BoundError;
use crate::interval::Interval;
use crate::problem::{Problem, StateKind};
use crate::solve::solve;
use crate::tape::{CentredWork, poly_interval};

/// The enclosure of one level set.
#[derive(Clone, Debug)]
pub struct Region {
    /// The level `c`, enclosed.
    pub level: Interval,
    /// A proven upper bound of `psi` (hence of `Psi`) on the level set.
    pub psi_max: f64,
    /// Chain-coordinate ranges.
    pub eta: Vec<Interval>,
    /// State ranges.
    pub x: Vec<Interval>,
    /// The box of the search coordinates (the states, or the outputs and
    /// the errors).
    pub z: Vec<Interval>,
    /// Whether the searches use the tape expanded about the peak of `psi`.
    pub about: bool,
}

/// Scratch buffers of [`Problem::contract`].
#[derive(Default)]
pub(crate) struct Contraction {
    pub(crate) regs: Vec<Interval>,
    pub(crate) out: Vec<Interval>,
    lin_regs: Vec<Interval>,
    lin: Vec<Interval>,
}

/// Levels at or above this share of the top of `psi` are searched with
/// the tape expanded about its peak.
const ABOUT_LEVEL: f64 = 0.5;

/// Most boxes any enclosure search evaluates.
const SEARCH_BUDGET: usize = 60_000;

/// Subdivisions of the other states before a solve is trusted (finer
/// pieces give tighter ranges).
const MIN_SOLVE_DEPTH: usize = 4;

/// Leaves kept when the output box is tightened.
const OUTPUT_LEAVES: usize = 4096;

impl Problem {
    /// The enclosure of `S_c \ Xr` for the level `c > 0`.
    pub fn region(&self, c: &Q) -> Result<Region, BoundError> {
        let level = Interval::from_q(c);
        let (leaves, psi_max) = self.outputs_at(level)?;
        let eta = self.eta_ranges(&leaves, level);
        let x = self.state_ranges(&eta, level)?;
        let z = if self.errors_coords {
            self.error_box(&eta, psi_max, level)
        } else {
            x.clone()
        };
        // Near the top, S_c lies next to the peak, where the expansion about
        // it is tight; further down it only costs (the deployable racetrack
        // at a quarter of the top: 158 s against 85 s, the same level).
        // Over the outputs and errors it bought nothing even there (the
        // guided racetrack's search at 563/10: 430 / 15.49 / 0.00624 in
        // 13.3 s with it, 430 / 15.53 / 0.00617 in 8.3 s without); over
        // the states it does (the guided arm at 79/5: 3,628 / 751 with it,
        // 8,910 / 2,021 without).
        let about =
            self.tape_about.is_some() && !self.errors_coords && level.lo >= ABOUT_LEVEL * psi_max;
        Ok(Region {
            level,
            psi_max,
            eta,
            x,
            z,
            about,
        })
    }

    /// A proven upper bound of `psi` on `{psi >= c} \ Xr` within the domain.
    pub fn psi_max(&self, c: &Q) -> Result<f64, BoundError> {
        Ok(self.outputs_at(Interval::from_q(c))?.1)
    }

    /// The output boxes that may meet `{psi >= c} \ Xr` within the domain,
    /// and the proven upper bound of `psi` over them.
    fn outputs_at(&self, level: Interval) -> Result<(Vec<Vec<Interval>>, f64), BoundError> {
        let radius = self.radius(level.lo)?;
        let m = self.output_vars.len();
        let leaves = self.output_leaves(vec![Interval::new(-radius, radius); m], level);
        if leaves.is_empty() {
            return Err(BoundError::EmptyLevel);
        }
        let psi_max = leaves
            .iter()
            .map(|b| self.psi_over(b).hi)
            .fold(f64::NEG_INFINITY, f64::max);
        Ok((leaves, psi_max))
    }

    /// `psi` over an output box (centred form).
    fn psi_over(&self, b: &[Interval]) -> Interval {
        let mut out = Vec::new();
        self.sets
            .eval_centred(b, &mut CentredWork::default(), &mut out);
        out[0]
    }

    /// A radius `R` with `|y|_inf >= R` outside `{psi >= c} ∩ domain`.
    fn radius(&self, c: f64) -> Result<f64, BoundError> {
        outputs_radius(&self.psi, &self.domain, c).ok_or(BoundError::Unbounded)
    }

    /// Subdivides the output box, keeping the boxes that may meet the level
    /// set outside the target.
    fn output_leaves(&self, start: Vec<Interval>, level: Interval) -> Vec<Vec<Interval>> {
        let mut w = CentredWork::default();
        let mut out = Vec::new();
        let mut keep = |b: &[Interval]| {
            self.sets.eval_centred(b, &mut w, &mut out);
            out[0].hi >= level.lo && out[1..].iter().all(|v| v.hi >= 0.0)
        };
        let mut leaves = vec![start];
        let mut spent = 0;
        loop {
            if leaves.len() * 2 > OUTPUT_LEAVES || spent > SEARCH_BUDGET {
                return leaves;
            }
            let mut next = Vec::with_capacity(leaves.len() * 2);
            for b in &leaves {
                let (k, _) = widest(b);
                for c in halves(b.clone(), k) {
                    spent += 1;
                    if keep(&c) {
                        next.push(c);
                    }
                }
            }
            if next.is_empty() {
                return next;
            }
            leaves = next;
        }
    }

    /// Ranges of the chain coordinates over the level set.
    fn eta_ranges(&self, leaves: &[Vec<Interval>], level: Interval) -> Vec<Interval> {
        let mut hull: Vec<Option<Interval>> = vec![None; self.neta];
        let put = |h: &mut Vec<Option<Interval>>, j: usize, v: Interval| {
            h[j] = Some(h[j].map_or(v, |o| o.hull(v)));
        };
        // Per leaf: the outputs from the leaf, the higher levels in order.
        let mut per_leaf: Vec<Vec<Interval>> = Vec::with_capacity(leaves.len());
        for leaf in leaves {
            let mut e = vec![Interval::ENTIRE; self.neta];
            for (i, &j) in self.output_vars.iter().enumerate() {
                e[j] = leaf[i];
                put(&mut hull, j, leaf[i]);
            }
            let slack = self.psi_over(leaf).sub(level);
            for (i, l, k, mu) in &self.virtuals {
                let two_mu = two_mu(mu);
                let r = two_mu.mul(slack).hi.max(0.0);
                let r = Interval::point(r).sqrt().hi;
                let j = self.output_vars[*i] + l;
                e[j] = poly_interval(k, &e).add(Interval::new(-r, r));
            }
            per_leaf.push(e);
        }
        for e in &per_leaf {
            for (j, v) in e.iter().enumerate() {
                put(&mut hull, j, *v);
            }
        }
        hull.into_iter()
            .map(|h| h.unwrap_or(Interval::ENTIRE))
            .collect()
    }

    /// The outputs' ranges and `|e^i_l| <= sqrt(2 mu^i_l (psi_max - c))`,
    /// in the order of the states.
    fn error_box(&self, eta: &[Interval], psi_max: f64, level: Interval) -> Vec<Interval> {
        let mut z = eta.to_vec();
        let slack = Interval::point(psi_max).sub(level);
        for (i, l, _, mu) in &self.virtuals {
            let r = two_mu(mu).mul(slack);
            let r = Interval::point(r.hi.max(0.0)).sqrt().hi;
            z[self.output_vars[*i] + l] = Interval::new(-r, r);
        }
        let mut out = vec![Interval::ENTIRE; self.nx];
        for (j, &k) in self.z_of.iter().enumerate() {
            out[k] = z[j];
        }
        out
    }

    /// Ranges of the states over the level set.
    fn state_ranges(&self, eta: &[Interval], level: Interval) -> Result<Vec<Interval>, BoundError> {
        let pi = Interval::pi().hi;
        let mut x: Vec<Interval> = self
            .kinds
            .iter()
            .map(|k| match k {
                StateKind::Chain(j) => eta[*j],
                StateKind::Angle => Interval::new(-pi, pi),
                StateKind::Solved => Interval::ENTIRE,
            })
            .collect();
        if self.solved.is_empty() {
            return Ok(x);
        }
        if let Some(p) = &self.polar {
            // s = +-|w| on the two branches.
            let (c, s) = (eta[p.cos_row], eta[p.sin_row]);
            let r = c.sqr().add(s.sqr()).sqrt().hi;
            x[p.speed] = Interval::new(-r, r);
            return Ok(x);
        }
        let ranges = self.solve_states(&x, eta, level)?;
        for (&k, r) in self.solved.iter().zip(ranges) {
            x[k] = r;
        }
        Ok(x)
    }

    /// Solves the affine chain map for the solved states over a
    /// subdivision of the others; the hull over the pieces that may meet
    /// the level set.
    fn solve_states(
        &self,
        x0: &[Interval],
        eta: &[Interval],
        level: Interval,
    ) -> Result<Vec<Interval>, BoundError> {
        let ns = self.solved.len();
        let free: Vec<usize> = (0..self.nx).filter(|k| !self.solved.contains(k)).collect();
        let mut stack = vec![(x0.to_vec(), 0usize)];
        let mut hull: Option<Vec<Interval>> = None;
        let (mut regs, mut out, mut lin) = (Vec::new(), Vec::new(), Vec::new());
        let mut cw = CentredWork::default();
        let mut spent = 0;
        let widths: Vec<f64> = x0.iter().map(|i| i.width()).collect();
        while let Some((b, depth)) = stack.pop() {
            spent += 1;
            if spent > SEARCH_BUDGET {
                return Err(self.unsolved("the search budget ran out"));
            }
            self.tape.eval_centred(&b, &mut cw, &mut out);
            if self.outside(&out, eta, level) {
                continue;
            }
            self.linear.eval(&b, &mut regs, &mut lin);
            let nr = self.rows.len();
            let jac = &lin[..nr * ns];
            let c = &lin[nr * ns..];
            let rhs: Vec<Interval> = self
                .rows
                .iter()
                .zip(c)
                .map(|(&j, &cj)| eta[j].sub(cj))
                .collect();
            let sol = if ns == 1 {
                // One state, several rows: each row with a nonzero slope confines it.
                let mut s: Option<Interval> = None;
                for (r, &j) in rhs.iter().zip(jac) {
                    if !j.contains_zero() {
                        let v = r.div(j);
                        s = Some(match s {
                            Some(o) => o.meet(v).unwrap_or(v),
                            None => v,
                        });
                    }
                }
                s.map(|v| vec![v])
            } else {
                solve(jac, &rhs, ns).map(|(u, _)| u)
            };
            match sol {
                Some(u) if depth >= MIN_SOLVE_DEPTH && u.iter().all(|v| v.is_bounded()) => {
                    hull = Some(match hull {
                        Some(h) => h.iter().zip(&u).map(|(a, b)| a.hull(*b)).collect(),
                        None => u,
                    });
                }
                _ if depth >= 24 => return Err(self.unsolved("the chain map is singular there")),
                _ => {
                    let k = free
                        .iter()
                        .copied()
                        .max_by(|&p, &q| b_rel(&b, p, &widths).total_cmp(&b_rel(&b, q, &widths)))
                        .ok_or_else(|| self.unsolved("no other state to subdivide"))?;
                    for c in halves(b, k) {
                        stack.push((c, depth + 1));
                    }
                }
            }
        }
        hull.ok_or(BoundError::EmptyLevel)
    }

    /// Narrows the solved states of a box of states to what the level set
    /// allows there, before the box is evaluated: on `S_c` every error
    /// obeys `|e^i_l|^2 <= 2 mu^i_l (psi(y) - c)`, so `eta^i_{l+1}` lies in
    /// `k^i_l + [-r, r]` over the box, and the affine chain map
    /// `eta_row = J x_solved + c` confines the solved states. Where `S_c` is
    /// thin in those states (a small `mu`: the car's speed close to
    /// `|k1(y)|`) this replaces many bisections of them by one solve.
    /// False when the box provably misses `S_c`; the box is unchanged where
    /// nothing is proven.
    pub(crate) fn contract(&self, b: &mut [Interval], r: &Region, w: &mut Contraction) -> bool {
        if self.errors_coords {
            return self.contract_errors(b, r);
        }
        if self.solved.is_empty() {
            return true;
        }
        self.tape_for(r).eval(b, &mut w.regs, &mut w.out);
        let mut allowed: Vec<Interval> = w.out[..self.neta].to_vec();
        let slack = w.out[self.psi_y_at()].sub(r.level);
        if slack.hi < 0.0 {
            return false;
        }
        for (i, l, k, mu) in &self.virtuals {
            let two_mu = two_mu(mu);
            let rad = Interval::point(two_mu.mul(slack).hi.max(0.0)).sqrt().hi;
            let j = self.output_vars[*i] + l;
            let band = poly_interval(k, &allowed).add(Interval::new(-rad, rad));
            match band.meet(allowed[j]) {
                Some(v) => allowed[j] = v,
                None => return false,
            }
        }
        self.linear.eval(b, &mut w.lin_regs, &mut w.lin);
        let (nr, ns) = (self.rows.len(), self.solved.len());
        let jac = &w.lin[..nr * ns];
        let rhs: Vec<Interval> = self
            .rows
            .iter()
            .zip(&w.lin[nr * ns..])
            .map(|(&j, &cj)| allowed[j].sub(cj))
            .collect();
        let sol: Option<Vec<Interval>> = if ns == 1 {
            let mut s: Option<Interval> = None;
            for (r, &j) in rhs.iter().zip(jac) {
                if !j.contains_zero() {
                    let v = r.div(j);
                    s = Some(match s {
                        Some(o) => match o.meet(v) {
                            Some(m) => m,
                            None => return false,
                        },
                        None => v,
                    });
                }
            }
            s.map(|v| vec![v])
        } else if nr == ns {
            solve(jac, &rhs, ns).map(|(u, _)| u)
        } else {
            None
        };
        if let Some(sol) = sol {
            for (&k, v) in self.solved.iter().zip(sol) {
                if !v.is_bounded() {
                    continue;
                }
                match b[k].meet(v) {
                    Some(m) => b[k] = m,
                    None => return false,
                }
            }
        }
        true
    }

    fn unsolved(&self, why: &str) -> BoundError {
        BoundError::NotSolvable {
            states: self
                .solved
                .iter()
                .map(|&k| self.state_names[k].clone())
                .collect(),
            why: why.into(),
        }
    }

    /// Narrows the errors of a box of outputs and errors to what `S_c`
    /// allows there: `sum_l e_l^2 / (2 mu_l) <= psi(y) - c`, so each error
    /// obeys `e_l^2 <= 2 mu_l (psi(y) - c - sum_{k != l} e_k^2 / (2 mu_k))`
    /// over the box. The maxima of the inputs lie on that curved boundary,
    /// and a box trimmed to it loses the corners where the enclosures are
    /// loosest (in 200,000 boxes, pointmass3: 64 / 58 / 84 against
    /// 127 / 129 / 246 without it; mixed13 settles in 37,000). False when
    /// the box provably misses `S_c`.
    fn contract_errors(&self, b: &mut [Interval], r: &Region) -> bool {
        let z_of = |j: usize| self.z_of[j];
        let y: Vec<Interval> = (0..self.output_vars.len())
            .map(|i| b[z_of(self.output_vars[i])])
            .collect();
        let top = poly_interval(&self.psi, &y).hi.min(r.psi_max);
        let slack = Interval::point(top).sub(r.level);
        let at: Vec<(usize, Interval)> = self
            .virtuals
            .iter()
            .map(|(i, l, _, mu)| {
                let two_mu = two_mu(mu);
                (z_of(self.output_vars[*i] + l), two_mu)
            })
            .collect();
        let terms: Vec<Interval> = at.iter().map(|&(k, m)| b[k].sqr().div(m)).collect();
        for (l, &(k, two_mu)) in at.iter().enumerate() {
            let others = terms
                .iter()
                .enumerate()
                .filter(|&(o, _)| o != l)
                .fold(Interval::point(0.0), |acc, (_, t)| acc.add(*t));
            let room = slack.sub(Interval::point(others.lo)).mul(two_mu).hi;
            if room < 0.0 {
                return false;
            }
            let rad = Interval::point(room).sqrt().hi;
            match b[k].meet(Interval::new(-rad, rad)) {
                Some(v) => b[k] = v,
                None => return false,
            }
        }
        true
    }

    /// Whether the tape's outputs over a box prove it misses `S_c \ Xr`.
    pub(crate) fn outside(&self, out: &[Interval], eta: &[Interval], level: Interval) -> bool {
        out[..self.neta]
            .iter()
            .zip(eta)
            .any(|(v, e)| v.meet(*e).is_none())
            || out[self.psi_at()].hi < level.lo
            || out[self.psi_y_at()].hi < level.lo
            || out[self.phi_at()].hi < 0.0
            || out[self.domain_at()..self.x_at()]
                .iter()
                .any(|d| d.hi < 0.0)
    }
}

fn b_rel(b: &[Interval], k: usize, widths: &[f64]) -> f64 {
    if widths[k] > 0.0 && widths[k].is_finite() {
        b[k].width() / widths[k]
    } else {
        0.0
    }
}

/// The least of [`coercive_radius`] of `psi` at `c` and of each domain
/// fact at 0: outside it `{psi >= c} ∩ domain` is empty; `None` when none
/// of them is coercive.
pub(crate) fn outputs_radius(psi: &Poly, domain: &[Poly], c: f64) -> Option<f64> {
    std::iter::once(coercive_radius(psi, c))
        .chain(domain.iter().map(|d| coercive_radius(d, 0.0)))
        .flatten()
        .reduce(f64::min)
}

/// `2 mu`, enclosed: `|e|^2 <= 2 mu (psi - c)` on `S_c` for the error of
/// weight `mu`.
fn two_mu(mu: &Q) -> Interval {
    Interval::from_q(mu).mul(Interval::point(2.0))
}

/// The box's two halves across side `k`, the lower first.
pub(crate) fn halves(mut b: Vec<Interval>, k: usize) -> [Vec<Interval>; 2] {
    let (lo, hi) = b[k].split();
    let mut other = b.clone();
    other[k] = hi;
    b[k] = lo;
    [b, other]
}

/// Index and width of the widest side.
pub(crate) fn widest(b: &[Interval]) -> (usize, f64) {
    b.iter()
        .enumerate()
        .map(|(k, i)| (k, i.width()))
        .fold((0, f64::NEG_INFINITY), |a, x| if x.1 > a.1 { x } else { a })
}

/// A radius `R >= 1` such that `p(y) < c` wherever `|y|_inf >= R`, when the
/// leading form of `p` is negative on the unit sphere of the max norm.
///
/// With `y = t w`, `|w|_inf = 1`, `t >= 1`: `p(y) <= -m t^d + S t^(d-1)`,
/// where `-m` bounds the leading form and `S` the other forms on the sphere;
/// that is below `-|c| <= c` for `t > (S + |c|) / m`.
pub fn coercive_radius(p: &Poly, c: f64) -> Option<f64> {
    let d = p.degree()?;
    if d == 0 {
        return None;
    }
    let n = p.nvars();
    let part = |k: u32| {
        Poly::from_terms(
            n,
            p.terms()
                .filter(|(e, _)| e.iter().sum::<u32>() == k)
                .map(|(e, c)| (e.to_vec(), c.clone())),
        )
    };
    let lead = part(d);
    let rest: Vec<Poly> = (0..d).map(part).collect();
    let mut m = f64::INFINITY;
    let mut s = Interval::point(0.0);
    for i in 0..n {
        for side in [-1.0, 1.0] {
            let mut face = vec![Interval::new(-1.0, 1.0); n];
            face[i] = Interval::point(side);
            m = m.min(face_min(&lead, face.clone())?);
            for q in &rest {
                s = s.add(Interval::point(poly_interval(q, &face).mag()));
            }
        }
    }
    let r = Interval::point(s.hi)
        .add(Interval::point(c.abs()))
        .div(Interval::point(m));
    Some(r.hi.max(1.0) * (1.0 + 1e-9) + 1e-9)
}

/// A positive lower bound of `-p` on a face, by subdivision; `None` when
/// `p` is not proven negative there.
fn face_min(p: &Poly, face: Vec<Interval>) -> Option<f64> {
    let mut stack = vec![(face, 0u32)];
    let mut m = f64::INFINITY;
    let mut spent = 0;
    while let Some((b, depth)) = stack.pop() {
        spent += 1;
        if spent > SEARCH_BUDGET {
            return None;
        }
        let lo = poly_interval(p, &b).neg().lo;
        if lo > 0.0 {
            m = m.min(lo);
            continue;
        }
        if depth >= 14 {
            return None;
        }
        let (k, w) = widest(&b);
        if w <= 0.0 {
            return None;
        }
        for c in halves(b, k) {
            stack.push((c, depth + 1));
        }
    }
    Some(m)
}
