//! The shipped examples end to end through the library: poly4 certifies,
//! the paper's racetrack and arm end with the obstruction.

use rasp_synth::{SynthConfig, synthesize};

fn run(name: &str) -> rasp_synth::Synthesis {
    let path = format!("{}/../../examples/{name}.rasp", env!("CARGO_MANIFEST_DIR"));
    let source = std::fs::read_to_string(&path).unwrap();
    let model = rasp_dsl::parse_model(&source, &path)
        .unwrap_or_else(|d| panic!("{}", d.render(&source, &path, false)));
    synthesize(&model, &SynthConfig::default()).unwrap()
}

#[test]
fn poly4_is_certified() {
    let s = run("poly4");
    assert!(s.certified, "{:?}", s.reason);
    assert!(s.controller.is_some());
}

#[test]
fn paper_racetrack_and_arm_end_with_the_obstruction() {
    for name in ["dubins", "arm2"] {
        let s = run(name);
        assert!(!s.certified);
        assert!(s.obstructions.blocks(), "{name}");
        assert!(
            s.k1.is_none(),
            "{name}: no SDP may run before the obstruction is reported"
        );
        let reason = s.reason.unwrap();
        assert!(reason.contains("guide"), "{reason}");
    }
}
