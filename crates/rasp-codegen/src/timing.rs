//! Speed measurement of generated controllers: the emitted C (compiled with
//! the strict flags at `-O2`) and Rust (`rustc -O`) each driven by a small
//! timer program over a fixed set of states, and the interpreter in process.
//!
//! Benchmarks only: the figures depend on the machine and nothing here is
//! meant to be asserted. Needs `cc` (or `$CC`) and `rustc` on the `PATH`.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use crate::lowered::{LoweredLaw, Scratch};
use crate::write::{Lang, write_lowered};

/// Passes over the state set per timing trial of the compiled timers.
pub const COMPILED_REPS: usize = 400;

/// Flags the generated C is compiled with, the ones the issue promises it
/// compiles cleanly under.
pub const C_STRICT_FLAGS: [&str; 6] = [
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
    "-O2",
];

/// Why a measurement could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TimingError {
    /// No states to evaluate at, or a state of the wrong length.
    #[error("the timing needs states of length {nx}; {got}")]
    States {
        /// State dimension of the law.
        nx: usize,
        /// What was wrong with the states given.
        got: String,
    },
    /// Writing a source file or starting a program failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A compiler or timer exited unsuccessfully.
    #[error("{what} failed: {stderr}")]
    Failed {
        /// Which step.
        what: String,
        /// Its standard error.
        stderr: String,
    },
    /// A timer printed something other than a number of nanoseconds.
    #[error("{what} printed {output:?}, not a time")]
    Output {
        /// Which timer.
        what: String,
        /// What it printed.
        output: String,
    },
}

// Seven trials of `reps` passes; the best trial is reported because noise
// from other processes only ever adds time.
const C_TIMER: &str = r#"#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "NAME_controller.h"

#define N STATES

static double xs[N * NAME_NX];

int main(int argc, char **argv)
{
    long reps = argc > 1 ? atol(argv[1]) : 1000;
    double best = 1e300, sink = 0.0;
    int i, trial;
    for (i = 0; i < N * NAME_NX; ++i) {
        unsigned long long bits;
        double d;
        if (scanf("%llx", &bits) != 1) {
            return 1;
        }
        memcpy(&d, &bits, sizeof d);
        xs[i] = d;
    }
    for (trial = 0; trial < 7; ++trial) {
        struct timespec t0, t1;
        long r;
        double ns;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (r = 0; r < reps; ++r) {
            for (i = 0; i < N; ++i) {
                double u[NAME_NU];
                int status = NAME_control(xs + i * NAME_NX, u);
                sink += u[0] + status;
            }
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / ((double)reps * N);
        if (ns < best) {
            best = ns;
        }
    }
    printf("%.2f %g\n", best, sink);
    return 0;
}
"#;

const RUST_TIMER: &str = r#"mod NAME_controller;

use std::hint::black_box;
use std::io::Read;
use std::time::Instant;

use NAME_controller::{NU, NX};

fn main() {
    let reps: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text).expect("stdin");
    let flat: Vec<f64> = text
        .split_whitespace()
        .map(|h| f64::from_bits(u64::from_str_radix(h, 16).expect("hex")))
        .collect();
    let xs: Vec<[f64; NX]> = flat.chunks(NX).map(|c| c.try_into().expect("NX")).collect();
    let mut best = f64::INFINITY;
    let mut sink = 0.0;
    for _ in 0..7 {
        let t = Instant::now();
        for _ in 0..reps {
            for x in &xs {
                let mut u = [0.0; NU];
                let s = NAME_controller::control(black_box(x), &mut u);
                sink += u[0] + s as i32 as f64;
            }
        }
        let ns = t.elapsed().as_nanos() as f64 / (reps * xs.len()) as f64;
        best = best.min(ns);
    }
    println!("{best:.2} {}", black_box(sink));
}
"#;

fn io_err(what: &str) -> impl FnOnce(std::io::Error) -> TimingError + '_ {
    move |source| TimingError::Io {
        what: what.to_string(),
        source,
    }
}

fn check_states(law: &LoweredLaw, states: &[Vec<f64>]) -> Result<(), TimingError> {
    let nx = law.nx();
    let got = if states.is_empty() {
        "none were given".to_string()
    } else if let Some((k, x)) = states.iter().enumerate().find(|(_, x)| x.len() != nx) {
        format!("state {k} has {}", x.len())
    } else {
        return Ok(());
    };
    Err(TimingError::States { nx, got })
}

fn run(cmd: &mut Command, what: &str) -> Result<(), TimingError> {
    let out = cmd.output().map_err(io_err(what))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(TimingError::Failed {
            what: what.to_string(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        })
    }
}

/// The states as the timers read them: one hexadecimal bit pattern a line,
/// so the compiled programs see exactly the doubles given.
pub fn encode_states(states: &[Vec<f64>]) -> String {
    states
        .iter()
        .flatten()
        .map(|v| format!("{:016x}\n", v.to_bits()))
        .collect()
}

/// Runs a timer executable with `reps` passes, feeding it `input` (from
/// [`encode_states`]); returns the nanoseconds per evaluation it prints.
pub fn time_exe(exe: &Path, input: &str, reps: usize) -> Result<f64, TimingError> {
    let what = exe.display().to_string();
    let mut child = Command::new(exe)
        .arg(reps.to_string())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(io_err(&what))?;
    // Drop the pipe after writing so the timer sees end of input.
    if let Some(mut stdin) = child.stdin.take() {
        stdin.write_all(input.as_bytes()).map_err(io_err(&what))?;
    }
    let out = child.wait_with_output().map_err(io_err(&what))?;
    if !out.status.success() {
        return Err(TimingError::Failed {
            what,
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        });
    }
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.split_whitespace()
        .next()
        .and_then(|s| s.parse().ok())
        .ok_or(TimingError::Output { what, output: text })
}

/// Writes the C and Rust sources of `law` and their timers into `dir`
/// (created if missing), compiles them, and returns nanoseconds per
/// control-law evaluation `(C -O2, Rust -O)`, the best of seven trials of
/// [`COMPILED_REPS`] passes over `states`.
pub fn time_generated(
    law: &LoweredLaw,
    states: &[Vec<f64>],
    dir: &Path,
) -> Result<(f64, f64), TimingError> {
    check_states(law, states)?;
    let id = &law.info().ident;
    write_lowered(law, Lang::C, dir).map_err(io_err("writing the C sources"))?;
    write_lowered(law, Lang::Rust, dir).map_err(io_err("writing the Rust source"))?;
    let subst = |t: &str| {
        t.replace("NAME", id)
            .replace("STATES", &states.len().to_string())
    };
    std::fs::write(dir.join("timer.c"), subst(C_TIMER)).map_err(io_err("writing timer.c"))?;
    std::fs::write(dir.join("timer.rs"), subst(RUST_TIMER)).map_err(io_err("writing timer.rs"))?;
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    run(
        Command::new(&cc)
            .current_dir(dir)
            .args(C_STRICT_FLAGS)
            .args(["-c", &format!("{id}_controller.c"), "-o", "controller.o"]),
        "cc (controller)",
    )?;
    run(
        Command::new(&cc).current_dir(dir).args([
            "-std=c99",
            "-O2",
            "timer.c",
            "controller.o",
            "-lm",
            "-o",
            "c_timer",
        ]),
        "cc (timer)",
    )?;
    run(
        Command::new("rustc").current_dir(dir).args([
            "--edition",
            "2021",
            "-O",
            "timer.rs",
            "-o",
            "rust_timer",
        ]),
        "rustc (timer)",
    )?;
    let input = encode_states(states);
    let c = time_exe(&dir.join("c_timer"), &input, COMPILED_REPS)?;
    let r = time_exe(&dir.join("rust_timer"), &input, COMPILED_REPS)?;
    Ok((c, r))
}

/// Nanoseconds per control-law evaluation of `law` by its interpreter
/// ([`LoweredLaw::control_with`]), best of five trials of 20 passes over
/// `states`.
pub fn time_interpreter(law: &LoweredLaw, states: &[Vec<f64>]) -> Result<f64, TimingError> {
    check_states(law, states)?;
    let mut s = Scratch::default();
    let mut u = vec![0.0; law.nu()];
    let mut best = f64::INFINITY;
    let mut sink = 0.0;
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..20 {
            for x in states {
                let st = law.control_with(std::hint::black_box(x), &mut u, &mut s);
                sink += u.first().copied().unwrap_or(0.0) + f64::from(st.code());
            }
        }
        best = best.min(t.elapsed().as_nanos() as f64 / (20 * states.len()) as f64);
    }
    std::hint::black_box(sink);
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::{Certification, ControlLaw};
    use rasp_cas::Cas;
    use rasp_poly::{Poly, Q};

    /// `x' = u` with `u = -x`: the smallest law there is.
    fn tiny() -> LoweredLaw {
        let mut cas = Cas::new();
        let x = cas.symbol("x");
        let one = cas.one();
        let zero = cas.zero();
        let q = |k: i64| Q::from_integer(k.into());
        let law = ControlLaw {
            cas: &cas,
            name: "tiny".into(),
            source: "tiny.rasp".into(),
            certified: Certification::NotCertified {
                reason: "a test".into(),
            },
            states: vec![("x".into(), x)],
            inputs: vec!["u".into()],
            outputs: vec!["y".into()],
            eta: vec![x],
            chains: vec![1],
            v: vec![Poly::from_terms(1, [(vec![1], q(-1))])],
            a: vec![vec![one]],
            alpha: vec![zero],
            certificate: Poly::from_terms(1, [(vec![2], q(1))]),
        };
        LoweredLaw::new(&law).expect("the tiny law lowers")
    }

    fn check(states: &[Vec<f64>], expect_ok: bool) {
        let law = tiny();
        let got = time_interpreter(&law, states);
        match (got, expect_ok) {
            (Ok(ns), true) => assert!(ns.is_finite() && ns >= 0.0, "{ns}"),
            (Err(TimingError::States { nx: 1, .. }), false) => {}
            (got, _) => panic!("{states:?}: {got:?}"),
        }
    }

    #[test]
    fn interpreter_checks_its_states() {
        check(&[], false);
        check(&[vec![0.5], vec![1.0, 2.0]], false);
        check(&[vec![0.5], vec![-3.0]], true);
        check(&[vec![f64::NAN]], true);
    }

    #[test]
    fn states_round_trip_as_bits() {
        let states = vec![vec![0.1, -0.0], vec![f64::MAX, 5e-324]];
        let text = encode_states(&states);
        let back: Vec<f64> = text
            .lines()
            .map(|h| f64::from_bits(u64::from_str_radix(h, 16).expect("hex")))
            .collect();
        let flat: Vec<f64> = states.into_iter().flatten().collect();
        assert_eq!(
            back.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            flat.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn missing_timer_is_an_error_not_a_panic() {
        let dir = tempfile::tempdir().expect("tempdir");
        let got = time_exe(&dir.path().join("no-such-timer"), "", 1);
        assert!(matches!(got, Err(TimingError::Io { .. })), "{got:?}");
    }

    #[test]
    fn generated_timers_compile_and_report() {
        let dir = tempfile::tempdir().expect("tempdir");
        let law = tiny();
        assert!(matches!(
            time_generated(&law, &[], dir.path()),
            Err(TimingError::States { .. })
        ));
        let (c, r) = time_generated(&law, &[vec![0.25], vec![-1.5]], dir.path())
            .expect("cc and rustc build the timers");
        assert!(
            c.is_finite() && c >= 0.0 && r.is_finite() && r >= 0.0,
            "{c} {r}"
        );
    }
}
