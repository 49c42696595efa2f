//! The data of a backstepping design and its validation.

use crate::Chains;
use num_traits::{Signed, Zero};
use rasp_poly::{Poly, Q, q_to_string};

/// Everything the recursion needs: `psi`, `k1` over the outputs, and the gains.
#[derive(Clone, Debug)]
pub struct Design {
    /// The chain structure (relative degrees).
    pub chains: Chains,
    /// The guiding function `psi(y)` (the safe set's, or a guide), over the `m` outputs.
    pub psi: Poly,
    /// The single-integrator controller `k1(y)`, one polynomial per output.
    pub k1: Vec<Poly>,
    /// Exponential rate `lambda > 0`.
    pub lambda: Q,
    /// `mu[i][l-1] = mu^i_l > 0` for `l = 1..gamma_i - 1`.
    pub mu: Vec<Vec<Q>>,
    /// `kappa[i][l-1] = kappa^i_l <= lambda/2` for `l = 1..gamma_i - 1`.
    pub kappa: Vec<Vec<Q>>,
}

/// Why a design cannot be backstepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// The numbers of outputs disagree.
    #[error("{what} has {got} entries, but the system has {want} outputs")]
    OutputCount {
        /// Which piece of data.
        what: &'static str,
        /// Entries given.
        got: usize,
        /// Outputs of the system.
        want: usize,
    },
    /// A polynomial is not over the outputs.
    #[error("{what} is a polynomial in {got} variables, but the system has {want} outputs")]
    Variables {
        /// Which piece of data.
        what: &'static str,
        /// Variables of the polynomial.
        got: usize,
        /// Outputs of the system.
        want: usize,
    },
    /// A chain's gain list has the wrong length.
    #[error(
        "chain {chain} has relative degree {gamma}, so it needs {want} values of {what}, but {got} were given"
    )]
    Levels {
        /// Which gain.
        what: &'static str,
        /// 1-based chain number.
        chain: usize,
        /// Its relative degree.
        gamma: usize,
        /// Values given.
        got: usize,
        /// Values needed.
        want: usize,
    },
    /// `lambda` is not positive.
    #[error("lambda must be positive, got {0}")]
    Lambda(String),
    /// Some `mu` is not positive.
    #[error("mu of chain {chain}, level {level} must be positive, got {value}")]
    Mu {
        /// 1-based chain.
        chain: usize,
        /// 1-based level.
        level: usize,
        /// The value.
        value: String,
    },
    /// Some `kappa` exceeds `lambda/2`, which breaks the certificate.
    #[error(
        "kappa of chain {chain}, level {level} is {value}, above lambda/2 = {half}: the certificate would not hold"
    )]
    Kappa {
        /// 1-based chain.
        chain: usize,
        /// 1-based level.
        level: usize,
        /// The value.
        value: String,
        /// `lambda/2`.
        half: String,
    },
    /// A relative degree of zero.
    #[error("chain {0} has relative degree 0")]
    ZeroDegree(usize),
}

impl Design {
    /// Checks shapes and signs of every piece of data.
    pub fn validate(&self) -> Result<(), DesignError> {
        let m = self.chains.len();
        let count = |what, got: usize| {
            if got == m {
                Ok(())
            } else {
                Err(DesignError::OutputCount { what, got, want: m })
            }
        };
        count("k1", self.k1.len())?;
        count("mu", self.mu.len())?;
        count("kappa", self.kappa.len())?;
        let vars = |what, p: &Poly| {
            if p.nvars() == m {
                Ok(())
            } else {
                Err(DesignError::Variables {
                    what,
                    got: p.nvars(),
                    want: m,
                })
            }
        };
        vars("psi", &self.psi)?;
        for k in &self.k1 {
            vars("k1", k)?;
        }
        if !self.lambda.is_positive() {
            return Err(DesignError::Lambda(q_to_string(&self.lambda)));
        }
        let half = &self.lambda / Q::from_integer(2.into());
        for i in 0..m {
            let gamma = self.chains.gamma(i);
            if gamma == 0 {
                return Err(DesignError::ZeroDegree(i + 1));
            }
            for (what, list) in [("mu", &self.mu[i]), ("kappa", &self.kappa[i])] {
                if list.len() != gamma - 1 {
                    return Err(DesignError::Levels {
                        what,
                        chain: i + 1,
                        gamma,
                        got: list.len(),
                        want: gamma - 1,
                    });
                }
            }
            for (l, mu) in self.mu[i].iter().enumerate() {
                if !mu.is_positive() || mu.is_zero() {
                    return Err(DesignError::Mu {
                        chain: i + 1,
                        level: l + 1,
                        value: q_to_string(mu),
                    });
                }
            }
            for (l, kappa) in self.kappa[i].iter().enumerate() {
                if kappa > &half {
                    return Err(DesignError::Kappa {
                        chain: i + 1,
                        level: l + 1,
                        value: q_to_string(kappa),
                        half: q_to_string(&half),
                    });
                }
            }
        }
        Ok(())
    }
}
