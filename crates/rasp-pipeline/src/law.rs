//! The law as the generated code computes it: lowered from the synthesis,
//! checked in floating point, its header stating the run's final verdict,
//! and in single precision compared with double.

use crate::closed_loop::{Loop, control_law};
use crate::float_check;
use crate::synthesis::{Run, revoke};
use rasp_codegen::{Certification, Config, Lang, LoweredLaw, Precision, Status, sources};
use rasp_sim::{ClosedLoop, SimConfig, admissible, candidate};
use serde::Serialize;
use serde_json::json;

/// Lowers the law of a run, if it has one.
pub fn lowered(run: &Run) -> Result<Option<LoweredLaw>, rasp_codegen::CodegenError> {
    control_law(&run.synthesis, &run.loaded.model.name, &run.loaded.path)
        .map(|law| LoweredLaw::new(&law))
        .transpose()
}

/// The run's controller as a closed loop, checked in floating point at
/// sampled states when the model has a simulation box; `None` without a
/// controller or when it cannot be lowered (the run is then revoked).
pub fn prepare(run: &mut Run, cfg: Option<&SimConfig>) -> Option<Loop> {
    let law = match lowered(run) {
        Ok(Some(l)) => l,
        Ok(None) => return None,
        Err(e) => {
            revoke(run, format!("code generation failed: {e}"));
            return None;
        }
    };
    let closed = match Loop::new(&mut run.synthesis, law) {
        Ok(c) => c,
        Err(e) => {
            revoke(run, format!("the closed loop cannot be lowered: {e}"));
            return None;
        }
    };
    if let Some(cfg) = cfg {
        let fc = float_check::check(&closed, cfg);
        run.report["floating_point_check"] = json!(fc);
        if let Some(why) = fc.problem() {
            revoke(run, why);
        }
    }
    Some(closed)
}

/// The lowered law, its header stating the run's final verdict.
pub fn final_law(run: &Run, closed: &Loop) -> LoweredLaw {
    let mut law = closed.law().clone();
    if !run.synthesis.certified {
        law.set_certification(Certification::NotCertified {
            reason: run.synthesis.reason.clone().unwrap_or_default(),
        });
    }
    law
}

/// What `rasp emit` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// Standalone C or Rust source in a precision.
    Code(Lang, Precision),
    /// Python: the same law built in CasADi SX.
    Casadi,
}

/// What [`emit`] made.
pub struct Emitted {
    /// The files, by name, with the run's verdict in their headers.
    pub files: Vec<(String, String)>,
    /// For single precision, its comparison with double.
    pub single: Option<SingleCheck>,
}

/// The files of `target` for the closed loop of `run`.
pub fn emit(
    run: &Run,
    closed: &Loop,
    cfg: Option<&SimConfig>,
    target: Target,
    deployed: Option<crate::deployment::Deployed>,
) -> Result<Emitted, String> {
    match target {
        Target::Code(lang, precision) => {
            let (mut law, single) = law_in(run, closed, cfg, precision)?;
            if let Some(d) = &deployed {
                law.set_deployment(Some(
                    d.for_code(crate::disturbance::code_notes(&run.report)),
                ));
            }
            let files = sources(&law, lang);
            Ok(Emitted { files, single })
        }
        Target::Casadi => {
            let law = control_law(&run.synthesis, &run.loaded.model.name, &run.loaded.path)
                .ok_or("the run has no control law")?;
            let mut law = law;
            law.certified = final_law(run, closed).info().certified.clone();
            let bounds = cfg.map(|c| c.bounds.as_slice());
            let name = format!("{}_casadi.py", law.ident());
            let text = rasp_codegen::emit_casadi(&law, bounds);
            let files = vec![(name, text)];
            Ok(Emitted {
                files,
                single: None,
            })
        }
    }
}

/// Single-precision code against the double-precision law, at the states of
/// the certified set that the floating-point check also draws.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SingleCheck {
    /// Certified states compared (both precisions returned status 0).
    pub states: usize,
    /// Certified states where the two precisions returned different statuses.
    pub status_differs: usize,
    /// Largest `max_i |u32_i - u64_i| / max_i |u64_i|` over the compared states.
    pub max_relative_error_u: f64,
    /// Largest `|Psi32 - Psi64|` over the compared states, relative to the largest `|Psi64|` there.
    pub max_relative_error_psi: f64,
}

impl SingleCheck {
    /// The comparison in one line.
    pub fn line(&self) -> String {
        format!(
            "single precision against double at {} states of the certified set: largest relative error of u {:.3e}, of Psi {:.3e} (relative to max |Psi|); statuses differ at {}",
            self.states,
            self.max_relative_error_u,
            self.max_relative_error_psi,
            self.status_differs
        )
    }
}

/// Box states drawn at most for the single-precision comparison.
const SINGLE_CANDIDATES: u64 = 20_000;
/// Certified states compared at most.
const SINGLE_STATES: usize = 1_000;
/// Seed of the comparison's draw (the floating-point check's seed).
const SINGLE_SEED: u64 = 0x5EED_F10A7;

/// The law to write in `precision`, with the run's verdict in its header;
/// for single precision also its comparison with double (when the model
/// has a simulation box to draw states from).
pub fn law_in(
    run: &Run,
    closed: &Loop,
    cfg: Option<&SimConfig>,
    precision: Precision,
) -> Result<(LoweredLaw, Option<SingleCheck>), String> {
    let double = final_law(run, closed);
    if precision == Precision::Double {
        return Ok((double, None));
    }
    let law = control_law(&run.synthesis, &run.loaded.model.name, &run.loaded.path)
        .ok_or("the run has no control law")?;
    let config = Config {
        precision: Precision::Single,
        ..*double.config()
    };
    let mut single = LoweredLaw::with_config(&law, config)
        .map_err(|e| format!("single-precision code generation failed: {e}"))?;
    single.set_certification(double.info().certified.clone());
    let check = cfg.map(|cfg| compare(closed, &double, &single, cfg));
    Ok((single, check))
}

/// Evaluates both precisions at seeded certified states.
fn compare(
    closed: &Loop,
    double: &LoweredLaw,
    single: &LoweredLaw,
    cfg: &SimConfig,
) -> SingleCheck {
    let mut c = SingleCheck::default();
    let (mut u64s, mut u32s) = (vec![0.0; double.nu()], vec![0.0; double.nu()]);
    let (mut psi_err, mut psi_max) = (0.0f64, 0.0f64);
    for i in 0..SINGLE_CANDIDATES {
        if c.states + c.status_differs == SINGLE_STATES {
            break;
        }
        let x = candidate(&cfg.bounds, SINGLE_SEED, i);
        if !admissible(closed as &dyn ClosedLoop, &x) {
            continue;
        }
        let (s64, s32) = (double.control(&x, &mut u64s), single.control(&x, &mut u32s));
        if s64 != s32 {
            c.status_differs += 1;
            continue;
        }
        if s64 != Status::Ok {
            continue;
        }
        c.states += 1;
        let norm = u64s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = u64s
            .iter()
            .zip(&u32s)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        if norm > 0.0 {
            c.max_relative_error_u = c.max_relative_error_u.max(err / norm);
        }
        let (p64, p32) = (double.certificate(&x), single.certificate(&x));
        psi_err = psi_err.max((p64 - p32).abs());
        psi_max = psi_max.max(p64.abs());
    }
    if psi_max > 0.0 {
        c.max_relative_error_psi = psi_err / psi_max;
    }
    c
}
