//! Layout of the eta variables: chain `i` has levels `1..=gamma_i`.

/// The chain structure given by a vector relative degree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chains {
    gamma: Vec<usize>,
    offset: Vec<usize>,
}

impl Chains {
    /// Chains for the relative degrees `gamma` (one per output, each at least 1).
    pub fn new(gamma: &[usize]) -> Chains {
        let mut offset = Vec::with_capacity(gamma.len());
        let mut total = 0;
        for &g in gamma {
            offset.push(total);
            total += g;
        }
        Chains {
            gamma: gamma.to_vec(),
            offset,
        }
    }

    /// Number of chains (outputs).
    pub fn len(&self) -> usize {
        self.gamma.len()
    }

    /// Whether there are no chains.
    pub fn is_empty(&self) -> bool {
        self.gamma.is_empty()
    }

    /// Relative degree of chain `i`.
    pub fn gamma(&self, i: usize) -> usize {
        self.gamma[i]
    }

    /// All relative degrees, in output order.
    pub fn gammas(&self) -> &[usize] {
        &self.gamma
    }

    /// Total number of eta variables (sum of the relative degrees).
    pub fn nvars(&self) -> usize {
        self.gamma.iter().sum()
    }

    /// Index of `eta^i_l` (`l` is 1-based, as in the spec) among all eta variables.
    pub fn var(&self, i: usize, l: usize) -> usize {
        debug_assert!(l >= 1 && l <= self.gamma[i]);
        self.offset[i] + l - 1
    }

    /// For each output `i`, the index of `y_i = eta^i_1`.
    pub fn output_vars(&self) -> Vec<usize> {
        self.offset.clone()
    }

    /// Names `eta1_1, eta1_2, ...` (chain, level; 1-based) for printing.
    pub fn var_names(&self) -> Vec<String> {
        (0..self.len())
            .flat_map(|i| (1..=self.gamma[i]).map(move |l| format!("eta{}_{}", i + 1, l)))
            .collect()
    }

    /// Chain indices in order of increasing relative degree (stable), the
    /// order in which mixed-degree chains must be built.
    pub fn build_order(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&i| self.gamma[i]);
        order
    }
}
