//! The library reports its stages to an observer: each once, in order,
//! each started before it finishes, and only the stages that run.

use rasp_pipeline::{Model, Observer, Options, Stage, synth};

/// Every call, in order.
#[derive(Default)]
struct Record(Vec<(&'static str, Stage)>);

impl Observer for Record {
    fn started(&mut self, stage: Stage) {
        self.0.push(("started", stage));
    }
    fn finished(&mut self, stage: Stage, seconds: f64) {
        assert!(seconds >= 0.0 && seconds.is_finite(), "{stage}: {seconds}");
        self.0.push(("finished", stage));
    }
}

fn model() -> Model {
    let file = format!(
        "{}/../../tests/systems/double_integrator_limits.rasp",
        env!("CARGO_MANIFEST_DIR")
    );
    let source = std::fs::read_to_string(&file).expect("the model file");
    Model::parse(source, &file).expect("a valid model")
}

/// The calls a run of `stages` makes: each started, then finished.
fn expected(stages: &[Stage]) -> Vec<(&'static str, Stage)> {
    stages
        .iter()
        .flat_map(|&s| [("started", s), ("finished", s)])
        .collect()
}

#[test]
fn a_deployed_and_simulated_run_reports_every_stage_once_in_order() {
    let mut seen = Record::default();
    let outcome = synth(model(), &Options::default(), &mut seen).expect("the run completes");
    assert!(outcome.certified(), "{:?}", outcome.run.synthesis.reason);
    assert_eq!(seen.0, expected(&Stage::ALL));
    // What the stages produced is there: the proven level, the simulation
    // and the period search in the report, the sources and plots as files.
    assert!(outcome.deployed.is_some());
    assert!(outcome.run.report["sampled_data"].is_object());
    let names = outcome.artifacts.names();
    for f in [
        "certificate.svg",
        "double_integrator_limits_controller.c",
        "double_integrator_limits_controller.rs",
        "report.json",
    ] {
        assert!(names.contains(&f), "{f} missing from {names:?}");
    }
}

#[test]
fn a_run_without_simulation_reports_neither_simulation_nor_period() {
    let mut seen = Record::default();
    let options = Options {
        simulate: false,
        ..Options::default()
    };
    synth(model(), &options, &mut seen).expect("the run completes");
    assert_eq!(
        seen.0,
        expected(&[
            Stage::Synthesis,
            Stage::FloatCheck,
            Stage::Deployment,
            Stage::Artifacts
        ])
    );
}
