//! Test helpers: a tiny infix reader building DAG expressions, so test
//! tables can be written as text.
#![allow(dead_code)]

use rasp_cas::{Cas, Id};
use rasp_poly::Q;

/// Reads `text` (`+ - * / ^`, integers, decimals, names, `sin cos tan exp
/// log sqrt`, `pi`) into the arena; names become symbols.
pub fn expr(cas: &mut Cas, text: &str) -> Id {
    let toks = lex(text);
    let mut p = Reader { toks, pos: 0, cas };
    let e = p.sum();
    assert!(p.pos == p.toks.len(), "trailing input in {text:?}");
    e
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(String),
    Name(String),
    Op(char),
}

fn lex(s: &str) -> Vec<Tok> {
    let cs: Vec<char> = s.chars().collect();
    let mut i = 0;
    let mut out = Vec::new();
    while i < cs.len() {
        let c = cs[i];
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let st = i;
            while i < cs.len() && (cs[i].is_ascii_digit() || cs[i] == '.') {
                i += 1;
            }
            out.push(Tok::Num(cs[st..i].iter().collect()));
        } else if c.is_alphabetic() || c == '_' {
            let st = i;
            while i < cs.len() && (cs[i].is_alphanumeric() || cs[i] == '_') {
                i += 1;
            }
            out.push(Tok::Name(cs[st..i].iter().collect()));
        } else {
            out.push(Tok::Op(c));
            i += 1;
        }
    }
    out
}

struct Reader<'a> {
    toks: Vec<Tok>,
    pos: usize,
    cas: &'a mut Cas,
}

impl Reader<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos)
    }
    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(&Tok::Op(c)) {
            self.pos += 1;
            true
        } else {
            false
        }
    }
    fn sum(&mut self) -> Id {
        let mut a = self.unary();
        loop {
            if self.eat('+') {
                let b = self.unary();
                a = self.cas.add(a, b);
            } else if self.eat('-') {
                let b = self.unary();
                a = self.cas.sub(a, b);
            } else {
                return a;
            }
        }
    }
    fn unary(&mut self) -> Id {
        if self.eat('-') {
            let a = self.unary();
            return self.cas.neg(a);
        }
        self.product()
    }
    fn product(&mut self) -> Id {
        let mut a = self.power();
        loop {
            if self.eat('*') {
                let b = self.power();
                a = self.cas.mul(a, b);
            } else if self.eat('/') {
                let b = self.power();
                a = self.cas.div(a, b);
            } else {
                return a;
            }
        }
    }
    fn power(&mut self) -> Id {
        let base = self.atom();
        if self.eat('^') {
            let neg = self.eat('-');
            let Some(Tok::Num(n)) = self.peek().cloned() else {
                panic!("exponent")
            };
            self.pos += 1;
            let k: i64 = n.parse().expect("integer exponent");
            return self.cas.pow(base, if neg { -k } else { k });
        }
        base
    }
    fn atom(&mut self) -> Id {
        match self.peek().cloned() {
            Some(Tok::Num(n)) => {
                self.pos += 1;
                let q = rasp_poly::q_parse(&n).expect("number");
                self.cas.constant(q)
            }
            Some(Tok::Name(n)) => {
                self.pos += 1;
                if n == "pi" {
                    return self.cas.pi();
                }
                if self.eat('(') {
                    let a = self.sum();
                    assert!(self.eat(')'));
                    return match n.as_str() {
                        "sin" => self.cas.sin(a),
                        "cos" => self.cas.cos(a),
                        "tan" => self.cas.tan(a),
                        "exp" => self.cas.exp(a),
                        "log" => self.cas.log(a),
                        "sqrt" => self.cas.sqrt(a),
                        f => panic!("unknown function {f}"),
                    };
                }
                self.cas.symbol(&n)
            }
            Some(Tok::Op('(')) => {
                self.pos += 1;
                let a = self.sum();
                assert!(self.eat(')'));
                a
            }
            t => panic!("unexpected {t:?}"),
        }
    }
}

/// A rational from text.
pub fn q(s: &str) -> Q {
    rasp_poly::q_parse(s).expect("rational")
}
