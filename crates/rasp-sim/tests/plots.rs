//! The figures are written as well-formed SVG and PNG files.

mod common;

use std::path::Path;

use common::DoubleIntegrator;
use rasp_sim::{
    PlotError, PlotOptions, SimConfig, SliceCertificate, plot_certificate, plot_output_plane,
    plot_slices, simulate,
};

fn result() -> rasp_sim::SimResult {
    let cfg = SimConfig {
        samples: 30,
        seed: 4,
        horizon: 60.0,
        stored_paths: 30,
        progress: false,
        ..SimConfig::new(DoubleIntegrator::bounds())
    };
    simulate(&DoubleIntegrator::certified(), &cfg).expect("valid")
}

fn options() -> PlotOptions {
    PlotOptions {
        prefix: "di_".into(),
        system_name: Some("double integrator".into()),
        window: Some([(-1.2, 1.2), (-1.2, 1.2)]),
        grid: 121,
        ..PlotOptions::default()
    }
}

// Both files exist under the expected names: the SVG parses as an SVG
// document with the expected texts, the PNG has its signature and a header
// of twice the SVG size (png_scale = 2).
fn check(files: &[std::path::PathBuf], dir: &Path, stem: &str, texts: &[&str]) {
    let svg_path = dir.join(format!("{stem}.svg"));
    let png_path = dir.join(format!("{stem}.png"));
    assert_eq!(files, [svg_path.clone(), png_path.clone()]);
    let svg = std::fs::read_to_string(&svg_path).expect("svg written");
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
    assert!(svg.trim_end().ends_with("</svg>"));
    for t in texts {
        assert!(svg.contains(t), "{t:?} missing from {stem}.svg");
    }
    let width: u32 = attr(&svg, "width");
    let height: u32 = attr(&svg, "height");
    let png = std::fs::read(&png_path).expect("png written");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&png[12..16], b"IHDR");
    let be = |k: usize| u32::from_be_bytes([png[k], png[k + 1], png[k + 2], png[k + 3]]);
    assert_eq!((be(16), be(20)), (2 * width, 2 * height));
    assert!(png.len() > 10_000, "a real picture, not an empty frame");
    let leftovers = std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .count();
    assert_eq!(leftovers, 0, "no temporary files left");
}

fn attr(svg: &str, name: &str) -> u32 {
    let key = format!("{name}=\"");
    let start = svg.find(&key).expect("attribute") + key.len();
    let end = start + svg[start..].find('"').expect("closing quote");
    svg[start..end].parse().expect("integer")
}

#[test]
fn output_plane_and_certificate_figures() {
    let dir = tempfile::tempdir().expect("tempdir");
    let r = result();
    let loop_ = DoubleIntegrator::certified();
    let files = plot_output_plane(&loop_, &r, &options(), dir.path()).expect("drawn");
    check(
        &files,
        dir.path(),
        "di_output_plane",
        &["double integrator", "ψ = 0", "φ = 0", "y₁ = x₁", "start"],
    );
    let files = plot_certificate(&r, &options(), dir.path()).expect("drawn");
    check(
        &files,
        dir.path(),
        "di_certificate",
        &["Ψ(x(t))", "time t", "30 trajectories"],
    );
}

#[test]
fn slices_for_several_mu() {
    let dir = tempfile::tempdir().expect("tempdir");
    let loops: Vec<DoubleIntegrator> = [0.25, 1.0, 4.0]
        .into_iter()
        .map(|mu| DoubleIntegrator {
            mu,
            ..DoubleIntegrator::certified()
        })
        .collect();
    use rasp_sim::ClosedLoop;
    type Certificate<'a> = Box<dyn Fn(&[f64]) -> f64 + Sync + 'a>;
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
    let slice = |y: &[f64], x: &mut [f64]| {
        x.copy_from_slice(&[y[0], 0.0, y[1], 0.0]);
    };
    let files = plot_slices(&loops[0], &slice, &slices, &options(), dir.path()).expect("drawn");
    check(
        &files,
        dir.path(),
        "di_slices",
        &["μ = 0.25", "μ = 1", "μ = 4", "ψ = 0", "slice x2 = x4 = 0"],
    );
    // Without a window there is nothing to frame the slice with.
    let no_window = PlotOptions {
        window: None,
        ..options()
    };
    assert!(matches!(
        plot_slices(&loops[0], &slice, &slices, &no_window, dir.path()),
        Err(PlotError::Unsupported(_))
    ));
}

#[test]
fn unsupported_inputs_are_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut r = result();
    for t in &mut r.trajectories {
        t.path = None;
    }
    let no_paths = PlotOptions {
        window: None,
        ..options()
    };
    let loop_ = DoubleIntegrator::certified();
    assert!(matches!(
        plot_output_plane(&loop_, &r, &no_paths, dir.path()),
        Err(PlotError::Unsupported(_))
    ));
    assert!(matches!(
        plot_certificate(&r, &options(), dir.path()),
        Err(PlotError::Unsupported(_))
    ));
    let bad_window = PlotOptions {
        window: Some([(1.0, 1.0), (0.0, 1.0)]),
        ..options()
    };
    assert!(plot_output_plane(&loop_, &result(), &bad_window, dir.path()).is_err());
    assert!(
        std::fs::read_dir(dir.path()).expect("dir").next().is_none(),
        "nothing written"
    );
}
