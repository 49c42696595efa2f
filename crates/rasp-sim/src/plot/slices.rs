//! Figure: the certified set `{Psi > 0}` on a slice of the state space, for several `mu`.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::PlotOptions;
use super::contour::Grid;
use super::render::{ensure_font, write_figure};
use super::style::*;
use crate::closed_loop::ClosedLoop;
use crate::error::PlotError;

/// The certificate of the controller built with one choice of `mu`.
#[derive(Clone, Copy)]
pub struct SliceCertificate<'a> {
    /// The backstepping gain the certificate was built with.
    pub mu: f64,
    /// `Psi(x)` on full states.
    pub certificate: &'a (dyn Fn(&[f64]) -> f64 + Sync),
}

/// Draws `slices.svg` and `.png` into `dir`: for each certificate the set
/// `{Psi(slice(y)) > 0}` over the output window `opts.window` (required),
/// shaded lighter for larger `mu`, inside the `psi = 0` contour of `loop_`.
/// `slice` maps an output `y` to the state on the slice (for example the
/// state with those outputs and all velocities zero).
pub fn plot_slices(
    loop_: &dyn ClosedLoop,
    slice: &(dyn Fn(&[f64], &mut [f64]) + Sync),
    certificates: &[SliceCertificate<'_>],
    opts: &PlotOptions,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let svg = slices_svg(loop_, slice, certificates, opts)?;
    write_figure(dir, &opts.file("slices"), &svg, opts.png_scale)
}

fn slices_svg(
    loop_: &dyn ClosedLoop,
    slice: &(dyn Fn(&[f64], &mut [f64]) + Sync),
    certificates: &[SliceCertificate<'_>],
    opts: &PlotOptions,
) -> Result<String, PlotError> {
    ensure_font()?;
    if loop_.ny() != 2 {
        return Err(PlotError::Unsupported(format!(
            "the slice plot needs 2 outputs, the loop has {}",
            loop_.ny()
        )));
    }
    if certificates.is_empty() {
        return Err(PlotError::Unsupported("no certificates to draw".into()));
    }
    let window =
        check_window(opts.window.ok_or_else(|| {
            PlotError::Unsupported("the slice plot needs an output window".into())
        })?)?;
    let (wx, wy) = (window[0], window[1]);
    let nx = loop_.nx();
    let grid = opts.grid.max(2);
    // Largest mu first: it has the largest set, and smaller ones are drawn on top.
    let mut order: Vec<&SliceCertificate> = certificates.iter().collect();
    order.sort_by(|a, b| b.mu.total_cmp(&a.mu));
    let sets: Vec<Grid> = order
        .iter()
        .map(|c| {
            Grid::sample(window, grid, |a, b| {
                let mut x = vec![0.0; nx];
                slice(&[a, b], &mut x);
                (c.certificate)(&x)
            })
        })
        .collect();
    let psi = Grid::sample(window, grid, |a, b| loop_.psi(&[a, b]));
    let minus_psi = Grid::sample(window, grid, |a, b| -loop_.psi(&[a, b]));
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
                opts.title("certified set {Ψ > 0} on the slice, for several μ"),
                font(22.0),
            )
            .margin(margin)
            .x_label_area_size(label_x)
            .y_label_area_size(label_y)
            .build_cartesian_2d(wx.0..wx.1, wy.0..wy.1)
            .map_err(draw_err)?;
        let scale = pixel_scale(chart.plotting_area().get_pixel_range(), window);
        let (cw, ch) = psi.cell();
        let pad = (
            (0.6 / scale.0.max(1e-12)).min(cw),
            (0.6 / scale.1.max(1e-12)).min(ch),
        );
        chart
            .draw_series(
                minus_psi
                    .positive_region(pad)
                    .into_iter()
                    .map(|p| Polygon::new(p, UNSAFE.filled())),
            )
            .map_err(draw_err)?
            .label("outside the safe set (ψ ≤ 0)")
            .legend(|(x, y)| legend_box((x, y), UNSAFE.filled()));

        let n = order.len();
        for (rank, (cert, set)) in order.iter().zip(&sets).enumerate() {
            // rank 0 is the largest mu: the lightest shade.
            let fill = green_shade(n - 1 - rank, n);
            let fill = if n == 1 { green_shade(1, 3) } else { fill };
            let edge = RGBColor(
                (fill.0 as f64 * 0.7) as u8,
                (fill.1 as f64 * 0.7) as u8,
                (fill.2 as f64 * 0.7) as u8,
            );
            chart
                .draw_series(
                    set.positive_region(pad)
                        .into_iter()
                        .map(|p| Polygon::new(p, fill.filled())),
                )
                .map_err(draw_err)?
                .label(format!("{{Ψ > 0}}, μ = {}", cert.mu))
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + legend_box((0, 0), fill.filled())
                        + legend_box((0, 0), edge.stroke_width(px(1.0)))
                });
            chart
                .draw_series(
                    set.zero_level()
                        .into_iter()
                        .map(|l| PathElement::new(l, edge.stroke_width(px(1.0)))),
                )
                .map_err(draw_err)?;
        }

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
            .bold_line_style(GRID_LINE.mix(0.35))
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
        let target = BLACK.stroke_width(px(1.5));
        for (k, l) in phi.zero_level().into_iter().enumerate() {
            let series = chart
                .draw_series(DashedLineSeries::new(l, pxi(6.0), pxi(4.0), target))
                .map_err(draw_err)?;
            if k == 0 {
                series
                    .label("φ = 0 (target boundary)")
                    .legend(move |(x, y)| legend_dash((x, y), target));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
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
