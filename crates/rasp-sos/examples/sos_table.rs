//! Prints the benchmark table (markdown) of random dense lower-bound
//! problems: solve times with QDLDL and with faer in the image form (and the
//! kernel form up to a basis of 40), faer's time as a share of QDLDL's in
//! the same run, then the default margin solve and the exact certification.
//!
//! `cargo run --release -p rasp-sos --example sos_table [max_vars_at_degree_6] [big]`
//! (`big` adds the 81-monomial box problem; the defaults are 5 and no).

#[path = "../benches/problems.rs"]
mod problems;

use rasp_sos::{DirectSolver, SdpForm};
use std::time::Duration;

fn ms(d: Duration) -> String {
    format!("{:.1}", d.as_secs_f64() * 1e3)
}

fn cell(r: &problems::Row, form: SdpForm, solver: DirectSolver) -> (String, Option<Duration>) {
    match r.solves.iter().find(|s| s.0 == form && s.1 == solver) {
        Some((_, _, Some((_, solve, it, _)))) => (format!("{} ({it})", ms(*solve)), Some(*solve)),
        Some((_, _, None)) => ("failed".into(), None),
        None => ("–".into(), None),
    }
}

fn ratio(a: Option<Duration>, b: Option<Duration>) -> String {
    match (a, b) {
        (Some(f), Some(q)) => format!("{:.2}", f.as_secs_f64() / q.as_secs_f64()),
        _ => "–".into(),
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let max_deg6_vars: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(5);
    let big = args.next().is_some_and(|a| a == "big");
    println!(
        "| vars | deg | basis | rows | image QDLDL ms (it) | image faer ms (it) | faer / QDLDL | kernel QDLDL ms (it) | kernel faer ms (it) | faer / QDLDL | bound | margin solve ms (auto) | certify ms | certified |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for case in problems::cases(max_deg6_vars, big) {
        let half = case.half().len();
        let mut plan = vec![
            (SdpForm::Image, DirectSolver::Qdldl),
            (SdpForm::Image, DirectSolver::Faer),
        ];
        if half <= 40 {
            plan.push((SdpForm::Kernel, DirectSolver::Qdldl));
            plan.push((SdpForm::Kernel, DirectSolver::Faer));
        }
        let r = problems::measure(case, 7 + case.nvars() as u64, &plan);
        let (iq, iqt) = cell(&r, SdpForm::Image, DirectSolver::Qdldl);
        let (ifa, ift) = cell(&r, SdpForm::Image, DirectSolver::Faer);
        let (kq, kqt) = cell(&r, SdpForm::Kernel, DirectSolver::Qdldl);
        let (kf, kft) = cell(&r, SdpForm::Kernel, DirectSolver::Faer);
        let bound = r
            .solves
            .iter()
            .find_map(|s| s.2.map(|x| x.3))
            .unwrap_or(f64::NAN);
        println!(
            "| {} | {} | {} | {} | {iq} | {ifa} | {} | {kq} | {kf} | {} | {bound:.6} | {} | {} | {} |",
            case.nvars(),
            case.degree(),
            r.basis,
            r.rows,
            ratio(ift, iqt),
            ratio(kft, kqt),
            ms(r.margin_solve),
            ms(r.certify),
            r.certified
        );
    }
}
