//! The node type of the expression DAG.

use rasp_poly::Q;

/// Index of a node in a [`crate::Cas`] arena; children always have smaller ids.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u32);

impl Id {
    /// The index as `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Elementary functions kept as nodes (`tan` is built as `sin/cos`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Fun {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Natural exponential.
    Exp,
    /// Natural logarithm.
    Log,
    /// Square root.
    Sqrt,
}

impl Fun {
    /// The name in the rasp language.
    pub fn name(self) -> &'static str {
        match self {
            Fun::Sin => "sin",
            Fun::Cos => "cos",
            Fun::Exp => "exp",
            Fun::Log => "log",
            Fun::Sqrt => "sqrt",
        }
    }
}

/// One node of the DAG, in canonical form.
///
/// Invariants kept by the constructors of [`crate::Cas`]:
/// - a `Sum` has at least one term, terms sorted by id with nonzero
///   coefficients, and no term is a constant, a sum or a product whose
///   coefficient is not one; a single term with a zero constant is never a sum;
/// - a `Prod` has factors sorted by id with nonzero exponents, no factor is a
///   constant or a product, its coefficient is nonzero, and a single factor
///   with exponent one has a coefficient other than one and is not a sum
///   (constants distribute over sums instead).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// An exact rational constant.
    Const(Q),
    /// A symbol, by its index in the symbol table.
    Sym(u32),
    /// The constant pi.
    Pi,
    /// `constant + sum coefficient * term`.
    Sum {
        /// The constant part.
        constant: Q,
        /// `(coefficient, term)` pairs.
        terms: Box<[(Q, Id)]>,
    },
    /// `coeff * prod base^exponent`.
    Prod {
        /// The rational coefficient.
        coeff: Q,
        /// `(base, exponent)` pairs.
        factors: Box<[(Id, i64)]>,
    },
    /// An elementary function of one argument.
    Func(Fun, Id),
    /// The result of an undefined operation (division by zero, log of a
    /// negative constant); absorbing.
    Undefined,
}

/// Children slices of the three node shapes that have children.
type Parts<'a> = (&'a [(Q, Id)], &'a [(Id, i64)], Option<Id>);

impl Node {
    /// The children of this node (with repetition as stored).
    pub fn children(&self) -> impl Iterator<Item = Id> + '_ {
        let (a, b, c): Parts<'_> = match self {
            Node::Sum { terms, .. } => (terms, &[], None),
            Node::Prod { factors, .. } => (&[], factors, None),
            Node::Func(_, x) => (&[], &[], Some(*x)),
            _ => (&[], &[], None),
        };
        a.iter().map(|t| t.1).chain(b.iter().map(|f| f.0)).chain(c)
    }
}
