//! A straight-line program over the states, built from CAS expressions and
//! exact polynomials, evaluated in intervals (for proofs) or in doubles (for
//! sampling). Constants keep their exact rational enclosure: nothing is
//! folded in floating point.

use std::collections::HashMap;
use std::ops::{Add, Div, Mul, Neg, Sub};

use rasp_cas::{Cas, Fun, Id, Node};
use rasp_poly::{Poly, Q};

use crate::interval::Interval;
use crate::penalty::MeanValue;

mod slope;

/// One instruction; operands name earlier instructions.
#[derive(Clone, Copy, Debug)]
enum Op {
    Input(usize),
    Const(Interval, f64),
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    Neg(u32),
    Pow(u32, i64),
    Func(Fun, u32),
    /// An angle of the vector `(x, y)`: `atan2(y, x)` in doubles,
    /// [`Interval::atan2`] over boxes (modulo `2 pi` across its cut).
    Angle(u32, u32),
}

/// A register of a [`Tape`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Slot(u32);

/// A program under construction and, once outputs are chosen, evaluation.
#[derive(Clone, Debug, Default)]
pub struct Tape {
    n_inputs: usize,
    ops: Vec<Op>,
    /// Per instruction, the inputs it depends on ([`bit`] of each).
    deps: Vec<u64>,
    outputs: Vec<u32>,
    /// Per output, the instructions it depends on, in order.
    slices: Vec<Vec<u32>>,
    /// Per output, whether [`Tape::slope_bound`] may bound it: its slice
    /// holds no angle, whose cut at `pi` a slope would not see.
    sloped: Vec<bool>,
    memo: HashMap<Id, u32>,
    /// Where state `k` lives, when not simply input `k`.
    state_slots: Vec<Slot>,
    /// Powers already computed, so that polynomials share them.
    powers: HashMap<(u32, i64), Slot>,
    /// Monomials already computed (by their variables' slots and powers).
    monomials: HashMap<Vec<(u32, u32)>, Slot>,
    /// `value - centre` already computed, by value and centre.
    offsets: HashMap<(u32, Q), Slot>,
}

impl Tape {
    /// An empty program over `n_inputs` inputs.
    pub fn new(n_inputs: usize) -> Tape {
        Tape {
            n_inputs,
            ..Tape::default()
        }
    }

    fn push(&mut self, op: Op) -> Slot {
        let d = |r: u32| self.deps[r as usize];
        let dep = match op {
            Op::Input(i) => bit(i),
            Op::Const(..) => 0,
            Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) | Op::Angle(a, b) => {
                d(a) | d(b)
            }
            Op::Neg(a) | Op::Pow(a, _) | Op::Func(_, a) => d(a),
        };
        self.deps.push(dep);
        self.ops.push(op);
        Slot(self.ops.len() as u32 - 1)
    }

    /// Makes CAS expressions read state `k` from `slots[k]` (states that
    /// are computed from the inputs rather than being inputs).
    pub fn set_state_slots(&mut self, slots: Vec<Slot>) {
        self.state_slots = slots;
    }

    /// `sqrt(a)`.
    pub fn sqrt(&mut self, a: Slot) -> Slot {
        self.push(Op::Func(Fun::Sqrt, a.0))
    }

    /// An angle of the vector `(x, y)` (see `Op::Angle`).
    pub fn angle(&mut self, y: Slot, x: Slot) -> Slot {
        self.push(Op::Angle(y.0, x.0))
    }

    /// A value known only to be real (a placeholder that proves nothing).
    pub fn entire(&mut self) -> Slot {
        self.push(Op::Const(Interval::ENTIRE, f64::NAN))
    }

    /// Input `k`.
    pub fn input(&mut self, k: usize) -> Slot {
        self.push(Op::Input(k))
    }

    /// An exact rational constant.
    pub fn constant(&mut self, q: &Q) -> Slot {
        let f = num_traits::ToPrimitive::to_f64(q).unwrap_or(f64::NAN);
        self.push(Op::Const(Interval::from_q(q), f))
    }

    /// `a + b`.
    pub fn add(&mut self, a: Slot, b: Slot) -> Slot {
        self.push(Op::Add(a.0, b.0))
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Slot, b: Slot) -> Slot {
        self.push(Op::Sub(a.0, b.0))
    }

    /// `a * b`.
    pub fn mul(&mut self, a: Slot, b: Slot) -> Slot {
        self.push(Op::Mul(a.0, b.0))
    }

    /// `a / b`.
    pub fn div(&mut self, a: Slot, b: Slot) -> Slot {
        self.push(Op::Div(a.0, b.0))
    }

    /// `a^k`.
    pub fn pow(&mut self, a: Slot, k: i64) -> Slot {
        if k == 1 {
            return a;
        }
        if let Some(&s) = self.powers.get(&(a.0, k)) {
            return s;
        }
        let s = self.push(Op::Pow(a.0, k));
        self.powers.insert((a.0, k), s);
        s
    }

    /// The monomial `prod vars[i]^e[i]`, built on the monomial with its
    /// last factor removed, so that a polynomial's monomials share prefixes.
    fn monomial(&mut self, factors: &[(u32, u32)]) -> Option<Slot> {
        let (&(v, e), rest) = factors.split_last()?;
        if let Some(&s) = self.monomials.get(factors) {
            return Some(s);
        }
        let f = self.pow(Slot(v), e as i64);
        let s = match self.monomial(rest) {
            Some(r) => self.mul(r, f),
            None => f,
        };
        self.monomials.insert(factors.to_vec(), s);
        Some(s)
    }

    /// `c * a`, without a multiplication when `c = 1`.
    fn scaled(&mut self, c: &Q, a: Slot) -> Slot {
        if c == &Q::from_integer(1.into()) {
            return a;
        }
        if c == &Q::from_integer((-1).into()) {
            return self.push(Op::Neg(a.0));
        }
        let k = self.constant(c);
        self.mul(k, a)
    }

    /// The CAS expression `root` with `states[k]` as input `k`.
    pub fn cas(&mut self, cas: &Cas, root: Id, states: &[Id]) -> Slot {
        for id in cas.reachable(&[root]) {
            if self.memo.contains_key(&id) {
                continue;
            }
            let s = self.cas_node(cas, id, states);
            self.memo.insert(id, s.0);
        }
        Slot(self.memo[&root])
    }

    fn cas_node(&mut self, cas: &Cas, id: Id, states: &[Id]) -> Slot {
        let at = |t: &Tape, c: &Id| Slot(t.memo[c]);
        match cas.node(id) {
            Node::Const(q) => self.constant(q),
            Node::Pi => self.push(Op::Const(Interval::pi(), std::f64::consts::PI)),
            Node::Undefined => self.push(Op::Const(Interval::ENTIRE, f64::NAN)),
            Node::Sym(_) => match states.iter().position(|&s| s == id) {
                Some(k) if !self.state_slots.is_empty() => self.state_slots[k],
                Some(k) => self.input(k),
                None => self.push(Op::Const(Interval::ENTIRE, f64::NAN)),
            },
            Node::Sum { constant, terms } => {
                let mut acc =
                    (!num_traits::Zero::is_zero(constant)).then(|| self.constant(constant));
                for (c, t) in terms.iter() {
                    let term = self.scaled(c, at(self, t));
                    acc = Some(match acc {
                        Some(a) => self.add(a, term),
                        None => term,
                    });
                }
                acc.unwrap_or_else(|| self.constant(constant))
            }
            Node::Prod { coeff, factors } => {
                let (mut num, mut den) = (None::<Slot>, None::<Slot>);
                for (b, e) in factors.iter() {
                    let p = self.pow(at(self, b), e.abs());
                    let side = if *e > 0 { &mut num } else { &mut den };
                    *side = Some(match *side {
                        Some(a) => self.mul(a, p),
                        None => p,
                    });
                }
                let num = num.unwrap_or_else(|| self.constant(&Q::from_integer(1.into())));
                let q = match den {
                    Some(d) => self.div(num, d),
                    None => num,
                };
                self.scaled(coeff, q)
            }
            Node::Func(f, a) => self.push(Op::Func(*f, self.memo[a])),
        }
    }

    /// The polynomial `p` in the values `vars`.
    pub fn poly(&mut self, p: &Poly, vars: &[Slot]) -> Slot {
        let mut acc = None;
        for (exps, c) in p.terms() {
            let factors: Vec<(u32, u32)> = exps
                .iter()
                .enumerate()
                .filter(|(_, e)| **e > 0)
                .map(|(i, &e)| (vars[i].0, e))
                .collect();
            let m = self.monomial(&factors);
            let term = match m {
                Some(m) => self.scaled(c, m),
                None => self.constant(c),
            };
            acc = Some(match acc {
                Some(a) => self.add(a, term),
                None => term,
            });
        }
        acc.unwrap_or_else(|| self.constant(&Q::from_integer(0.into())))
    }

    /// The polynomial `p` in the values `vars`, expanded exactly in the
    /// powers of `vars - centre`. Near the centre those powers are small, so
    /// the interval values of the terms (and of their derivatives) no longer
    /// cancel: the guided arm's `psi` over a box `0.006` wide in the angles
    /// next to its peak had derivative enclosures of `+-15,000` in the powers
    /// of `y` itself, from terms of ten thousand that cancel (its proven
    /// torques in 200,000 boxes: 12,562 / 2,923 against 22,025 / 5,378).
    ///
    /// Far from the centre the powers are large instead: where the level
    /// set is wide (the deployable racetrack, far below the peak) this form
    /// loosened `Psi` until singular boxes were no longer pruned. So it is
    /// used only near the top (`crate::region`), and alone there: its
    /// intersection with the plain expansion gave the guided arm the same
    /// bounds to the last bit over 1,083,220 boxes, in 1.47 times the time.
    pub fn poly_about(&mut self, p: &Poly, vars: &[Slot], centre: &[Q]) -> Slot {
        use num_traits::Zero;
        if centre.iter().all(Q::is_zero) {
            return self.poly(p, vars);
        }
        let n = p.nvars();
        let subs: Vec<Poly> = (0..n)
            .map(|i| &Poly::var(n, i) + &Poly::constant(n, centre[i].clone()))
            .collect();
        let shifted = p.compose(&subs);
        let d: Vec<Slot> = vars
            .iter()
            .zip(centre)
            .map(|(&v, c)| {
                if c.is_zero() {
                    return v;
                }
                if let Some(&s) = self.offsets.get(&(v.0, c.clone())) {
                    return s;
                }
                let k = self.constant(c);
                let s = self.sub(v, k);
                self.offsets.insert((v.0, c.clone()), s);
                s
            })
            .collect();
        self.poly(&shifted, &d)
    }

    /// Number of instructions.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Declares the outputs, in order.
    pub fn set_outputs(&mut self, outs: &[Slot]) {
        self.outputs = outs.iter().map(|s| s.0).collect();
        self.slices = self
            .outputs
            .iter()
            .map(|&k| {
                let mut need = vec![false; k as usize + 1];
                need[k as usize] = true;
                for i in (0..=k as usize).rev() {
                    if need[i] {
                        for a in operands(self.ops[i]) {
                            need[a as usize] = true;
                        }
                    }
                }
                (0..=k).filter(|&i| need[i as usize]).collect()
            })
            .collect();
        self.sloped = self
            .slices
            .iter()
            .map(|sl| {
                sl.iter()
                    .all(|&i| !matches!(self.ops[i as usize], Op::Angle(..)))
            })
            .collect();
    }

    /// Mean-value enclosures of the outputs over the box `x`, intersected
    /// with the natural ones: `f(X) ⊆ f(m) + f'(X) (X - m)`, with `f'(X)`
    /// by forward differentiation in intervals. Tighter on small boxes,
    /// where the natural enclosure's dependency error dominates.
    pub fn eval_centred(&self, x: &[Interval], w: &mut CentredWork, out: &mut Vec<Interval>) {
        let mut natural = std::mem::take(&mut w.natural);
        if let Some(last) = self.ops.len().checked_sub(1) {
            self.eval_to(x, &mut natural, last as u32);
        }
        self.eval_centred_after(x, &natural, w, out);
        w.natural = natural;
    }

    /// [`Tape::eval_centred`] given the registers `natural` that
    /// [`Tape::eval`] left over the same box `x` (the values, which the
    /// forward differentiation would otherwise compute again).
    pub(crate) fn eval_centred_after(
        &self,
        x: &[Interval],
        natural: &[Interval],
        w: &mut CentredWork,
        out: &mut Vec<Interval>,
    ) {
        debug_assert_eq!(natural.len(), self.ops.len());
        let n = self.n_inputs;
        let mid: Vec<Interval> = x.iter().map(|i| Interval::point(i.mid())).collect();
        self.eval(&mid, &mut w.mid_regs, &mut w.at_mid);
        // Registers: value then n partial derivatives, flattened. Only the
        // partials of the inputs an instruction depends on are computed
        // and read (about half of them, in the shipped examples' tapes);
        // the others are exactly zero, and a term with such a factor is
        // dropped, which is what the arithmetic with that zero gives.
        let s = n + 1;
        let zero = Interval::point(0.0);
        w.dual.resize(self.ops.len() * s, zero);
        let has = |d: u64, j: usize| d & bit(j - 1) != 0;
        for (k, op) in self.ops.iter().enumerate() {
            let (done, rest) = w.dual.split_at_mut(k * s);
            let me = &mut rest[..s];
            let arg = |r: u32| &done[r as usize * s..r as usize * s + s];
            let dep_of = |r: u32| self.deps[r as usize];
            me[0] = natural[k];
            let dep = self.deps[k];
            if self.linear_partials(k, done, me) {
                continue;
            }
            match *op {
                Op::Mul(ra, rb) => {
                    let (a, b) = (arg(ra), arg(rb));
                    let (da, db) = (dep_of(ra), dep_of(rb));
                    for j in bits(dep, n) {
                        me[j] = match (has(da, j), has(db, j)) {
                            (true, true) => a[j].mul(b[0]).add(a[0].mul(b[j])),
                            (true, false) => a[j].mul(b[0]),
                            _ => a[0].mul(b[j]),
                        };
                    }
                }
                Op::Div(ra, rb) => {
                    let (a, b) = (arg(ra), arg(rb));
                    let (da, db) = (dep_of(ra), dep_of(rb));
                    let q = me[0];
                    for j in bits(dep, n) {
                        let num = match (has(da, j), has(db, j)) {
                            (true, true) => a[j].sub(q.mul(b[j])),
                            (true, false) => a[j],
                            _ => q.mul(b[j]).neg(),
                        };
                        me[j] = num.div(b[0]);
                    }
                }
                Op::Pow(a, e) => {
                    let a = arg(a);
                    let d = Interval::point(e as f64).mul(a[0].powi(e - 1));
                    for j in bits(dep, n) {
                        me[j] = d.mul(a[j]);
                    }
                }
                Op::Angle(ry, rx) => {
                    let (y, x) = (arg(ry), arg(rx));
                    let (dy, dx) = (dep_of(ry), dep_of(rx));
                    // d atan2 = (x dy - y dx) / (x^2 + y^2).
                    let r2 = x[0].sqr().add(y[0].sqr());
                    for j in bits(dep, n) {
                        let num = match (has(dy, j), has(dx, j)) {
                            (true, true) => x[0].mul(y[j]).sub(y[0].mul(x[j])),
                            (true, false) => x[0].mul(y[j]),
                            _ => y[0].mul(x[j]).neg(),
                        };
                        me[j] = num.div(r2);
                    }
                }
                Op::Input(_) | Op::Const(..) | Op::Add(..) | Op::Sub(..) | Op::Neg(_) => {
                    unreachable!("linear_partials")
                }
                Op::Func(f, a) => {
                    let a = arg(a);
                    let d = match f {
                        Fun::Sin => a[0].cos(),
                        Fun::Cos => a[0].sin().neg(),
                        Fun::Exp => me[0],
                        Fun::Log => Interval::point(1.0).div(a[0]),
                        Fun::Sqrt => Interval::point(0.5).div(me[0]),
                    };
                    for j in bits(dep, n) {
                        me[j] = d.mul(a[j]);
                    }
                }
            }
        }
        // The outputs' partials are read whole (`mean_value`, `corner`).
        for &k in &self.outputs {
            let dep = self.deps[k as usize];
            for j in 1..s {
                if !has(dep, j) {
                    w.dual[k as usize * s + j] = zero;
                }
            }
        }
        out.clear();
        for (o, &k) in self.outputs.iter().enumerate() {
            let r = &w.dual[k as usize * s..k as usize * s + s];
            let mut mv = w.at_mid[o];
            for j in 0..n {
                mv = mv.add(r[1 + j].mul(x[j].sub(mid[j])));
            }
            out.push(r[0].meet(mv).unwrap_or(r[0]));
        }
    }

    /// The partials of instruction `k` in `me` when it is linear in its
    /// operands (an input, a constant, a sum, a difference, a negation),
    /// whose derivatives and slopes are the same; `done` holds the
    /// instructions before it, laid out as [`CentredWork`]'s `dual`. False,
    /// with `me` untouched, for the others.
    fn linear_partials(&self, k: usize, done: &[Interval], me: &mut [Interval]) -> bool {
        let n = self.n_inputs;
        let s = n + 1;
        let arg = |r: u32| &done[r as usize * s..r as usize * s + s];
        let has = |r: u32, j: usize| self.deps[r as usize] & bit(j - 1) != 0;
        let dep = self.deps[k];
        match self.ops[k] {
            Op::Input(i) => {
                for j in bits(dep, n) {
                    me[j] = Interval::point(if j == 1 + i { 1.0 } else { 0.0 });
                }
            }
            Op::Const(..) => {}
            op @ (Op::Add(ra, rb) | Op::Sub(ra, rb)) => {
                let (a, b) = (arg(ra), arg(rb));
                let add = matches!(op, Op::Add(..));
                for j in bits(dep, n) {
                    me[j] = match (has(ra, j), has(rb, j), add) {
                        (true, true, true) => a[j].add(b[j]),
                        (true, true, false) => a[j].sub(b[j]),
                        (true, false, _) => a[j],
                        (false, _, true) => b[j],
                        (false, _, false) => b[j].neg(),
                    };
                }
            }
            Op::Neg(ra) => {
                let a = arg(ra);
                for j in bits(dep, n) {
                    me[j] = a[j].neg();
                }
            }
            _ => return false,
        }
        true
    }

    /// Mean-value data of output `o` from the last [`Tape::eval_centred`]
    /// in `w`: its value at that box's midpoint and its partial derivatives
    /// over the box.
    pub(crate) fn mean_value<'w>(&self, w: &'w CentredWork, o: usize) -> MeanValue<'w> {
        let s = self.n_inputs + 1;
        let k = self.outputs[o] as usize;
        MeanValue {
            value: w.at_mid[o],
            grad: &w.dual[k * s + 1..k * s + s],
        }
    }

    /// A bound of output `o` over the box `x` (the upper one when `upper`,
    /// else the lower) by the mean-value form about Baumann's optimal
    /// centre, from the derivative enclosures of the last
    /// [`Tape::eval_centred`] over `x` in `w`: `f(X) ⊆ f(c) + f'(X) (X -
    /// c)` holds for every `c` in `X`, and the centre at the end of `X_j`
    /// where `f` can only be larger (for the upper bound), or at the point
    /// that balances the two ends when `f'_j` changes sign, gives the
    /// least bound. A function monotone in every side is bounded exactly.
    ///
    /// The value at the centre comes from `at_point`, a tape with the same
    /// outputs (at a point the plain expansion is as tight and cheaper),
    /// evaluated only as far as output `o`. When `slope_above` is given and
    /// the bound is above it (for the lower bound: minus the bound), the
    /// slope form about the same centre ([`Tape::slope_bound`]) is taken as
    /// well, and the narrower of the two kept.
    pub(crate) fn corner(
        &self,
        at_point: &Tape,
        x: &[Interval],
        w: &mut CentredWork,
        o: usize,
        upper: bool,
        slope_above: Option<f64>,
    ) -> f64 {
        let s = self.n_inputs + 1;
        let k = self.outputs[o] as usize;
        let grad = &w.dual[k * s + 1..k * s + s];
        w.centre.clear();
        for (g, xj) in grad.iter().zip(x) {
            // The derivative of the function bounded above.
            let (a, b) = if upper { (g.lo, g.hi) } else { (-g.hi, -g.lo) };
            let c = if a >= 0.0 {
                xj.hi
            } else if b <= 0.0 {
                xj.lo
            } else {
                ((b * xj.hi - a * xj.lo) / (b - a)).clamp(xj.lo, xj.hi)
            };
            w.centre
                .push(Interval::point(if c.is_finite() { c } else { xj.mid() }));
        }
        let fc = at_point.eval_output(&w.centre, &mut w.regs, o);
        let mut acc = fc;
        for ((g, xj), cj) in grad.iter().zip(x).zip(&w.centre) {
            acc = acc.add(g.mul(xj.sub(*cj)));
        }
        let bound = if upper { acc.hi } else { -acc.lo };
        if slope_above.is_some_and(|t| bound > t) && self.sloped[o] {
            if !std::ptr::eq(self, at_point) {
                self.eval_output(&w.centre, &mut w.cregs, o);
            } else {
                std::mem::swap(&mut w.regs, &mut w.cregs);
            }
            let by_slope = self.slope_bound(x, w, o, fc);
            if let Some(m) = acc.meet(by_slope) {
                acc = m;
            }
        }
        if upper { acc.hi } else { acc.lo }
    }

    /// Interval enclosures of the outputs over the box `x`.
    pub fn eval(&self, x: &[Interval], regs: &mut Vec<Interval>, out: &mut Vec<Interval>) {
        if let Some(last) = self.ops.len().checked_sub(1) {
            self.eval_to(x, regs, last as u32);
        }
        out.clear();
        out.extend(self.outputs.iter().map(|&k| regs[k as usize]));
    }

    /// Evaluates the instructions up to `last` over the box `x` in `regs`;
    /// returns the enclosure of instruction `last`.
    fn eval_to(&self, x: &[Interval], regs: &mut Vec<Interval>, last: u32) -> Interval {
        debug_assert_eq!(x.len(), self.n_inputs);
        regs.clear();
        for op in &self.ops[..=last as usize] {
            let v = apply(*op, x, regs);
            regs.push(v);
        }
        regs[last as usize]
    }

    /// The enclosure of output `o` over the box `x`, from only the
    /// instructions it depends on (`Psi` needs 136 of the arm's 452,
    /// its inputs 307); `regs` holds them after, the other registers are stale.
    fn eval_output(&self, x: &[Interval], regs: &mut Vec<Interval>, o: usize) -> Interval {
        debug_assert_eq!(x.len(), self.n_inputs);
        regs.resize(self.ops.len(), Interval::point(0.0));
        for &k in &self.slices[o] {
            regs[k as usize] = apply(self.ops[k as usize], x, regs);
        }
        regs[self.outputs[o] as usize]
    }

    /// The outputs in doubles at the point `x` (no rigour: for sampling).
    pub fn eval_f64(&self, x: &[f64], regs: &mut Vec<f64>, out: &mut Vec<f64>) {
        regs.clear();
        for op in &self.ops {
            let r = |k: u32| regs[k as usize];
            let v = match *op {
                Op::Input(k) => x[k],
                Op::Const(_, f) => f,
                Op::Add(a, b) => r(a) + r(b),
                Op::Sub(a, b) => r(a) - r(b),
                Op::Mul(a, b) => r(a) * r(b),
                Op::Div(a, b) => r(a) / r(b),
                Op::Neg(a) => -r(a),
                Op::Pow(a, k) => r(a).powi(k as i32),
                Op::Angle(y, x) => r(y).atan2(r(x)),
                Op::Func(f, a) => match f {
                    Fun::Sin => r(a).sin(),
                    Fun::Cos => r(a).cos(),
                    Fun::Exp => r(a).exp(),
                    Fun::Log => r(a).ln(),
                    Fun::Sqrt => r(a).sqrt(),
                },
            };
            regs.push(v);
        }
        out.clear();
        out.extend(self.outputs.iter().map(|&k| regs[k as usize]));
    }
}

/// Buffers of [`Tape::eval_centred`].
#[derive(Clone, Debug, Default)]
pub struct CentredWork {
    /// Scratch registers of the corner forms' point evaluations.
    regs: Vec<Interval>,
    /// The registers at the box's midpoint, kept for the slopes about it.
    mid_regs: Vec<Interval>,
    natural: Vec<Interval>,
    at_mid: Vec<Interval>,
    dual: Vec<Interval>,
    centre: Vec<Interval>,
    /// This tape's registers at the centre of a corner form.
    cregs: Vec<Interval>,
    /// Slopes about that centre, laid out as `dual`.
    slope: Vec<Interval>,
}

/// The instructions an instruction reads.
fn operands(op: Op) -> impl Iterator<Item = u32> {
    let (a, b) = match op {
        Op::Input(_) | Op::Const(..) => (None, None),
        Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) | Op::Angle(a, b) => {
            (Some(a), Some(b))
        }
        Op::Neg(a) | Op::Pow(a, _) | Op::Func(_, a) => (Some(a), None),
    };
    a.into_iter().chain(b)
}

/// One instruction over the box `x`, its operands read from `regs`.
#[inline]
fn apply(op: Op, x: &[Interval], regs: &[Interval]) -> Interval {
    let r = |k: u32| regs[k as usize];
    match op {
        Op::Input(k) => x[k],
        Op::Const(i, _) => i,
        Op::Add(a, b) => r(a).add(r(b)),
        Op::Sub(a, b) => r(a).sub(r(b)),
        Op::Mul(a, b) if a == b => r(a).sqr(),
        Op::Mul(a, b) => r(a).mul(r(b)),
        Op::Div(a, b) => r(a).div(r(b)),
        Op::Neg(a) => r(a).neg(),
        Op::Pow(a, k) => r(a).powi(k),
        Op::Angle(y, x) => r(y).atan2(r(x)),
        Op::Func(f, a) => match f {
            Fun::Sin => r(a).sin(),
            Fun::Cos => r(a).cos(),
            Fun::Exp => r(a).exp(),
            Fun::Log => r(a).log(),
            Fun::Sqrt => r(a).sqrt(),
        },
    }
}

/// The bit of input `j` in a dependency mask: inputs from 63 on share the
/// last one, so each of them counts as depending on all of them.
fn bit(j: usize) -> u64 {
    1 << j.min(63)
}

/// The registers `1 + j` of the partials in `dep` among `n` inputs.
fn bits(dep: u64, n: usize) -> impl Iterator<Item = usize> {
    (0..n).filter(move |&j| dep & bit(j) != 0).map(|j| j + 1)
}

/// Interval value of a polynomial at a box (for the small searches in the
/// output space, where building a tape does not pay).
pub fn poly_interval(p: &Poly, x: &[Interval]) -> Interval {
    let mut acc = Interval::point(0.0);
    for (exps, c) in p.terms() {
        let mut m = Interval::from_q(c);
        for (i, &e) in exps.iter().enumerate() {
            if e > 0 {
                m = m.mul(x[i].powi(e as i64));
            }
        }
        acc = acc.add(m);
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use rasp_poly::Poly;

    fn q(n: i64, d: i64) -> Q {
        Q::new(n.into(), d.into())
    }

    #[test]
    fn a_polynomial_about_a_centre_is_tight_near_it_and_holds_its_range_far_from_it() {
        // (y - 19/10)^4 expanded has terms near 30 that cancel at y = 1.9.
        let y = Poly::var(1, 0);
        let p = (&y - &Poly::constant(1, q(19, 10))).pow(4);
        let centre = [q(19, 10)];
        let mut t = Tape::new(1);
        let v = t.input(0);
        let plain = t.poly(&p, &[v]);
        let about = t.poly_about(&p, &[v], &centre);
        t.set_outputs(&[plain, about]);
        let mut out = Vec::new();
        let near = [Interval::new(1.85, 1.95)];
        t.eval(&near, &mut Vec::new(), &mut out);
        let exact = 0.05f64.powi(4);
        assert!(out[1].lo <= 0.0 && exact <= out[1].hi, "{out:?}");
        assert!(out[1].width() < 1e-4 && out[0].width() > 1.0, "{out:?}");
        // Far from the centre it still holds the range.
        let far = [Interval::new(-3.0, -2.9)];
        t.eval(&far, &mut Vec::new(), &mut out);
        let (lo, hi) = (4.8f64.powi(4), 4.9f64.powi(4));
        assert!(out[1].lo <= lo && hi <= out[1].hi, "{out:?}");
    }

    #[test]
    fn the_corner_form_is_exact_for_monotone_functions_and_never_looser_than_the_centred() {
        // f = x^2 + y - x y and g = x^2 (one output each) over boxes in x, y.
        let x = Poly::var(2, 0);
        let y = Poly::var(2, 1);
        let mut t = Tape::new(2);
        let v = [t.input(0), t.input(1)];
        let f = t.poly(&(&(&x.pow(2) + &y) - &(&x * &y)), &v);
        let g = t.poly(&x.pow(2), &v);
        t.set_outputs(&[f, g]);
        let (mut w, mut out) = (CentredWork::default(), Vec::new());
        // Monotone in both sides of [1, 2] x [0, 1]: exactly [1, 4].
        let b = [Interval::new(1.0, 2.0), Interval::new(0.0, 1.0)];
        t.eval_centred(&b, &mut w, &mut out);
        let (hi, lo) = (
            t.corner(&t, &b, &mut w, 0, true, Some(f64::NEG_INFINITY)),
            t.corner(&t, &b, &mut w, 0, false, Some(f64::NEG_INFINITY)),
        );
        assert!(lo <= 1.0 && lo > 1.0 - 1e-12, "{lo}");
        assert!((4.0..4.0 + 1e-12).contains(&hi), "{hi}");
        assert!(out[0].hi > 4.4 && out[0].lo < 0.6, "{out:?}");
        // x^2 on [-1, 2], whose derivative changes sign: range [0, 4].
        let b = [Interval::new(-1.0, 2.0), Interval::point(0.0)];
        t.eval_centred(&b, &mut w, &mut out);
        let mv = t.mean_value(&w, 1);
        let centred = mv.value.add(mv.grad[0].mul(b[0].sub(Interval::point(0.5))));
        let (hi, lo) = (
            t.corner(&t, &b, &mut w, 1, true, Some(f64::NEG_INFINITY)),
            t.corner(&t, &b, &mut w, 1, false, Some(f64::NEG_INFINITY)),
        );
        assert!(lo <= 0.0 && 4.0 <= hi, "[{lo}, {hi}]");
        assert!(
            centred.lo < lo && hi < centred.hi,
            "[{lo}, {hi}] {centred:?}"
        );
    }

    #[test]
    fn the_centred_form_is_tight_on_small_boxes_of_an_expanded_polynomial() {
        // (y - 19/10)^4 expanded: the natural enclosure suffers from cancellation.
        let y = Poly::var(1, 0);
        let p = (&y - &Poly::constant(1, q(19, 10)))
            .pow(4)
            .scale(&q(300, 1));
        let mut t = Tape::new(1);
        let v = t.input(0);
        let s = t.poly(&p, &[v]);
        t.set_outputs(&[s]);
        let b = [Interval::new(2.41, 2.4115)];
        let (mut nat, mut cen) = (Vec::new(), Vec::new());
        t.eval(&b, &mut Vec::new(), &mut nat);
        t.eval_centred(&b, &mut CentredWork::default(), &mut cen);
        let exact = 300.0 * (2.41f64 - 1.9).powi(4);
        assert!(cen[0].lo <= exact && exact <= cen[0].hi, "{cen:?}");
        assert!(cen[0].width() < 0.5, "centred {cen:?} natural {nat:?}");
    }

    /// `2 + x0^2` and `g = x0 x1 / (2 + x0^2)`, for the property tests.
    fn quotient(tp: &mut Tape, x: &[Slot]) -> (Slot, Slot) {
        let two = tp.constant(&q(2, 1));
        let x0sq = tp.mul(x[0], x[0]);
        let den = tp.add(two, x0sq);
        let num = tp.mul(x[0], x[1]);
        (den, tp.div(num, den))
    }

    #[test]
    fn a_slope_about_the_centre_halves_the_derivative_form_of_a_square() {
        // x^2 (as a power and as a product) over [-1, 1] about 0: the slope
        // X + 0 against the derivative 2 X, so [-1, 1] against [-2, 2].
        let mut t = Tape::new(1);
        let v = t.input(0);
        let (p, m) = (t.pow(v, 2), t.mul(v, v));
        t.set_outputs(&[p, m]);
        let b = [Interval::new(-1.0, 1.0)];
        let mut w = CentredWork::default();
        t.eval_centred(&b, &mut w, &mut Vec::new());
        for o in 0..2 {
            let grad = t.mean_value(&w, o).grad[0];
            assert!(grad.lo <= -2.0 && 2.0 <= grad.hi && grad.width() < 4.0 + 1e-9);
            w.centre = vec![Interval::point(0.0)];
            let fc = t.eval_output(&w.centre, &mut w.cregs, o);
            let s = t.slope_bound(&b, &mut w, o, fc);
            assert!(
                s.lo <= 0.0 && 1.0 <= s.hi && s.width() <= 2.0 + 1e-9,
                "{o}: {s:?}"
            );
            // The corner form takes the narrower of the two.
            let hi = t.corner(&t, &b, &mut w, o, true, Some(f64::NEG_INFINITY));
            assert!((1.0..1.0 + 1e-9).contains(&hi), "{o}: {hi}");
        }
    }

    proptest::proptest! {
        #[test]
        fn slopes_about_any_point_of_the_box_hold_the_function_over_it(
            lo in proptest::collection::vec(-2f64..2.0, 3),
            w in proptest::collection::vec(0f64..1.0, 3),
            c in proptest::collection::vec(0f64..1.0, 3),
            t in proptest::collection::vec(proptest::collection::vec(0f64..1.0, 3), 8),
        ) {
            // Every kind of instruction a slope has a rule for but the angle.
            let mut tp = Tape::new(3);
            let x: Vec<Slot> = (0..3).map(|i| tp.input(i)).collect();
            let (den, g) = quotient(&mut tp, &x);
            let cube = tp.pow(x[2], 3);
            let r = tp.add(den, cube);
            let r2 = tp.mul(r, r);
            let k = tp.sqrt(r2);
            let s2 = tp.push(Op::Func(Fun::Sin, x[2].0));
            let c1 = tp.push(Op::Func(Fun::Cos, x[1].0));
            let e1 = tp.push(Op::Func(Fun::Exp, x[1].0));
            let l = tp.push(Op::Func(Fun::Log, den.0));
            let sg = tp.mul(s2, g);
            let h0 = tp.sub(sg, e1);
            let h1 = tp.mul(h0, c1);
            let h2 = tp.add(h1, l);
            let h = tp.push(Op::Neg(h2.0));
            tp.set_outputs(&[g, k, h]);
            let f = |p: &[f64]| {
                let d = 2.0 + p[0] * p[0];
                let g = p[0] * p[1] / d;
                let h = (p[2].sin() * g - p[1].exp()) * p[1].cos() + d.ln();
                [g, (d + p[2].powi(3)).abs(), -h]
            };
            let b: Vec<Interval> = lo.iter().zip(&w).map(|(l, w)| Interval::new(*l, l + w)).collect();
            let mut cw = CentredWork::default();
            tp.eval_centred(&b, &mut cw, &mut Vec::new());
            cw.centre = b.iter().zip(&c).map(|(i, c)| Interval::point(i.lo + c * i.width())).collect();
            let centre = cw.centre.clone();
            for o in 0..3 {
                // `slopes_at_mid` below moves the centre to the midpoint.
                cw.centre = centre.clone();
                let fc = tp.eval_output(&centre, &mut cw.cregs, o);
                let s = tp.slope_bound(&b, &mut cw, o, fc);
                // And about the midpoint, as the multiplier's form takes them.
                proptest::prop_assert!(tp.slopes_at_mid(&mut cw, o));
                let mid: Vec<Interval> = b.iter().map(|i| Interval::point(i.mid())).collect();
                let fm = tp.eval_output(&mid, &mut Vec::new(), o);
                let about_mid = tp
                    .slopes_of(&cw, o)
                    .iter()
                    .zip(&b)
                    .zip(&mid)
                    .fold(fm, |acc, ((sj, bj), mj)| acc.add(sj.mul(bj.sub(*mj))));
                for tj in &t {
                    let at: Vec<f64> = b.iter().zip(tj).map(|(i, t)| i.lo + t * i.width()).collect();
                    let v = f(&at)[o];
                    let slack = 1e-12 * (1.0 + v.abs());
                    for (ei, e) in [s, about_mid].iter().enumerate() {
                        proptest::prop_assert!(e.lo - slack <= v && v <= e.hi + slack, "{o} {ei}: {v} {e:?}");
                    }
                }
            }
        }

        #[test]
        fn partials_hold_the_derivatives_and_are_zero_off_the_inputs_used(
            lo in proptest::collection::vec(-2f64..2.0, 3),
            w in proptest::collection::vec(0f64..1.0, 3),
            t in proptest::collection::vec(0.01f64..0.99, 3),
        ) {
            // g uses x0 and x1, k only x2, h all three (through g).
            let mut tp = Tape::new(3);
            let x: Vec<Slot> = (0..3).map(|i| tp.input(i)).collect();
            let one = tp.constant(&q(1, 1));
            let (_, g) = quotient(&mut tp, &x);
            let x2sq = tp.pow(x[2], 2);
            let r = tp.add(one, x2sq);
            let k = tp.sqrt(r);
            let s2 = tp.push(Op::Func(Fun::Sin, x[2].0));
            let e1 = tp.push(Op::Func(Fun::Exp, x[1].0));
            let sg = tp.mul(s2, g);
            let h = tp.sub(sg, e1);
            tp.set_outputs(&[g, k, h]);
            let b: Vec<Interval> = lo.iter().zip(&w).map(|(l, w)| Interval::new(*l, l + w)).collect();
            let mut cw = CentredWork::default();
            let mut out = Vec::new();
            tp.eval_centred(&b, &mut cw, &mut out);
            let zero = Interval::point(0.0);
            proptest::prop_assert_eq!(tp.mean_value(&cw, 0).grad[2], zero);
            proptest::prop_assert_eq!(tp.mean_value(&cw, 1).grad[0], zero);
            proptest::prop_assert_eq!(tp.mean_value(&cw, 1).grad[1], zero);
            let f = |p: &[f64]| {
                let g = p[0] * p[1] / (2.0 + p[0] * p[0]);
                [g, (1.0 + p[2] * p[2]).sqrt(), p[2].sin() * g - p[1].exp()]
            };
            let at: Vec<f64> = b.iter().zip(&t).map(|(i, t)| i.lo + t * i.width()).collect();
            for (o, v) in f(&at).iter().enumerate() {
                proptest::prop_assert!(out[o].lo <= *v && *v <= out[o].hi, "{o}: {v} {:?}", out[o]);
            }
            // Central differences, inside the box, against each partial.
            let step = 1e-6;
            for j in 0..3 {
                let (mut up, mut down) = (at.clone(), at.clone());
                up[j] += step;
                down[j] -= step;
                let (fu, fd) = (f(&up), f(&down));
                for o in 0..3 {
                    let d = (fu[o] - fd[o]) / (2.0 * step);
                    let gi = tp.mean_value(&cw, o).grad[j];
                    proptest::prop_assert!(
                        gi.lo - 1e-6 <= d && d <= gi.hi + 1e-6,
                        "d{o}/dx{j}: {d} {gi:?}"
                    );
                }
            }
        }
    }
}
