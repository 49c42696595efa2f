//! The synthesised controller as a closed loop for the simulator: the same
//! lowered control law the generated code computes, the dynamics and output
//! map lowered the same way, and the sets as polynomials.

use rasp_cas::{Cas, Id};
use rasp_codegen::{Certification, ControlLaw, FlatProgram, LoweredLaw, Scratch, Status, lower};
use rasp_poly::{F64Poly, Poly};
use rasp_sim::{ClosedLoop, ControlStatus};
use rasp_synth::Synthesis;
use std::cell::RefCell;

/// Per-thread buffers, so that no evaluation allocates: the simulator
/// calls these millions of times from every Monte Carlo thread.
#[derive(Default)]
struct Buffers {
    /// Register file of the compiled programs.
    regs: Vec<f64>,
    /// `(x, u)` or `(x, xdot)`, the inputs of the dynamics and of the rate.
    joined: Vec<f64>,
    /// The law's buffers.
    law: Scratch,
}

thread_local! {
    static BUFFERS: RefCell<Buffers> = RefCell::new(Buffers::default());
}

/// Evaluates `p` at `(a, b)` joined (`b` may be empty) into `out`; NaN on
/// an arity mismatch.
fn run(p: &FlatProgram, (a, b): (&[f64], &[f64]), out: &mut [f64]) {
    BUFFERS.with(|s| {
        let s = &mut *s.borrow_mut();
        s.joined.clear();
        s.joined.extend_from_slice(a);
        s.joined.extend_from_slice(b);
        if p.eval(&s.joined, out, &mut s.regs).is_err() {
            out.iter_mut().for_each(|v| *v = f64::NAN);
        }
    });
}

/// The control law of a synthesis, ready for code generation.
pub fn control_law<'a>(s: &'a Synthesis, name: &str, source: &str) -> Option<ControlLaw<'a>> {
    let b = s.backstep.as_ref()?;
    let certified = if s.certified {
        Certification::Certified {
            note: rasp_synth::internal::certified_note(s.internal.as_ref()),
        }
    } else {
        Certification::NotCertified {
            reason: s.reason.clone().unwrap_or_default(),
        }
    };
    Some(ControlLaw::from_system(
        &s.cas,
        &s.analysis.system,
        (b.v.clone(), b.certificate.clone()),
        (name.to_string(), source.to_string()),
        certified,
    ))
}

/// A synthesised closed loop.
#[derive(Clone)]
pub struct Loop {
    law: LoweredLaw,
    xdot: FlatProgram,
    /// The disturbance fields `p_k(x)`, flattened disturbance by disturbance.
    disturbances: Option<FlatProgram>,
    outputs: FlatProgram,
    rate: FlatProgram,
    psi: F64Poly,
    phi: F64Poly,
    guide: Option<F64Poly>,
    marks: Vec<Vec<f64>>,
    k1: Vec<F64Poly>,
    lambda: f64,
    nx: usize,
    nu: usize,
    names: Vec<String>,
    state_names: Vec<String>,
}

impl Loop {
    /// Lowers everything the simulator needs from a synthesis (which must
    /// have a controller); `cas` gains the closed-loop expressions.
    pub fn new(s: &mut Synthesis, law: LoweredLaw) -> Result<Loop, String> {
        let controller = s.controller.clone().ok_or("no controller")?;
        let design = s.design.clone().ok_or("no design")?;
        let a = &s.analysis.system;
        let cas: &mut Cas = &mut s.cas;
        let (states, inputs) = (a.states.clone(), a.inputs.clone());
        let xdot: Vec<Id> = (0..states.len())
            .map(|i| {
                let mut terms = vec![a.f[i]];
                for (j, &u) in inputs.iter().enumerate() {
                    terms.push(cas.mul(a.g[j][i], u));
                }
                cas.sum(&terms)
            })
            .collect();
        let grad = cas.gradient(controller.certificate, &states);
        let rate_syms: Vec<Id> = (0..states.len())
            .map(|i| cas.symbol(&format!("__rasp_xdot{i}")))
            .collect();
        let prods: Vec<Id> = grad
            .iter()
            .zip(&rate_syms)
            .map(|(&g, &d)| cas.mul(g, d))
            .collect();
        let rate = cas.sum(&prods);
        let all: Vec<Id> = states.iter().chain(&inputs).copied().collect();
        let with_rates: Vec<Id> = states.iter().chain(&rate_syms).copied().collect();
        let err = |e: rasp_codegen::CodegenError| e.to_string();
        let flat = |p: rasp_codegen::Program| FlatProgram::new(&p);
        let fields: Vec<Id> = a.p.iter().flatten().copied().collect();
        let disturbances = if fields.is_empty() {
            None
        } else {
            Some(lower(cas, &fields, &states).map(flat).map_err(err)?)
        };
        Ok(Loop {
            xdot: lower(cas, &xdot, &all).map(flat).map_err(err)?,
            disturbances,
            outputs: lower(cas, &a.h, &states).map(flat).map_err(err)?,
            rate: lower(cas, &[rate], &with_rates).map(flat).map_err(err)?,
            law,
            psi: s.analysis.psi.to_f64_poly(),
            phi: s.analysis.phi.to_f64_poly(),
            guide: s.guide.is_some().then(|| s.guiding.to_f64_poly()),
            marks: s
                .psi_obstructions
                .critical_points
                .iter()
                .map(|p| p.y.clone())
                .collect(),
            // The design's k1: the certified one times the model's k1_scale.
            k1: design.k1.iter().map(Poly::to_f64_poly).collect(),
            lambda: num_traits::ToPrimitive::to_f64(&design.lambda).unwrap_or(0.0),
            nx: states.len(),
            nu: inputs.len(),
            names: a.output_names.clone(),
            state_names: states
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    cas.symbol_name(x)
                        .map_or_else(|| format!("x{}", i + 1), str::to_string)
                })
                .collect(),
        })
    }

    /// The lowered control law.
    pub fn law(&self) -> &LoweredLaw {
        &self.law
    }

    /// The same loop with every program interpreted instead of run as
    /// native code (`bench --sim` measures the two in one process).
    pub fn without_native(&self) -> Loop {
        Loop {
            law: self.law.without_native(),
            xdot: self.xdot.without_native(),
            disturbances: self.disturbances.as_ref().map(FlatProgram::without_native),
            outputs: self.outputs.without_native(),
            rate: self.rate.without_native(),
            ..self.clone()
        }
    }
}

impl ClosedLoop for Loop {
    fn nx(&self) -> usize {
        self.nx
    }
    fn nu(&self) -> usize {
        self.nu
    }
    fn ny(&self) -> usize {
        self.names.len()
    }
    fn control(&self, x: &[f64], u: &mut [f64]) -> ControlStatus {
        let status = BUFFERS.with(|s| self.law.control_with(x, u, &mut s.borrow_mut().law));
        match status {
            // Outside the certified level set u is still the law's input.
            Status::Ok | Status::Outside => ControlStatus::Ok,
            Status::Singular => ControlStatus::Singular,
            Status::NonFinite => ControlStatus::NonFinite,
        }
    }
    fn dynamics(&self, x: &[f64], u: &[f64], xdot: &mut [f64]) {
        run(&self.xdot, (x, u), xdot);
    }
    fn outputs(&self, x: &[f64], y: &mut [f64]) {
        run(&self.outputs, (x, &[]), y);
    }
    fn nd(&self) -> usize {
        self.disturbances
            .as_ref()
            .map_or(0, |p| p.n_outputs() / self.nx.max(1))
    }
    fn disturbance_fields(&self, x: &[f64], p: &mut [f64]) {
        match &self.disturbances {
            Some(prog) => run(prog, (x, &[]), p),
            None => p.iter_mut().for_each(|v| *v = 0.0),
        }
    }
    fn psi(&self, y: &[f64]) -> f64 {
        self.psi.eval(y)
    }
    fn phi(&self, y: &[f64]) -> f64 {
        self.phi.eval(y)
    }
    fn certificate(&self, x: &[f64]) -> f64 {
        BUFFERS.with(|s| self.law.certificate_with(x, &mut s.borrow_mut().law))
    }
    fn certificate_rate(&self, x: &[f64], xdot: &[f64]) -> f64 {
        let mut out = [0.0];
        run(&self.rate, (x, xdot), &mut out);
        out[0]
    }
    fn lambda(&self) -> f64 {
        self.lambda
    }
    fn k1(&self, y: &[f64], v: &mut [f64]) {
        for (vi, k) in v.iter_mut().zip(&self.k1) {
            *vi = k.eval(y);
        }
    }
    fn guide(&self, y: &[f64]) -> Option<f64> {
        self.guide.as_ref().map(|g| g.eval(y))
    }
    fn obstruction_points(&self) -> Vec<Vec<f64>> {
        self.marks.clone()
    }
    fn state_name(&self, i: usize) -> String {
        self.state_names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("x{}", i + 1))
    }
    fn output_name(&self, i: usize) -> String {
        self.names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("y{}", i + 1))
    }
}
