//! The exact-in-probability zero test.
//!
//! An expression is read as a rational function of formal variables: one per
//! symbol; for `sin`/`cos`, one circle parameter `t` per angle unit (angles
//! that are integer-linear in monomials of the symbols are expanded by angle
//! addition, `cos = (1-t^2)/(1+t^2)`, `sin = 2t/(1+t^2)`, so `sin^2 + cos^2 = 1`
//! holds exactly); for `exp`, one variable per exponent unit
//! (`exp(a+b) = exp(a) exp(b)`); for `pi`, `log` and `sqrt`, a fresh variable
//! each, except that `sqrt(a)` takes a true square root of the value of `a`
//! (points where there is none are resampled). The function is evaluated at uniformly random points modulo the prime
//! `p = 2^61 - 1` (and, when the constants are large, also over Q at random
//! integers in `[-2^31, 2^31)`).
//!
//! A nonzero value proves the formal function nonzero; when only symbols,
//! rational operations, `sin`, `cos`, `exp` of polynomial arguments and `pi`
//! occur, the formal variables are algebraically independent functions, so
//! this proves the expression nonzero (`certain`). With `log`, `sqrt` or
//! non-polynomial arguments, relations such as `sqrt(a) sqrt(b) = sqrt(ab)`
//! are unknown to the test and a nonzero verdict may be a false alarm.
//!
//! A zero value at `r` independent points bounds the probability that a
//! nonzero expression was declared zero by `(d / (S - D))^r` (Schwartz-Zippel),
//! `d` a bound on the degree of the numerator, `D` on the degrees of all
//! denominators met on the way (points making one vanish are resampled) and
//! `S` the size of the sample set (`p`). This assumes no numerator
//! coefficient is a multiple of `p`, which is why large constants also get
//! exact trials over Q.

use std::collections::{BTreeMap, HashMap};

use num_integer::Integer;
use num_traits::ToPrimitive;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_poly::Q;

use crate::atoms::AtomKey;
use crate::cas::Cas;
use crate::field::{Field, Fp, Fp2};
use crate::node::{Fun, Id, Node};

/// Settings of the zero test.
#[derive(Clone, Debug)]
pub struct ZeroConfig {
    /// Independent random points per expression.
    pub trials: u32,
    /// Seed of the random points (fixed, so verdicts are reproducible).
    pub seed: u64,
}

impl Default for ZeroConfig {
    fn default() -> Self {
        ZeroConfig {
            trials: 3,
            seed: 0x5eed_cafe_f00d,
        }
    }
}

/// The outcome of a zero test.
#[derive(Clone, Debug, PartialEq)]
pub enum ZeroVerdict {
    /// Identically zero, except with probability at most `error_bound`.
    Zero {
        /// Upper bound on the probability that the expression is in fact nonzero.
        error_bound: f64,
    },
    /// Not identically zero.
    NonZero {
        /// Whether the verdict is a proof (see the module documentation).
        certain: bool,
        /// A floating-point point (symbol name, value) where the value is nonzero,
        /// for display; empty if none was found in floating point.
        witness: Vec<(String, f64)>,
        /// The floating-point value at the witness.
        value: f64,
    },
    /// Every sample point was singular or an exponent was out of range.
    Undetermined {
        /// Why.
        reason: String,
    },
}

impl ZeroVerdict {
    /// Whether the verdict is `Zero`.
    pub fn is_zero(&self) -> bool {
        matches!(self, ZeroVerdict::Zero { .. })
    }
    /// Whether the verdict is `NonZero`.
    pub fn is_nonzero(&self) -> bool {
        matches!(self, ZeroVerdict::NonZero { .. })
    }
}

/// How one transcendental node is evaluated.
#[derive(Clone, Debug)]
enum Form {
    /// `sin`/`cos`: quarter turns and `(unit, multiple)` parts.
    Trig {
        quarter: u8,
        parts: Vec<(usize, i64)>,
    },
    /// `exp`: `(unit, multiple)` parts.
    Exp { parts: Vec<(usize, i64)> },
    /// A square root of the argument's value (points without one are resampled).
    Sqrt,
    /// A fresh variable.
    Fresh,
}

/// Everything about a set of roots the random trials need.
struct Plan {
    order: Vec<Id>,
    forms: HashMap<Id, Form>,
    symbols: Vec<Id>,
    trig_units: usize,
    exp_units: usize,
    deg: HashMap<Id, (u64, u64)>,
    den_total: u64,
    certain: bool,
    big_constants: bool,
    sqrt_count: usize,
}

/// One random point of the formal variables.
struct Point<F> {
    sym: HashMap<Id, F>,
    trig: Vec<(F, F)>,
    exp: Vec<F>,
    fresh: HashMap<Id, F>,
}

impl Cas {
    /// Zero test of one expression with the default settings.
    pub fn zero_test(&self, root: Id) -> ZeroVerdict {
        self.zero_test_many(&[root], &ZeroConfig::default())
            .remove(0)
    }

    /// Whether `root` is identically zero (the `Zero` verdict).
    pub fn is_identically_zero(&self, root: Id) -> bool {
        self.zero_test(root).is_zero()
    }

    /// Zero test of `a - b`.
    pub fn equal(&mut self, a: Id, b: Id) -> ZeroVerdict {
        let d = self.sub(a, b);
        self.zero_test(d)
    }

    /// Zero tests of many roots, sharing every evaluation.
    pub fn zero_test_many(&self, roots: &[Id], cfg: &ZeroConfig) -> Vec<ZeroVerdict> {
        let plan = self.plan(roots);
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let trials = cfg.trials.max(1);
        let mut out: Vec<Option<ZeroVerdict>> = vec![None; roots.len()];
        let mut bound = vec![1.0f64; roots.len()];
        let mut zeros = vec![0u32; roots.len()];
        let mut failures = vec![0u32; roots.len()];
        self.run_trials::<Fp>(
            &plan,
            roots,
            trials,
            &mut rng,
            &mut out,
            &mut bound,
            &mut zeros,
            &mut failures,
        );
        if plan.big_constants {
            let mut z2 = vec![0u32; roots.len()];
            self.run_trials::<Q>(
                &plan,
                roots,
                2,
                &mut rng,
                &mut out,
                &mut bound,
                &mut z2,
                &mut failures,
            );
            for (z, k) in zeros.iter_mut().zip(z2) {
                *z += k;
            }
        }
        // A square root of a constant that is not a square modulo p makes
        // every point of F_p singular; the extension field has the root.
        if plan.sqrt_count > 0 && (0..roots.len()).any(|k| out[k].is_none() && zeros[k] == 0) {
            let mut z2 = vec![0u32; roots.len()];
            let mut f2 = vec![0u32; roots.len()];
            self.run_trials::<Fp2>(
                &plan, roots, trials, &mut rng, &mut out, &mut bound, &mut z2, &mut f2,
            );
            for k in 0..roots.len() {
                zeros[k] += z2[k];
                failures[k] += f2[k];
            }
        }
        let mut verdicts = Vec::with_capacity(roots.len());
        for (k, v) in out.into_iter().enumerate() {
            verdicts.push(match v {
                Some(v) => v,
                None if zeros[k] > 0 => ZeroVerdict::Zero {
                    error_bound: bound[k],
                },
                None => ZeroVerdict::Undetermined {
                    reason: format!(
                        "every one of {} sample points was a singular point of the expression",
                        failures[k]
                    ),
                },
            });
        }
        verdicts
    }

    #[allow(clippy::too_many_arguments)]
    fn run_trials<F: Field>(
        &self,
        plan: &Plan,
        roots: &[Id],
        trials: u32,
        rng: &mut ChaCha8Rng,
        out: &mut [Option<ZeroVerdict>],
        bound: &mut [f64],
        zeros: &mut [u32],
        failures: &mut [u32],
    ) {
        let set = F::sample_set_size();
        // Each square root exists at about half the points.
        let max_attempts = trials * 8 * (1u32 << plan.sqrt_count.min(8));
        let mut attempts = 0;
        while attempts < max_attempts {
            let open: Vec<usize> = (0..roots.len())
                .filter(|&k| out[k].is_none() && zeros[k] < trials && failures[k] < max_attempts)
                .collect();
            if open.is_empty() {
                break;
            }
            attempts += 1;
            let Some(point) = random_point::<F>(plan, rng) else {
                continue;
            };
            let sub: Vec<Id> = open.iter().map(|&k| roots[k]).collect();
            let vals = self.eval_formal(plan, &point, &sub);
            for (&k, v) in open.iter().zip(vals) {
                match v {
                    None => failures[k] += 1,
                    Some(v) if v.is_zero() => {
                        zeros[k] += 1;
                        let dn = plan.deg.get(&roots[k]).map(|d| d.0).unwrap_or(0) as f64;
                        let denom = set - plan.den_total as f64;
                        let per = if denom > 0.0 {
                            (dn / denom).min(1.0)
                        } else {
                            1.0
                        };
                        bound[k] *= per;
                    }
                    Some(_) => {
                        let (witness, value) = self.float_witness(roots[k], rng);
                        out[k] = Some(ZeroVerdict::NonZero {
                            certain: plan.certain,
                            witness,
                            value,
                        });
                    }
                }
            }
        }
    }

    /// A floating-point point where the expression is visibly nonzero.
    fn float_witness(&self, root: Id, rng: &mut ChaCha8Rng) -> (Vec<(String, f64)>, f64) {
        let syms: Vec<Id> = self
            .reachable(&[root])
            .into_iter()
            .filter(|&i| self.is_symbol(i))
            .collect();
        let mut best: Option<(Vec<(Id, f64)>, f64)> = None;
        for _ in 0..16 {
            let pt: Vec<(Id, f64)> = syms
                .iter()
                .map(|&s| (s, rng.gen_range(-1.5..1.5)))
                .collect();
            let v = self.eval_f64(&[root], &pt)[0];
            if v.is_finite() && best.as_ref().is_none_or(|b| v.abs() > b.1.abs()) {
                best = Some((pt, v));
            }
        }
        match best {
            Some((pt, v)) if v != 0.0 => (
                pt.into_iter()
                    .map(|(s, x)| (self.symbol_name(s).unwrap_or("?").to_string(), x))
                    .collect(),
                v,
            ),
            _ => (Vec::new(), 0.0),
        }
    }

    fn plan(&self, roots: &[Id]) -> Plan {
        let order = self.reachable(roots);
        let mut certain = true;
        let mut big_constants = false;
        let mut symbols = Vec::new();
        let mut raw: Vec<(Id, bool, crate::atoms::LinearForm)> = Vec::new();
        let mut fresh = Vec::new();
        let mut sqrts = Vec::new();
        for &id in &order {
            match self.node(id) {
                Node::Sym(_) => symbols.push(id),
                Node::Pi => fresh.push(id),
                Node::Func(Fun::Sin | Fun::Cos, a) => {
                    raw.push((id, true, self.linear_form(*a, true)))
                }
                Node::Func(Fun::Exp, a) => raw.push((id, false, self.linear_form(*a, false))),
                Node::Func(Fun::Log, _) => {
                    certain = false;
                    fresh.push(id);
                }
                Node::Func(Fun::Sqrt, _) => {
                    certain = false;
                    sqrts.push(id);
                }
                Node::Const(q) => big_constants |= q.numer().bits() > 40 || q.denom().bits() > 40,
                Node::Sum { constant, terms } => {
                    big_constants |= constant.numer().bits() > 40 || constant.denom().bits() > 40;
                    big_constants |= terms
                        .iter()
                        .any(|(c, _)| c.numer().bits() > 40 || c.denom().bits() > 40);
                }
                Node::Prod { coeff, .. } => {
                    big_constants |= coeff.numer().bits() > 40 || coeff.denom().bits() > 40;
                }
                Node::Undefined => {}
            }
        }
        // Angle and exponent units: atom / lcm of its coefficients' denominators.
        let mut lcm: BTreeMap<(bool, AtomKey), num_bigint::BigInt> = BTreeMap::new();
        for (_, trig, lf) in &raw {
            certain &= lf.exact;
            for (a, c) in &lf.terms {
                let e = lcm.entry((*trig, a.clone())).or_insert_with(|| 1.into());
                *e = e.lcm(c.denom());
            }
        }
        let mut unit_index: BTreeMap<(bool, AtomKey), usize> = BTreeMap::new();
        let (mut nt, mut ne) = (0, 0);
        for key in lcm.keys() {
            let n = if key.0 { &mut nt } else { &mut ne };
            unit_index.insert(key.clone(), *n);
            *n += 1;
        }
        let mut forms = HashMap::new();
        for id in fresh {
            forms.insert(id, Form::Fresh);
        }
        let sqrt_count = sqrts.len();
        for id in sqrts {
            forms.insert(id, Form::Sqrt);
        }
        for (id, trig, lf) in raw {
            let mut parts = Vec::new();
            let mut ok = true;
            for (a, c) in &lf.terms {
                let key = (trig, a.clone());
                let m = c * Q::from_integer(lcm[&key].clone());
                match m.to_integer().to_i64() {
                    Some(k) if k.abs() <= crate::cas::MAX_EXPONENT => {
                        parts.push((unit_index[&key], k))
                    }
                    _ => ok = false,
                }
            }
            let form = match (ok, trig) {
                (false, _) => {
                    certain = false;
                    Form::Fresh
                }
                (true, true) => Form::Trig {
                    quarter: lf.quarter,
                    parts,
                },
                (true, false) => Form::Exp { parts },
            };
            forms.insert(id, form);
        }
        let mut plan = Plan {
            order,
            forms,
            symbols,
            trig_units: nt,
            exp_units: ne,
            deg: HashMap::new(),
            den_total: 0,
            certain,
            big_constants,
            sqrt_count,
        };
        self.degree_bounds(&mut plan);
        plan
    }

    /// Bounds on numerator and denominator degrees of every node.
    fn degree_bounds(&self, plan: &mut Plan) {
        let mut total: u64 = 0;
        for &id in &plan.order {
            let d = match self.node(id) {
                Node::Const(_) | Node::Undefined => (0, 0),
                Node::Sym(_) | Node::Pi => (1, 0),
                Node::Sum { terms, .. } => {
                    let dd = terms
                        .iter()
                        .fold(0u64, |s, (_, t)| s.saturating_add(plan.deg[t].1));
                    let dn = terms.iter().fold(dd, |m, (_, t)| {
                        let (n, d) = plan.deg[t];
                        m.max(n.saturating_add(dd - d))
                    });
                    (dn, dd)
                }
                Node::Prod { factors, .. } => {
                    factors.iter().fold((0u64, 0u64), |(n, d), (b, e)| {
                        let (bn, bd) = plan.deg[b];
                        let k = e.unsigned_abs();
                        let (pn, pd) = if *e > 0 { (bn, bd) } else { (bd, bn) };
                        (
                            n.saturating_add(pn.saturating_mul(k)),
                            d.saturating_add(pd.saturating_mul(k)),
                        )
                    })
                }
                Node::Func(..) => match plan.forms.get(&id) {
                    Some(Form::Trig { parts, .. }) => {
                        let k = parts
                            .iter()
                            .fold(0u64, |s, p| s.saturating_add(2 * p.1.unsigned_abs()));
                        (k, k)
                    }
                    Some(Form::Exp { parts }) => parts.iter().fold((0, 0), |(n, d), p| {
                        if p.1 > 0 {
                            (n + p.1 as u64, d)
                        } else {
                            (n, d + p.1.unsigned_abs())
                        }
                    }),
                    Some(Form::Sqrt) => match self.node(id) {
                        Node::Func(_, a) => plan.deg.get(a).copied().unwrap_or((1, 0)),
                        _ => (1, 0),
                    },
                    _ => (1, 0),
                },
            };
            total = total.saturating_add(d.1);
            plan.deg.insert(id, d);
        }
        plan.den_total = total;
    }

    /// Evaluates the roots as formal rational functions at `pt`; `None` where
    /// a division by zero (a singular point) was met.
    fn eval_formal<F: Field>(&self, plan: &Plan, pt: &Point<F>, roots: &[Id]) -> Vec<Option<F>> {
        let needed = self.reachable(roots);
        let mut val: HashMap<Id, Option<F>> = HashMap::with_capacity(needed.len());
        for id in needed {
            let get = |c: &Id| val.get(c).cloned().flatten();
            let v: Option<F> = match self.node(id) {
                Node::Const(q) => F::from_q(q),
                Node::Undefined => None,
                Node::Sym(_) => pt.sym.get(&id).cloned(),
                Node::Pi => pt.fresh.get(&id).cloned(),
                Node::Sum { constant, terms } => (|| {
                    let mut s = F::from_q(constant)?;
                    for (c, t) in terms.iter() {
                        s = s.add(&F::from_q(c)?.mul(&get(t)?));
                    }
                    Some(s)
                })(),
                Node::Prod { coeff, factors } => (|| {
                    let mut p = F::from_q(coeff)?;
                    for (b, e) in factors.iter() {
                        p = p.mul(&get(b)?.pow(*e)?);
                    }
                    Some(p)
                })(),
                Node::Func(f, _) => match plan.forms.get(&id) {
                    Some(Form::Trig { quarter, parts }) => {
                        let mut z = (F::one(), F::zero());
                        for &(u, k) in parts {
                            let w = cpow(&pt.trig[u], k);
                            z = cmul(&z, &w);
                        }
                        for _ in 0..*quarter {
                            z = (z.1.neg(), z.0);
                        }
                        Some(if *f == Fun::Sin { z.1 } else { z.0 })
                    }
                    Some(Form::Sqrt) => match self.node(id) {
                        Node::Func(_, a) => get(a).and_then(|v| v.sqrt()),
                        _ => None,
                    },
                    Some(Form::Exp { parts }) => (|| {
                        let mut p = F::one();
                        for &(u, k) in parts {
                            p = p.mul(&pt.exp[u].pow(k)?);
                        }
                        Some(p)
                    })(),
                    _ => pt.fresh.get(&id).cloned(),
                },
            };
            val.insert(id, v);
        }
        roots
            .iter()
            .map(|r| val.get(r).cloned().flatten())
            .collect()
    }
}

fn random_point<F: Field>(plan: &Plan, rng: &mut ChaCha8Rng) -> Option<Point<F>> {
    let sym = plan.symbols.iter().map(|&s| (s, F::random(rng))).collect();
    let mut trig = Vec::with_capacity(plan.trig_units);
    for _ in 0..plan.trig_units {
        let t = F::random(rng);
        let t2 = t.mul(&t);
        let inv = F::one().add(&t2).inv()?;
        let c = F::one().sub(&t2).mul(&inv);
        let s = t.add(&t).mul(&inv);
        trig.push((c, s));
    }
    let mut exp = Vec::with_capacity(plan.exp_units);
    for _ in 0..plan.exp_units {
        let e = F::random(rng);
        if e.is_zero() {
            return None;
        }
        exp.push(e);
    }
    let fresh = plan
        .forms
        .iter()
        .filter(|(_, f)| matches!(f, Form::Fresh))
        .map(|(&id, _)| (id, F::random(rng)))
        .collect();
    Some(Point {
        sym,
        trig,
        exp,
        fresh,
    })
}

fn cmul<F: Field>(a: &(F, F), b: &(F, F)) -> (F, F) {
    (
        a.0.mul(&b.0).sub(&a.1.mul(&b.1)),
        a.0.mul(&b.1).add(&a.1.mul(&b.0)),
    )
}

/// `(c + i s)^k` on the unit circle (a negative power is the conjugate's).
fn cpow<F: Field>(z: &(F, F), k: i64) -> (F, F) {
    let mut base = if k < 0 {
        (z.0.clone(), z.1.neg())
    } else {
        z.clone()
    };
    let mut n = k.unsigned_abs();
    let mut acc = (F::one(), F::zero());
    while n > 0 {
        if n & 1 == 1 {
            acc = cmul(&acc, &base);
        }
        base = cmul(&base, &base);
        n >>= 1;
    }
    acc
}
