//! Proven bounds on level sets against answers derived by hand.

use num_traits::ToPrimitive;
use rasp_poly::Q;
use rasp_synth::deploy::bound_problem;
use rasp_synth::{SynthConfig, synthesize};

const DOUBLE_INTEGRATOR: &str = "model di
state p, v
input a
der(p) = v
der(v) = a
output y = p
safe psi = 1 - y^2
target phi = y^2 - 1/100
synthesis { mu = 1 k1_degree = 1 }
";

fn q(n: i64, d: i64) -> Q {
    Q::new(n.into(), d.into())
}

/// The double integrator's certified synthesis, with `[k0, k, mu, kappa]`
/// of its linear `k1(y) = k0 - k y` and its backstepping.
fn linear_double_integrator() -> (rasp_synth::Synthesis, [f64; 4]) {
    let model = rasp_dsl::parse_model(DOUBLE_INTEGRATOR, "di.rasp").unwrap();
    let s = synthesize(&model, &SynthConfig::default()).unwrap();
    assert!(s.certified, "{:?}", s.reason);
    let k1 = &s.k1.as_ref().unwrap().k1[0];
    assert!(k1.degree().unwrap_or(0) <= 1);
    let k0 = k1.coeff(&[0]).to_f64().unwrap();
    let k = -k1.coeff(&[1]).to_f64().unwrap();
    let d = s.design.as_ref().unwrap();
    let (mu, kappa) = (
        d.mu[0][0].to_f64().unwrap(),
        d.kappa[0][0].to_f64().unwrap(),
    );
    (s, [k0, k, mu, kappa])
}

/// The double integrator with a linear `k1(y) = k0 - k y`: in `(y, e)` with
/// `e = v - k1(y)`, the input is affine, `u = (kappa - k) e + (k^2 - 2 mu) y
/// - k k0`, and `S_c` is the ellipse `y^2 + e^2 / (2 mu) <= 1 - c`. So
/// `sup |u| = |k k0| + sqrt(1 - c) sqrt(a^2 + 2 mu b^2)` with
/// `a = k^2 - 2 mu`, `b = kappa - k`, attained at `y* = rho a / sqrt(..)`.
#[test]
fn the_double_integrator_input_bound_is_within_ten_percent_of_the_exact_supremum() {
    let (mut s, [k0, k, mu, kappa]) = linear_double_integrator();
    let d = s.design.clone().unwrap();
    let p = bound_problem(&mut s).unwrap().unwrap();
    for c in [q(1, 10), q(1, 2), q(9, 10)] {
        let rho = (1.0 - c.to_f64().unwrap()).sqrt();
        let (a, b) = (k * k - 2.0 * mu, kappa - k);
        let norm = (a * a + 2.0 * mu * b * b).sqrt();
        let exact = (k * k0).abs() + rho * norm;
        assert!(
            (rho * a / norm).abs() > 0.1,
            "the maximiser must lie outside the target"
        );
        let l = p.level_at(&c).unwrap();
        let bound = l.bounds.abs_bound(0);
        assert!(
            bound >= exact,
            "c = {c}: bound {bound} below the supremum {exact}"
        );
        assert!(
            bound <= 1.1 * exact,
            "c = {c}: bound {bound} above 1.1 x {exact}"
        );
        let sampled = l.bounds.abs_sampled(0);
        assert!(sampled <= exact * (1.0 + 1e-9) && sampled >= 0.9 * exact);
        // Outside the target psi <= 1 - 1/100, so the reach-time bound
        // ln(M / c) / lambda holds with M = 99/100 (and within 1% of it).
        let lambda = d.lambda.to_f64().unwrap();
        let t = (0.99 / c.to_f64().unwrap()).ln() / lambda;
        let tr = l.reach_time_bound;
        assert!(
            tr >= t && tr <= t * 1.01 + 1e-9,
            "c = {c}: {tr} against {t}"
        );
        eprintln!(
            "c = {c}: bound {bound:.6} exact {exact:.6} sampled {sampled:.6} boxes {} time {tr:.4} ({t:.4})",
            l.bounds.boxes
        );
    }
}

/// A decision resumed from the boxes a lower level left open is sound and
/// complete where a fresh one is: on the double integrator with the limit
/// `|u| <= sup |u|` over `S_{1/2}` (by hand, as above; the supremum falls
/// as `c` grows), a decision at `c = 1/10` stopped after three boxes hands
/// its open boxes to `c = 3/10`, where the limit fails and must not be
/// proven, and to `c = 7/10`, where it holds and is proven.
#[test]
fn a_decision_resumed_from_a_lower_level_proves_only_what_holds() {
    use rasp_bound::{Interval, Open, Verdict};
    let (mut s, [k0, k, mu, kappa]) = linear_double_integrator();
    let (a, b) = (k * k - 2.0 * mu, kappa - k);
    let sup = |c: f64| (k * k0).abs() + (1.0 - c).sqrt() * (a * a + 2.0 * mu * b * b).sqrt();
    let l = sup(0.5);
    let limits = vec![Some(Interval::new(-l, l))];
    let p = bound_problem(&mut s).unwrap().unwrap();
    let (v, open) = p.decide_from(&p.region(&q(1, 10)).unwrap(), &limits, 3, None);
    assert_eq!(v, Verdict::Unknown, "a few boxes decide nothing at 1/10");
    let open: Open = open.expect("an open decision leaves its boxes");
    let (v, _) = p.decide_from(&p.region(&q(3, 10)).unwrap(), &limits, 200_000, Some(&open));
    assert_ne!(
        v,
        Verdict::Holds,
        "the limit fails at 3/10: {} > {l}",
        sup(0.3)
    );
    let (v, _) = p.decide_from(&p.region(&q(7, 10)).unwrap(), &limits, 200_000, Some(&open));
    assert_eq!(
        v,
        Verdict::Holds,
        "the limit holds at 7/10: {} < {l}",
        sup(0.7)
    );
}

/// The synthesis of the model file at `rel` (from the repository root),
/// with `edit` applied to its text first.
fn synthesised(rel: &str, edit: impl Fn(String) -> String) -> rasp_synth::Synthesis {
    let path = format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"));
    let source = edit(std::fs::read_to_string(&path).unwrap());
    let model = rasp_dsl::parse_model(&source, &path).unwrap();
    synthesize(&model, &SynthConfig::default()).unwrap()
}

fn example(name: &str) -> rasp_synth::Synthesis {
    synthesised(&format!("examples/{name}.rasp"), |s| s)
}

/// Checks the proven bounds of the level chosen without limits against
/// every `|u_i|` at 100,000 states drawn from `S_c` minus the target,
/// evaluated independently of the bound engine by the CAS's own f64
/// evaluator of the controller's `u(x)`: never below, at most 1.5 times.
fn check_against_samples(mut s: rasp_synth::Synthesis, seed: u64) -> rasp_bound::Problem {
    assert!(s.certified);
    let p = bound_problem(&mut s).unwrap().unwrap();
    let limits = vec![None; p.nu()];
    let l = p.choose_level(&limits).unwrap();
    let states = p.sample(&l.region, &l.bounds, 100_000, seed);
    assert_eq!(states.len(), 100_000);
    let ctrl = s.controller.as_ref().unwrap();
    let xs = s.analysis.system.states.clone();
    let mut worst = vec![0.0f64; p.nu()];
    for x in &states {
        let point: Vec<_> = xs.iter().copied().zip(x.iter().copied()).collect();
        let u = s.cas.eval_f64(&ctrl.u, &point);
        for (w, v) in worst.iter_mut().zip(&u) {
            *w = w.max(v.abs());
        }
        let psi = s.cas.eval_f64(&[ctrl.certificate], &point)[0];
        assert!(
            psi >= l.level.to_f64().unwrap() * (1.0 - 1e-9),
            "a sample outside S_c"
        );
    }
    for (i, w) in worst.iter().enumerate() {
        let b = l.bounds.abs_bound(i);
        assert!(*w <= b, "u{i}: sampled {w} above the proven {b}");
        assert!(
            *w >= b / 1.5,
            "u{i}: proven {b} more than 1.5 x the sampled {w}"
        );
    }
    p
}

/// mixed13, the shipped example whose bound search settles fastest.
#[test]
fn proven_bounds_hold_at_sampled_states_of_the_level_set() {
    check_against_samples(example("mixed13"), 7);
}

/// A unicycle (`tests/systems/unicycle_disc.rasp`, `mu = 1/100`): its speed
/// is solved from the chain map and its heading is an angle, so every box
/// of the search has its speed narrowed to what `S_c` allows there
/// (`Problem::contract`) before it is evaluated. The bounds found that way
/// must hold at the sampled states as well.
#[test]
fn bounds_with_a_contracted_solved_state_hold_at_sampled_states() {
    let s = synthesised("tests/systems/unicycle_disc.rasp", |s| s);
    let p = check_against_samples(s, 11);
    use rasp_bound::StateKind;
    assert!(p.kinds().contains(&StateKind::Solved), "{:?}", p.kinds());
    assert!(p.kinds().contains(&StateKind::Angle), "{:?}", p.kinds());
    assert!(p.over_velocity());
}

/// The search runs over the velocity only where the law is symmetric
/// under the mirror `(theta + pi, -v)`: a constant push on the speed,
/// `der(v) = a + 1/10`, puts `cos(theta) / 10` into the drift of `ydot`,
/// which the mirror negates, so that unicycle is searched over its states,
/// and its bounds still hold at sampled states.
#[test]
fn an_asymmetric_unicycle_is_searched_over_its_states() {
    let s = synthesised("tests/systems/unicycle_disc.rasp", |s| {
        s.replace("der(v) = a", "der(v) = a + 1/10")
    });
    let p = check_against_samples(s, 5);
    assert!(!p.over_velocity());
}

/// The unicycle with `mu = 1`: at low levels `S_c` holds states that stop
/// the car (`v = 0`, where `det A = v` vanishes), so no such level has
/// bounded inputs. The search runs over the velocity (`w = (v cos theta, v
/// sin theta)`), where a box whose `det A` may vanish has its midpoint's
/// errors moved to `w = 0`: that state lies in `S_c` here, and ends the
/// decision as a failure within 3,000 boxes, where the search for a proof
/// would spend its whole budget. The state reported is that stopped car,
/// with its `Psi` at or above the level.
#[test]
fn a_level_set_across_the_singular_set_fails_fast() {
    let mut s = synthesised("tests/systems/unicycle_disc.rasp", |s| {
        s.replace("mu = 1/100", "mu = 1")
    });
    let p = bound_problem(&mut s).unwrap().unwrap();
    let none = vec![None; p.nu()];
    for c in [q(1, 10), q(1, 2)] {
        let r = p.region(&c).unwrap();
        match p.decide(&r, &none, 3_000) {
            rasp_bound::Verdict::Fails { ratio, state, psi } => {
                assert!(ratio.is_infinite(), "c = {c}: {ratio}");
                assert!(state[3].abs() < 1e-9, "c = {c}: {state:?}");
                assert!(psi >= c.to_f64().unwrap(), "c = {c}: Psi {psi}");
            }
            v => panic!("c = {c}: {v:?}"),
        }
    }
}

/// Largest gap between the empirical distribution functions of `a` and
/// `b` (the two-sample Kolmogorov-Smirnov statistic).
fn ks_statistic(mut a: Vec<f64>, mut b: Vec<f64>) -> f64 {
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut gap) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        gap = gap.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    gap
}

/// The deployable racetrack's `S_c` is a thin tube about `v = |k1(y)|`, in
/// which the sampling refines its cover of boxes before drawing (at `c =
/// 10`, 0.2% of the draws within the search's boxes land inside). Its states
/// must be distributed as those of plain rejection within the search's
/// boxes (which gives up on a state after 200 draws, so it finds fewer):
/// per state coordinate, the two-sample Kolmogorov-Smirnov statistic stays
/// below its critical value at the 0.1% level, `1.949 sqrt((n + m) / nm)`.
#[test]
fn refined_draws_are_distributed_as_plain_rejection() {
    let mut s = example("dubins-deploy");
    let p = bound_problem(&mut s).unwrap().unwrap();
    let l = p.level_at(&q(10, 1)).unwrap();
    let refined = p.sample(&l.region, &l.bounds, 10_000, 3);
    let plain = p.sample_unrefined(&l.region, &l.bounds, 10_000, 4);
    let (n, m) = (refined.len() as f64, plain.len() as f64);
    assert!(n == 10_000.0 && m >= 2_000.0, "{n} {m}");
    let critical = 1.949 * ((n + m) / (n * m)).sqrt();
    for k in 0..p.nx() {
        let coord = |v: &[Vec<f64>]| v.iter().map(|x| x[k]).collect::<Vec<f64>>();
        let d = ks_statistic(coord(&refined), coord(&plain));
        let name = &p.state_names()[k];
        eprintln!("{name}: KS statistic {d:.4} of {n} and {m} states (critical {critical:.4})");
        assert!(d < critical, "{name}: {d} against {critical}");
    }
}

/// Declared input limits, exact.
type Limits = Vec<Option<(Q, Q)>>;

/// The double integrator's bound problem with the limit `|u| <= L` of the
/// known-answer tests below, `L` (in doubles) and the best level `c*` for it.
fn limited_double_integrator() -> (rasp_bound::Problem, Limits, f64, f64) {
    let (mut s, [k0, k, mu, kappa]) = linear_double_integrator();
    let (a, b) = (k * k - 2.0 * mu, kappa - k);
    let norm = (a * a + 2.0 * mu * b * b).sqrt();
    let lim = rasp_bound::round_up((k * k0).abs() + 0.5f64.sqrt() * norm);
    let l = lim.to_f64().unwrap();
    let best = 1.0 - ((l - (k * k0).abs()) / norm).powi(2);
    let p = bound_problem(&mut s).unwrap().unwrap();
    (p, vec![Some((-lim.clone(), lim))], l, best)
}

/// The level search on a known answer: the double integrator with the
/// limit `|u| <= L`, where `sup |u|` over `S_c` (by hand, as above) falls
/// to `L` at `c* = 1 - ((L - |k k0|) / norm)^2`. The chosen level lies
/// within the bisection's 1% and the three-digit rounding above `c*`; the
/// witness that refutes the levels below it is a state of `S_c` for the
/// level it was found at, with `Psi` below `c*` (where the limit breaks)
/// and above that level; and fewer boxes per decision never certify a
/// lower level than the default.
#[test]
fn the_level_search_finds_the_known_best_level_with_a_witness_below_it() {
    let (p, limits, _, best) = limited_double_integrator();
    let chosen = p.choose_level(&limits).unwrap();
    let c = chosen.level.to_f64().unwrap();
    assert!(chosen.miss.is_none());
    assert!(c >= best && c <= best * 1.012, "level {c} against {best}");
    let r = chosen.refuted.expect("a level below was refuted");
    let (at, psi) = (r.level.to_f64().unwrap(), r.psi);
    assert!(
        r.ratio > 1.0 && at <= psi && psi < best,
        "{r:?} against {best}"
    );
    let few = p.choose_level_with(&limits, Some(1_000)).unwrap();
    eprintln!(
        "best {best:.5}: level {c:.5}, witness {psi:.5} (found at {at:.5}); with 1,000 boxes {:.5}",
        few.level.to_f64().unwrap()
    );
    assert!(few.level >= chosen.level, "{} < {c}", few.level);
}

/// A refuting state's `Psi` handed to the level search moves only its
/// bracket: below the known best level `c*` (as above) the level is found
/// within the same 1.2%; above it (a wrong hint) the level comes out
/// above the hint, higher than it need be, and still proven within the
/// limit.
#[test]
fn a_refuting_hint_moves_only_the_bracket_of_the_level_search() {
    let (p, limits, l, best) = limited_double_integrator();
    let below = p
        .choose_level_above(&limits, None, Some(0.9 * best))
        .unwrap();
    let c = below.level.to_f64().unwrap();
    assert!(below.miss.is_none());
    assert!(c >= best && c <= best * 1.012, "level {c} against {best}");
    let hint = 0.5 * (best + 1.0);
    let above = p.choose_level_above(&limits, None, Some(hint)).unwrap();
    let c = above.level.to_f64().unwrap();
    assert!(above.miss.is_none());
    assert!(c >= hint, "level {c} below the hint {hint}");
    assert!(
        above.bounds.abs_bound(0) <= l,
        "{:?}",
        above.bounds.input_range
    );
}
