//! Figure: trajectories in the output plane over the safe set, the target and the `k1` field.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::PlotOptions;
use super::contour::Grid;
use super::render::{ensure_font, write_figure};
use super::style::*;
use crate::closed_loop::ClosedLoop;
use crate::error::PlotError;
use crate::monte_carlo::SimResult;
use crate::trajectory::{Outcome, Trajectory};

/// Draws `output_plane.svg` and `.png` into `dir`: the `psi = 0` and
/// `phi = 0` contours, the `k1` field and the stored trajectories of `result`
/// as dashed lines from an orange start dot to a green end cross (red when
/// the trajectory did not reach the target). Needs two outputs.
pub fn plot_output_plane(
    loop_: &dyn ClosedLoop,
    result: &SimResult,
    opts: &PlotOptions,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let svg = output_plane_svg(loop_, result, opts)?;
    write_figure(dir, &opts.file("output_plane"), &svg, opts.png_scale)
}

fn output_plane_svg(
    loop_: &dyn ClosedLoop,
    result: &SimResult,
    opts: &PlotOptions,
) -> Result<String, PlotError> {
    ensure_font()?;
    if loop_.ny() != 2 {
        return Err(PlotError::Unsupported(format!(
            "the output plane needs 2 outputs, the loop has {}",
            loop_.ny()
        )));
    }
    let shown: Vec<&Trajectory> = result
        .trajectories
        .iter()
        .filter(|t| t.path.as_ref().is_some_and(|p| !p.is_empty()))
        .take(opts.max_trajectories)
        .collect();
    let window = match opts.window {
        Some(w) => w,
        None => extent(
            shown.iter().flat_map(|t| {
                let p = t.path.as_ref().map_or(&[][..], |p| &p.y[..]);
                p.chunks_exact(2).map(|c| (c[0], c[1]))
            }),
            0.1,
        )
        .ok_or_else(|| {
            PlotError::Unsupported("no window given and no stored paths to fit one to".into())
        })?,
    };
    let window = check_window(window)?;
    let (wx, wy) = (window[0], window[1]);

    let grid = opts.grid.max(2);
    let psi = Grid::sample(window, grid, |a, b| loop_.psi(&[a, b]));
    let minus_psi = Grid::sample(window, grid, |a, b| -loop_.psi(&[a, b]));
    let minus_phi = Grid::sample(window, grid, |a, b| -loop_.phi(&[a, b]));
    let phi = Grid::sample(window, grid, |a, b| loop_.phi(&[a, b]));

    let width = px(opts.width.max(300) as f64);
    let (label_x, label_y, margin, caption) = (px(55.0), px(70.0), px(16.0), px(44.0));
    let height = equal_aspect_height(
        width,
        window,
        (label_y + 2 * margin, label_x + caption + 2 * margin),
    );
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                opts.title("closed-loop trajectories in the output plane"),
                font(22.0),
            )
            .margin(margin)
            .x_label_area_size(label_x)
            .y_label_area_size(label_y)
            .build_cartesian_2d(wx.0..wx.1, wy.0..wy.1)
            .map_err(draw_err)?;
        let scale = pixel_scale(chart.plotting_area().get_pixel_range(), window);
        let (cw, ch) = psi.cell();
        // Half a pixel of overlap hides the seams between fill pieces.
        let pad = (0.6 / scale.0.max(1e-12), 0.6 / scale.1.max(1e-12));
        let pad = (pad.0.min(cw), pad.1.min(ch));

        let unsafe_fill = minus_psi.positive_region(pad);
        chart
            .draw_series(
                unsafe_fill
                    .into_iter()
                    .map(|p| Polygon::new(p, UNSAFE.filled())),
            )
            .map_err(draw_err)?
            .label("outside the safe set (ψ ≤ 0)")
            .legend(|(x, y)| legend_box((x, y), UNSAFE.filled()));
        chart
            .draw_series(
                minus_phi
                    .positive_region(pad)
                    .into_iter()
                    .map(|p| Polygon::new(p, TARGET_FILL.filled())),
            )
            .map_err(draw_err)?
            .label("target (φ < 0)")
            .legend(|(x, y)| legend_box((x, y), TARGET_FILL.filled()));

        let (xfmt, yfmt) = (tick_formatter(wx.1 - wx.0), tick_formatter(wy.1 - wy.0));
        chart
            .configure_mesh()
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .axis_style(BLACK.stroke_width(px(1.0)))
            .x_desc(loop_.output_name(0))
            .y_desc(loop_.output_name(1))
            .axis_desc_style(font(18.0))
            .label_style(font(14.0))
            .light_line_style(TRANSPARENT)
            .bold_line_style(GRID_LINE.mix(0.5))
            .draw()
            .map_err(draw_err)?;

        chart
            .draw_series(
                psi.zero_level()
                    .into_iter()
                    .map(|l| PathElement::new(l, BLACK.stroke_width(px(2.0)))),
            )
            .map_err(draw_err)?
            .label("ψ = 0 (safe-set boundary)")
            .legend(|(x, y)| legend_line((x, y), BLACK.stroke_width(px(2.0))));
        chart
            .draw_series(
                phi.zero_level()
                    .into_iter()
                    .map(|l| PathElement::new(l, TARGET_LINE.stroke_width(px(2.0)))),
            )
            .map_err(draw_err)?
            .label("φ = 0 (target boundary)")
            .legend(|(x, y)| legend_line((x, y), TARGET_LINE.stroke_width(px(2.0))));

        if loop_
            .guide(&[0.5 * (wx.0 + wx.1), 0.5 * (wy.0 + wy.1)])
            .is_some()
        {
            let guide = Grid::sample(window, grid, |a, b| {
                loop_.guide(&[a, b]).unwrap_or(f64::NAN)
            });
            let style = GUIDE_LINE.stroke_width(px(2.0));
            chart
                .draw_series(
                    guide
                        .zero_level()
                        .into_iter()
                        .map(|l| PathElement::new(l, style)),
                )
                .map_err(draw_err)?
                .label("ψ_g = 0 (certified guide set inside)")
                .legend(move |(x, y)| legend_line((x, y), style));
        }
        let arrows = k1_arrows(loop_, window, opts.arrows.max(2), scale);
        chart
            .draw_series(
                arrows
                    .into_iter()
                    .map(|l| PathElement::new(l, ARROW.stroke_width(px(1.0)))),
            )
            .map_err(draw_err)?
            .label("k₁(y), single-integrator field")
            .legend(|(x, y)| {
                let s = ARROW.stroke_width(px(1.0));
                let (a, b) = (pxi(13.0), pxi(4.0));
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (pxi(18.0), 0)], s)
                    + PathElement::new(vec![(a, -b), (pxi(18.0), 0), (a, b)], s)
            });

        let dash = TRAJECTORY.mix(0.85).stroke_width(px(1.4));
        for (k, t) in shown.iter().enumerate() {
            let Some(path) = &t.path else { continue };
            let pts: Vec<(f64, f64)> = path.y.chunks_exact(2).map(|c| (c[0], c[1])).collect();
            let series = chart
                .draw_series(DashedLineSeries::new(pts, pxi(6.0), pxi(4.0), dash))
                .map_err(draw_err)?;
            if k == 0 {
                series
                    .label(format!("trajectories ({} shown)", shown.len()))
                    .legend(move |(x, y)| legend_dash((x, y), dash));
            }
        }
        let ends = |reached: bool| {
            shown
                .iter()
                .filter(move |t| (t.outcome == Outcome::Reached) == reached)
                .filter_map(|t| {
                    let p = t.path.as_ref()?;
                    let y = p.output(p.len().checked_sub(1)?)?;
                    Some((*y.first()?, *y.get(1)?))
                })
                .collect::<Vec<_>>()
        };
        let starts: Vec<(f64, f64)> = shown
            .iter()
            .filter_map(|t| {
                let y = t.path.as_ref()?.output(0)?;
                Some((*y.first()?, *y.get(1)?))
            })
            .collect();
        chart
            .draw_series(
                starts
                    .iter()
                    .map(|&p| Circle::new(p, px(3.0), START.filled())),
            )
            .map_err(draw_err)?
            .label("start")
            .legend(|(x, y)| Circle::new((x + pxi(9.0), y), px(3.0), START.filled()));
        chart
            .draw_series(
                ends(true)
                    .into_iter()
                    .map(|p| Cross::new(p, px(4.0), END.stroke_width(px(2.0)))),
            )
            .map_err(draw_err)?
            .label("end (target reached)")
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
                .label("end (target not reached)")
                .legend(|(x, y)| {
                    Cross::new((x + pxi(9.0), y), px(4.0), FAILURE.stroke_width(px(2.0)))
                });
        }

        // Drawn last so that trajectories do not hide the obstruction.
        let marks = loop_.obstruction_points();
        if !marks.is_empty() {
            let style = OBSTRUCTION.stroke_width(px(2.5));
            chart
                .draw_series(
                    marks
                        .iter()
                        .filter(|p| p.len() >= 2)
                        .map(|p| Cross::new((p[0], p[1]), px(7.0), style)),
                )
                .map_err(draw_err)?
                .label("critical point of ψ outside the target")
                .legend(move |(x, y)| Cross::new((x + pxi(9.0), y), px(5.0), style));
        }

        chart
            .configure_series_labels()
            .position(legend_corner(loop_, window))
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

// Arrows of k1 on a regular grid inside the safe set, with lengths growing
// as the square root of |k1| so that weak and strong regions both show.
fn k1_arrows(
    loop_: &dyn ClosedLoop,
    window: [(f64, f64); 2],
    n: usize,
    scale: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let (wx, wy) = (window[0], window[1]);
    let step = ((wx.1 - wx.0) / n as f64, (wy.1 - wy.0) / n as f64);
    let mut field = Vec::new();
    let mut v = [0.0; 2];
    for j in 0..n {
        for i in 0..n {
            let y = [
                wx.0 + (i as f64 + 0.5) * step.0,
                wy.0 + (j as f64 + 0.5) * step.1,
            ];
            let inside = loop_.psi(&y);
            if inside.is_nan() || inside <= 0.0 {
                continue;
            }
            loop_.k1(&y, &mut v);
            let px = (v[0] * scale.0, v[1] * scale.1);
            let mag = px.0.hypot(px.1);
            if mag.is_finite() && mag > 0.0 {
                field.push((y, px, mag));
            }
        }
    }
    let max = field.iter().map(|f| f.2).fold(0.0, f64::max);
    let spacing = (step.0 * scale.0).min(step.1 * scale.1);
    let mut out = Vec::with_capacity(2 * field.len());
    for (y, px, mag) in field {
        let len = 0.85 * spacing * (mag / max).sqrt().max(0.2);
        // The arrow is centred on its grid point.
        let from = (
            y[0] - 0.5 * len * px.0 / mag / scale.0,
            y[1] - 0.5 * len * px.1 / mag / scale.1,
        );
        let [shaft, head] = arrow(from, px, len, scale);
        out.push(shaft);
        out.push(head);
    }
    out
}

/// The place (corners first, then edge middles and the centre, which is
/// where a racetrack's hole is) whose legend-sized patch covers the least of
/// the safe set and no obstruction marker, so the legend hides as little as
/// possible.
fn legend_corner(loop_: &dyn ClosedLoop, window: [(f64, f64); 2]) -> SeriesLabelPosition {
    use SeriesLabelPosition as P;
    let [(x0, x1), (y0, y1)] = window;
    let (w, h) = (0.42 * (x1 - x0), 0.3 * (y1 - y0));
    let marks = loop_.obstruction_points();
    let (left, right, mid_x) = (
        (x0, x0 + w),
        (x1 - w, x1),
        (0.5 * (x0 + x1 - w), 0.5 * (x0 + x1 + w)),
    );
    let (top, bottom, mid_y) = (
        (y1 - h, y1),
        (y0, y0 + h),
        (0.5 * (y0 + y1 - h), 0.5 * (y0 + y1 + h)),
    );
    let corners = [
        (P::UpperRight, right, top),
        (P::UpperLeft, left, top),
        (P::LowerRight, right, bottom),
        (P::LowerLeft, left, bottom),
        (P::UpperMiddle, mid_x, top),
        (P::LowerMiddle, mid_x, bottom),
        (P::MiddleRight, right, mid_y),
        (P::MiddleLeft, left, mid_y),
        (P::MiddleMiddle, mid_x, mid_y),
    ];
    let cost = |(xa, xb): (f64, f64), (ya, yb): (f64, f64)| {
        let n = 24;
        let mut safe = 0usize;
        for i in 0..n {
            for j in 0..n {
                let a = xa + (i as f64 + 0.5) / n as f64 * (xb - xa);
                let b = ya + (j as f64 + 0.5) / n as f64 * (yb - ya);
                if loop_.psi(&[a, b]) > 0.0 || loop_.phi(&[a, b]) < 0.0 {
                    safe += 1;
                }
            }
        }
        let covered = marks
            .iter()
            .any(|p| p.len() >= 2 && p[0] >= xa && p[0] <= xb && p[1] >= ya && p[1] <= yb);
        safe + if covered { n * n } else { 0 }
    };
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, xr, yr) in corners {
        let c = cost(xr, yr);
        if c < best.0 {
            best = (c, pos);
        }
    }
    best.1
}
