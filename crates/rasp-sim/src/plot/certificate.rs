//! Figure: the certificate `Psi(x(t))` along trajectories.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::PlotOptions;
use super::render::{ensure_font, write_figure};
use super::style::*;
use crate::error::PlotError;
use crate::monte_carlo::SimResult;
use crate::trajectory::{Outcome, Trajectory};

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

fn certificate_svg(result: &SimResult, opts: &PlotOptions) -> Result<String, PlotError> {
    ensure_font()?;
    let shown: Vec<&Trajectory> = result
        .trajectories
        .iter()
        .filter(|t| t.path.as_ref().is_some_and(|p| !p.is_empty()))
        .take(opts.max_trajectories)
        .collect();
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

    let width = px(opts.width.max(300) as f64);
    let height = (0.62 * width as f64).round() as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                opts.title(&format!(
                    "certificate Ψ(x(t)) along {} trajectories",
                    shown.len()
                )),
                font(22.0),
            )
            .margin(px(16.0))
            .x_label_area_size(px(55.0))
            .y_label_area_size(px(75.0))
            .build_cartesian_2d(window[0].0..window[0].1, window[1].0..window[1].1)
            .map_err(draw_err)?;
        let (xfmt, yfmt) = (
            tick_formatter(window[0].1 - window[0].0),
            tick_formatter(window[1].1 - window[1].0),
        );
        chart
            .configure_mesh()
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .axis_style(BLACK.stroke_width(px(1.0)))
            .x_desc("time t")
            .y_desc("Ψ(x(t))")
            .axis_desc_style(font(18.0))
            .label_style(font(14.0))
            .light_line_style(TRANSPARENT)
            .bold_line_style(GRID_LINE.mix(0.5))
            .draw()
            .map_err(draw_err)?;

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
        for (k, t) in shown.iter().enumerate() {
            let Some(p) = &t.path else { continue };
            let pts: Vec<(f64, f64)> =
                p.t.iter()
                    .copied()
                    .zip(p.certificate.iter().copied())
                    .collect();
            let series = chart
                .draw_series(LineSeries::new(pts, line))
                .map_err(draw_err)?;
            if k == 0 {
                series
                    .label("Ψ(x(t)) along a trajectory")
                    .legend(move |(x, y)| legend_line((x, y), line));
            }
        }
        let ends = |reached: bool| {
            shown
                .iter()
                .filter(move |t| (t.outcome == Outcome::Reached) == reached)
                .filter_map(|t| {
                    let p = t.path.as_ref()?;
                    Some((*p.t.last()?, *p.certificate.last()?))
                })
                .collect::<Vec<_>>()
        };
        chart
            .draw_series(
                ends(true)
                    .into_iter()
                    .map(|p| Cross::new(p, px(4.0), END.stroke_width(px(2.0)))),
            )
            .map_err(draw_err)?
            .label("target reached")
            .legend(|(x, y)| Cross::new((x + pxi(9.0), y), px(4.0), END.stroke_width(px(2.0))));
        let failed = ends(false);
        if !failed.is_empty() {
            chart
                .draw_series(
                    failed
                        .into_iter()
                        .map(|p| Cross::new(p, px(4.0), FAILURE.stroke_width(px(2.0)))),
                )
                .map_err(draw_err)?
                .label("stopped outside the target")
                .legend(|(x, y)| {
                    Cross::new((x + pxi(9.0), y), px(4.0), FAILURE.stroke_width(px(2.0)))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .margin(px(10.0))
            .legend_area_size(px(26.0))
            .background_style(WHITE.mix(0.9))
            .border_style(GRID_LINE)
            .label_font(font(13.0))
            .draw()
            .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    Ok(nominal_size(svg, width, height))
}
