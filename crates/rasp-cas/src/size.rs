//! Sizes of expressions: shared DAG nodes versus the tree written out.

use std::collections::HashMap;

use num_traits::{One, Zero};

use crate::cas::Cas;
use crate::node::{Id, Node};

impl Cas {
    /// Number of distinct nodes reachable from `roots` (the shared DAG).
    pub fn dag_size(&self, roots: &[Id]) -> usize {
        self.reachable(roots).len()
    }

    /// Number of nodes of the same expressions written out as trees (n-ary
    /// sums and products, a leaf per coefficient other than one), saturating.
    pub fn tree_size(&self, roots: &[Id]) -> u64 {
        let mut memo: HashMap<Id, u64> = HashMap::new();
        for id in self.reachable(roots) {
            let s = match self.node(id) {
                Node::Sum { constant, terms } => {
                    terms
                        .iter()
                        .fold(1 + u64::from(!constant.is_zero()), |a, (c, t)| {
                            a.saturating_add(memo[t])
                                .saturating_add(u64::from(!c.is_one()))
                        })
                }
                Node::Prod { coeff, factors } => factors
                    .iter()
                    .fold(1 + u64::from(!coeff.is_one()), |a, (b, e)| {
                        a.saturating_add(memo[b]).saturating_add(u64::from(*e != 1))
                    }),
                Node::Func(_, a) => memo[a].saturating_add(1),
                _ => 1,
            };
            memo.insert(id, s);
        }
        roots.iter().fold(0u64, |a, r| a.saturating_add(memo[r]))
    }
}
