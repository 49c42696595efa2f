//! The automatic guide search on the shipped examples: the found guide is
//! certified exactly by the pipeline's own checks, and covers at least the
//! share measured when the test was written (fewer rounds than the model's
//! `search` block asks, to keep the test fast).

use num_traits::ToPrimitive;
use rasp_synth::obstruction::OutputBox;
use rasp_synth::scaling::Scaling;
use rasp_synth::search::{GuideFamily, GuideSearchOptions, GuideSearchProblem, search_guide};
use rasp_synth::{SynthConfig, synthesize};

fn load(name: &str) -> (rasp_dsl::Model, GuideSearchProblem) {
    let path = format!("{}/../../examples/{name}.rasp", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&path).unwrap();
    let model = rasp_dsl::parse_model(&source, &path)
        .unwrap_or_else(|d| panic!("{}", d.render(&source, &path, false)));
    let mut cas = rasp_cas::Cas::new();
    let a = rasp_cas::analyse(&model, &mut cas).unwrap();
    let b = model.synthesis.simulation.output_box.clone().unwrap();
    let lo: Vec<_> = b.iter().map(|p| p.0.clone()).collect();
    let hi: Vec<_> = b.iter().map(|p| p.1.clone()).collect();
    let f = |v: &[rasp_poly::Q]| v.iter().map(|q| q.to_f64().unwrap()).collect();
    let problem = GuideSearchProblem {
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
    (model, problem)
}

/// Runs the search (level family) and checks certification, coverage and the iteration log.
fn check(name: &str, degree: u32, iterations: u32, min_coverage: f64, psi_guides: bool) {
    check_with(
        name,
        degree,
        iterations,
        min_coverage,
        psi_guides,
        GuideFamily::Level,
    );
}

/// Runs the search with the given family and checks certification, coverage and the iteration log.
fn check_with(
    name: &str,
    degree: u32,
    iterations: u32,
    min_coverage: f64,
    psi_guides: bool,
    family: GuideFamily,
) {
    let (_, problem) = load(name);
    let opts = GuideSearchOptions {
        degree,
        iterations,
        patience: iterations,
        family,
        ..GuideSearchOptions::default()
    };
    let r = search_guide(&problem, &opts).unwrap();
    assert!(r.certified, "{name}: {:?}", r.failure);
    assert_eq!(r.psi_guides, psi_guides, "{name}");
    assert!(
        r.coverage >= min_coverage,
        "{name}: coverage {} below {min_coverage}",
        r.coverage
    );
    if !psi_guides {
        let check = r.check.as_ref().expect("a guide check");
        assert!(check.ok(), "{name}: {:?}", check.failure());
        assert!(r.chosen as usize <= r.iterations.len());
        assert!(
            r.iterations
                .iter()
                .all(|i| i.coverage >= 0.0 && i.coverage <= 1.0)
        );
        // The guide is positive at the start point, which lies in the target.
        assert!(r.guide.eval_f64(&r.start) > 0.0, "{name}");
        assert!(problem.phi.eval_f64(&r.start) < 0.0, "{name}");
    }
}

#[test]
fn racetrack_guide_is_certified() {
    // Measured 0.9376 with 3 rounds (0.9608 with the model file's 40: the
    // search stops after 6, when the coverage stops growing).
    check("dubins", 6, 3, 0.93, false);
}

#[test]
fn arm_guide_is_certified() {
    // Measured 0.9858 with 3 rounds (0.9940 after 7).
    check("arm2", 4, 3, 0.98, false);
}

#[test]
fn ball_family_still_certifies() {
    // The slower family grown from a ball: measured 0.0400 with 4 rounds.
    check_with("dubins", 4, 4, 0.035, false, GuideFamily::Ball);
}

#[test]
fn poly4_keeps_psi() {
    check("poly4", 4, 5, 1.0, true);
}

#[test]
fn shipped_dubins_guide_certifies_through_the_pipeline() {
    let (model, _) = load("dubins-guided");
    let s = synthesize(&model, &SynthConfig::default()).unwrap();
    assert!(s.certified, "{:?}", s.reason);
    assert!(s.coverage.unwrap() > 0.95, "{:?}", s.coverage);
}
