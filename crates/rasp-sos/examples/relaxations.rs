//! Prints a markdown table of the SOS, SDSOS and DSOS lower bounds of the
//! `sos_table` random dense problems at degree 6 (same seeds), with the
//! solve time of each: the relaxations trade bound for speed.
//!
//! `cargo run --release -p rasp-sos --example relaxations [max_vars]` (default 5).

#[path = "../benches/problems.rs"]
mod problems;

use rasp_sos::{GramCone, LinPoly, Poly, SolveOptions, SosProgram};

fn main() {
    let max_vars: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    println!("| vars | basis | cone | bound | solve ms (it) | status |");
    println!("|---|---|---|---|---|---|");
    for nvars in 3..=max_vars {
        let case = problems::Case::Dense { nvars, degree: 6 };
        let p = case.poly(7 + nvars as u64);
        for cone in [GramCone::Psd, GramCone::Sdd, GramCone::Dd] {
            let mut prog = SosProgram::new(nvars);
            let gamma = prog.new_scalar("gamma");
            let f = LinPoly::known(p.clone()) - gamma * &Poly::one(nvars);
            let Ok(id) = prog.add_sos("p - gamma", f) else {
                continue;
            };
            if prog.set_cone(id, cone).is_err() || prog.maximize(gamma).is_err() {
                continue;
            }
            let basis = prog.basis_sizes()[0].1;
            match prog.solve(&SolveOptions::default()) {
                Ok(sol) => println!(
                    "| {nvars} | {basis} | {cone:?} | {} | {:.1} ({}) | {} |",
                    sol.objective.map_or("–".to_string(), |b| format!("{b:.6}")),
                    sol.solve_time.as_secs_f64() * 1e3,
                    sol.iterations,
                    sol.status
                ),
                Err(e) => println!("| {nvars} | {basis} | {cone:?} | – | – | {e} |"),
            }
        }
    }
}
