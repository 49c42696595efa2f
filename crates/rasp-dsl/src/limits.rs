//! The bounds of the integer settings, stated once for the language and the
//! command line, with one wording for a value outside them.

/// An inclusive range of allowed integers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IntRange {
    /// Least allowed value.
    pub lo: u32,
    /// Largest allowed value.
    pub hi: u32,
}

impl IntRange {
    /// Whether `n` lies in the range.
    pub fn contains(self, n: i64) -> bool {
        n >= i64::from(self.lo) && n <= i64::from(self.hi)
    }

    /// The message for a value outside the range (`found` as the user wrote it).
    pub fn message(self, subject: &str, found: &str) -> String {
        format!(
            "{subject} must be an integer from {} to {}, found {found}",
            self.lo, self.hi
        )
    }
}

/// Sampled trajectories (`simulate { samples }`, `--samples`).
pub const SAMPLES: IntRange = IntRange {
    lo: 1,
    hi: 10_000_000,
};
/// Boxes per decision of the level search (`--decision-boxes`).
pub const DECISION_BOXES: IntRange = IntRange {
    lo: 1_000,
    hi: 1_000_000_000,
};
/// Degree of `k1` (`k1_degree`).
pub const K1_DEGREE: IntRange = IntRange { lo: 1, hi: 20 };
/// Degree of the S-procedure multipliers (`multiplier_degree`).
pub const MULTIPLIER_DEGREE: IntRange = IntRange { lo: 0, hi: 20 };
/// Degree of a searched guide (`search { degree }`).
pub const SEARCH_DEGREE: IntRange = IntRange { lo: 1, hi: 20 };
/// Rounds of the guide search (`search { iterations }`).
pub const SEARCH_ITERATIONS: IntRange = IntRange { lo: 1, hi: 10_000 };
/// Timing runs of `rasp bench` (`--runs`).
pub const BENCH_RUNS: IntRange = IntRange { lo: 1, hi: 10_000 };
