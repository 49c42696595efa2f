//! The control law handed to code generation, and its validation.

use rasp_cas::{Cas, Id, SystemAnalysis};
use rasp_poly::Poly;

use crate::error::CodegenError;

/// Whether the law's certificate was proved, printed in every header.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Certification {
    /// The reach-avoid certificate was checked exactly.
    Certified {
        /// What was certified and how (one line or a few).
        note: String,
    },
    /// No proof: numerical only, or not attempted.
    NotCertified {
        /// Why not.
        reason: String,
    },
}

/// Everything the generated controller computes, as CAS expressions in the
/// states and polynomials in the chain coordinates.
#[derive(Clone, Debug)]
pub struct ControlLaw<'a> {
    /// The arena holding every id below.
    pub cas: &'a Cas,
    /// Model name; sanitised to a C identifier for file and function names.
    pub name: String,
    /// Model file path, for the header comment.
    pub source: String,
    /// Certification status, printed in the header.
    pub certified: Certification,
    /// State names and their symbol ids, declaration order.
    pub states: Vec<(String, Id)>,
    /// Input names, declaration order.
    pub inputs: Vec<String>,
    /// Output names, declaration order.
    pub outputs: Vec<String>,
    /// Chain coordinates as CAS ids in the states, chain-major.
    pub eta: Vec<Id>,
    /// Relative degrees, one per output.
    pub chains: Vec<usize>,
    /// Top values `v_i` as polynomials over the eta variables.
    pub v: Vec<Poly>,
    /// Decoupling matrix `A(x)`, `m x m`, row-major.
    pub a: Vec<Vec<Id>>,
    /// Drift `alpha(x)`.
    pub alpha: Vec<Id>,
    /// Certificate `Psi` over the eta variables.
    pub certificate: Poly,
}

impl<'a> ControlLaw<'a> {
    /// The law of a backstepping design (`v` and `Psi` over the chain
    /// coordinates) on an analysed system, with the names the CAS knows.
    pub fn from_system(
        cas: &'a Cas,
        system: &SystemAnalysis,
        (v, certificate): (Vec<Poly>, Poly),
        (name, source): (String, String),
        certified: Certification,
    ) -> ControlLaw<'a> {
        let named = |id: Id, fallback: &str| cas.symbol_name(id).unwrap_or(fallback).to_string();
        ControlLaw {
            cas,
            name,
            source,
            certified,
            states: system
                .states
                .iter()
                .map(|&id| (named(id, "x"), id))
                .collect(),
            inputs: system.inputs.iter().map(|&id| named(id, "u")).collect(),
            outputs: system.output_names.clone(),
            eta: system.eta.iter().flatten().copied().collect(),
            chains: system.gamma.iter().map(|&g| g as usize).collect(),
            v,
            a: system.a.clone(),
            alpha: system.alpha.clone(),
            certificate,
        }
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.states.len()
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.inputs.len()
    }

    /// Number of chain coordinates.
    pub fn neta(&self) -> usize {
        self.eta.len()
    }

    /// The model name as a C identifier (also used for the Rust file name).
    pub fn ident(&self) -> String {
        sanitise_ident(&self.name)
    }

    /// Names of the chain coordinates: `eta1_1, eta1_2, eta2_1, ...`.
    pub fn eta_names(&self) -> Vec<String> {
        self.chains
            .iter()
            .enumerate()
            .flat_map(|(i, &g)| (1..=g).map(move |l| format!("eta{}_{}", i + 1, l)))
            .collect()
    }

    /// Checks that every piece has the size the others imply.
    pub fn validate(&self) -> Result<(), CodegenError> {
        let m = self.inputs.len();
        if self.states.is_empty() {
            return Err(CodegenError::Empty("state"));
        }
        if m == 0 {
            return Err(CodegenError::Empty("input"));
        }
        let shape = |what: &str, got: usize, want: usize| {
            if got == want {
                Ok(())
            } else {
                Err(CodegenError::Shape {
                    what: what.to_string(),
                    got,
                    want,
                })
            }
        };
        shape("the output list", self.outputs.len(), m)?;
        shape("the list of relative degrees", self.chains.len(), m)?;
        if let Some(i) = self.chains.iter().position(|&g| g == 0) {
            return Err(CodegenError::ZeroDegree(i + 1));
        }
        let neta: usize = self.chains.iter().sum();
        shape("eta", self.eta.len(), neta)?;
        shape("v", self.v.len(), m)?;
        shape("the decoupling matrix", self.a.len(), m)?;
        for (i, row) in self.a.iter().enumerate() {
            shape(
                &format!("row {} of the decoupling matrix", i + 1),
                row.len(),
                m,
            )?;
        }
        shape("alpha", self.alpha.len(), m)?;
        let vars = |what: String, p: &Poly| {
            if p.nvars() == neta {
                Ok(())
            } else {
                Err(CodegenError::PolyVariables {
                    what,
                    got: p.nvars(),
                    want: neta,
                })
            }
        };
        for (i, p) in self.v.iter().enumerate() {
            vars(format!("v{}", i + 1), p)?;
        }
        vars("the certificate".to_string(), &self.certificate)?;
        let n = self.cas.len();
        let ids = self
            .states
            .iter()
            .map(|s| s.1)
            .chain(self.eta.iter().copied())
            .chain(self.a.iter().flatten().copied())
            .chain(self.alpha.iter().copied());
        for id in ids {
            if id.index() >= n {
                return Err(CodegenError::UnknownNode(id.0));
            }
        }
        Ok(())
    }
}

/// C99 keywords: generated names always carry a suffix (`NAME_control`),
/// but a keyword-named model gets the prefix too so that the bare name,
/// which users may reuse in their own code, is never a keyword.
const KEYWORDS: &[&str] = &[
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
    "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
    "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "typedef",
    "union", "unsigned", "void", "volatile", "while",
];

/// A C identifier from a model name: letters, digits and `_` are kept,
/// everything else becomes `_`; a leading digit or underscore (reserved in
/// C) gets the prefix `m`, and an empty name becomes `model`.
pub fn sanitise_ident(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() {
        return "model".to_string();
    }
    if s.starts_with(|c: char| c.is_ascii_digit() || c == '_') || KEYWORDS.contains(&s.as_str()) {
        s.insert(0, 'm');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers() {
        for (name, want) in [
            ("poly4", "poly4"),
            ("arm-2", "arm_2"),
            ("2link", "m2link"),
            ("_x", "m_x"),
            ("", "model"),
            ("int", "mint"),
            ("Dubins car", "Dubins_car"),
            ("bras\u{e9}", "bras_"),
        ] {
            assert_eq!(sanitise_ident(name), want, "{name:?}");
        }
    }
}
