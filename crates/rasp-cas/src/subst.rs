//! Substitution of symbols by expressions, memoised per node.

use std::collections::HashMap;

use crate::cas::Cas;
use crate::node::{Id, Node};

impl Cas {
    /// Replaces symbols by expressions in every root at once (one pass, so
    /// shared subexpressions are rebuilt once). `map` holds `(symbol, value)`.
    pub fn subst(&mut self, roots: &[Id], map: &[(Id, Id)]) -> Vec<Id> {
        let mut done: HashMap<Id, Id> = map.iter().copied().collect();
        let keys: Vec<Id> = map.iter().map(|p| p.0).collect();
        for id in self.reachable(roots) {
            if done.contains_key(&id) {
                continue;
            }
            let node = self.node(id).clone();
            let changed = node
                .children()
                .any(|c| done.get(&c).is_some_and(|&v| v != c));
            let new = if changed {
                self.rebuild(&node, &|c| done.get(&c).copied().unwrap_or(c))
            } else {
                id
            };
            done.insert(id, new);
        }
        let _ = keys;
        roots
            .iter()
            .map(|r| done.get(r).copied().unwrap_or(*r))
            .collect()
    }

    /// Replaces symbols in one root.
    pub fn subst1(&mut self, root: Id, map: &[(Id, Id)]) -> Id {
        self.subst(&[root], map)[0]
    }

    /// Whether `id` is a symbol node.
    pub fn is_symbol(&self, id: Id) -> bool {
        matches!(self.node(id), Node::Sym(_))
    }
}
