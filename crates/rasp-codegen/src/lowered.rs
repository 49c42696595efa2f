//! A whole control law lowered to programs, and its interpreter, which
//! computes exactly what the generated code computes.

use rasp_cas::Id;
use rasp_poly::Poly;

use crate::builder::Builder;
use crate::deployment::Deployment;
use crate::error::CodegenError;
use crate::flat::FlatProgram;
use crate::law::{Certification, ControlLaw};
use crate::lower::CasLowerer;
use crate::polyeval::{PolyStrategy, lower_polys};
use crate::precision::Precision;
use crate::program::{Program, Reg};
use crate::solve::{DET_TOLERANCE, PIVOT_TOLERANCE, Solved, solve};

/// Outcome of one evaluation of the control law (the C status codes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// `u` holds the control input (C: 0).
    Ok,
    /// The decoupling matrix is singular within the pivot tolerance (C: 1).
    Singular,
    /// A state, an intermediate result or the input is NaN or infinite (C: 2).
    NonFinite,
    /// `u` holds the control input, but `Psi(x)` is below the deployment's
    /// level, so the state is outside the certified set (C: 3).
    Outside,
}

impl Status {
    /// The C return code: 0, 1, 2 or 3.
    pub fn code(self) -> i32 {
        match self {
            Status::Ok => 0,
            Status::Singular => 1,
            Status::NonFinite => 2,
            Status::Outside => 3,
        }
    }
}

/// Choices of the lowering.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// How polynomials in eta are evaluated.
    pub poly: PolyStrategy,
    /// Relative pivot threshold of the solve.
    pub pivot_tolerance: f64,
    /// Absolute threshold on `|det A(x)|` when the law has no deployment
    /// (with one, half its proven clearance is used).
    pub det_tolerance: f64,
    /// The floating-point type of the generated code and the interpreter.
    pub precision: Precision,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            poly: PolyStrategy::default(),
            pivot_tolerance: PIVOT_TOLERANCE,
            det_tolerance: DET_TOLERANCE,
            precision: Precision::Double,
        }
    }
}

/// Names and provenance of a law, for the headers of generated files.
#[derive(Clone, Debug, PartialEq)]
pub struct LawInfo {
    /// The model name as a C identifier.
    pub ident: String,
    /// The model name as written.
    pub name: String,
    /// The model file.
    pub source: String,
    /// Certification status.
    pub certified: Certification,
    /// State names.
    pub states: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Relative degrees.
    pub chains: Vec<usize>,
    /// Names of the chain coordinates.
    pub eta_names: Vec<String>,
    /// Short definitions of the chain coordinates in the states, where they
    /// fit on a line (`None` for long ones).
    pub eta_text: Vec<Option<String>>,
    /// The certified level set and what is proven on it; when set, the
    /// control function also checks `Psi(x)` against the level (status 3).
    pub deployment: Option<Deployment>,
}

/// The control law as three programs over the states: the control program
/// (outputs `A(x)` row-major, then `v(eta(x)) - alpha(x)`), the certificate
/// and the chain coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct LoweredLaw {
    info: LawInfo,
    /// The deployment's level rounded down, kept for the interpreter.
    level: Option<f64>,
    /// The absolute determinant threshold in force, rounded down to the
    /// precision.
    det_min: f64,
    config: Config,
    control: Program,
    certificate: Program,
    eta: Program,
    /// The control and certificate programs compiled for evaluation.
    control_flat: FlatProgram,
    certificate_flat: FlatProgram,
}

/// Reusable buffers for evaluations without allocation.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    regs: Vec<f64>,
    out: Vec<f64>,
    w: Vec<f64>,
}

/// Longest chain-coordinate definition printed in a header comment.
const ETA_TEXT_LIMIT: usize = 72;

impl LoweredLaw {
    /// The same law evaluated without native code (the interpreter's flat
    /// operation list), as a baseline for the compiled one.
    pub fn without_native(&self) -> LoweredLaw {
        LoweredLaw {
            control_flat: self.control_flat.without_native(),
            certificate_flat: self.certificate_flat.without_native(),
            ..self.clone()
        }
    }

    /// Lowers `law` with the default configuration.
    pub fn new(law: &ControlLaw) -> Result<LoweredLaw, CodegenError> {
        LoweredLaw::with_config(law, Config::default())
    }

    /// Lowers `law`.
    pub fn with_config(law: &ControlLaw, config: Config) -> Result<LoweredLaw, CodegenError> {
        law.validate()?;
        crate::fits::check_constants(law, config.precision)?;
        let tol = config.pivot_tolerance;
        if !(tol.is_finite() && (0.0..1.0).contains(&tol)) {
            return Err(CodegenError::PivotTolerance(tol));
        }
        let det_tol = config.det_tolerance;
        if !(det_tol.is_finite() && det_tol >= 0.0) {
            return Err(CodegenError::DetTolerance(det_tol));
        }
        let states: Vec<Id> = law.states.iter().map(|s| s.1).collect();
        let nx = states.len();

        // Control: eta, v(eta), A, alpha in one program so that they share
        // every common subexpression.
        let a_ids: Vec<Id> = law.a.iter().flatten().copied().collect();
        let mut b = Builder::with_precision(nx, config.precision);
        let mut low = CasLowerer::new(law.cas, &states);
        let all: Vec<Id> = law
            .eta
            .iter()
            .chain(&a_ids)
            .chain(&law.alpha)
            .copied()
            .collect();
        low.prepare(&all);
        let eta = lower_all(&mut low, &mut b, &law.eta)?;
        let v_polys: Vec<&Poly> = law.v.iter().collect();
        let v = lower_polys(&mut b, &v_polys, &eta, config.poly);
        let a = lower_all(&mut low, &mut b, &a_ids)?;
        let alpha = lower_all(&mut low, &mut b, &law.alpha)?;
        let rhs: Vec<Reg> = v.iter().zip(&alpha).map(|(&v, &al)| b.sub(v, al)).collect();
        let outputs: Vec<Reg> = a.iter().chain(&rhs).copied().collect();
        let control = b.finish(&outputs);

        let mut b = Builder::with_precision(nx, config.precision);
        let mut low = CasLowerer::new(law.cas, &states);
        low.prepare(&law.eta);
        let eta = lower_all(&mut low, &mut b, &law.eta)?;
        let psi = lower_polys(&mut b, &[&law.certificate], &eta, config.poly);
        let certificate = b.finish(&psi);

        let mut b = Builder::with_precision(nx, config.precision);
        let mut low = CasLowerer::new(law.cas, &states);
        low.prepare(&law.eta);
        let eta = lower_all(&mut low, &mut b, &law.eta)?;
        let eta = b.finish(&eta);

        let eta_text = law
            .eta
            .iter()
            .map(|&id| {
                // tree_size bounds the text before it is built.
                if law.cas.tree_size(&[id]) > ETA_TEXT_LIMIT as u64 {
                    return None;
                }
                let t = law.cas.to_text(id);
                (t.len() <= ETA_TEXT_LIMIT).then_some(t)
            })
            .collect();
        let info = LawInfo {
            ident: law.ident(),
            name: law.name.clone(),
            source: law.source.clone(),
            certified: law.certified.clone(),
            states: law.states.iter().map(|s| s.0.clone()).collect(),
            inputs: law.inputs.clone(),
            outputs: law.outputs.clone(),
            chains: law.chains.clone(),
            eta_names: law.eta_names(),
            eta_text,
            deployment: None,
        };
        Ok(LoweredLaw {
            info,
            level: None,
            det_min: round_down(det_tol, config.precision),
            config,
            control_flat: FlatProgram::new(&control),
            certificate_flat: FlatProgram::new(&certificate),
            control,
            certificate,
            eta,
        })
    }

    /// Names and provenance.
    pub fn info(&self) -> &LawInfo {
        &self.info
    }

    /// Replaces the certification stated in the headers (a check after
    /// lowering can withdraw it).
    pub fn set_certification(&mut self, certified: Certification) {
        self.info.certified = certified;
    }

    /// Sets (or clears) the certified level set the control function checks
    /// and the headers state.
    pub fn set_deployment(&mut self, d: Option<Deployment>) {
        let precision = self.config.precision;
        self.level = d.as_ref().map(|d| d.level_in(precision));
        let clearance = d.as_ref().and_then(|d| d.det_lower);
        self.det_min = round_down(
            det_threshold(clearance, self.config.det_tolerance),
            precision,
        );
        self.info.deployment = d;
    }

    /// The absolute threshold on `|det A(x)|` of the solve (a determinant
    /// no larger is singular), as the generated code states it.
    pub fn det_min(&self) -> f64 {
        self.det_min
    }

    /// The configuration it was lowered with.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.info.states.len()
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.info.inputs.len()
    }

    /// Number of chain coordinates.
    pub fn neta(&self) -> usize {
        self.info.eta_names.len()
    }

    /// The control program: outputs `A(x)` row-major, then `v - alpha`.
    pub fn control_program(&self) -> &Program {
        &self.control
    }

    /// The certificate program: one output, `Psi(x)`.
    pub fn certificate_program(&self) -> &Program {
        &self.certificate
    }

    /// The chain-coordinate program: outputs `eta(x)`.
    pub fn eta_program(&self) -> &Program {
        &self.eta
    }

    /// `u = A(x)^-1 (v(eta(x)) - alpha(x))`; `u` is zeroed unless the status
    /// is `Ok` or `Outside`. A state or input slice of the wrong length
    /// counts as a non-finite input.
    pub fn control(&self, x: &[f64], u: &mut [f64]) -> Status {
        self.control_with(x, u, &mut Scratch::default())
    }

    /// [`LoweredLaw::control`] with caller-provided buffers.
    pub fn control_with(&self, x: &[f64], u: &mut [f64], s: &mut Scratch) -> Status {
        let m = self.nu();
        let mut status = self.control_status(x, u.len(), s);
        if status == Status::Ok
            && let Some(level) = self.level
        {
            // The generated code calls its certificate function here.
            let psi = self.certificate_with(x, s);
            if !psi.is_finite() {
                status = Status::NonFinite;
            } else if psi < level {
                status = Status::Outside;
            }
        }
        match status {
            Status::Ok | Status::Outside => u.copy_from_slice(&s.w[..m]),
            _ => u.fill(0.0),
        }
        status
    }

    fn control_status(&self, x: &[f64], u_len: usize, s: &mut Scratch) -> Status {
        let m = self.nu();
        if x.len() != self.nx() || u_len != m || !self.state_finite(x) {
            return Status::NonFinite;
        }
        s.out.clear();
        s.out.resize(self.control.n_outputs(), 0.0);
        if self.control_flat.eval(x, &mut s.out, &mut s.regs).is_err() || !all_finite(&s.out) {
            return Status::NonFinite;
        }
        s.w.clear();
        s.w.resize(m, 0.0);
        let (a, b) = s.out.split_at_mut(m * m);
        let (tol, precision) = (self.config.pivot_tolerance, self.config.precision);
        match solve(a, b, m, (tol, self.det_min), &mut s.w, precision) {
            Solved::Ok => {}
            Solved::Singular => return Status::Singular,
            Solved::NonFinite => return Status::NonFinite,
        }
        if !all_finite(&s.w) {
            return Status::NonFinite;
        }
        Status::Ok
    }

    /// `Psi(x)`; NaN for a non-finite state or a slice of the wrong length.
    pub fn certificate(&self, x: &[f64]) -> f64 {
        self.certificate_with(x, &mut Scratch::default())
    }

    /// [`LoweredLaw::certificate`] with caller-provided buffers.
    pub fn certificate_with(&self, x: &[f64], s: &mut Scratch) -> f64 {
        if x.len() != self.nx() || !self.state_finite(x) {
            return f64::NAN;
        }
        let mut out = [0.0];
        match self.certificate_flat.eval(x, &mut out, &mut s.regs) {
            Ok(()) => out[0],
            Err(_) => f64::NAN,
        }
    }

    /// `eta(x)` into `out`; all NaN for a non-finite state or wrong lengths.
    pub fn eta(&self, x: &[f64], out: &mut [f64]) {
        if x.len() != self.nx() || !self.state_finite(x) {
            out.fill(f64::NAN);
            return;
        }
        if self.eta.eval(x, out, &mut Vec::new()).is_err() {
            out.fill(f64::NAN);
        }
    }
}

impl LoweredLaw {
    /// Whether every state is finite in the law's precision (a double
    /// beyond the float range is infinite for single-precision code).
    fn state_finite(&self, x: &[f64]) -> bool {
        let p = self.config.precision;
        x.iter().all(|&v| p.round(v).is_finite())
    }
}

fn lower_all(low: &mut CasLowerer, b: &mut Builder, ids: &[Id]) -> Result<Vec<Reg>, CodegenError> {
    ids.iter().map(|&id| low.lower(b, id)).collect()
}

/// The threshold for a proven clearance `|det A(x)| >= d` on the certified
/// set: `d / 2`. No state of the set is then reported singular while the
/// computed determinant is within `d / 2` of the exact one (rounding errors
/// of the code are many orders smaller on the shipped laws), and a state
/// outside it with a determinant below `d / 2` gets status 1 instead of an
/// input the certificate says nothing about.
/// Without a positive clearance, `default`.
fn det_threshold(clearance: Option<f64>, default: f64) -> f64 {
    match clearance {
        Some(d) if d.is_finite() && d > 0.0 => d / 2.0,
        _ => default,
    }
}

/// `x` rounded down to `precision`, so that the generated code's test is
/// never stricter than the stated threshold.
fn round_down(x: f64, precision: Precision) -> f64 {
    match precision {
        Precision::Double => x,
        Precision::Single => {
            let f = x as f32;
            f64::from(if f64::from(f) > x { f.next_down() } else { f })
        }
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}
