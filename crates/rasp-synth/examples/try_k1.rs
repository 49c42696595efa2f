//! Tries step one on a model's guiding function with several settings (a development aid).

use rasp_poly::q_parse;
use rasp_synth::k1::{K1Options, K1Problem, solve_k1};

fn main() {
    let path = std::env::args().nth(1).expect("usage: try_k1 FILE");
    let source = std::fs::read_to_string(&path).unwrap();
    let model = rasp_dsl::parse_model(&source, &path)
        .unwrap_or_else(|d| panic!("{}", d.render(&source, &path, false)));
    let mut cas = rasp_cas::Cas::new();
    let a = rasp_cas::analyse(&model, &mut cas).unwrap();
    let b = model.synthesis.simulation.output_box.clone().unwrap();
    let lo: Vec<_> = b.iter().map(|p| p.0.clone()).collect();
    let hi: Vec<_> = b.iter().map(|p| p.1.clone()).collect();
    for (deg, md, lam, form) in [
        (3, None, None, rasp_sos::SdpForm::Image),
        (3, None, None, rasp_sos::SdpForm::Kernel),
        (3, None, Some("1/10"), rasp_sos::SdpForm::Image),
        (4, None, None, rasp_sos::SdpForm::Image),
        (5, None, None, rasp_sos::SdpForm::Image),
    ] {
        let p = K1Problem {
            psi: a.guide.clone().unwrap_or(a.psi.clone()),
            phi: a.phi.clone(),
            domain: a.domain.clone(),
            scaling: rasp_synth::scaling::Scaling::from_box(&lo, &hi),
            k1_degree: deg,
            multiplier_degree: md,
        };
        let opts = K1Options {
            lambda: lam.map(|l| q_parse(l).unwrap()),
            sdp_form: form,
            ..K1Options::default()
        };
        let r = solve_k1(&p, &opts).unwrap();
        let v = match &r.verdict {
            rasp_synth::k1::K1Verdict::Certified(c) => format!("certified N={}", c.denominator),
            other => format!("{other:?}").chars().take(300).collect(),
        };
        println!(
            "deg {deg} md {md:?} lam {lam:?} {form:?}: lambda {} stats lmax {:?} margin {:?} solve {:?} -> {v}",
            r.lambda, r.stats.lambda_max, r.stats.margin, r.stats.solve
        );
    }
}
