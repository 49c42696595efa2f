//! What `rasp check` learns from a model: affine extraction, vector relative
//! degree, chain coordinates, decoupling matrix, drift and their verdicts.

use rasp_dsl::{Model, OutputFn, Span};
use rasp_poly::Poly;

use crate::cas::Cas;
use crate::error::CasError;
use crate::lower::Site;
use crate::node::Id;
pub use crate::warning::CasWarning;
use crate::zero::{ZeroConfig, ZeroVerdict};

/// Expressions whose tree is larger than this are not printed in full.
pub const TEXT_LIMIT: u64 = 4000;

/// Trees larger than this are not handed to `simplify` (it would give up anyway).
const SIMPLIFY_TREE_LIMIT: u64 = 50_000;

/// A control-affine system given as DAG ids (what [`analyse_system`] needs).
#[derive(Clone, Debug)]
pub struct ControlSystem {
    /// State symbols.
    pub states: Vec<Id>,
    /// Input symbols.
    pub inputs: Vec<Id>,
    /// Disturbance symbols (they enter affinely; the nominal system has them zero).
    pub disturbances: Vec<Id>,
    /// `xdot[i]`, full right-hand sides (affine in the inputs and disturbances).
    pub xdot: Vec<Id>,
    /// Output names, in order.
    pub output_names: Vec<String>,
    /// Output maps `h_i(x)`.
    pub h: Vec<Id>,
    /// Where each right-hand side `xdot[i]` is written (for diagnostics), if known.
    pub xdot_spans: Vec<Option<Span>>,
    /// Where each output's expression is written, if known.
    pub output_spans: Vec<Option<Span>>,
}

/// The analysis of the dynamics alone.
#[derive(Clone, Debug)]
pub struct SystemAnalysis {
    /// State symbols.
    pub states: Vec<Id>,
    /// Input symbols.
    pub inputs: Vec<Id>,
    /// Output names.
    pub output_names: Vec<String>,
    /// Drift `f(x) = xdot at u = 0`.
    pub f: Vec<Id>,
    /// Input fields: `g[j][i] = d xdot_i / d u_j`.
    pub g: Vec<Vec<Id>>,
    /// Disturbance symbols.
    pub disturbances: Vec<Id>,
    /// Disturbance fields: `p[k][i] = d xdot_i / d w_k`.
    pub p: Vec<Vec<Id>>,
    /// Output maps.
    pub h: Vec<Id>,
    /// Vector relative degree, output order.
    pub gamma: Vec<u32>,
    /// Chain coordinates `eta[i][l] = L_f^l h_i`, `l = 0 .. gamma_i - 1`.
    pub eta: Vec<Vec<Id>>,
    /// Decoupling matrix `a[i][j] = L_{g_j} L_f^{gamma_i - 1} h_i`.
    pub a: Vec<Vec<Id>>,
    /// Drift terms `alpha[i] = L_f^{gamma_i} h_i`.
    pub alpha: Vec<Id>,
    /// `det A(x)`.
    pub det_a: Id,
    /// `det A(x)` simplified, as text in the language syntax.
    pub det_a_text: String,
    /// Warnings (singular set, internal dynamics, poles, sets).
    pub warnings: Vec<CasWarning>,
    /// How `det A(x) != 0` everywhere was proven, when it was.
    pub nonsingular: Option<String>,
    /// `n - sum gamma`.
    pub internal_dynamics_dim: usize,
}

/// Everything `rasp check` reports about a model.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The analysis of the dynamics (relative degree, `A(x)`, verdicts).
    pub system: SystemAnalysis,
    /// Output symbols (variables of the set polynomials).
    pub outputs: Vec<Id>,
    /// Safe set polynomial `psi(y)` (nvars = number of outputs).
    pub psi: Poly,
    /// Target polynomial `phi(y)`.
    pub phi: Poly,
    /// Guide polynomial, if the model gives one.
    pub guide: Option<Poly>,
    /// Domain facts `d(y) >= 0`.
    pub domain: Vec<Poly>,
}

/// Lowers a model and analyses it; collects every error it can.
pub fn analyse(model: &Model, cas: &mut Cas) -> Result<Analysis, Vec<CasError>> {
    let low = cas.lower_model(model);
    let sys = ControlSystem {
        states: low.states.clone(),
        inputs: low.inputs.clone(),
        disturbances: low.disturbances.clone(),
        xdot: low.xdot.clone(),
        output_names: model.outputs.iter().map(|o| o.0.name.clone()).collect(),
        h: low.h.clone(),
        xdot_spans: spans_or_none(&model.spans.dynamics, model.states.len()),
        output_spans: spans_or_none(&model.spans.outputs, model.outputs.len()),
    };
    let mut errors: Vec<CasError> = low
        .undefined
        .iter()
        .map(|(site, reason)| {
            let (what, span) = match *site {
                Site::Let(i) => (
                    format!("`{}`", model.lets[i].name),
                    Some(model.lets[i].span),
                ),
                Site::Dynamics(i) => (
                    format!("der({})", model.states[i].name),
                    sys.xdot_spans.get(i).copied().flatten(),
                ),
                Site::Output(i) => (
                    format!("the output {}", model.outputs[i].0.name),
                    sys.output_spans.get(i).copied().flatten(),
                ),
            };
            CasError::Undefined {
                what,
                reason: Some(*reason),
                span,
            }
        })
        .collect();
    if !errors.is_empty() {
        return Err(errors);
    }
    let poly = |cas: &mut Cas, of: &OutputFn, errors: &mut Vec<CasError>| {
        let id = cas.lower_output_expr(&of.expr, &low.outputs);
        let p = cas.to_poly(id, &low.outputs);
        if p.is_none() {
            errors.push(CasError::NotPolynomial {
                name: of.name.clone(),
                span: Some(of.span),
            });
        }
        p.unwrap_or_else(|| Poly::zero(low.outputs.len()))
    };
    let psi = poly(cas, &model.safe, &mut errors);
    let phi = poly(cas, &model.target, &mut errors);
    let guide = model.guide.as_ref().map(|gd| poly(cas, gd, &mut errors));
    let domain = model
        .domain
        .iter()
        .map(|d| poly(cas, d, &mut errors))
        .collect();
    let mut sys = match analyse_system(cas, &sys) {
        Ok(s) if errors.is_empty() => s,
        Ok(_) => return Err(errors),
        Err(mut e) => {
            e.extend(errors);
            return Err(e);
        }
    };
    let mut analysis = Analysis {
        system: sys.clone(),
        outputs: low.outputs,
        psi,
        phi,
        guide,
        domain,
    };
    sys.warnings.extend(crate::poles::pole_warnings(
        cas, model, &analysis, &low.xdot,
    ));
    sys.warnings
        .extend(crate::target::target_warnings(cas, model, &analysis));
    analysis.system = sys;
    Ok(analysis)
}

/// Model spans as optional spans, `None` where the model has none (a model built by hand).
fn spans_or_none(spans: &[Span], n: usize) -> Vec<Option<Span>> {
    (0..n).map(|i| spans.get(i).copied()).collect()
}

/// The smallest span covering all given spans (`None` if there is none).
pub(crate) fn covering(spans: &[Option<Span>]) -> Option<Span> {
    let spans: Vec<Span> = spans.iter().flatten().copied().collect();
    let start = spans.iter().map(|s| s.start).min()?;
    let end = spans.iter().map(|s| s.end).max()?;
    Some(Span { start, end })
}

/// Affine extraction, relative degree, decoupling matrix and verdicts.
#[allow(clippy::needless_range_loop)] // (state, input, input) triples by index
pub fn analyse_system(cas: &mut Cas, sys: &ControlSystem) -> Result<SystemAnalysis, Vec<CasError>> {
    let cfg = ZeroConfig::default();
    let n = sys.states.len();
    let m = sys.inputs.len();
    let state_name =
        |cas: &Cas, i: usize| cas.symbol_name(sys.states[i]).unwrap_or("?").to_string();
    // The inputs, then the disturbances: the system must be affine in all.
    let all: Vec<Id> = sys
        .inputs
        .iter()
        .chain(&sys.disturbances)
        .copied()
        .collect();
    let input_name = |cas: &Cas, j: usize| cas.symbol_name(all[j]).unwrap_or("?").to_string();
    let among = if sys.disturbances.is_empty() {
        "inputs"
    } else {
        "inputs and disturbances"
    };
    let mut errors = Vec::new();
    let undefined = cas.undefined();
    for (i, &x) in sys.xdot.iter().enumerate() {
        if cas.reachable(&[x]).contains(&undefined) {
            errors.push(CasError::Undefined {
                what: format!("der({})", state_name(cas, i)),
                reason: None,
                span: sys.xdot_spans.get(i).copied().flatten(),
            });
        }
    }
    for (i, &h) in sys.h.iter().enumerate() {
        if cas.reachable(&[h]).contains(&undefined) {
            errors.push(CasError::Undefined {
                what: format!("output {}", sys.output_names[i]),
                reason: None,
                span: sys.output_spans.get(i).copied().flatten(),
            });
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }

    // Affine extraction: f at u = 0 and w = 0, g_j = d xdot / d u_j,
    // p_k = d xdot / d w_k, and every second derivative in the inputs and
    // disturbances must vanish identically.
    let zero_inputs: Vec<(Id, Id)> = all.iter().map(|&u| (u, cas.zero())).collect();
    let f = cas.subst(&sys.xdot, &zero_inputs);
    let raw_g: Vec<Vec<Id>> = all
        .iter()
        .map(|&u| sys.xdot.iter().map(|&x| cas.deriv(x, u)).collect())
        .collect();
    let mut second = Vec::new();
    for i in 0..n {
        for j in 0..all.len() {
            for k in j..all.len() {
                second.push((i, j, k, cas.deriv(raw_g[j][i], all[k])));
            }
        }
    }
    let ids: Vec<Id> = second.iter().map(|s| s.3).collect();
    let verdicts = cas.zero_test_many(&ids, &cfg);
    let mut bad_state = vec![false; n];
    for ((i, j, k, _), v) in second.iter().zip(&verdicts) {
        let what = || {
            format!(
                "the second derivative of der({}) in the inputs",
                state_name(cas, *i)
            )
        };
        match v {
            ZeroVerdict::Zero { .. } => {}
            ZeroVerdict::NonZero { .. } if !bad_state[*i] => {
                bad_state[*i] = true;
                errors.push(CasError::NotAffine {
                    among,
                    state: state_name(cas, *i),
                    inputs: (input_name(cas, *j), input_name(cas, *k)),
                    span: sys.xdot_spans.get(*i).copied().flatten(),
                });
            }
            ZeroVerdict::NonZero { .. } => {}
            ZeroVerdict::Undetermined { reason } => errors.push(CasError::Undetermined {
                what: what(),
                reason: reason.clone(),
                span: sys.xdot_spans.get(*i).copied().flatten(),
            }),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let mut g: Vec<Vec<Id>> = raw_g
        .iter()
        .map(|col| cas.subst(col, &zero_inputs))
        .collect();
    let p = g.split_off(m);

    // Relative degree, chains, decoupling matrix and drift.
    let mut gamma = Vec::new();
    let mut eta = Vec::new();
    let mut a = Vec::new();
    let mut alpha = Vec::new();
    for (i, &h) in sys.h.iter().enumerate() {
        let mut p = h;
        let mut chain = vec![h];
        let mut found = false;
        for r in 1..=n.max(1) {
            let row: Vec<Id> = g.iter().map(|gj| cas.lie(p, &sys.states, gj)).collect();
            let verdicts = cas.zero_test_many(&row, &cfg);
            if let Some(v) = verdicts
                .iter()
                .find(|v| matches!(v, ZeroVerdict::Undetermined { .. }))
            {
                let reason = match v {
                    ZeroVerdict::Undetermined { reason } => reason.clone(),
                    _ => String::new(),
                };
                errors.push(CasError::Undetermined {
                    what: format!("L_g L_f^{} {}", r - 1, sys.output_names[i]),
                    reason,
                    span: sys.output_spans.get(i).copied().flatten(),
                });
                break;
            }
            if verdicts.iter().any(|v| v.is_nonzero()) {
                let row: Vec<Id> = row
                    .iter()
                    .zip(&verdicts)
                    .map(|(&e, v)| if v.is_zero() { cas.zero() } else { e })
                    .collect();
                gamma.push(r as u32);
                a.push(row);
                alpha.push(cas.lie(p, &sys.states, &f));
                eta.push(chain.clone());
                found = true;
                break;
            }
            if r < n {
                p = cas.lie(p, &sys.states, &f);
                chain.push(p);
            }
        }
        if !found
            && !errors
                .iter()
                .any(|e| matches!(e, CasError::Undetermined { .. }))
        {
            errors.push(CasError::RelativeDegreeNotReached {
                output: sys.output_names[i].clone(),
                n,
                span: sys.output_spans.get(i).copied().flatten(),
            });
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    if a.len() != m {
        return Err(vec![CasError::Shape(format!(
            "{} outputs for {} inputs",
            a.len(),
            m
        ))]);
    }
    let det_a = cas.det(&a).map_err(|e| vec![e])?;
    let det_verdict = cas.zero_test_many(&[det_a], &cfg).remove(0);
    let shown = cas.display(det_a);
    match det_verdict {
        ZeroVerdict::Zero { .. } => {
            let matrix = a
                .iter()
                .map(|r| r.iter().map(|&e| cas.display(e).text).collect())
                .collect();
            return Err(vec![CasError::RelativeDegreeNotDefined {
                matrix,
                det: "0".into(),
                span: covering(&sys.output_spans),
            }]);
        }
        ZeroVerdict::Undetermined { reason } => {
            return Err(vec![CasError::Undetermined {
                what: "det A(x)".into(),
                reason,
                span: covering(&sys.output_spans),
            }]);
        }
        ZeroVerdict::NonZero { .. } => {}
    }
    let mut warnings = Vec::new();
    let outputs_span = covering(&sys.output_spans);
    let nonsingular = crate::nonsingular::prove_nonzero(cas, det_a, &sys.states);
    match &shown.singular_set {
        _ if nonsingular.is_some() => {}
        Some(eq) => warnings.push(CasWarning::Singular {
            equation: eq.clone(),
            span: outputs_span,
        }),
        None if shown.never_zero => {}
        None => {
            // Too large to simplify: warn unless det A is constant.
            let grads = cas.gradient(det_a, &sys.states);
            let constant = cas.zero_test_many(&grads, &cfg).iter().all(|v| v.is_zero());
            if !constant {
                warnings.push(CasWarning::MaybeSingular {
                    dag_nodes: cas.dag_size(&[det_a]),
                    printed: !shown.text.starts_with("<expression of"),
                    span: outputs_span,
                });
            }
        }
    }
    let sum: usize = gamma.iter().map(|&k| k as usize).sum();
    let internal_dynamics_dim = n.saturating_sub(sum);
    if internal_dynamics_dim > 0 {
        let coordinates: Vec<Id> = eta.iter().flatten().copied().collect();
        let used = cas.reachable(&coordinates);
        let outside: Vec<usize> = (0..n).filter(|i| !used.contains(&sys.states[*i])).collect();
        let span = outside
            .first()
            .and_then(|&i| sys.xdot_spans.get(i).copied().flatten())
            .or(outputs_span);
        warnings.push(CasWarning::InternalDynamics {
            dim: internal_dynamics_dim,
            outside: outside.iter().map(|&i| state_name(cas, i)).collect(),
            span,
        });
    }
    Ok(SystemAnalysis {
        states: sys.states.clone(),
        inputs: sys.inputs.clone(),
        output_names: sys.output_names.clone(),
        f,
        g,
        disturbances: sys.disturbances.clone(),
        p,
        h: sys.h.clone(),
        gamma,
        eta,
        a,
        alpha,
        det_a,
        det_a_text: shown.text,
        warnings,
        nonsingular,
        internal_dynamics_dim,
    })
}

/// Text of an expression for people, with where it vanishes.
#[derive(Clone, Debug)]
pub struct Shown {
    /// The simplified form when small enough, else the DAG form, else a size note.
    pub text: String,
    /// `numerator = 0`, when the simplified numerator is not constant and not
    /// visibly positive.
    pub singular_set: Option<String>,
    /// Whether the simplified numerator visibly never vanishes.
    pub never_zero: bool,
}

impl Cas {
    /// A readable text of `id` (simplified if possible, bounded in size).
    pub fn display(&mut self, id: Id) -> Shown {
        let tree = self.tree_size(&[id]);
        let simplified = if tree <= SIMPLIFY_TREE_LIMIT {
            self.simplify(id)
        } else {
            None
        };
        let (best, singular_set, never_zero) = match simplified {
            Some(s) => {
                let best = if self.tree_size(&[s.id]) <= tree {
                    s.id
                } else {
                    id
                };
                let num_const = self.as_const(s.numerator).is_some();
                let eq = (!num_const && !s.numerator_never_zero).then(|| {
                    if self.tree_size(&[s.monic_numerator]) <= TEXT_LIMIT {
                        format!("{} = 0", self.to_text(s.monic_numerator))
                    } else {
                        format!(
                            "an expression of {} DAG nodes vanishes",
                            self.dag_size(&[s.monic_numerator])
                        )
                    }
                });
                (best, eq, num_const || s.numerator_never_zero)
            }
            None => (id, None, false),
        };
        let text = if self.tree_size(&[best]) <= TEXT_LIMIT {
            self.to_text(best)
        } else {
            format!(
                "<expression of {} DAG nodes, {} nodes as a tree>",
                self.dag_size(&[best]),
                self.tree_size(&[best])
            )
        };
        Shown {
            text,
            singular_set,
            never_zero,
        }
    }
}
