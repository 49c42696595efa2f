//! Deterministic sample points in boxes, for the checks that can only look
//! (poles in the safe set, where the target lies): the same model always
//! gets the same verdict.

use num_traits::ToPrimitive;
use rasp_dsl::Model;

/// Half-width of the box searched when the model gives none.
pub(crate) const DEFAULT_HALF_WIDTH: f64 = 10.0;

/// A small xorshift generator (no dependency, reproducible across platforms).
pub(crate) struct Rng(u64);

impl Rng {
    /// A generator with a fixed seed.
    pub(crate) fn new(seed: u64) -> Rng {
        Rng(seed | 1)
    }

    /// Uniform in `[0, 1)`.
    pub(crate) fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform point of the box `[lo_i, hi_i]`.
    pub(crate) fn point(&mut self, bounds: &[(f64, f64)]) -> Vec<f64> {
        bounds
            .iter()
            .map(|&(lo, hi)| lo + (hi - lo) * self.unit())
            .collect()
    }
}

/// `n` points of a box: its centre first (models put their origin there),
/// then uniform ones from a fixed seed.
pub(crate) fn box_points(bounds: &[(f64, f64)], seed: u64, n: usize) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(seed);
    let centre: Vec<f64> = bounds.iter().map(|(lo, hi)| (lo + hi) / 2.0).collect();
    let mut out = vec![centre];
    out.extend((1..n).map(|_| rng.point(bounds)));
    out
}

/// The box of initial states in f64, if the model gives one.
pub(crate) fn state_box(model: &Model) -> Option<Vec<(f64, f64)>> {
    let b = model.synthesis.simulation.initial_box.as_ref()?;
    b.iter()
        .map(|(lo, hi)| Some((lo.to_f64()?, hi.to_f64()?)))
        .collect()
}

/// The plot box of the outputs in f64, if the model gives one.
pub(crate) fn plot_box(model: &Model) -> Option<Vec<(f64, f64)>> {
    let b = model.synthesis.simulation.output_box.as_ref()?;
    b.iter()
        .map(|(lo, hi)| Some((lo.to_f64()?, hi.to_f64()?)))
        .collect()
}

/// `[-10, 10]^n`.
pub(crate) fn default_box(n: usize) -> Vec<(f64, f64)> {
    vec![(-DEFAULT_HALF_WIDTH, DEFAULT_HALF_WIDTH); n]
}

/// A number for a message: three significant digits, tiny values as 0.
pub(crate) fn short(x: f64) -> String {
    if x.abs() < 1e-9 {
        "0".to_string()
    } else {
        let s = format!("{x:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}
