//! The last stage, and the whole of `rasp synth` as one call: the law
//! checked in floating point, deployed, simulated, and its files (sources,
//! plots, JSON and Markdown reports) as values; writing them is the
//! caller's business.

use crate::deployment::{self, Deployed};
use crate::error::PipelineError;
use crate::law::{law_in, prepare};
use crate::model::Model;
use crate::observer::{Observer, Stage, stage};
use crate::options::Options;
use crate::simulation::{
    DEFAULT_SEED, SYNTH_SAMPLES, Simulated, clean, limit_violations, sim_config, simulate_and_plot,
    summary_line,
};
use crate::synthesis::{Run, reports, revoke, synthesise};
use rasp_codegen::{Lang, LoweredLaw, sources};
use serde_json::json;

/// One file of a run: its plain name and its contents.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct File {
    /// The file name, without directories (`report.json`, `NAME_controller.c`, ...).
    pub name: String,
    /// The bytes to write.
    pub contents: Vec<u8>,
}

/// The files a run produces, in the order they were made.
#[derive(Clone, Debug, Default)]
pub struct Artifacts {
    /// Every file.
    pub files: Vec<File>,
}

impl Artifacts {
    fn add(&mut self, name: impl Into<String>, contents: impl Into<Vec<u8>>) {
        self.files.push(File {
            name: name.into(),
            contents: contents.into(),
        });
    }

    /// The contents of the file called `name`, if the run made one.
    pub fn get(&self, name: &str) -> Option<&[u8]> {
        self.files
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.contents.as_slice())
    }

    /// The file called `name` as text, if the run made one and it is UTF-8.
    pub fn text(&self, name: &str) -> Option<&str> {
        self.get(name).and_then(|b| std::str::from_utf8(b).ok())
    }

    /// The files' names, in order.
    pub fn names(&self) -> Vec<&str> {
        self.files.iter().map(|f| f.name.as_str()).collect()
    }
}

/// Everything a run of [`synth`] produced.
pub struct Outcome {
    /// The synthesis with its final verdict and `report.json`.
    pub run: Run,
    /// The level set the deployment analysis proved, when it ran and
    /// proved one.
    pub deployed: Option<Deployed>,
    /// The law exactly as the generated code computes it, its header
    /// stating the final verdict; `None` without a controller.
    pub law: Option<LoweredLaw>,
    /// The files.
    pub artifacts: Artifacts,
}

impl Outcome {
    /// Whether the run is certified end to end.
    pub fn certified(&self) -> bool {
        self.run.synthesis.certified
    }

    /// Whether the files should be kept: a certified run, or with
    /// `allow_uncertified` any run with a controller (marked NOT certified).
    pub fn keep(&self, allow_uncertified: bool) -> bool {
        self.certified() || (allow_uncertified && self.run.synthesis.controller.is_some())
    }
}

/// Runs every stage of `rasp synth` on `model`: synthesis, then
/// [`deliver`].
pub fn synth(
    model: Model,
    options: &Options,
    observer: &mut dyn Observer,
) -> Result<Outcome, PipelineError> {
    let run = synthesise(model, &options.synthesis, observer)?;
    deliver(run, options, observer)
}

/// The stages after the synthesis: checks the controller in floating
/// point, deploys it, simulates it and makes its sources, plots and
/// reports; a failed check or an unclean simulation revokes the
/// certificate before the sources are made, so their headers tell the
/// truth.
pub fn deliver(
    mut run: Run,
    options: &Options,
    observer: &mut dyn Observer,
) -> Result<Outcome, PipelineError> {
    let mut artifacts = Artifacts::default();
    let mut law = None;
    let mut deployed = None;
    let cfg = sim_config(&run, options.samples, DEFAULT_SEED, SYNTH_SAMPLES).map(|mut c| {
        c.progress = options.sim_progress;
        c
    });
    let closed = stage(observer, Stage::FloatCheck, || {
        prepare(&mut run, cfg.as_ref())
    });
    if let Some(closed) = closed {
        deployed = deployment::wanted(&run, options.deploy)
            .then(|| {
                stage(observer, Stage::Deployment, || {
                    let n = options.deploy_samples;
                    deployment::analyse(&mut run, &closed, cfg.as_ref(), n, options.decision_boxes)
                })
            })
            .flatten();
        let cfg_all = cfg.clone();
        if let Some(cfg) = cfg.filter(|_| options.simulate) {
            let initial = deployed.as_ref().map(|d| d.initial_states(cfg.samples));
            let Simulated {
                summary,
                json,
                plots,
            } = stage(observer, Stage::Simulation, || {
                simulate_and_plot(&run, &closed, &cfg, true, initial)
            })?;
            for p in plots {
                artifacts.add(p.name, p.bytes);
            }
            run.report["simulation"] = json;
            // No drawn state in the certified set is no evidence either way; the
            // report says so, and the proof stands.
            if summary.samples == 0 {
                run.report["simulation_note"] = json!(
                    "no initial state of the simulation box was drawn inside the certified set"
                );
            } else if !clean(&summary) {
                revoke(
                    &mut run,
                    format!(
                        "the closed-loop simulation is not clean: {}",
                        summary_line(&summary)
                    ),
                );
            }
            if let Some(why) = crate::simulation::internal_blowup(&run, &cfg, &summary) {
                revoke(&mut run, why);
            }
            if limit_violations(&run.report["simulation"]) > 0 && run.synthesis.certified {
                revoke(
                    &mut run,
                    "a simulated input left its declared limits from the certified level set"
                        .into(),
                );
            }
            // Only from a level set: in all of C_Psi the inputs are unbounded
            // near the singular set, and so is the rate a held input needs.
            if let Some(d) = deployed
                .as_ref()
                .filter(|_| run.synthesis.certified && clean(&summary))
            {
                let initial = d.initial_states(cfg.samples);
                run.report["sampled_data"] = stage(observer, Stage::SampledData, || {
                    crate::period::search(&closed, &cfg, &summary, &initial)
                });
            }
            run.simulation = Some(summary);
        }
        observer.started(Stage::Artifacts);
        let t = std::time::Instant::now();
        let (mut code, single) = law_in(&run, &closed, cfg_all.as_ref(), options.precision)
            .map_err(PipelineError::Codegen)?;
        if let Some(d) = deployed.as_ref().filter(|_| run.synthesis.certified) {
            code.set_deployment(Some(
                d.for_code(crate::disturbance::code_notes(&run.report)),
            ));
        }
        if let Some(single) = single {
            run.report["single_precision"] = json!(single);
        }
        let mut names = Vec::new();
        for lang in [Lang::C, Lang::Rust] {
            for (name, text) in sources(&code, lang) {
                artifacts.add(name.clone(), text);
                names.push(name);
            }
        }
        run.report["generated"] = json!(names);
        run.report["ssa_instructions"] = json!(code.control_program().op_count());
        law = Some(code);
        for (name, text) in reports(&mut run) {
            artifacts.add(name, text);
        }
        observer.finished(Stage::Artifacts, t.elapsed().as_secs_f64());
    } else {
        stage(observer, Stage::Artifacts, || {
            for (name, text) in reports(&mut run) {
                artifacts.add(name, text);
            }
        });
    }
    Ok(Outcome {
        run,
        deployed,
        law,
        artifacts,
    })
}
