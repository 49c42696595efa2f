//! Printing polynomials in the rasp expression syntax.

use crate::{Poly, Q};
use num_traits::{One, Signed};
use std::fmt;

/// A [`Poly`] together with variable names, printable as rasp source text.
pub struct PolyDisplay<'a> {
    poly: &'a Poly,
    names: &'a [&'a str],
}

impl<'a> PolyDisplay<'a> {
    pub(crate) fn new(poly: &'a Poly, names: &'a [&'a str]) -> Self {
        assert_eq!(names.len(), poly.nvars(), "one name per variable is needed");
        PolyDisplay { poly, names }
    }
}

fn write_abs_coeff(f: &mut fmt::Formatter<'_>, c: &Q) -> fmt::Result {
    if c.is_integer() {
        write!(f, "{}", c.numer().abs())
    } else {
        write!(f, "{}/{}", c.numer().abs(), c.denom())
    }
}

impl fmt::Display for PolyDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.poly.is_zero() {
            return write!(f, "0");
        }
        // Highest degree first reads the way people write polynomials.
        for (k, (e, c)) in self.poly.terms().rev().enumerate() {
            let negative = c.is_negative();
            match (k, negative) {
                (0, true) => write!(f, "-")?,
                (0, false) => {}
                (_, true) => write!(f, " - ")?,
                (_, false) => write!(f, " + ")?,
            }
            let constant = e.iter().all(|&x| x == 0);
            let unit = c.abs().is_one();
            if constant || !unit {
                write_abs_coeff(f, c)?;
            }
            let mut need_star = constant || !unit;
            for (i, &p) in e.iter().enumerate() {
                if p == 0 {
                    continue;
                }
                if need_star {
                    write!(f, "*")?;
                }
                need_star = true;
                write!(f, "{}", self.names[i])?;
                if p > 1 {
                    write!(f, "^{p}")?;
                }
            }
        }
        Ok(())
    }
}
