//! The run in a few lines of text, as `rasp synth` prints it.

use crate::synthesis::Run;

/// A few lines for the terminal, the verdict last; `color` colours the
/// warnings that point into the source.
pub fn summary(run: &Run, color: bool) -> String {
    let s = &run.synthesis;
    let mut out = String::new();
    let gamma: Vec<String> = s
        .analysis
        .system
        .gamma
        .iter()
        .map(|g| g.to_string())
        .collect();
    out.push_str(&format!(
        "{}: relative degree {{{}}}, det A = {}\n",
        run.loaded.path,
        gamma.join(", "),
        s.analysis.system.det_a_text
    ));
    // Warnings that know their expression point at it, as `rasp check` does.
    let warnings = &s.analysis.system.warnings;
    for w in warnings.iter().filter(|w| w.span().is_none()) {
        out.push_str(&format!("warning: {w}\n"));
    }
    out.push_str(&rasp_cas::warning_diagnostics(warnings).render(
        &run.loaded.source,
        &run.loaded.path,
        color,
    ));
    if let Some(k1) = &s.k1 {
        let detail = &run.report["sos"];
        let margin = k1
            .stats
            .margin
            .map(|m| format!(", margin {m:.3e}"))
            .unwrap_or_default();
        let bases: Vec<String> = k1
            .stats
            .basis_sizes
            .iter()
            .map(|(name, n)| format!("{name} {n}"))
            .collect();
        out.push_str(&format!(
            "step one: {} (lambda = {}{margin}; Gram matrix sides: {})\n",
            detail["status"].as_str().unwrap_or(""),
            rasp_poly::q_to_string(&k1.lambda),
            bases.join(", ")
        ));
    }
    if let Some(c) = s.coverage.filter(|_| s.guide.is_some()) {
        out.push_str(&format!(
            "guide {} covers {:.1}% of the safe set\n",
            s.guiding_name,
            100.0 * c
        ));
    }
    if s.backstep.is_some() {
        out.push_str("step two: backstepping done; certificate identity checked exactly\n");
    }
    if let Some(fc) = run.report.get("floating_point_check") {
        out.push_str(&format!(
            "floating point: law and Psi evaluated at {} sampled states ({} in the certified set), {} non-finite\n",
            fc["candidates"],
            fc["certified_states"],
            fc["psi_non_finite"].as_u64().unwrap_or(0) + fc["control_non_finite"].as_u64().unwrap_or(0)
        ));
    }
    if let Some(d) = run.report.get("deployment") {
        out.push_str(&crate::deployment::summary_line(d));
    }
    if let Some(t) = run.report.get("disturbance_tolerance") {
        out.push_str(&crate::disturbance::summary_line(t));
    }
    if let Some(sim) = &run.simulation {
        let limits = if run.loaded.model.input_limits.iter().any(Option::is_some) {
            format!(
                "; {} trajectories broke an input limit",
                crate::simulation::limit_violations(&run.report["simulation"])
            )
        } else {
            String::new()
        };
        // The proven reach time beside the simulated one, so that a bound
        // far above what trajectories take is visible.
        let proven = run.report["deployment"]["limits_met"] == serde_json::json!(true);
        let reach = match (
            sim.max_time_to_target,
            run.report["deployment"]["reach_time_bound"]
                .as_f64()
                .filter(|_| proven),
        ) {
            (Some(t), Some(b)) => {
                format!("; longest time to the target {t:.4e}, proven at most {b:.4e} from S_c")
            }
            (Some(t), None) => format!("; longest time to the target {t:.4e}"),
            _ => String::new(),
        };
        out.push_str(&format!(
            "simulation: {}{limits}{reach}\n",
            crate::simulation::summary_line(sim)
        ));
    }
    if let Some(p) = run.report.get("sampled_data") {
        out.push_str(&match p["max_period_simulated"].as_f64() {
            Some(h) => format!(
                "sampled data: with u held over each period, all {} simulated trajectories stay safe and reach the target up to a period of {h:.4e} (simulated, not proven)\n",
                p["trajectories"]
            ),
            None => format!(
                "sampled data: already at a period of {:.4e} some simulated trajectory fails\n",
                p["first_failing_period"].as_f64().unwrap_or(f64::NAN)
            ),
        });
    }
    if s.certified {
        match &s.internal {
            Some(i) if !i.proven() => {
                out.push_str(&format!(
                    "CERTIFIED for the outputs only: exact rational certificate; {}{}\n",
                    i.sentence(),
                    simulated_ranges(run)
                ));
            }
            Some(i) => out.push_str(&format!(
                "CERTIFIED: exact rational certificate; {}\n",
                i.sentence()
            )),
            None => out.push_str("CERTIFIED: exact rational certificate\n"),
        }
    } else {
        out.push_str(&format!(
            "NOT CERTIFIED: {}\n",
            s.reason.as_deref().unwrap_or("unknown reason")
        ));
    }
    out
}

/// `; in simulation theta in [-5.4, 5.5]`: the range of each state outside
/// the chains, when a simulation ran.
fn simulated_ranges(run: &Run) -> String {
    let Some(sim) = &run.simulation else {
        return String::new();
    };
    let parts: Vec<String> = crate::simulation::outside_chains(run, sim)
        .into_iter()
        .map(|(_, name, (lo, hi))| format!("{name} in [{lo:.4}, {hi:.4}]"))
        .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!("; in simulation {}", parts.join(", "))
    }
}
