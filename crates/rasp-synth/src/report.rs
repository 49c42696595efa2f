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
        // The certified rate and k1; the model's `k1_scale` gives the design's.
        "lambda": q_to_string(&k1.lambda),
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
            "backstepping": ms(t.backstepping), "controller": ms(t.controller), "domain": ms(t.domain),
        },
    });
    if !s.domain.is_empty() {
        v["domain_of_definition"] = domain_json(s);
    }
    if let Some(i) = &s.internal {
        v["internal_dynamics"] = json!({
            "dim": i.dim,
            "states": i.states,
            "certified": i.proven(),
            "proof": i.proof,
            "why_not": i.why,
            "statement": i.sentence(),
        });
    }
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
        // The model's `k1_scale`, as the ratio of the law's rate to the certified one.
        if let Some(k1) = s.k1.as_ref().filter(|k| k.lambda != d.lambda) {
            v["backstepping"]["k1_scale"] = Value::String(q_to_string(&(&d.lambda / &k1.lambda)));
        }
    }
    v
}

/// Each partial operation, its condition, and how it was decided.
fn domain_json(s: &Synthesis) -> Value {
    use crate::domain::DomainVerdict;
    let names: Vec<&str> = s
        .analysis
        .system
        .states
        .iter()
        .map(|&x| s.cas.symbol_name(x).unwrap_or("?"))
        .collect();
    Value::Array(
        s.domain
            .iter()
            .map(|c| {
                let (proof, witness) = match &c.verdict {
                    DomainVerdict::Everywhere(how) => (format!("at every state: {how}"), None),
                    DomainVerdict::OnCertifiedSet { boxes } => (
                        format!("on a set holding the certified set, by interval branch and bound ({boxes} boxes)"),
                        None,
                    ),
                    DomainVerdict::Unproven { why, witness } => (
                        format!("not proven: {why}"),
                        witness.as_ref().map(|w| {
                            json!({
                                "state": names.iter().zip(&w.x).map(|(n, v)| (n.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
                                "Psi": w.psi,
                                "argument": w.value,
                            })
                        }),
                    ),
                };
                json!({
                    "operation": c.op.operation,
                    "site": c.op.site,
                    "condition": format!("{} {}", c.op.text, c.op.requirement.relation()),
                    "proven": c.proven(),
                    "proof": proof,
                    "witness": witness,
                })
            })
            .collect(),
    )
}

/// `report.md`: the same, for people: a page of tables, exact numbers as
/// fractions without quotes, the simulation as a table.
pub fn report_md(report: &Value) -> String {
    let mut out = String::new();
    let get = |k: &str| report.get(k).filter(|v| !v.is_null());
    let text = |k: &str| get(k).map(plain).unwrap_or_default();
    let _ = writeln!(out, "# rasp synthesis report: {}\n", text("model"));
    let certified = get("certified").and_then(Value::as_bool).unwrap_or(false);
    let internal = get("internal_dynamics");
    let outputs_only = internal
        .and_then(|i| i.get("certified"))
        .and_then(Value::as_bool)
        == Some(false);
    if certified && outputs_only {
        let _ = writeln!(
            out,
            "**CERTIFIED for the outputs only**: exact rational certificate.\n"
        );
    } else if certified {
        let _ = writeln!(out, "**CERTIFIED**: exact rational certificate.\n");
    } else {
        let _ = writeln!(out, "**NOT CERTIFIED**.\n");
    }
    if let Some(r) = get("reason") {
        let _ = writeln!(out, "Reason: {}\n", plain(r));
    }
    if let Some(st) = internal.and_then(|i| i.get("statement")) {
        let _ = writeln!(out, "Internal dynamics: {}\n", plain(st));
    }
    let _ = writeln!(out, "Model file: `{}`\n", text("source"));

    let _ = writeln!(out, "## System\n");
    let mut rows = vec![
        ("relative degree", braces(get("relative_degree"))),
        ("det A(x)", code(&text("decoupling_det"))),
        (
            "internal dynamics",
            format!("dimension {}", text("internal_dynamics_dim")),
        ),
        ("guiding function", code(&text("guiding_function"))),
    ];
    if let Some(g) = get("guide") {
        rows.push(("guide", code(&plain(g))));
    }
    // Coverage means something only for a certified set.
    if let (true, Some(c)) = (certified, get("coverage").and_then(Value::as_f64)) {
        rows.push(("coverage of the safe set", format!("{:.1}%", 100.0 * c)));
    }
    table(&mut out, ("", ""), &rows);
    let warnings: Vec<&Value> = get("warnings")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .collect();
    if !warnings.is_empty() {
        let _ = writeln!(out, "### Warnings\n");
        for w in warnings {
            let _ = writeln!(out, "- {}", plain(w));
        }
        let _ = writeln!(out);
    }

    if let Some(sos) = get("sos") {
        let _ = writeln!(out, "## Step one: k1 by SOS\n");
        let labels = [
            ("status", "status"),
            ("detail", "detail"),
            ("lambda", "lambda"),
            ("lambda_max", "largest feasible lambda"),
            ("margin", "margin"),
            ("delta", "delta"),
            ("basis_sizes", "Gram matrix sides"),
            ("iterations", "solver iterations"),
        ];
        table(&mut out, ("", ""), &fields(sos, &labels));
    }
    if let Some(b) = get("backstepping") {
        let _ = writeln!(out, "## Step two: backstepping\n");
        let rows = vec![
            ("identity check", text("identity_check")),
            ("lambda", plain(&b["lambda"])),
            ("mu (per chain)", per_chain(&b["mu"])),
            ("kappa (per chain)", per_chain(&b["kappa"])),
        ];
        table(&mut out, ("", ""), &rows);
    }
    if let Some(sim) = get("simulation") {
        let _ = writeln!(out, "## Closed-loop simulation\n");
        let labels = [
            ("requested", "trajectories requested"),
            ("samples", "trajectories simulated"),
            ("attempts", "initial states drawn"),
            (
                "acceptance_rate",
                "share of drawn states in the certified set",
            ),
            ("reached", "reached the target"),
            ("left_safe_set", "left the safe set"),
            ("certificate_violations", "certificate violations"),
            ("singular", "stopped at a singular A(x)"),
            ("non_finite", "non-finite values"),
            ("stalled", "stalled"),
            ("step_limit", "hit the step limit"),
            ("timed_out", "timed out"),
            ("mean_time_to_target", "mean time to target"),
            ("max_time_to_target", "longest time to target"),
            (
                "min_psi_margin",
                "least dPsi/dt - lambda Psi along the trajectories (outside the target)",
            ),
            ("max_abs_u", "largest |u|"),
            ("horizon", "horizon"),
            ("seed", "seed"),
        ];
        let mut rows = fields(sim, &labels);
        // Keys this page does not know yet are shown under their own names.
        if let Some(obj) = sim.as_object() {
            for (k, v) in obj {
                if k != "plots" && !v.is_null() && labels.iter().all(|(key, _)| key != k) {
                    rows.push((k.as_str(), plain(v)));
                }
            }
        }
        table(&mut out, ("quantity", "value"), &rows);
        let plots: Vec<String> = sim["plots"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(Value::as_str)
            .filter(|p| p.ends_with(".svg"))
            .map(|p| format!("[{p}]({p})"))
            .collect();
        if !plots.is_empty() {
            let _ = writeln!(out, "Plots: {}\n", plots.join(", "));
        }
    }
    if let Some(t) = get("times_ms").and_then(Value::as_object) {
        let _ = writeln!(out, "## Stage times\n");
        let rows: Vec<(&str, String)> = t.iter().map(|(k, v)| (k.as_str(), plain(v))).collect();
        table(&mut out, ("stage", "ms"), &rows);
    }
    out
}

/// A JSON value as text for people: strings without quotes, floats to four
/// significant digits, lists in brackets.
fn plain(v: &Value) -> String {
    match v {
        Value::Null => "-".to_string(),
        Value::String(s) => s.clone(),
        Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => i.to_string(),
            (None, Some(x)) => significant(x),
            _ => n.to_string(),
        },
        Value::Array(items) => {
            let inner: Vec<String> = items.iter().map(plain).collect();
            format!("[{}]", inner.join(", "))
        }
        other => other.to_string(),
    }
}

/// Four significant digits, without an exponent for ordinary magnitudes.
fn significant(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        return format!("{}", x as i64);
    }
    if !x.is_finite() {
        return x.to_string();
    }
    let magnitude = x.abs().log10().floor();
    if (-4.0..6.0).contains(&magnitude) {
        let decimals = (3.0 - magnitude).max(0.0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// `[2, 2]` as `{2, 2}`, the notation of the vector relative degree.
fn braces(v: Option<&Value>) -> String {
    let items: Vec<String> = v
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .map(plain)
        .collect();
    format!("{{{}}}", items.join(", "))
}

/// Per-chain gains `[[1], [2, 3]]` as `chain 1: 1; chain 2: 2, 3`.
fn per_chain(v: &Value) -> String {
    let chains: Vec<String> = v
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
        .map(|(i, c)| {
            let levels: Vec<String> = c.as_array().into_iter().flatten().map(plain).collect();
            format!("chain {}: {}", i + 1, levels.join(", "))
        })
        .collect();
    if chains.is_empty() {
        plain(v)
    } else {
        chains.join("; ")
    }
}

/// Inline code, unless empty.
fn code(s: &str) -> String {
    if s.is_empty() {
        "-".to_string()
    } else {
        format!("`{s}`")
    }
}

/// The labelled fields of an object that are present, in label order.
fn fields<'a>(obj: &Value, labels: &[(&str, &'a str)]) -> Vec<(&'a str, String)> {
    labels
        .iter()
        .filter_map(|(key, label)| {
            let v = obj.get(*key).filter(|v| !v.is_null())?;
            let shown = match (*key, v) {
                ("basis_sizes", Value::Array(items)) => items
                    .iter()
                    .map(|pair| match pair.as_array().map(Vec::as_slice) {
                        Some([name, side]) => format!("{} {}", plain(name), plain(side)),
                        _ => plain(pair),
                    })
                    .collect::<Vec<_>>()
                    .join(", "),
                ("acceptance_rate", Value::Number(n)) => {
                    format!("{:.1}%", 100.0 * n.as_f64().unwrap_or(f64::NAN))
                }
                _ => plain(v),
            };
            Some((*label, shown))
        })
        .collect()
}

/// A two-column Markdown table (cells with `|` escaped).
fn table(out: &mut String, head: (&str, &str), rows: &[(&str, String)]) {
    let cell = |s: &str| s.replace('|', "\\|");
    let _ = writeln!(out, "| {} | {} |\n|---|---|", cell(head.0), cell(head.1));
    for (k, v) in rows {
        let _ = writeln!(out, "| {} | {} |", cell(k), cell(v));
    }
    let _ = writeln!(out);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_has_tables_and_unquoted_exact_numbers() {
        let report = json!({
            "model": "m",
            "certified": true,
            "source": "m.rasp",
            "relative_degree": [2, 2],
            "decoupling_det": "-v",
            "internal_dynamics_dim": 0,
            "guiding_function": "psi",
            "coverage": 0.5,
            "warnings": ["w"],
            "sos": { "status": "certified", "lambda": "1/50000", "margin": 1.1036e-5,
                     "basis_sizes": [["s0", 3], ["sigma", 6]] },
            "identity_check": "passed",
            "backstepping": { "lambda": "1/50000", "mu": [["1"], ["2"]], "kappa": [["-1/2"], ["-1/2"]] },
            "simulation": { "reached": 100, "samples": 100, "max_abs_u": 1523.8, "new_key": 7,
                            "plots": ["a.svg", "a.png"] },
            "times_ms": { "cas": 1.5 },
        });
        let page = report_md(&report);
        assert!(page.contains("| lambda | 1/50000 |"), "{page}");
        assert!(!page.contains("\"1/50000\""), "{page}");
        assert!(page.contains("| relative degree | {2, 2} |"), "{page}");
        assert!(
            page.contains("| Gram matrix sides | s0 3, sigma 6 |"),
            "{page}"
        );
        assert!(
            page.contains("| mu (per chain) | chain 1: 1; chain 2: 2 |"),
            "{page}"
        );
        assert!(page.contains("| reached the target | 100 |"), "{page}");
        assert!(page.contains("| largest \\|u\\| | 1524 |"), "{page}");
        assert!(page.contains("| new_key | 7 |"), "{page}");
        assert!(
            page.contains("[a.svg](a.svg)") && !page.contains("a.png"),
            "{page}"
        );
        assert!(
            page.contains("| coverage of the safe set | 50.0% |"),
            "{page}"
        );
        assert!(!page.contains("```json"), "{page}");
    }

    #[test]
    fn an_uncertified_page_has_no_coverage() {
        let page = report_md(&json!({ "model": "m", "certified": false, "coverage": 1.0 }));
        assert!(page.contains("**NOT CERTIFIED**"), "{page}");
        assert!(!page.contains("coverage"), "{page}");
    }
}
