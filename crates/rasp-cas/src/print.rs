//! Printing in the rasp language's expression syntax, parenthesised by
//! precedence only where needed.

use std::collections::HashMap;
use std::rc::Rc;

use num_traits::{One, Signed, Zero};
use rasp_poly::{Q, q_to_string};

use crate::cas::Cas;
use crate::node::{Id, Node};

/// Binding strength of printed text (higher binds tighter).
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Prec {
    Sum = 1,
    Mul = 2,
    Neg = 3,
    Pow = 4,
    Atom = 5,
}

/// Memoised text of nodes.
struct Printer<'a> {
    cas: &'a Cas,
    memo: HashMap<Id, (Rc<str>, Prec)>,
}

impl Cas {
    /// The expression as text in the rasp syntax (`3*x^2*y/7 - sin(q1 + q2)`).
    /// This writes the tree out: check [`Cas::tree_size`] first on big DAGs.
    pub fn to_text(&self, root: Id) -> String {
        let mut p = Printer {
            cas: self,
            memo: HashMap::new(),
        };
        for id in self.reachable(&[root]) {
            let t = p.text(id);
            p.memo.insert(id, t);
        }
        p.memo
            .get(&root)
            .map(|t| t.0.to_string())
            .unwrap_or_default()
    }
}

fn q_prec(q: &Q) -> Prec {
    if q.is_negative() {
        Prec::Neg
    } else if q.is_integer() {
        Prec::Atom
    } else {
        Prec::Mul
    }
}

impl Printer<'_> {
    fn get(&self, id: Id) -> (Rc<str>, Prec) {
        self.memo
            .get(&id)
            .cloned()
            .unwrap_or_else(|| (Rc::from("?"), Prec::Atom))
    }

    fn text(&self, id: Id) -> (Rc<str>, Prec) {
        match self.cas.node(id) {
            Node::Const(q) => (Rc::from(q_to_string(q)), q_prec(q)),
            Node::Sym(_) => (
                Rc::from(self.cas.symbol_name(id).unwrap_or("?")),
                Prec::Atom,
            ),
            Node::Pi => (Rc::from("pi"), Prec::Atom),
            Node::Undefined => (Rc::from("undefined"), Prec::Atom),
            Node::Func(f, a) => (
                Rc::from(format!("{}({})", f.name(), self.get(*a).0)),
                Prec::Atom,
            ),
            Node::Prod { coeff, factors } => {
                let (s, p) = self.product(coeff, factors);
                (Rc::from(s), p)
            }
            Node::Sum { constant, terms } => {
                let mut out = String::new();
                for (k, (c, t)) in terms.iter().enumerate() {
                    let factors: Vec<(Id, i64)> = match self.cas.node(*t) {
                        Node::Prod { factors, .. } => factors.to_vec(),
                        _ => vec![(*t, 1)],
                    };
                    let (body, _) = self.product(&c.abs(), &factors);
                    match (k, c.is_negative()) {
                        (0, true) => out.push('-'),
                        (0, false) => {}
                        (_, true) => out.push_str(" - "),
                        (_, false) => out.push_str(" + "),
                    }
                    out.push_str(&body);
                }
                if !constant.is_zero() {
                    out.push_str(if constant.is_negative() { " - " } else { " + " });
                    out.push_str(&q_to_string(&constant.abs()));
                }
                (Rc::from(out), Prec::Sum)
            }
        }
    }

    /// `coeff * prod base^e` with denominators after a `/`.
    fn product(&self, coeff: &Q, factors: &[(Id, i64)]) -> (String, Prec) {
        let neg = coeff.is_negative();
        let c = coeff.abs();
        let mut num: Vec<(String, Prec)> = Vec::new();
        let mut den: Vec<(String, Prec)> = Vec::new();
        let has_num = factors.iter().any(|f| f.1 > 0);
        if !c.numer().is_one() || !has_num {
            num.push((c.numer().to_string(), Prec::Atom));
        }
        if !c.denom().is_one() {
            den.push((c.denom().to_string(), Prec::Atom));
        }
        for &(b, e) in factors {
            let (bt, bp) = self.get(b);
            let k = e.unsigned_abs();
            let item = if k == 1 {
                (paren(&bt, bp, Prec::Neg), bp.max(Prec::Mul))
            } else {
                (format!("{}^{}", paren(&bt, bp, Prec::Atom), k), Prec::Pow)
            };
            if e > 0 {
                num.push(item)
            } else {
                den.push(item)
            }
        }
        let mut prec = if num.len() == 1 && den.is_empty() {
            num[0].1
        } else {
            Prec::Mul
        };
        let mut s = num
            .iter()
            .map(|x| x.0.as_str())
            .collect::<Vec<_>>()
            .join("*");
        if !den.is_empty() {
            s.push('/');
            if den.len() == 1 && den[0].1 >= Prec::Pow {
                s.push_str(&den[0].0);
            } else {
                s.push('(');
                s.push_str(
                    &den.iter()
                        .map(|x| x.0.as_str())
                        .collect::<Vec<_>>()
                        .join("*"),
                );
                s.push(')');
            }
        }
        if neg {
            s.insert(0, '-');
            prec = Prec::Neg;
        }
        (s, prec)
    }
}

/// Wraps `t` in parentheses when it binds less tightly than `need`.
fn paren(t: &str, have: Prec, need: Prec) -> String {
    if have < need {
        format!("({t})")
    } else {
        t.to_string()
    }
}
