//! A normal form for display: numerator polynomial over factored
//! denominators, with `sin`/`cos` of integer-linear angles expanded and
//! `sin^2 = 1 - cos^2` applied. Used to print `det A` readably; the zero test
//! never depends on it. Expansion is bounded by a term budget, so on large
//! DAGs `simplify` gives up (`None`) instead of blowing up.

use std::collections::{BTreeMap, HashMap};

use num_integer::Integer;
use num_traits::{One, Zero};
use rasp_poly::{Poly, Q, graded_cmp};

use crate::atoms::AtomKey;
use crate::cas::Cas;
use crate::node::{Fun, Id, Node};

/// Terms allowed in any intermediate polynomial of `simplify`.
pub const SIMPLIFY_BUDGET: usize = 2000;

/// The result of [`Cas::simplify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Simplified {
    /// The simplified expression, `numerator / denominator`.
    pub id: Id,
    /// The expanded numerator (after cancelling denominator factors it is
    /// divisible by).
    pub numerator: Id,
    /// The denominator, a product of powers of polynomial factors (`1` if none).
    pub denominator: Id,
    /// The numerator divided by its leading coefficient (the equation of
    /// where the expression vanishes, `monic_numerator = 0`).
    pub monic_numerator: Id,
    /// Whether the numerator visibly never vanishes: a nonzero constant term
    /// and only even powers with coefficients of one sign.
    pub numerator_never_zero: bool,
}

/// What a polynomial variable stands for.
#[derive(Clone, Debug)]
enum Var {
    /// A symbol (or an opaque node such as `exp(x)`, `pi`).
    Node(Id),
    /// `cos(unit)` / `sin(unit)` of an angle unit `monomial / den`.
    Cos(AtomKey, Q),
    Sin(AtomKey, Q),
}

/// Numerator over a product of registered factors.
#[derive(Clone, Debug)]
struct Frac {
    num: Poly,
    den: BTreeMap<usize, u32>,
}

struct Simp<'a> {
    cas: &'a Cas,
    n: usize,
    /// (cos var, sin var) pairs for the reduction `s^2 = 1 - c^2`.
    pairs: Vec<(usize, usize)>,
    node_var: HashMap<Id, usize>,
    unit_var: HashMap<AtomKey, (usize, Q)>,
    factors: Vec<Poly>,
    /// Term products spent so far (bounded by [`SIMPLIFY_WORK`]).
    work: std::cell::Cell<u64>,
}

/// Term-by-term multiplications allowed in one `simplify`.
pub const SIMPLIFY_WORK: u64 = 400_000;

impl Cas {
    /// A readable normal form of `root` (see the module documentation), or
    /// `None` when the expansion exceeds [`SIMPLIFY_BUDGET`] terms.
    pub fn simplify(&mut self, root: Id) -> Option<Simplified> {
        let (vars, frac, factors) = {
            let mut s = Simp::prepare(self, root);
            let frac = s.run(root)?;
            (s.vars(), frac, s.factors)
        };
        let ids: Vec<Id> = vars.iter().map(|v| self.var_id(v)).collect();
        let numerator = self.from_poly(&frac.num, &ids);
        let lc = frac
            .num
            .terms()
            .next_back()
            .map(|t| t.1.clone())
            .unwrap_or_else(Q::one);
        let monic_numerator = self.from_poly(&frac.num.scale(&lc.recip()), &ids);
        let constant = frac.num.constant_term();
        let numerator_never_zero = !constant.is_zero()
            && frac.num.terms().all(|(e, c)| {
                e.iter().all(|k| k % 2 == 0) && (c > &Q::zero()) == (constant > Q::zero())
            });
        let mut den = Vec::new();
        for (&k, &e) in &frac.den {
            let f = self.from_poly(&factors[k], &ids);
            den.push((f, e as i64));
        }
        let denominator = self.product_raw(Q::one(), den);
        let id = self.div(numerator, denominator);
        Some(Simplified {
            id,
            numerator,
            denominator,
            monic_numerator,
            numerator_never_zero,
        })
    }

    fn var_id(&mut self, v: &Var) -> Id {
        match v {
            Var::Node(id) => *id,
            Var::Cos(key, l) | Var::Sin(key, l) => {
                let angle = match key {
                    AtomKey::Mono(m) => {
                        let f: Vec<(Id, i64)> = m.iter().map(|&(s, e)| (s, e as i64)).collect();
                        self.product_raw(l.recip(), f)
                    }
                    AtomKey::Node(a) => self.scale(&l.recip(), *a),
                };
                if matches!(v, Var::Cos(..)) {
                    self.cos(angle)
                } else {
                    self.sin(angle)
                }
            }
        }
    }
}

/// Largest multiple of an angle unit that `simplify` expands: `cos(k a)` is
/// a polynomial of degree `k` in `cos(a)` whose coefficients grow like
/// `2^k`, so its value in doubles loses every digit long before `k = 64`.
const MAX_MULTIPLE: u32 = 8;

/// Whether the term `c * key` of an angle may be expanded: not a constant
/// part (`cos(64)` would become a polynomial in `cos(1)`) and not a large
/// multiple.
fn expandable(key: &AtomKey, c: &Q) -> bool {
    let constant = matches!(key, AtomKey::Mono(m) if m.is_empty());
    let bound = Q::from_integer(MAX_MULTIPLE.into());
    !constant && *c <= bound && -c <= bound
}

impl<'a> Simp<'a> {
    /// Chooses the variables: symbols, opaque nodes and angle units.
    fn prepare(cas: &'a Cas, root: Id) -> Simp<'a> {
        let mut s = Simp {
            cas,
            n: 0,
            pairs: Vec::new(),
            node_var: HashMap::new(),
            unit_var: HashMap::new(),
            factors: Vec::new(),
            work: std::cell::Cell::new(0),
        };
        let mut lcm: BTreeMap<AtomKey, num_bigint::BigInt> = BTreeMap::new();
        let mut opaque = Vec::new();
        for id in cas.reachable(&[root]) {
            match cas.node(id) {
                Node::Sym(_) | Node::Pi => opaque.push(id),
                Node::Func(Fun::Sin | Fun::Cos, a) => {
                    let lf = cas.linear_form(*a, true);
                    if lf.exact && lf.terms.iter().all(|(k, c)| expandable(k, c)) {
                        for (k, c) in lf.terms {
                            let e = lcm.entry(k).or_insert_with(|| 1.into());
                            *e = e.lcm(c.denom());
                        }
                    } else {
                        opaque.push(id);
                    }
                }
                Node::Func(..) => opaque.push(id),
                _ => {}
            }
        }
        for id in opaque {
            s.node_var.insert(id, s.n);
            s.n += 1;
        }
        for (k, l) in lcm {
            s.unit_var.insert(k, (s.n, Q::from_integer(l)));
            s.pairs.push((s.n, s.n + 1));
            s.n += 2;
        }
        s
    }

    fn vars(&self) -> Vec<Var> {
        let mut v: Vec<Option<Var>> = vec![None; self.n];
        for (&id, &k) in &self.node_var {
            v[k] = Some(Var::Node(id));
        }
        for (key, (k, l)) in &self.unit_var {
            v[*k] = Some(Var::Cos(key.clone(), l.clone()));
            v[*k + 1] = Some(Var::Sin(key.clone(), l.clone()));
        }
        v.into_iter()
            .map(|x| x.unwrap_or(Var::Node(Id(0))))
            .collect()
    }

    fn run(&mut self, root: Id) -> Option<Frac> {
        let mut memo: HashMap<Id, Frac> = HashMap::new();
        // Nodes under opaque functions need no normal form: only walk what
        // the root needs.
        let mut need = vec![root];
        let mut order = Vec::new();
        let mut seen = std::collections::HashSet::new();
        while let Some(id) = need.pop() {
            if !seen.insert(id) {
                continue;
            }
            order.push(id);
            if self.node_var.contains_key(&id) {
                continue;
            }
            match self.cas.node(id) {
                Node::Func(Fun::Sin | Fun::Cos, _) => {}
                n => need.extend(n.children()),
            }
        }
        order.sort_unstable();
        for id in order {
            let f = self.frac_of(id, &memo)?;
            memo.insert(id, f);
        }
        memo.remove(&root)
    }

    fn constant(&self, q: Q) -> Frac {
        Frac {
            num: Poly::constant(self.n, q),
            den: BTreeMap::new(),
        }
    }

    fn frac_of(&mut self, id: Id, memo: &HashMap<Id, Frac>) -> Option<Frac> {
        if let Some(&k) = self.node_var.get(&id) {
            return Some(Frac {
                num: Poly::var(self.n, k),
                den: BTreeMap::new(),
            });
        }
        match self.cas.node(id) {
            Node::Const(q) => Some(self.constant(q.clone())),
            Node::Undefined => None,
            Node::Func(f, a) => {
                let lf = self.cas.linear_form(*a, true);
                let (mut re, mut im) = (Poly::one(self.n), Poly::zero(self.n));
                for (key, c) in &lf.terms {
                    let (cv, l) = self.unit_var.get(key)?.clone();
                    let k = (c * &l).to_integer();
                    let k: i64 = k.to_string().parse().ok()?;
                    let sign = if k < 0 { -Q::one() } else { Q::one() };
                    let (c0, s0) = (
                        Poly::var(self.n, cv),
                        Poly::var(self.n, cv + 1).scale(&sign),
                    );
                    for _ in 0..k.unsigned_abs() {
                        let nre = self.reduce(&(self.mul(&re, &c0)? - self.mul(&im, &s0)?))?;
                        let nim = self.reduce(&(self.mul(&re, &s0)? + self.mul(&im, &c0)?))?;
                        re = nre;
                        im = nim;
                    }
                }
                for _ in 0..lf.quarter {
                    let t = -im;
                    im = re;
                    re = t;
                }
                let num = if *f == Fun::Sin { im } else { re };
                Some(Frac {
                    num,
                    den: BTreeMap::new(),
                })
            }
            Node::Sum { constant, terms } => {
                let parts: Vec<(Q, &Frac)> = terms
                    .iter()
                    .map(|(c, t)| memo.get(t).map(|f| (c.clone(), f)))
                    .collect::<Option<_>>()?;
                let mut den: BTreeMap<usize, u32> = BTreeMap::new();
                for (_, f) in &parts {
                    for (&k, &e) in &f.den {
                        let slot = den.entry(k).or_insert(0);
                        *slot = (*slot).max(e);
                    }
                }
                let mut num = self.times_den(Poly::constant(self.n, constant.clone()), &den)?;
                for (c, f) in parts {
                    let mut missing = den.clone();
                    for (k, e) in &f.den {
                        if let Some(m) = missing.get_mut(k) {
                            *m -= e;
                        }
                    }
                    num += self.times_den(f.num.scale(&c), &missing)?;
                    if num.len() > SIMPLIFY_BUDGET {
                        return None;
                    }
                }
                self.cancel(Frac { num, den })
            }
            Node::Prod { coeff, factors } => {
                let mut acc = self.constant(coeff.clone());
                for (b, e) in factors.iter() {
                    let f = memo.get(b)?;
                    let k = u32::try_from(e.unsigned_abs()).ok()?;
                    if *e > 0 {
                        for _ in 0..k {
                            acc.num = self.reduce(&self.mul(&acc.num, &f.num)?)?;
                        }
                        for (&i, &d) in &f.den {
                            *acc.den.entry(i).or_insert(0) += d * k;
                        }
                    } else {
                        if f.num.is_zero() {
                            return None;
                        }
                        let moved: BTreeMap<usize, u32> =
                            f.den.iter().map(|(&i, &d)| (i, d * k)).collect();
                        acc.num = self.times_den(acc.num, &moved)?;
                        let (scale, idx) = self.register(&f.num);
                        acc.num = acc.num.scale(&num_traits::Pow::pow(&scale.recip(), k));
                        if let Some(i) = idx {
                            *acc.den.entry(i).or_insert(0) += k;
                        }
                    }
                }
                self.cancel(acc)
            }
            Node::Sym(_) | Node::Pi => None,
        }
    }

    /// `a * b`, `None` once the work budget is spent.
    fn mul(&self, a: &Poly, b: &Poly) -> Option<Poly> {
        let w = self
            .work
            .get()
            .saturating_add((a.len() as u64).saturating_mul(b.len() as u64));
        self.work.set(w);
        (w <= SIMPLIFY_WORK).then(|| a * b)
    }

    /// `p * prod factors^e`, expanded and reduced.
    fn times_den(&self, mut p: Poly, den: &BTreeMap<usize, u32>) -> Option<Poly> {
        for (&k, &e) in den {
            for _ in 0..e {
                p = self.reduce(&self.mul(&p, &self.factors[k])?)?;
            }
        }
        Some(p)
    }

    /// Registers a denominator factor made monic; returns the leading
    /// coefficient taken out and the factor index (`None` for a constant).
    fn register(&mut self, p: &Poly) -> (Q, Option<usize>) {
        let lc = p
            .terms()
            .next_back()
            .map(|t| t.1.clone())
            .unwrap_or_else(Q::one);
        if p.degree() == Some(0) {
            return (lc, None);
        }
        let monic = p.scale(&lc.recip());
        if let Some(k) = self.factors.iter().position(|f| *f == monic) {
            return (lc, Some(k));
        }
        self.factors.push(monic);
        (lc, Some(self.factors.len() - 1))
    }

    /// Divides out every denominator factor the numerator is a multiple of.
    fn cancel(&self, mut f: Frac) -> Option<Frac> {
        if f.num.is_zero() {
            f.den.clear();
            return Some(f);
        }
        for (k, e) in f.den.iter_mut() {
            while *e > 0 {
                let w = self
                    .work
                    .get()
                    .saturating_add((f.num.len() * self.factors[*k].len()) as u64);
                self.work.set(w);
                if w > SIMPLIFY_WORK {
                    return None;
                }
                match divide_exact(&f.num, &self.factors[*k]) {
                    Some(q) => {
                        f.num = q;
                        *e -= 1;
                    }
                    None => break,
                }
            }
        }
        f.den.retain(|_, e| *e > 0);
        Some(f)
    }

    /// Applies `sin^2 = 1 - cos^2` to every angle unit; `None` past the budget.
    fn reduce(&self, p: &Poly) -> Option<Poly> {
        if p.len() > SIMPLIFY_BUDGET {
            return None;
        }
        let mut cur = p.clone();
        for &(c, s) in &self.pairs {
            if cur.degree_in(s) < 2 {
                continue;
            }
            let mut terms: Vec<(Vec<u32>, Q)> = Vec::new();
            for (e, k) in cur.terms() {
                let half = e[s] / 2;
                let mut base = e.to_vec();
                base[s] = e[s] % 2;
                // (1 - c^2)^half by the binomial theorem.
                let mut binom = Q::one();
                for j in 0..=half {
                    let mut ex = base.clone();
                    ex[c] += 2 * j;
                    let sign = if j % 2 == 0 { Q::one() } else { -Q::one() };
                    terms.push((ex, k * &binom * sign));
                    binom = binom * Q::from_integer((half - j).into())
                        / Q::from_integer((j + 1).into());
                }
            }
            cur = Poly::from_terms(self.n, terms);
            if cur.len() > SIMPLIFY_BUDGET {
                return None;
            }
        }
        Some(cur)
    }
}

/// `a / b` when `b` divides `a` exactly in the polynomial ring.
pub(crate) fn divide_exact(a: &Poly, b: &Poly) -> Option<Poly> {
    let n = a.nvars();
    let (be, bc) = b
        .terms()
        .next_back()
        .map(|(e, c)| (e.to_vec(), c.clone()))?;
    let mut r = a.clone();
    let mut q = Poly::zero(n);
    for _ in 0..SIMPLIFY_BUDGET {
        let Some((re, rc)) = r.terms().next_back().map(|(e, c)| (e.to_vec(), c.clone())) else {
            return Some(q);
        };
        if re.iter().zip(&be).any(|(x, y)| x < y) {
            return None;
        }
        let ex: Vec<u32> = re.iter().zip(&be).map(|(x, y)| x - y).collect();
        let m = Poly::monomial(rc / &bc, &ex);
        r -= &m * b;
        q += m;
        debug_assert!(
            r.terms()
                .next_back()
                .is_none_or(|(e, _)| graded_cmp(e, &re).is_lt())
        );
    }
    None
}
