//! Interval slopes: `f(x) - f(c) = S(x) (x - c)` with `S(x)` in `S` for
//! every `x` of a box, each instruction's slope taking its operands at the
//! centre `c` where the identity allows (Krawczyk and Neumaier's slopes),
//! for the forms over `Psi` on boxes across the boundary of `S_c`.

use std::ops::{Add, Div, Mul, Neg, Sub};

use rasp_cas::Fun;

use super::{CentredWork, Op, Tape, bit, bits};
use crate::interval::Interval;

impl Tape {
    /// `f(c) + S (X - c)` for output `o` over the box `x`, with `fc` an
    /// enclosure of `f(c)` at the centre `c` in `w.centre` and `S` its
    /// slopes about `c`: `f(x) - f(c) = S(x) (x - c)` with `S(x)` in `S`
    /// for every `x` in the box. Each instruction's slope takes the
    /// operand values at `c` where the identity allows (`a b - a(c) b(c)
    /// = (a - a(c)) b + a(c) (b - b(c))`), so it is usually narrower than
    /// the derivative's enclosure, which needs them over the whole box: for
    /// a square, `a + a(c)` against `2 a`, which near a peak halves the
    /// form's overestimate.
    ///
    /// Reads the natural enclosures that [`Tape::eval_centred_after`] left
    /// in `w` over the same box, and this tape's registers at `c` in
    /// `w.cregs` ([`Tape::eval_output`] of output `o`).
    pub(super) fn slope_bound(
        &self,
        x: &[Interval],
        w: &mut CentredWork,
        o: usize,
        fc: Interval,
    ) -> Interval {
        self.slopes(w, o, false);
        let s = self.n_inputs + 1;
        let k = self.outputs[o] as usize;
        let mut acc = fc;
        for j in bits(self.deps[k], self.n_inputs) {
            acc = acc.add(w.slope[k * s + j].mul(x[j - 1].sub(w.centre[j - 1])));
        }
        acc
    }

    /// Computes the slopes of output `o` about the midpoint of the box of
    /// the last [`Tape::eval_centred_after`] in `w` (from the registers it
    /// left there, at the midpoint and over the box), as
    /// [`Tape::slope_bound`] does about its centre, for
    /// [`Tape::slopes_of`]; false (and nothing computed) when the output
    /// reads an angle.
    pub(crate) fn slopes_at_mid(&self, w: &mut CentredWork, o: usize) -> bool {
        if !self.sloped[o] {
            return false;
        }
        self.slopes(w, o, true);
        let s = self.n_inputs + 1;
        let k = self.outputs[o] as usize;
        for j in 1..s {
            if self.deps[k] & bit(j - 1) == 0 {
                w.slope[k * s + j] = Interval::point(0.0);
            }
        }
        true
    }

    /// The slopes of output `o` that [`Tape::slopes_at_mid`] left in `w`:
    /// `f(x) - f(m) = S(x) (x - m)` with `S(x)` in them over the box, so
    /// they stand wherever a mean-value form about `m` takes the
    /// derivatives' enclosures, and are usually narrower.
    pub(crate) fn slopes_of<'w>(&self, w: &'w CentredWork, o: usize) -> &'w [Interval] {
        let s = self.n_inputs + 1;
        let k = self.outputs[o] as usize;
        &w.slope[k * s + 1..k * s + s]
    }

    /// The slopes of output `o`'s instructions about a centre into
    /// `w.slope`, from this tape's registers there (at the midpoint in
    /// `w.mid_regs` when `at_mid`, else in `w.cregs`) and the natural
    /// enclosures in `w.dual`.
    fn slopes(&self, w: &mut CentredWork, o: usize, at_mid: bool) {
        let n = self.n_inputs;
        let s = n + 1;
        let zero = Interval::point(0.0);
        let CentredWork {
            mid_regs,
            cregs,
            dual,
            slope,
            ..
        } = w;
        let centre = if at_mid { &*mid_regs } else { &*cregs };
        slope.resize(self.ops.len() * s, zero);
        let nat = |k: u32| dual[k as usize * s];
        let at_c = |k: u32| centre[k as usize];
        let has = |d: u64, j: usize| d & bit(j - 1) != 0;
        for &k in &self.slices[o] {
            let k = k as usize;
            let (done, rest) = slope.split_at_mut(k * s);
            let me = &mut rest[..s];
            let arg = |r: u32| &done[r as usize * s..r as usize * s + s];
            let dep_of = |r: u32| self.deps[r as usize];
            let dep = self.deps[k];
            if self.linear_partials(k, done, me) {
                continue;
            }
            match self.ops[k] {
                Op::Mul(ra, rb) if ra == rb => {
                    let a = arg(ra);
                    let h = nat(ra).add(at_c(ra));
                    for j in bits(dep, n) {
                        me[j] = a[j].mul(h);
                    }
                }
                Op::Mul(ra, rb) => {
                    let (a, b) = (arg(ra), arg(rb));
                    let (da, db) = (dep_of(ra), dep_of(rb));
                    let (nb, ca) = (nat(rb), at_c(ra));
                    for j in bits(dep, n) {
                        me[j] = match (has(da, j), has(db, j)) {
                            (true, true) => a[j].mul(nb).add(ca.mul(b[j])),
                            (true, false) => a[j].mul(nb),
                            _ => ca.mul(b[j]),
                        };
                    }
                }
                Op::Div(ra, rb) => {
                    let (a, b) = (arg(ra), arg(rb));
                    let (da, db) = (dep_of(ra), dep_of(rb));
                    let (qc, nb) = (at_c(k as u32), nat(rb));
                    for j in bits(dep, n) {
                        let num = match (has(da, j), has(db, j)) {
                            (true, true) => a[j].sub(qc.mul(b[j])),
                            (true, false) => a[j],
                            _ => qc.mul(b[j]).neg(),
                        };
                        me[j] = num.div(nb);
                    }
                }
                Op::Pow(ra, e) => {
                    let a = arg(ra);
                    let (na, ca) = (nat(ra), at_c(ra));
                    // (a^e - a(c)^e) / (a - a(c)): the sum of a^i a(c)^(e-1-i),
                    // and, by the mean value theorem, e a^(e-1) somewhere
                    // between a and a(c), both in the natural enclosure.
                    let by_mvt = Interval::point(e as f64).mul(na.powi(e - 1));
                    let h = if e == 0 {
                        zero
                    } else if e >= 2 {
                        let sum =
                            (0..e).fold(zero, |acc, i| acc.add(na.powi(i).mul(ca.powi(e - 1 - i))));
                        sum.meet(by_mvt).unwrap_or(sum)
                    } else {
                        by_mvt
                    };
                    for j in bits(dep, n) {
                        me[j] = h.mul(a[j]);
                    }
                }
                Op::Angle(..) => unreachable!("sloped outputs read no angle"),
                Op::Input(_) | Op::Const(..) | Op::Add(..) | Op::Sub(..) | Op::Neg(_) => {
                    unreachable!("linear_partials")
                }
                Op::Func(f, ra) => {
                    let a = arg(ra);
                    // By the mean value theorem, f' somewhere between a
                    // and a(c); for the root, 1 / (sqrt a + sqrt a(c)).
                    let na = nat(ra);
                    let h = match f {
                        Fun::Sin => na.cos(),
                        Fun::Cos => na.sin().neg(),
                        Fun::Exp => nat(k as u32),
                        Fun::Log => Interval::point(1.0).div(na),
                        Fun::Sqrt => Interval::point(1.0).div(nat(k as u32).add(at_c(k as u32))),
                    };
                    for j in bits(dep, n) {
                        me[j] = h.mul(a[j]);
                    }
                }
            }
        }
    }
}
