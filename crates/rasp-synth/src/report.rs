//! What `rasp synth` writes: `k1.json`, `certificate.json`, `report.json`
//! and `report.md`, built from a [`Synthesis`] (no file I/O here).

use crate::k1::{K1Verdict, ScaledSets};
use crate::pipeline::Synthesis;
use crate::scaling::Scaling;
use rasp_backstep::{Backstepping, Design};
use rasp_dsl::Model;
use rasp_poly::{Poly, Q, q_to_string};
use serde_json::{Value, json};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::time::Duration;

fn ms(d: Duration) -> f64 {
    (d.as_secs_f64() * 1e6).round() / 1e3
}

pub(crate) fn qs(list: &[Vec<Q>]) -> Value {
    Value::Array(
        list.iter()
            .map(|l| Value::Array(l.iter().map(|q| Value::String(q_to_string(q))).collect()))
            .collect(),
    )
}

/// A polynomial printed with the given variable names.
pub fn poly_text(p: &Poly, names: &[String]) -> String {
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    p.display(&names).to_string()
}

/// `k1.json`: enough, with the model, to rebuild the controller exactly.
pub fn k1_json(s: &Synthesis) -> Option<Value> {
    let (k1, design) = (s.k1.as_ref()?, s.design.as_ref()?);
    let outputs = &s.analysis.system.output_names;
    let mut v = json!({
        "outputs": outputs,
        "certified": s.certified,
        "lambda": q_to_string(&design.lambda),
        "mu": qs(&design.mu),
        "kappa": qs(&design.kappa),
        "k1": k1.k1.iter().map(|p| poly_text(p, outputs)).collect::<Vec<_>>(),
    });
    if s.guide.is_some() {
        v["guide"] = Value::String(poly_text(&s.guiding, outputs));
    }
    Some(v)
}

/// `certificate.json`: the exact SOS certificates and `Psi(x)`, bound to the
/// model (`source` is the path the generated code's header names) by its
/// digest and by everything `rasp verify` recomputes from it.
pub fn certificate_json(s: &mut Synthesis, model: &Model, source: &str) -> Value {
    let outputs = s.analysis.system.output_names.clone();
    let mut v = json!({ "certified": s.certified, "outputs": outputs });
    v["model"] = json!({ "name": model.name, "source": source, "digest": model_digest(model) });
    v["sets"] = sets_json(&s.analysis);
    v["system"] = system_json(&s.cas, &s.analysis.system);
    if let Some(r) = &s.reason {
        v["reason"] = Value::String(r.clone());
    }
    if let Some(k1) = &s.k1 {
        v["scaling"] = scaling_json(&s.scaling, &k1.scaled);
        v["lambda"] = Value::String(q_to_string(&k1.lambda));
        v["k1"] = json!(
            k1.k1
                .iter()
                .map(|p| poly_text(p, &outputs))
                .collect::<Vec<_>>()
        );
        v["k1_sos"] = match &k1.verdict {
            K1Verdict::Certified(c) => serde_json::to_value(c.as_ref()).unwrap_or(Value::Null),
            K1Verdict::NumericalOnly(why) => json!({ "numerical_only": why }),
            K1Verdict::Infeasible { status, suggestion } => {
                json!({ "infeasible": status, "suggestion": suggestion })
            }
        };
    }
    if let Some(g) = &s.guide {
        v["guide"] = Value::String(poly_text(&s.guiding, &outputs));
        v["containment_sos"] = match &g.containment {
            Some(c) => serde_json::to_value(c.as_ref()).unwrap_or(Value::Null),
            None => json!({ "numerical_only": g.containment_failure }),
        };
        if let Some(e) = &g.eps {
            v["containment_eps"] = Value::String(q_to_string(e));
        }
        if let Some(p) = &g.target_point {
            v["guide_meets_target_at"] =
                Value::Array(p.iter().map(|q| Value::String(q_to_string(q))).collect());
        }
    }
    if let Some(c) = &s.controller {
        v["Psi"] = Value::String(s.cas.to_text(c.certificate));
    }
    if let (Some(d), Some(b)) = (&s.design, &s.backstep) {
        v["backstepping"] = backstepping_json(d, b);
    }
    v
}

/// The CAS's relative degrees, chain coordinates, `A(x)` and `alpha(x)`, as text.
pub fn system_json(cas: &rasp_cas::Cas, a: &rasp_cas::SystemAnalysis) -> Value {
    let text = |ids: &[rasp_cas::Id]| ids.iter().map(|&i| cas.to_text(i)).collect::<Vec<_>>();
    json!({
        "relative_degree": a.gamma,
        "eta": a.eta.iter().map(|c| text(c)).collect::<Vec<_>>(),
        "decoupling_matrix": a.a.iter().map(|r| text(r)).collect::<Vec<_>>(),
        "drift": text(&a.alpha),
    })
}

/// The gains, virtual controls `k^i_l`, top values `v_i` and `Psi` in eta.
pub fn backstepping_json(d: &Design, b: &Backstepping) -> Value {
    let eta = b.chains.var_names();
    let texts = |l: &[Poly]| l.iter().map(|p| poly_text(p, &eta)).collect::<Vec<_>>();
    json!({
        "lambda": q_to_string(&d.lambda),
        "mu": qs(&d.mu),
        "kappa": qs(&d.kappa),
        "virtual_controls": b.k.iter().map(|k| texts(k)).collect::<Vec<_>>(),
        "v": texts(&b.v),
        "Psi_eta": poly_text(&b.certificate, &eta),
    })
}

/// `sha256:` and the hex SHA-256 of the model's canonical rendering
/// ([`rasp_dsl::render_model`]): comments and layout do not change it, any
/// coefficient does.
pub fn model_digest(model: &Model) -> String {
    let hash = Sha256::digest(rasp_dsl::render_model(model).as_bytes());
    let hex: String = hash.iter().map(|b| format!("{b:02x}")).collect();
    format!("sha256:{hex}")
}

/// `psi`, `phi` and the domain facts, as text in the outputs.
pub fn sets_json(a: &rasp_cas::Analysis) -> Value {
    let outputs = &a.system.output_names;
    json!({
        "psi": poly_text(&a.psi, outputs),
        "phi": poly_text(&a.phi, outputs),
        "domain": a.domain.iter().map(|d| poly_text(d, outputs)).collect::<Vec<_>>(),
    })
}

/// The change of variables and the scaled sets the k1 certificate speaks about.
pub fn scaling_json(scaling: &Scaling, scaled: &ScaledSets) -> Value {
    let z: Vec<String> = (1..=scaling.centre.len())
        .map(|i| format!("z{i}"))
        .collect();
    json!({
        "meaning": "y = centre + half * z; psi_scaled(z) = psi(y) / psi_factor, phi_scaled(z) = phi(y) / phi_factor",
        "centre": scaling.centre.iter().map(q_to_string).collect::<Vec<_>>(),
        "half": scaling.half.iter().map(q_to_string).collect::<Vec<_>>(),
        "psi_factor": q_to_string(&scaled.psi_factor),
        "phi_factor": q_to_string(&scaled.phi_factor),
        "psi_scaled": poly_text(&scaled.psi, &z),
        "phi_scaled": poly_text(&scaled.phi, &z),
    })
}

/// `report.json`: every verdict, number and stage time of the run.
pub fn report_json(s: &Synthesis, model_name: &str, source: &str, parse: Duration) -> Value {
    let a = &s.analysis.system;
    let t = &s.times;
    let mut v = json!({
        "model": model_name,
        "source": source,
        "certified": s.certified,
        "relative_degree": a.gamma,
        "decoupling_det": a.det_a_text,
        "internal_dynamics_dim": a.internal_dynamics_dim,
        "warnings": a.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
        "guiding_function": s.guiding_name,
        "obstructions": s.obstructions,
        "psi_obstructions": s.psi_obstructions,
        // Coverage is of the certified set: an uncertified run has none.
        "coverage": s.coverage.filter(|_| s.certified),
        "times_ms": {
            "parse": ms(parse), "cas": ms(t.cas), "obstruction": ms(t.obstruction), "guide": ms(t.guide),
            "sos_setup": ms(t.sos_setup), "sos_solve": ms(t.sos_solve), "certification": ms(t.certification),
            "backstepping": ms(t.backstepping), "controller": ms(t.controller),
        },
    });
    if let Some(r) = &s.reason {
        v["reason"] = Value::String(r.clone());
    }
    if s.guide.is_some() {
        v["guide"] = Value::String(poly_text(&s.guiding, &a.output_names));
    }
    if let Some(found) = &s.search {
        v["guide_search"] = json!({
            "certified": found.certified,
            "psi_guides": found.psi_guides,
            "coverage": found.coverage,
            "coverage_seed": found.coverage_seed,
            "iterations": found.iterations,
            "chosen": found.chosen,
            "failure": found.failure,
            "time_ms": ms(found.time),
        });
    }
    if let Some(g) = &s.guide {
        v["guide_containment"] = json!({
            "certified": g.containment.is_some(),
            "eps": g.eps.as_ref().map(q_to_string),
            "failure": g.containment_failure,
            "meets_target": g.target_point.is_some(),
        });
    }
    if let Some(k1) = &s.k1 {
        let (status, detail) = match &k1.verdict {
            K1Verdict::Certified(c) => (
                "certified",
                format!("exact certificate, rounding denominator {}", c.denominator),
            ),
            K1Verdict::NumericalOnly(why) => ("numerical_only", why.clone()),
            K1Verdict::Infeasible { status, suggestion } => {
                ("infeasible", format!("{status}: {suggestion}"))
            }
        };
        v["sos"] = json!({
            "status": status,
            "detail": detail,
            "lambda": q_to_string(&k1.lambda),
            "lambda_max": k1.stats.lambda_max,
            "margin": k1.stats.margin,
            "delta": k1.stats.delta,
            "basis_sizes": k1.stats.basis_sizes,
            "iterations": k1.stats.iterations,
            "k1_degree": k1.stats.k1_degree,
        });
    }
    v["identity_check"] = Value::String(if s.backstep.is_some() {
        "passed (exact polynomial identity)".into()
    } else {
        "not run".into()
    });
    if let Some(d) = &s.design {
        v["backstepping"] =
            json!({ "lambda": q_to_string(&d.lambda), "mu": qs(&d.mu), "kappa": qs(&d.kappa) });
    }
    v
}

/// `report.md`: the same, for people.
pub fn report_md(report: &Value) -> String {
    let mut out = String::new();
    let get = |k: &str| report.get(k).cloned().unwrap_or(Value::Null);
    let _ = writeln!(
        out,
        "# rasp synthesis report: {}\n",
        get("model").as_str().unwrap_or("")
    );
    let _ = writeln!(out, "- source: `{}`", get("source").as_str().unwrap_or(""));
    let certified = get("certified").as_bool().unwrap_or(false);
    let _ = writeln!(
        out,
        "- **{}**",
        if certified {
            "CERTIFIED (exact rational certificate)"
        } else {
            "NOT CERTIFIED"
        }
    );
    if let Some(r) = report.get("reason").and_then(Value::as_str) {
        let _ = writeln!(out, "- reason: {r}");
    }
    let _ = writeln!(out, "- relative degree: {}", get("relative_degree"));
    let _ = writeln!(
        out,
        "- det A(x) = `{}`",
        get("decoupling_det").as_str().unwrap_or("")
    );
    let _ = writeln!(
        out,
        "- internal dynamics dimension: {}",
        get("internal_dynamics_dim")
    );
    for w in get("warnings").as_array().into_iter().flatten() {
        let _ = writeln!(out, "- warning: {}", w.as_str().unwrap_or(""));
    }
    let _ = writeln!(
        out,
        "- guiding function: `{}`",
        get("guiding_function").as_str().unwrap_or("")
    );
    if let Some(g) = report.get("guide").and_then(Value::as_str) {
        let _ = writeln!(out, "- guide: `{g}`");
    }
    if let Some(c) = report.get("coverage").and_then(Value::as_f64) {
        let _ = writeln!(out, "- coverage of the safe set: {:.1}%", 100.0 * c);
    }
    if let Some(sos) = report.get("sos") {
        let _ = writeln!(out, "\n## Step one (SOS)\n");
        for k in [
            "status",
            "detail",
            "lambda",
            "lambda_max",
            "margin",
            "delta",
            "basis_sizes",
            "iterations",
        ] {
            if let Some(x) = sos.get(k).filter(|x| !x.is_null()) {
                let _ = writeln!(
                    out,
                    "- {k}: {}",
                    x.as_str()
                        .map(str::to_string)
                        .unwrap_or_else(|| x.to_string())
                );
            }
        }
    }
    if let Some(b) = report.get("backstepping") {
        let _ = writeln!(
            out,
            "\n## Step two (backstepping)\n\n- identity check: {}\n- lambda: {}\n- mu: {}\n- kappa: {}",
            get("identity_check").as_str().unwrap_or(""),
            b["lambda"],
            b["mu"],
            b["kappa"]
        );
    }
    if let Some(sim) = report.get("simulation") {
        let _ = writeln!(
            out,
            "\n## Closed-loop simulation\n\n```json\n{}\n```",
            serde_json::to_string_pretty(sim).unwrap_or_default()
        );
    }
    let _ = writeln!(out, "\n## Stage times (ms)\n\n| stage | ms |\n|---|---|");
    if let Some(t) = report.get("times_ms").and_then(Value::as_object) {
        for (k, v) in t {
            let _ = writeln!(out, "| {k} | {v} |");
        }
    }
    out
}
