//! The deployable certificate of a run (`synth --deploy`, or a model with
//! input limits): the level `c` of `Psi`, the proven input bounds and
//! singularity clearance on `S_c` beside the largest values at sampled
//! states, the reach-time bound, and the share of `C_Psi` kept.

use num_traits::ToPrimitive;
use rasp_bound::{Level, Problem};
use rasp_codegen::Status;
use rasp_poly::Q;
use rasp_sim::{ClosedLoop, SimConfig, admissible, candidate};
use serde_json::{Value, json};

use crate::closed_loop::Loop;
use crate::refute::{self, Point};
use crate::synthesis::{Run, revoke};

/// States of `S_c` sampled for the largest input beside each bound, by
/// default.
pub const SAMPLED_STATES: usize = 100_000;

/// Seed of those samples.
pub const SAMPLE_SEED: u64 = 20261216;

/// States of `C_Psi` drawn for the share that `S_c` keeps (its standard
/// error is then at most 0.4 percentage points).
const COVERAGE_STATES: u64 = 15_000;

/// Most box states drawn for them: a thin `C_Psi` (small `mu`) is a small
/// part of the simulation box.
const COVERAGE_MAX_DRAWS: u64 = 4_000_000;

/// First step of the climbs that look for the highest state breaking a
/// limit, as a share of each side of the box that holds `S_c`.
const CLIMB_STEP: f64 = 0.05;

/// One input on the certified level set.
#[derive(Clone, Debug)]
pub struct InputReport {
    /// The input's name.
    pub name: String,
    /// The declared limit.
    pub limit: Option<(f64, f64)>,
    /// Proven bound of `|u_i|`.
    pub bound: f64,
    /// Largest `|u_i|` at the sampled states (generated-code arithmetic).
    pub sampled: f64,
}

/// Seconds of the three parts of one analysis that `rasp bench --deploy`
/// reports.
#[derive(Clone, Copy, Debug, Default)]
pub struct DeployTimes {
    /// Building the bound problem.
    pub problem: f64,
    /// Choosing and proving the level (with limits, after drawing states
    /// of `C_Psi` and searching a refuting state from them).
    pub level: f64,
    /// Sampling the states of `S_c`.
    pub sampling: f64,
}

/// What the generated code states about the level (issue 13).
#[derive(Clone, Debug)]
pub struct Deployed {
    /// The proven level and bounds.
    pub level: Level,
    /// Per input: its limit, proven bound and sampled maximum.
    pub inputs: Vec<InputReport>,
    /// States sampled uniformly from `S_c \ Xr`.
    pub states: Vec<Vec<f64>>,
    /// How long its parts took.
    pub times: DeployTimes,
}

impl Deployed {
    /// What the generated code states: the level, the proven input bounds,
    /// the reach-time bound, the clearance and the run's further `notes`.
    pub fn for_code(&self, notes: Vec<String>) -> rasp_codegen::Deployment {
        rasp_codegen::Deployment {
            level: self.level.level.clone(),
            reach_time_bound: self.level.reach_time_bound,
            input_bounds: self
                .inputs
                .iter()
                .map(|i| rasp_codegen::InputBound {
                    input: i.name.clone(),
                    limit: i.limit,
                    bound: i.bound,
                })
                .collect(),
            clearance: Some(format!(
                "|det A(x)| >= {:.4e} on the certified set",
                self.level.bounds.det_lower
            )),
            det_lower: Some(self.level.bounds.det_lower),
            notes,
        }
    }

    /// The first `n` sampled states of the level set, to simulate from.
    pub fn initial_states(&self, n: usize) -> Vec<Vec<f64>> {
        self.states.iter().take(n).cloned().collect()
    }
}

/// Whether the run asks for the deployment analysis.
pub fn wanted(run: &Run, flag: bool) -> bool {
    let m = &run.loaded.model;
    flag || m.input_limits.iter().any(Option::is_some) || !m.disturbances.is_empty()
}

/// The deployment `rasp emit` carries into the code: limits and
/// disturbances call for it (the code then has its level and status 3, as
/// `synth` writes it), unless `ignore` drops it on purpose; then the second
/// value says what was dropped.
pub fn for_emit(
    run: &mut Run,
    closed: &Loop,
    cfg: Option<&SimConfig>,
    ignore: bool,
) -> (Option<Deployed>, Option<&'static str>) {
    match (wanted(run, false), ignore) {
        (false, _) => (None, None),
        (true, true) => (
            None,
            Some(
                "the emitted law carries no deployment (no certified level, no status 3); its inputs are not proven within the model's limits",
            ),
        ),
        (true, false) => (analyse(run, closed, cfg, SAMPLED_STATES, None), None),
    }
}

/// Chooses and proves the level; adds the report keys. A model whose
/// limits no level meets, or whose level cannot be proven, loses its
/// certificate (exit 3); without limits only the report says why.
pub fn analyse(
    run: &mut Run,
    closed: &Loop,
    cfg: Option<&SimConfig>,
    samples: usize,
    decision_boxes: Option<usize>,
) -> Option<Deployed> {
    if !run.synthesis.certified {
        return None;
    }
    let limits = run.loaded.model.input_limits.clone();
    let has_limits = limits.iter().any(Option::is_some);
    let boxes = rasp_bound::decision_boxes(has_limits, decision_boxes);
    let t0 = std::time::Instant::now();
    let problem = match rasp_synth::deploy::bound_problem(&mut run.synthesis)? {
        Ok(p) => p,
        Err(e) => return fail(run, has_limits, e.to_string(), boxes),
    };
    let mut times = DeployTimes {
        problem: t0.elapsed().as_secs_f64(),
        ..DeployTimes::default()
    };
    let t = std::time::Instant::now();
    let lim_f = limits_f64(&limits);
    let mut c_psi = before_level(closed, cfg, &lim_f);
    let hint = c_psi.as_ref().and_then(CPsi::hint_psi);
    let level = match problem.choose_level_above(&limits, Some(boxes), hint) {
        Ok(l) => l,
        Err(e) => return fail(run, has_limits, e.to_string(), boxes),
    };
    times.level = t.elapsed().as_secs_f64();
    let model = &run.loaded.model;
    let (level, refused) = if problem.nd() > 0 {
        let names: Vec<String> = model.disturbances.iter().map(|w| w.name.clone()).collect();
        let t = crate::disturbance::certify(&problem, level, &names, &model.disturbance_bounds);
        run.report["disturbance_tolerance"] = t.report;
        (t.level, t.refused)
    } else {
        (level, None)
    };
    let t = std::time::Instant::now();
    let states = problem.sample(&level.region, &level.bounds, samples, SAMPLE_SEED);
    times.sampling = t.elapsed().as_secs_f64();
    let sampled = sampled_max(closed, &states, problem.nu());
    let seconds = t0.elapsed().as_secs_f64();
    let inputs: Vec<InputReport> = (0..problem.nu())
        .map(|i| InputReport {
            name: problem.input_names()[i].clone(),
            limit: lim_f[i],
            bound: level.bounds.abs_bound(i),
            sampled: sampled[i].max(level.bounds.abs_sampled(i)),
        })
        .collect();
    if c_psi.is_none() {
        c_psi = cfg.map(|cfg| sample_c_psi(closed, cfg, &lim_f));
    }
    let (coverage, refuted) = match &mut c_psi {
        Some(c_psi) => {
            let (v, refuted) = coverage(closed, c_psi, &level, &lim_f, &states);
            (Some(v), refuted)
        }
        None => (None, None),
    };
    let refuted_above =
        refuted.filter(|&p| p >= level.level.to_f64().unwrap_or(f64::INFINITY) * (1.0 + 1e-9));
    run.report["deployment"] = report(&problem, &level, &inputs, coverage, states.len(), seconds);
    run.report["deployment"]["decision_boxes"] = json!(boxes);
    // Limits that no level meets are the reason, whatever else is missing.
    if let Some(mut miss) = level.miss {
        // The sampled states of S_c are evidence too: the larger factor
        // seen at a state is the one to report.
        let sampled = inputs
            .iter()
            .filter_map(|i| i.limit.map(|(lo, hi)| i.sampled / lo.abs().min(hi.abs())))
            .fold(0.0, f64::max);
        if sampled > miss.at_state.unwrap_or(0.0) && sampled > 1.0 {
            miss.at_state = Some(sampled);
        }
        run.report["deployment"]["limits_miss"]["factor_at_state"] = json!(miss.at_state);
        revoke(run, miss_sentence(&level.level, &miss));
        return None;
    }
    // The proof is rigorous without samples, but "certified" also means the
    // generated law was seen to agree with it in floating point on S_c.
    if states.is_empty() {
        revoke(
            run,
            "no state of S_c was found by sampling the boxes the bound search kept, so the proven bounds could not be checked against the generated law".into(),
        );
        return None;
    }
    // A sampled input above its proven bound would be a defect of the proof
    // or of the generated arithmetic: never certify past it.
    if let Some(i) = inputs.iter().find(|i| i.sampled > i.bound * (1.0 + 1e-9)) {
        let why = format!(
            "input {} reaches {:.6e} at a sampled state of S_c, above its proven bound {:.6e}",
            i.name, i.sampled, i.bound
        );
        revoke(run, why);
        return None;
    }
    if let Some(why) = refused {
        revoke(run, why);
        return None;
    }
    // A state of S_c where the law breaks a limit contradicts the proof,
    // like a sampled input above its bound.
    if let Some(psi) = refuted_above {
        let why = format!(
            "a local search found a state with Psi = {psi:.6e}, in S_c, where the generated law breaks an input limit or meets the singular set"
        );
        revoke(run, why);
        return None;
    }
    Some(Deployed {
        level,
        inputs,
        states,
        times,
    })
}

/// Why no level meets the limits, with both factors: the one a state of
/// `S_c` shows (no proof can pass it) and the proven one.
fn miss_sentence(c: &Q, miss: &rasp_bound::Miss) -> String {
    let c = rasp_poly::q_to_string(c);
    match miss.at_state {
        Some(f) => format!(
            "the input limits hold on no level of Psi: at the highest level tried, c = {c}, the law needs {f:.3} times an input's limit at a state of S_c (found by sampling and search: no level up to it can be proven), and the proven bounds there reach {:.3} times the limits",
            miss.proven
        ),
        None => format!(
            "the input limits are not proven on any level of Psi: at the highest level tried, c = {c}, the proven bounds reach {:.3} times the limits, and no state breaking them was found (more --decision-boxes may prove a level)",
            miss.proven
        ),
    }
}

/// The deployment in one line for the terminal.
pub fn summary_line(d: &Value) -> String {
    if let Some(e) = d.get("error").and_then(Value::as_str) {
        return format!("deployment: no level proven: {e}\n");
    }
    let bounds: Vec<String> = d["input_bounds"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|b| {
            let limit = b["limit"]
                .as_array()
                .map(|l| {
                    let f = |v: &Value| v.as_f64().map_or("?".into(), |x| format!("{x}"));
                    format!(", limits [{}, {}]", f(&l[0]), f(&l[1]))
                })
                .unwrap_or_default();
            format!(
                "|{}| <= {:.4e} (sampled {:.4e}{limit})",
                b["input"].as_str().unwrap_or("?"),
                b["bound"].as_f64().unwrap_or(f64::NAN),
                b["sampled_max"].as_f64().unwrap_or(f64::NAN)
            )
        })
        .collect();
    let share = d["coverage_of_c_psi"]["share"].as_f64();
    let ceiling = &d["coverage_of_c_psi"]["ceiling"];
    let most = match (ceiling["refuted_level"].as_f64(), ceiling["share"].as_f64()) {
        (Some(_), Some(s)) => format!(" (no level of this law keeps more than {:.1}%)", 100.0 * s),
        (None, Some(_)) => " (no state found refutes a lower level)".to_string(),
        _ => String::new(),
    };
    let number = |v: &Value, f: &dyn Fn(f64) -> String| {
        v.as_f64()
            .filter(|x| x.is_finite())
            .map_or("not proven".to_string(), f)
    };
    let clearance = number(&d["singularity_clearance"]["proven_lower_bound"], &|x| {
        format!(">= {x:.4e}")
    });
    let reach = number(&d["reach_time_bound"], &|x| format!("within {x:.4e}"));
    let level = d["level"].as_str().unwrap_or("?");
    if d["limits_met"] == json!(false) {
        return format!(
            "deployment: no level proven: the input limits are not met; at the highest level tried, c = {level}, the proven bounds are {}\n",
            bounds.join(", ")
        );
    }
    format!(
        "deployment: level c = {level}, proven on S_c: {}, |det A| {clearance}, target {reach}; S_c holds {} of the sampled C_Psi{most}\n",
        bounds.join(", "),
        share.map_or("an unknown share".to_string(), |s| format!(
            "{:.1}%",
            100.0 * s
        )),
    )
}

fn fail(run: &mut Run, has_limits: bool, why: String, boxes: usize) -> Option<Deployed> {
    run.report["deployment"] = json!({ "error": why, "decision_boxes": boxes });
    let declared = run
        .loaded
        .model
        .disturbance_bounds
        .iter()
        .any(Option::is_some);
    if has_limits || declared {
        revoke(run, format!("the input limits cannot be proven: {why}"));
    }
    None
}

/// Largest `|u_i|` of the generated law at the states (status 0 only).
fn sampled_max(closed: &Loop, states: &[Vec<f64>], nu: usize) -> Vec<f64> {
    let mut best = vec![0.0f64; nu];
    let mut u = vec![0.0; nu];
    for x in states {
        if closed.law().control(x, &mut u) == Status::Ok {
            for (b, v) in best.iter_mut().zip(&u) {
                *b = b.max(v.abs());
            }
        }
    }
    best
}

/// The declared limits in doubles.
pub fn limits_f64(limits: &[Option<(Q, Q)>]) -> Vec<Option<(f64, f64)>> {
    limits
        .iter()
        .map(|l| {
            l.as_ref().map(|(a, b)| {
                (
                    a.to_f64().unwrap_or(f64::NAN),
                    b.to_f64().unwrap_or(f64::NAN),
                )
            })
        })
        .collect()
}

/// States of `C_Psi` drawn from the simulation box, the inputs' sizes
/// there, and the highest refuting state a local search finds from them
/// (with limits), before any level is chosen.
pub struct CPsi {
    sampled: Vec<Point>,
    abs_u: Vec<Vec<f64>>,
    draws: u64,
    /// The highest refuting state found, with limits.
    hint: Option<Point>,
}

impl CPsi {
    /// `Psi` at the highest refuting state found, the level search's hint.
    pub fn hint_psi(&self) -> Option<f64> {
        self.hint.as_ref().map(|p| p.psi)
    }
}

/// With limits, the states of `C_Psi` drawn before the level search (see
/// `sample_c_psi`), whose highest state found breaking a limit starts
/// the search above it; `None` without limits or a simulation box, where
/// they are drawn after it, for the coverage only.
pub fn before_level(
    closed: &Loop,
    cfg: Option<&SimConfig>,
    limits: &[Option<(f64, f64)>],
) -> Option<CPsi> {
    let has_limits = limits.iter().any(Option::is_some);
    cfg.filter(|_| has_limits)
        .map(|cfg| sample_c_psi(closed, cfg, limits))
}

/// Draws [`COVERAGE_STATES`] states of `C_Psi` in the simulation box and,
/// with limits, climbs from them to the highest state where the law
/// breaks one ([`refute::highest`], steps a share of the spread of the
/// states drawn): the level search starts above it.
fn sample_c_psi(closed: &Loop, cfg: &SimConfig, limits: &[Option<(f64, f64)>]) -> CPsi {
    let nu = limits.len();
    let (mut draws, mut u) = (0u64, vec![0.0; nu]);
    let mut sampled: Vec<Point> = Vec::new();
    let mut abs_u: Vec<Vec<f64>> = vec![Vec::new(); nu];
    while (sampled.len() as u64) < COVERAGE_STATES && draws < COVERAGE_MAX_DRAWS {
        let x = candidate(&cfg.bounds, SAMPLE_SEED, draws);
        draws += 1;
        if !admissible(closed, &x) {
            continue;
        }
        if refute::ratio(closed, &x, limits, &mut u).is_finite() {
            for (s, v) in abs_u.iter_mut().zip(&u) {
                s.push(v.abs());
            }
        }
        let psi = closed.certificate(&x);
        sampled.push(Point { psi, state: x });
    }
    let hint = limits.iter().any(Option::is_some).then(|| {
        let spread: Vec<f64> = (0..closed.nx())
            .map(|k| {
                let (lo, hi) = sampled
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                        (a.min(p.state[k]), b.max(p.state[k]))
                    });
                match hi - lo {
                    w if w > 0.0 && w.is_finite() => CLIMB_STEP * w,
                    _ => CLIMB_STEP,
                }
            })
            .collect();
        refute::highest(closed, &sampled, limits, &spread)
    });
    CPsi {
        sampled,
        abs_u,
        draws,
        hint: hint.flatten(),
    }
}

/// Share of the sampled `C_Psi` states (of the simulation box, outside
/// the target) that lie in `S_c`; beside it what the same states say of
/// every level of this law: the 90th percentile of each input over
/// `C_Psi`, and the ceiling, the share of `C_Psi` above the highest level
/// refuted by a state where the law breaks a limit or meets the singular
/// set: found by local searches from these states and from the states
/// `on_level` of `S_c` ([`refute::highest`]), or the level search's
/// witness. No level of this law keeps more, so the ceiling shows whether
/// the level is set by the law or by the proof. Also the `Psi` of that
/// refuting state, when one was found.
fn coverage(
    closed: &Loop,
    c_psi: &mut CPsi,
    level: &Level,
    limits: &[Option<(f64, f64)>],
    on_level: &[Vec<f64>],
) -> (Value, Option<f64>) {
    let CPsi {
        sampled,
        abs_u,
        draws,
        hint,
    } = c_psi;
    let draws = *draws;
    let n = sampled.len();
    let scale: Vec<f64> = level
        .region
        .x
        .iter()
        .map(|i| match i.width() {
            w if w > 0.0 && w.is_finite() => CLIMB_STEP * w,
            _ => CLIMB_STEP,
        })
        .collect();
    let mut starts: Vec<Point> = on_level
        .iter()
        .map(|x| Point {
            psi: closed.certificate(x),
            state: x.clone(),
        })
        .collect();
    starts.extend_from_slice(sampled);
    let t0 = std::time::Instant::now();
    let climbed = refute::highest(closed, &starts, limits, &scale)
        .map(|w| (w, "a local search from sampled states"));
    let search_seconds = t0.elapsed().as_secs_f64();
    let searched = level.refuted.as_ref().map(|r| {
        let w = Point {
            psi: r.psi,
            state: r.state.clone(),
        };
        (w, "the level search's witness")
    });
    // The state the level search started above, found the same way.
    let before = hint
        .clone()
        .map(|w| (w, "a local search from sampled states"));
    let floor = climbed
        .into_iter()
        .chain(searched)
        .chain(before)
        .max_by(|a, b| a.0.psi.total_cmp(&b.0.psi));
    let share = |keep: &dyn Fn(f64) -> bool| {
        (n > 0).then(|| sampled.iter().filter(|w| keep(w.psi)).count() as f64 / n as f64)
    };
    let c = level.level.to_f64().unwrap_or(f64::NAN);
    let refuted = floor.as_ref().map(|(w, _)| w.psi);
    let report = json!({
        "share": share(&|p| p >= c),
        "c_psi_states": n,
        "box_draws": draws,
        "abs_u_p90": abs_u.iter_mut().map(|v| percentile(v, 0.9)).collect::<Vec<_>>(),
        "ceiling": match floor {
            Some((w, by)) => json!({
                "share": share(&|p| p > w.psi),
                "refuted_level": w.psi,
                "refuted_by": by,
                "state": w.state,
                "search_seconds": search_seconds,
            }),
            None => json!({
                "share": share(&|_| true),
                "refuted_level": null,
                "search_seconds": search_seconds,
            }),
        },
    });
    (report, refuted)
}

/// The `q`-quantile of `v` (nearest rank); `None` when it is empty.
fn percentile(v: &mut [f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[rank - 1])
}

fn report(
    p: &Problem,
    l: &Level,
    inputs: &[InputReport],
    coverage: Option<Value>,
    sampled_states: usize,
    seconds: f64,
) -> Value {
    let b = &l.bounds;
    json!({
        "level": rasp_poly::q_to_string(&l.level),
        "level_f64": l.level.to_f64(),
        "reach_time_bound": l.reach_time_bound,
        "psi_max_bound": l.region.psi_max,
        "input_bounds": inputs.iter().map(|i| json!({
            "input": i.name,
            "limit": i.limit.map(|(a, b)| [a, b]),
            "bound": i.bound,
            "sampled_max": i.sampled,
            "ratio": i.bound / i.sampled,
        })).collect::<Vec<_>>(),
        "singularity_clearance": {
            "quantity": "|det A(x)|",
            "proven_lower_bound": b.det_lower,
            "sampled_min": b.det_sampled,
        },
        "coverage_of_c_psi": coverage,
        "refuted_below": l.refuted.as_ref().map(|r| json!({
            "level": rasp_poly::q_to_string(&r.level),
            "psi_at_state": r.psi,
            "state": r.state,
            "ratio": r.ratio.is_finite().then_some(r.ratio),
        })),
        "state_box": p.state_names().iter().zip(&l.region.x).map(|(n, i)| json!({
            "state": n, "range": [i.lo, i.hi],
        })).collect::<Vec<_>>(),
        "sampled_states": sampled_states,
        "boxes": b.boxes,
        "settled": b.settled,
        "seconds": seconds,
        "limits_met": l.miss.is_none(),
        "limits_miss": l.miss.map(|m| json!({
            "proven_factor": m.proven,
            "factor_at_state": m.at_state,
        })),
    })
}
