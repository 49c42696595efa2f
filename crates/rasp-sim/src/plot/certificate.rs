//! Figure: the certificate `Psi(x(t))` along trajectories.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::PlotOptions;
use super::chart::*;
use super::render::{FigureFile, ensure_font, figure_files, write_figure};
use super::style::*;
use crate::error::PlotError;
use crate::monte_carlo::SimResult;

/// Draws `certificate.svg` and `.png` into `dir`: `Psi(x(t))` against time
/// along the stored trajectories of `result`, with their end points marked.
pub fn plot_certificate(
    result: &SimResult,
    opts: &PlotOptions,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let svg = certificate_svg(result, opts)?;
    write_figure(dir, &opts.file("certificate"), &svg, opts.png_scale)
}

/// The files of [`plot_certificate`], in memory.
pub fn certificate_files(
    result: &SimResult,
    opts: &PlotOptions,
) -> Result<Vec<FigureFile>, PlotError> {
    let svg = certificate_svg(result, opts)?;
    figure_files(&opts.file("certificate"), &svg, opts.png_scale)
}

fn certificate_svg(result: &SimResult, opts: &PlotOptions) -> Result<String, PlotError> {
    ensure_font()?;
    let shown = opts.shown(result);
    let points = shown.iter().flat_map(|t| {
        let p = t.path.as_ref().map(|p| (&p.t[..], &p.certificate[..]));
        let (ts, cs) = p.unwrap_or((&[], &[]));
        ts.iter().copied().zip(cs.iter().copied())
    });
    let [(_, t_max), (c_lo, c_hi)] = extent(points, 0.04).ok_or_else(|| {
        PlotError::Unsupported("no stored paths to draw the certificate along".into())
    })?;
    // Time starts at zero; the value axis always shows the level Psi = 0.
    let window = check_window([(0.0, t_max.max(1e-9)), (c_lo.min(0.0), c_hi.max(0.0))])?;

    let width = drawn_width(opts);
    let height = (0.62 * width as f64).round() as u32;
    svg_figure(width, height, |root| {
        let mut chart = chart_on(
            root,
            opts.title(&format!(
                "certificate Ψ(x(t)) along {} trajectories",
                shown.len()
            )),
            window,
            (55.0, 75.0),
        )?;
        draw_mesh(&mut chart, window, ("time t", "Ψ(x(t))"), 0.5)?;

        chart
            .draw_series(DashedLineSeries::new(
                vec![(window[0].0, 0.0), (window[0].1, 0.0)],
                pxi(8.0),
                pxi(5.0),
                BLACK.stroke_width(px(1.0)),
            ))
            .map_err(draw_err)?
            .label("Ψ = 0 (boundary of the certified set)")
            .legend(|(x, y)| legend_dash((x, y), BLACK.stroke_width(px(1.0))));
        let line = TRAJECTORY.mix(0.55).stroke_width(px(1.0));
        let paths = shown.iter().filter_map(|t| t.path.as_ref()).map(|p| {
            let pts = p.t.iter().copied().zip(p.certificate.iter().copied());
            LineSeries::new(pts, line)
        });
        draw_listed_once(
            &mut chart,
            paths,
            "Ψ(x(t)) along a trajectory",
            move |(x, y)| legend_line((x, y), line),
        )?;
        draw_ends(
            &mut chart,
            &shown,
            |p| Some((*p.t.last()?, *p.certificate.last()?)),
            ("target reached", "stopped outside the target"),
        )?;
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)
    })
}
