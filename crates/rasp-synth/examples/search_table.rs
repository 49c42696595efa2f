//! Runs the guide search on the shipped examples and prints a markdown table
//! (example, degree, iterations, time per iteration, total time, coverage,
//! seed), then each found guide. Arguments: model files (default: dubins,
//! arm2, poly4); `--progress` prints every round; `--no-psi` searches even
//! when `psi` guides; `--ball` grows the ball family instead of the level
//! family; `--degree N`, `--iterations N` and the other numeric flags set
//! the search options of the same names.

use num_traits::ToPrimitive;
use rasp_synth::obstruction::OutputBox;
use rasp_synth::scaling::Scaling;
use rasp_synth::search::{
    DEFAULT_GUIDE_DEGREE, DEFAULT_ITERATIONS, GuideSearchOptions, GuideSearchProblem, search_guide,
};

fn problem(path: &str) -> (String, GuideSearchProblem, GuideSearchOptions) {
    let source = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let model = rasp_dsl::parse_model(&source, path)
        .unwrap_or_else(|d| panic!("{}", d.render(&source, path, false)));
    let mut cas = rasp_cas::Cas::new();
    let a = rasp_cas::analyse(&model, &mut cas).expect("the model analyses");
    let b = model
        .synthesis
        .simulation
        .output_box
        .clone()
        .expect("the model has a plot box");
    let lo: Vec<_> = b.iter().map(|p| p.0.clone()).collect();
    let hi: Vec<_> = b.iter().map(|p| p.1.clone()).collect();
    let f = |v: &[rasp_poly::Q]| v.iter().map(|q| q.to_f64().unwrap_or(0.0)).collect();
    let search = model.synthesis.search.clone().unwrap_or_default();
    let opts = GuideSearchOptions {
        degree: search.degree.unwrap_or(DEFAULT_GUIDE_DEGREE),
        iterations: search.iterations.unwrap_or(DEFAULT_ITERATIONS),
        ..GuideSearchOptions::default()
    };
    let p = GuideSearchProblem {
        psi: a.psi.clone(),
        phi: a.phi.clone(),
        domain: a.domain.clone(),
        region: OutputBox {
            lo: f(&lo),
            hi: f(&hi),
        },
        scaling: Scaling::from_box(&lo, &hi),
        k1_degree: model.synthesis.k1_degree.unwrap_or(3),
        multiplier_degree: model.synthesis.multiplier_degree,
        lambda: model.synthesis.lambda.clone(),
    };
    (model.name.clone(), p, opts)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let progress = args.iter().any(|a| a == "--progress");
    let no_psi = args.iter().any(|a| a == "--no-psi");
    let mut files: Vec<String> = args
        .iter()
        .filter(|a| a.ends_with(".rasp"))
        .cloned()
        .collect();
    if files.is_empty() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");
        files = ["dubins", "arm2", "poly4"]
            .iter()
            .map(|n| format!("{dir}/{n}.rasp"))
            .collect();
    }
    let mut guides = Vec::new();
    println!(
        "| example | degree | iterations | time per iteration | total time | coverage | certified | seed |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for path in &files {
        let (name, p, mut opts) = problem(path);
        opts.progress = progress;
        let flag = |name: &str| {
            args.iter()
                .position(|a| a == name)
                .and_then(|i| args.get(i + 1))
                .and_then(|v| v.parse::<f64>().ok())
        };
        if let Some(d) = flag("--degree") {
            opts.degree = d as u32;
        }
        if let Some(n) = flag("--iterations") {
            opts.iterations = n as u32;
        }
        if let Some(c) = flag("--cap") {
            opts.cap = c;
        }
        if let Some(f) = flag("--frontier") {
            opts.frontier = f;
        }
        if let Some(n) = flag("--patience") {
            opts.patience = n as u32;
        }
        if let Some(k) = flag("--keep") {
            opts.keep = k;
        }
        if let Some(c) = flag("--level-cap") {
            opts.level_cap = c;
        }
        if let Some(f) = flag("--psi-floor") {
            opts.psi_floor = f;
        }
        if let Some(n) = flag("--samples") {
            opts.objective_samples = n as usize;
        }
        if let Some(l) = flag("--lambda") {
            opts.lambda = l;
        }
        if let Some(e) = flag("--margin-cap") {
            opts.margin_cap = e;
        }
        if args.iter().any(|a| a == "--ball") {
            opts.family = rasp_synth::search::GuideFamily::Ball;
        }
        opts.use_psi_if_it_guides = !no_psi;
        let r = search_guide(&p, &opts).expect("the search runs");
        let n = r.iterations.len();
        let per = if n > 0 {
            r.iterations
                .iter()
                .map(|i| i.time.as_secs_f64())
                .sum::<f64>()
                / n as f64
        } else {
            0.0
        };
        let label = if r.psi_guides {
            format!("{name} (psi guides)")
        } else {
            name.clone()
        };
        println!(
            "| {label} | {} | {n} | {:.3} s | {:.2} s | {:.4} | {} | {} |",
            r.guide.degree().unwrap_or(0),
            per,
            r.time.as_secs_f64(),
            r.coverage,
            r.certified,
            r.coverage_seed
        );
        let names: Vec<String> = (1..=p.psi.nvars()).map(|i| format!("y{i}")).collect();
        let names: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        // The level family's guide is psi minus a cut term: print that term.
        let cut = p.psi.clone() - r.guide.clone();
        guides.push(format!(
            "{name}: chosen round {}, start {:?}, guide psi_g = {}\n  (= psi - ({})){}",
            r.chosen,
            r.start,
            r.guide.display(&names),
            cut.display(&names),
            r.failure.map(|f| format!(" ({f})")).unwrap_or_default()
        ));
    }
    println!();
    for g in guides {
        println!("{g}");
    }
}
