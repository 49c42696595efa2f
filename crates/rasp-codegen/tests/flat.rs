//! The compiled evaluator ([`FlatProgram`]: native code in double
//! precision, the flat operation list in single) and the flat list alone
//! against the interpreter ([`Program::eval`]): bit for bit, for every
//! program of the test laws, at seeded random states of each model's box
//! (well beyond it too) and at non-finite states.

mod common;

use common::{EXAMPLES, TEST_SYSTEMS, example};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_codegen::{Config, FlatProgram, LoweredLaw, Precision, Program};

/// Random states per model and precision.
const STATES: usize = 2000;

/// Same bits, or both NaN.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn check(name: &str, p: &Program, xs: &[Vec<f64>]) {
    let compiled = FlatProgram::new(p);
    // Native code on this host for every double-precision program, so
    // the comparison below is of the compiled code, not of a fallback.
    assert_eq!(
        compiled.is_compiled(),
        p.precision() == Precision::Double,
        "{name}"
    );
    for flat in [compiled, FlatProgram::interpreted(p)] {
        let (mut want, mut got) = (vec![0.0; p.n_outputs()], vec![0.0; p.n_outputs()]);
        let (mut s1, mut s2) = (Vec::new(), Vec::new());
        for x in xs {
            p.eval(x, &mut want, &mut s1).expect("arity");
            flat.eval(x, &mut got, &mut s2).expect("arity");
            for (g, w) in got.iter().zip(&want) {
                assert!(same(*g, *w), "{name} at {x:?}: {got:?} vs {want:?}");
            }
        }
        assert!(flat.eval(&xs[0][1..], &mut got, &mut s2).is_err());
    }
}

#[test]
fn flat_programs_match_the_interpreter_bit_for_bit() {
    // coupled3: a law with three inputs and a 3 x 3 A(x).
    for &(name, _) in EXAMPLES.iter().chain(TEST_SYSTEMS) {
        let ex = example(name);
        let bx = ex.state_box();
        let mut rng = ChaCha8Rng::seed_from_u64(0xf1a7 ^ name.len() as u64);
        let mut xs: Vec<Vec<f64>> = (0..STATES)
            .map(|k| {
                // A fifth of the states up to ten times beyond the box.
                let widen = if k % 5 == 0 { 10.0 } else { 1.0 };
                bx.iter()
                    .map(|&(lo, hi)| widen * rng.gen_range(lo..=hi))
                    .collect()
            })
            .collect();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300] {
            let mut x = xs[0].clone();
            x[0] = bad;
            xs.push(x);
        }
        for precision in [Precision::Double, Precision::Single] {
            let config = Config {
                precision,
                ..Config::default()
            };
            let law = LoweredLaw::with_config(&ex.law(), config).expect("lowers");
            check(name, law.control_program(), &xs);
            check(name, law.certificate_program(), &xs);
            check(name, law.eta_program(), &xs);
        }
    }
}
