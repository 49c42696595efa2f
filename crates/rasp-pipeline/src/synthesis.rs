//! The synthesis stage: a [`Model`] to a [`Run`], the exact certificate,
//! the backstepped law and `report.json`, to which later stages add keys.

use crate::error::PipelineError;
use crate::model::Model;
use crate::observer::{Observer, Stage, stage};
use rasp_synth::report::{certificate_json, k1_json, report_json, report_md};
use rasp_synth::{SynthConfig, Synthesis, synthesize};
use serde_json::{Value, json};

/// A finished synthesis with its report, ready to be deployed or extended.
pub struct Run {
    /// The model as loaded.
    pub loaded: Model,
    /// Everything the synthesis produced.
    pub synthesis: Synthesis,
    /// `report.json`, to which later stages add keys.
    pub report: Value,
    /// The closed-loop simulation's counts, when one ran.
    pub simulation: Option<rasp_sim::Summary>,
}

/// Synthesises `model` with `cfg` (reported to `observer` as
/// [`Stage::Synthesis`]); a run that does not certify is a `Run` too.
pub fn synthesise(
    model: Model,
    cfg: &SynthConfig,
    observer: &mut dyn Observer,
) -> Result<Run, PipelineError> {
    let synthesis = stage(observer, Stage::Synthesis, || synthesize(&model.model, cfg))?;
    let report = report_json(&synthesis, &model.model.name, &model.path, model.parse_time);
    Ok(Run {
        loaded: model,
        synthesis,
        report,
        simulation: None,
    })
}

/// Withdraws the certificate of a run: the proof holds, but the controller
/// does not work as certified (or adds the finding to the reason of a run
/// that was never certified).
pub fn revoke(run: &mut Run, why: String) {
    let s = &mut run.synthesis;
    let reason = match (&s.reason, s.certified) {
        (Some(r), false) => format!("{r}; also, {why}"),
        _ => why,
    };
    s.certified = false;
    s.reason = Some(reason.clone());
    run.report["certified"] = json!(false);
    run.report["reason"] = json!(reason);
    run.report["coverage"] = serde_json::Value::Null;
}

/// The JSON and Markdown files of a run, by name: `k1.json` (when step one
/// ran), `certificate.json`, `report.json` and `report.md`.
pub fn reports(run: &mut Run) -> Vec<(String, String)> {
    let mut files = Vec::new();
    if let Some(k1) = k1_json(&run.synthesis) {
        files.push(("k1.json".into(), pretty(&k1)));
    }
    let cert = certificate_json(&mut run.synthesis, &run.loaded.model, &run.loaded.path);
    files.push(("certificate.json".into(), pretty(&cert)));
    files.push(("report.json".into(), pretty(&run.report)));
    files.push(("report.md".into(), report_md(&run.report)));
    files
}

/// `v` as pretty JSON with a final newline, as the files hold it.
pub fn pretty(v: &Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}
