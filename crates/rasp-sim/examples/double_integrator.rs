//! Simulates the hand-written double-integrator loop of the tests and draws
//! the three figures into the directory given as the first argument.

#[path = "../tests/common/mod.rs"]
mod common;

use common::DoubleIntegrator;
use rasp_sim::{
    ClosedLoop, PlotOptions, SimConfig, SliceCertificate, plot_certificate, plot_output_plane,
    plot_slices, simulate,
};

type Certificate<'a> = Box<dyn Fn(&[f64]) -> f64 + Sync + 'a>;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "sim-plots".into());
    let dir = std::path::Path::new(&dir);
    let loop_ = DoubleIntegrator::certified();
    let cfg = SimConfig {
        samples: 1000,
        seed: 1,
        horizon: 60.0,
        stored_paths: 100,
        ..SimConfig::new(DoubleIntegrator::bounds())
    };
    let result = simulate(&loop_, &cfg)?;
    println!("{}", result.summary);
    let opts = PlotOptions {
        system_name: Some("Double integrator".into()),
        window: Some([(-1.15, 1.15), (-1.15, 1.15)]),
        ..PlotOptions::default()
    };
    let mut files = plot_output_plane(&loop_, &result, &opts, dir)?;
    files.extend(plot_certificate(&result, &opts, dir)?);
    let loops: Vec<DoubleIntegrator> = [0.1, 0.25, 1.0, 4.0]
        .into_iter()
        .map(|mu| DoubleIntegrator {
            mu,
            ..DoubleIntegrator::certified()
        })
        .collect();
    let certs: Vec<Certificate> = loops
        .iter()
        .map(|l| Box::new(move |x: &[f64]| l.certificate(x)) as Certificate)
        .collect();
    let slices: Vec<SliceCertificate> = loops
        .iter()
        .zip(&certs)
        .map(|(l, c)| SliceCertificate {
            mu: l.mu,
            certificate: c.as_ref(),
        })
        .collect();
    let slice = |y: &[f64], x: &mut [f64]| x.copy_from_slice(&[y[0], 0.0, y[1], 0.0]);
    files.extend(plot_slices(&loop_, &slice, &slices, &opts, dir)?);
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
