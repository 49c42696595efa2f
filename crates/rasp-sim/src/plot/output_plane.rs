//! Figure: trajectories in the output plane over the safe set, the target and the `k1` field.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::PlotOptions;
use super::chart::*;
use super::contour::Grid;
use super::render::{FigureFile, ensure_font, figure_files, write_figure};
use super::style::*;
use crate::closed_loop::ClosedLoop;
use crate::error::PlotError;
use crate::monte_carlo::SimResult;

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

/// The files of [`plot_output_plane`], in memory.
pub fn output_plane_files(
    loop_: &dyn ClosedLoop,
    result: &SimResult,
    opts: &PlotOptions,
) -> Result<Vec<FigureFile>, PlotError> {
    let svg = output_plane_svg(loop_, result, opts)?;
    figure_files(&opts.file("output_plane"), &svg, opts.png_scale)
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
    let shown = opts.shown(result);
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
    let minus_psi = psi.negated();
    let phi = Grid::sample(window, grid, |a, b| loop_.phi(&[a, b]));
    let minus_phi = phi.negated();

    let (width, height) = plane_size(opts, window);
    svg_figure(width, height, |root| {
        let (mut chart, scale) = plane_chart(
            root,
            opts.title("closed-loop trajectories in the output plane"),
            window,
        )?;
        let pad = seam_pad(scale, psi.cell());

        draw_unsafe(&mut chart, &minus_psi, pad)?;
        draw_region(&mut chart, &minus_phi, pad, TARGET_FILL, "target (φ < 0)")?;
        draw_mesh(
            &mut chart,
            window,
            (&loop_.output_name(0), &loop_.output_name(1)),
            0.5,
        )?;

        draw_safe_boundary(&mut chart, &psi)?;
        draw_level(
            &mut chart,
            &phi,
            TARGET_LINE.stroke_width(px(2.0)),
            "φ = 0 (target boundary)",
        )?;

        if loop_
            .guide(&[0.5 * (wx.0 + wx.1), 0.5 * (wy.0 + wy.1)])
            .is_some()
        {
            let guide = Grid::sample(window, grid, |a, b| {
                loop_.guide(&[a, b]).unwrap_or(f64::NAN)
            });
            draw_level(
                &mut chart,
                &guide,
                GUIDE_LINE.stroke_width(px(2.0)),
                "ψ_g = 0 (certified guide set inside)",
            )?;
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
        let paths = shown.iter().filter_map(|t| t.path.as_ref()).map(|p| {
            let pts: Vec<(f64, f64)> = p.y.chunks_exact(2).map(|c| (c[0], c[1])).collect();
            DashedLineSeries::new(pts, pxi(6.0), pxi(4.0), dash)
        });
        draw_listed_once(
            &mut chart,
            paths,
            format!("trajectories ({} shown)", shown.len()),
            move |(x, y)| legend_dash((x, y), dash),
        )?;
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
        draw_ends(
            &mut chart,
            &shown,
            |p| {
                let y = p.output(p.len().checked_sub(1)?)?;
                Some((*y.first()?, *y.get(1)?))
            },
            ("end (target reached)", "end (target not reached)"),
        )?;

        // Drawn last so that trajectories do not hide the obstruction.
        let marks = loop_.obstruction_points();
        if !marks.is_empty() {
            draw_crosses(
                &mut chart,
                marks.iter().filter(|p| p.len() >= 2).map(|p| (p[0], p[1])),
                (7.0, 5.0),
                OBSTRUCTION.stroke_width(px(2.5)),
                "critical point of ψ outside the target",
            )?;
        }

        draw_legend(&mut chart, legend_corner(loop_, window))
    })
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
