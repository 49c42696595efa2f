//! From a program to printable statements: which values get a named
//! temporary and which are written inline into their single use, and the
//! precedence-aware text of expressions. Shared by the C and Rust printers,
//! so both languages compute the same operations in the same order.

use crate::program::{BinOp, Func, Inst, Program};

/// Most operations written in one expression before values get a temporary.
pub(crate) const INLINE_LIMIT: usize = 6;

/// An expression tree over inputs, constants and temporaries.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Expr {
    Input(u32),
    Const(f64),
    Temp(usize),
    Neg(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    Call(Func, Box<Expr>),
}

impl Expr {
    /// Operations in the tree.
    fn size(&self) -> usize {
        match self {
            Expr::Input(_) | Expr::Const(_) | Expr::Temp(_) => 0,
            Expr::Neg(a) | Expr::Call(_, a) => 1 + a.size(),
            Expr::Bin(_, a, b) => 1 + a.size() + b.size(),
        }
    }

    fn rename(self, map: &[usize]) -> Expr {
        match self {
            Expr::Temp(k) => Expr::Temp(map[k]),
            Expr::Neg(a) => Expr::Neg(Box::new(a.rename(map))),
            Expr::Call(f, a) => Expr::Call(f, Box::new(a.rename(map))),
            Expr::Bin(op, a, b) => Expr::Bin(op, Box::new(a.rename(map)), Box::new(b.rename(map))),
            leaf => leaf,
        }
    }
}

/// Statements of one function: temporaries `t0, t1, ...` in order, then
/// one expression per program output.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Plan {
    pub temps: Vec<Expr>,
    pub outputs: Vec<Expr>,
}

/// Splits `p` into temporaries and inline expressions.
pub(crate) fn plan(p: &Program) -> Plan {
    let n = p.insts().len();
    let uses = p.use_counts();
    let mut is_temp = vec![false; n];
    // The expression of every instruction, referring to temporaries by
    // instruction index until they are renumbered.
    let mut exprs: Vec<Expr> = Vec::with_capacity(n);
    for (k, inst) in p.insts().iter().enumerate() {
        let operands: Vec<usize> = inst.operands().map(|r| r.index()).collect();
        // Inline operands: operations with one use that are not temporaries.
        let inline =
            |j: usize, is_temp: &[bool]| p.insts()[j].is_operation() && !is_temp[j] && uses[j] == 1;
        let mut size = 1 + operands
            .iter()
            .filter(|&&j| inline(j, &is_temp))
            .map(|&j| exprs[j].size())
            .sum::<usize>();
        while size > INLINE_LIMIT {
            // Give the largest inline operand a temporary.
            let Some(&j) = operands
                .iter()
                .filter(|&&j| inline(j, &is_temp))
                .max_by_key(|&&j| (exprs[j].size(), j))
            else {
                break;
            };
            is_temp[j] = true;
            size -= exprs[j].size();
        }
        let operand = |j: usize| -> Expr {
            if is_temp[j] {
                Expr::Temp(j)
            } else {
                exprs[j].clone()
            }
        };
        let e = match *inst {
            Inst::Input(i) => Expr::Input(i),
            Inst::Const(c) => Expr::Const(c),
            Inst::Neg(a) => Expr::Neg(Box::new(operand(a.index()))),
            Inst::Call(f, a) => Expr::Call(f, Box::new(operand(a.index()))),
            Inst::Bin(op, a, b) => Expr::Bin(
                op,
                Box::new(operand(a.index())),
                Box::new(operand(b.index())),
            ),
        };
        if inst.is_operation() && uses[k] > 1 {
            is_temp[k] = true;
        }
        exprs.push(e);
    }
    let mut number = vec![usize::MAX; n];
    let mut temps = Vec::new();
    for k in 0..n {
        if is_temp[k] {
            number[k] = temps.len();
            temps.push(k);
        }
    }
    let temps = temps
        .into_iter()
        .map(|k| exprs[k].clone().rename(&number))
        .collect();
    let outputs = p
        .outputs()
        .iter()
        .map(|r| {
            let k = r.index();
            if is_temp[k] {
                Expr::Temp(number[k])
            } else {
                exprs[k].clone().rename(&number)
            }
        })
        .collect();
    Plan { temps, outputs }
}

/// Binding strength of printed text (higher binds tighter).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Prec {
    Sum = 1,
    Product = 2,
    Unary = 3,
    Postfix = 4,
}

/// What differs between the C and Rust spelling of expressions.
pub(crate) trait Syntax {
    /// A finite or non-finite literal and its precedence.
    fn literal(&self, c: f64) -> (String, Prec);
    /// Input `k`.
    fn input(&self, k: u32) -> String {
        format!("x[{k}]")
    }
    /// Temporary `k`.
    fn temp(&self, k: usize) -> String {
        format!("t{k}")
    }
    /// `f(arg)`; `arg` is the already printed argument and its precedence.
    fn call(&self, f: Func, arg: (String, Prec), literal: bool) -> String;
}

/// The shortest decimal that reads back as `c` (finite `c`).
pub(crate) fn shortest(c: f64) -> String {
    format!("{c:?}")
}

/// The shortest decimal that reads back as `c` in `precision` (`c` already
/// rounded to it).
pub(crate) fn shortest_in(c: f64, precision: crate::Precision) -> String {
    match precision {
        crate::Precision::Double => shortest(c),
        crate::Precision::Single => format!("{:?}", c as f32),
    }
}

/// The text of `e`, parenthesised only where precedence requires.
pub(crate) fn text(e: &Expr, s: &impl Syntax) -> (String, Prec) {
    match e {
        Expr::Input(k) => (s.input(*k), Prec::Postfix),
        Expr::Temp(k) => (s.temp(*k), Prec::Postfix),
        Expr::Const(c) => s.literal(*c),
        Expr::Neg(a) => (
            format!("-{}", at_least(text(a, s), Prec::Unary)),
            Prec::Unary,
        ),
        Expr::Call(f, a) => {
            let literal = matches!(**a, Expr::Const(_));
            (s.call(*f, text(a, s), literal), Prec::Postfix)
        }
        Expr::Bin(op, a, b) => {
            let (prec, sym) = match op {
                BinOp::Add => (Prec::Sum, "+"),
                BinOp::Sub => (Prec::Sum, "-"),
                BinOp::Mul => (Prec::Product, "*"),
                BinOp::Div => (Prec::Product, "/"),
            };
            // Left-associative operators: the right operand needs strictly
            // tighter binding, or `a + (b + c)` would print as `a + b + c`
            // and be evaluated in another order.
            let left = at_least(text(a, s), prec);
            let right = above(text(b, s), prec);
            (format!("{left} {sym} {right}"), prec)
        }
    }
}

/// `t` in parentheses unless it binds at least as tightly as `need`.
pub(crate) fn at_least(t: (String, Prec), need: Prec) -> String {
    if t.1 >= need {
        t.0
    } else {
        format!("({})", t.0)
    }
}

fn above(t: (String, Prec), need: Prec) -> String {
    if t.1 > need {
        t.0
    } else {
        format!("({})", t.0)
    }
}

/// Splits `text` into lines of at most `width` characters at spaces.
pub(crate) fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    for para in text.lines() {
        let mut line = String::new();
        for word in para.split_whitespace() {
            if !line.is_empty() && line.len() + 1 + word.len() > width {
                lines.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Plain;
    impl Syntax for Plain {
        fn literal(&self, c: f64) -> (String, Prec) {
            let p = if c < 0.0 { Prec::Unary } else { Prec::Postfix };
            (shortest(c), p)
        }
        fn call(&self, f: Func, arg: (String, Prec), _: bool) -> String {
            format!("{f:?}({})", arg.0)
        }
    }

    fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
        Expr::Bin(op, Box::new(a), Box::new(b))
    }

    fn check(e: Expr, want: &str) {
        assert_eq!(text(&e, &Plain).0, want);
    }

    #[test]
    fn precedence() {
        let (x, y, z) = (Expr::Input(0), Expr::Input(1), Expr::Temp(2));
        check(
            bin(BinOp::Add, bin(BinOp::Add, x.clone(), y.clone()), z.clone()),
            "x[0] + x[1] + t2",
        );
        check(
            bin(BinOp::Add, x.clone(), bin(BinOp::Add, y.clone(), z.clone())),
            "x[0] + (x[1] + t2)",
        );
        check(
            bin(BinOp::Sub, x.clone(), bin(BinOp::Mul, y.clone(), z.clone())),
            "x[0] - x[1] * t2",
        );
        check(
            bin(BinOp::Mul, bin(BinOp::Sub, x.clone(), y.clone()), z.clone()),
            "(x[0] - x[1]) * t2",
        );
        check(
            bin(BinOp::Div, x.clone(), bin(BinOp::Mul, y.clone(), z.clone())),
            "x[0] / (x[1] * t2)",
        );
        check(
            Expr::Neg(Box::new(bin(BinOp::Add, x.clone(), y.clone()))),
            "-(x[0] + x[1])",
        );
        check(
            bin(
                BinOp::Mul,
                Expr::Neg(Box::new(x.clone())),
                Expr::Const(-2.5),
            ),
            "-x[0] * -2.5",
        );
        check(
            Expr::Call(Func::Sin, Box::new(bin(BinOp::Add, x, Expr::Const(0.1)))),
            "Sin(x[0] + 0.1)",
        );
    }

    #[test]
    fn wrapping() {
        assert_eq!(wrap("aa bb cc dd", 5), vec!["aa bb", "cc dd"]);
        assert_eq!(wrap("one\n\ntwo", 10), vec!["one", "", "two"]);
        assert_eq!(
            wrap("averyveryverylongword x", 5),
            vec!["averyveryverylongword", "x"]
        );
    }
}
