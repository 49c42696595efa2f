//! A certified controller for a model built at run time: a double
//! integrator whose actuator limit is given on the command line
//! (`cargo run --release -p rasp-pipeline --example runtime_model -- 3`),
//! synthesised, deployed and evaluated without writing a file; the stages
//! are reported as they end.

use rasp_pipeline::{Model, Observer, Options, PipelineError, Stage, synth};

/// Prints each stage as it ends.
struct Print;

impl Observer for Print {
    fn finished(&mut self, stage: Stage, seconds: f64) {
        println!("{stage}: {seconds:.3} s");
    }
}

fn main() -> Result<(), PipelineError> {
    let limit: u32 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(2);
    let text = format!(
        "model double_integrator
state p, v
input a in [-{limit}, {limit}]
der(p) = v
der(v) = a
output y = p
safe psi = 1 - y^2
target phi = y^2 - 1/100
synthesis {{
  mu = 1
  k1_degree = 1
  simulate {{
    box p in [-1, 1], v in [-1, 1]
    horizon = 400
    samples = 20
  }}
}}
"
    );
    let model = Model::parse(text, "runtime.rasp")?;
    let outcome = synth(model, &Options::default(), &mut Print)?;
    match &outcome.run.synthesis.reason {
        None => println!("certified"),
        Some(why) => println!("not certified: {why}"),
    }
    if let Some(d) = &outcome.deployed {
        for i in &d.inputs {
            println!("|{}| <= {:.4} proven on the level set", i.name, i.bound);
        }
    }
    for f in &outcome.artifacts.files {
        println!("{} ({} bytes)", f.name, f.contents.len());
    }
    if let Some(law) = &outcome.law {
        let mut u = [0.0];
        let status = law.control(&[0.5, 0.0], &mut u);
        println!("u(0.5, 0) = {:.6} ({status:?})", u[0]);
    }
    Ok(())
}
