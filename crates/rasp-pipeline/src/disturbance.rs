//! The certified tolerance of a model's disturbances on the deployed level
//! set (issue 14): each disturbance alone, a joint box, and the declared
//! bounds certified by raising the level when they need it.

use num_traits::ToPrimitive;
use rasp_bound::{Interval, Level, Problem, SearchOptions, Tolerance};
use rasp_poly::Q;
use serde_json::{Value, json};

/// What the run learned about its disturbances.
pub struct Tolerated {
    /// The level to deploy (raised when the declared bounds needed it).
    pub level: Level,
    /// The `"disturbance_tolerance"` report entry.
    pub report: Value,
    /// Why the declared bounds are not certified, when they are not.
    pub refused: Option<String>,
}

/// `D` enclosed from above, so a proof for it covers the exact bound.
fn upper(d: &Q) -> f64 {
    Interval::from_q(d).hi
}

/// Each disturbance's tolerance alone on a level, then the joint box
/// spanned by them.
fn tolerances(p: &Problem, l: &Level) -> (Vec<Tolerance>, Option<Tolerance>) {
    let opt = SearchOptions::default();
    let alone: Vec<Tolerance> = (0..p.nd())
        .map(|k| {
            let mut d = vec![0.0; p.nd()];
            d[k] = 1.0;
            p.tolerance(l, &d, opt)
        })
        .collect();
    let spans: Vec<f64> = alone.iter().map(|t| t.proven).collect();
    let joint = (p.nd() > 1 && spans.iter().all(|s| s.is_finite() && *s > 0.0))
        .then(|| p.tolerance(l, &spans, opt));
    (alone, joint)
}

/// Certifies the declared bounds (raising the level if need be) and
/// reports every tolerance on the level deployed.
pub fn certify(p: &Problem, level: Level, names: &[String], declared: &[Option<Q>]) -> Tolerated {
    let lambda = p.lambda().to_f64().unwrap_or(f64::NAN);
    let d: Vec<f64> = declared
        .iter()
        .map(|b| b.as_ref().map_or(0.0, upper))
        .collect();
    let any_declared = declared.iter().any(Option::is_some);
    let (level, raised) = if !any_declared {
        (level, true)
    } else {
        match p.raise_for(level.clone(), &d) {
            Ok(Some(l)) => (l, true),
            Ok(None) | Err(_) => (level, false),
        }
    };
    let (alone, joint) = tolerances(p, &level);
    let refused = (!raised).then(|| {
        let best: Vec<String> = names
            .iter()
            .zip(&alone)
            .map(|(n, t)| format!("|{n}| <= {:.4e}", t.proven))
            .collect();
        format!(
            "the declared disturbance bounds hold on no level of Psi up to 0.99 of its maximum; at c = {} rasp proves only {}",
            rasp_poly::q_to_string(&level.level),
            best.join(", ")
        )
    });
    let disturbed_reach = 2.0 * level.reach_time_bound;
    let report = json!({
        "rate_kept": lambda / 2.0,
        "meaning": "for |w_k| <= D_k, dPsi/dt >= (lambda/2) Psi on S_c minus the target: S_c stays invariant and the target is reached",
        "level": rasp_poly::q_to_string(&level.level),
        "reach_time_bound": disturbed_reach,
        "per_disturbance": names.iter().zip(&alone).zip(declared).map(|((n, t), dec)| json!({
            "disturbance": n,
            "declared": dec.as_ref().map(|q| q.to_f64()),
            "proven": finite(t.proven),
            "sampled_min": finite(t.sampled),
            "ratio": finite(t.sampled / t.proven),
            "boxes": t.boxes,
            "settled": t.settled,
        })).collect::<Vec<_>>(),
        "joint_box": joint.map(|j| json!({
            "scale": finite(j.proven),
            "bounds": names.iter().zip(&alone).map(|(n, t)| json!({
                "disturbance": n,
                "proven": finite(j.proven * t.proven),
            })).collect::<Vec<_>>(),
            "settled": j.settled,
        })),
        "declared_certified": any_declared.then_some(refused.is_none()),
    });
    Tolerated {
        level,
        report,
        refused,
    }
}

/// JSON has no infinity: an unbounded tolerance is `null`.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The tolerances in one line for the terminal.
pub fn summary_line(t: &Value) -> String {
    let parts: Vec<String> = t["per_disturbance"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|d| {
            let proven = d["proven"]
                .as_f64()
                .map_or("any size".to_string(), |v| format!("{v:.4e}"));
            let declared = d["declared"]
                .as_f64()
                .map_or(String::new(), |v| format!(" (declared {v:.4e})"));
            format!(
                "|{}| <= {proven}{declared}",
                d["disturbance"].as_str().unwrap_or("?")
            )
        })
        .collect();
    format!(
        "disturbances: proven tolerated on S_c alone: {}, keeping dPsi/dt >= {:.4e} Psi\n",
        parts.join(", "),
        t["rate_kept"].as_f64().unwrap_or(f64::NAN)
    )
}

/// The box a simulation drives the disturbances in: the declared bounds,
/// else the proven joint box (or the tolerance alone of a single one).
pub fn simulated_box(run: &crate::synthesis::Run) -> Result<Vec<f64>, String> {
    let model = &run.loaded.model;
    if model.disturbances.is_empty() {
        return Err("the model declares no disturbance to drive".into());
    }
    let t = &run.report["disturbance_tolerance"];
    // The joint box with several disturbances; a single one has its own.
    let single = model.disturbances.len() == 1;
    let proven = |k: usize| {
        let joint = t["joint_box"]["bounds"][k]["proven"].as_f64();
        joint.or_else(|| {
            single
                .then(|| t["per_disturbance"][0]["proven"].as_f64())
                .flatten()
        })
    };
    model
        .disturbances
        .iter()
        .zip(&model.disturbance_bounds)
        .enumerate()
        .map(|(k, (w, declared))| match declared {
            Some(d) => Ok(upper(d)),
            None => proven(k).ok_or_else(|| {
                format!(
                    "no bound for the disturbance `{}`: declare `disturbance {} in [-D, D]`, or certify a level so that rasp proves one",
                    w.name, w.name
                )
            }),
        })
        .collect()
}

/// What the generated code's header states about disturbances and the
/// sampling period, from the report.
pub fn code_notes(report: &Value) -> Vec<String> {
    let mut notes = Vec::new();
    let t = &report["disturbance_tolerance"];
    if let Some(ws) = t["per_disturbance"].as_array() {
        let each: Vec<String> = ws
            .iter()
            .map(|w| {
                let d = w["proven"]
                    .as_f64()
                    .map_or("any size".to_string(), |v| format!("{v:.4e}"));
                format!("|{}| <= {d}", w["disturbance"].as_str().unwrap_or("?"))
            })
            .collect();
        notes.push(format!(
            "Proven disturbance tolerance, each alone: {}; then dPsi/dt >= {:.4e} Psi on the certified set, which stays invariant, and the target is reached within {:.4e} time units.",
            each.join(", "),
            t["rate_kept"].as_f64().unwrap_or(f64::NAN),
            t["reach_time_bound"].as_f64().unwrap_or(f64::NAN)
        ));
    }
    let p = &report["sampled_data"];
    match p["max_period_simulated"].as_f64() {
        Some(h) => notes.push(format!(
            "Simulated, not proven: with u held over each period (zero-order hold), all {} simulated trajectories from the certified set stayed safe and reached the target at periods up to {h:.4e} time units.",
            p["trajectories"]
        )),
        None if p.is_object() => notes.push(format!(
            "Simulated, not proven: with u held over each period, some trajectory from the certified set failed already at a period of {:.4e} time units.",
            p["first_failing_period"].as_f64().unwrap_or(f64::NAN)
        )),
        None => {}
    }
    notes
}
