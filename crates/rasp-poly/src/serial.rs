//! JSON form `{"nvars": n, "terms": [[[e1, ...], "p/q"], ...]}`.

use crate::{Poly, q_parse, q_to_string};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

#[derive(Serialize, Deserialize)]
struct Wire {
    nvars: usize,
    terms: Vec<(Vec<u32>, String)>,
}

impl Serialize for Poly {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Wire {
            nvars: self.nvars(),
            terms: self
                .terms()
                .map(|(e, c)| (e.to_vec(), q_to_string(c)))
                .collect(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Poly {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Poly, D::Error> {
        let w = Wire::deserialize(d)?;
        let mut terms = Vec::with_capacity(w.terms.len());
        for (e, c) in w.terms {
            if e.len() != w.nvars {
                return Err(D::Error::custom(format!(
                    "exponent vector of length {} in a polynomial of {} variables",
                    e.len(),
                    w.nvars
                )));
            }
            let q = q_parse(&c)
                .ok_or_else(|| D::Error::custom(format!("not a rational number: {c:?}")))?;
            terms.push((e, q));
        }
        Ok(Poly::from_terms(w.nvars, terms))
    }
}
