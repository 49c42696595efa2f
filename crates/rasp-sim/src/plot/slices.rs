//! Figure: the certified set `{Psi > 0}` on a slice of the state space, for several `mu`.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::PlotOptions;
use super::chart::*;
use super::contour::Grid;
use super::render::{FigureFile, ensure_font, figure_files, write_figure};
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

/// The files of [`plot_slices`], in memory.
pub fn slices_files(
    loop_: &dyn ClosedLoop,
    slice: &(dyn Fn(&[f64], &mut [f64]) + Sync),
    certificates: &[SliceCertificate<'_>],
    opts: &PlotOptions,
) -> Result<Vec<FigureFile>, PlotError> {
    let svg = slices_svg(loop_, slice, certificates, opts)?;
    figure_files(&opts.file("slices"), &svg, opts.png_scale)
}

/// "slice x2 = x4 = 0": the states the slice holds fixed, grouped by value,
/// found by mapping a few outputs of the window to states.
fn slice_name(
    loop_: &dyn ClosedLoop,
    slice: &(dyn Fn(&[f64], &mut [f64]) + Sync),
    window: [(f64, f64); 2],
) -> String {
    let [(a0, a1), (b0, b1)] = window;
    let probes = [
        [a0, b0],
        [a1, b0],
        [a0, b1],
        [(a0 + a1) / 2.0, (b0 + b1) / 3.0],
    ];
    let states: Vec<Vec<f64>> = probes
        .iter()
        .map(|y| {
            let mut x = vec![0.0; loop_.nx()];
            slice(y, &mut x);
            x
        })
        .collect();
    // (value, names) in state order of first appearance.
    let mut fixed: Vec<(f64, Vec<String>)> = Vec::new();
    for i in 0..loop_.nx() {
        let v = states[0][i];
        if !states.iter().all(|x| x[i] == v) {
            continue;
        }
        let name = loop_.state_name(i);
        match fixed.iter_mut().find(|(w, _)| *w == v) {
            Some((_, names)) => names.push(name),
            None => fixed.push((v, vec![name])),
        }
    }
    if fixed.is_empty() {
        return "slice".to_string();
    }
    let parts: Vec<String> = fixed
        .iter()
        .map(|(v, names)| format!("{} = {}", names.join(" = "), short_value(*v)))
        .collect();
    format!("slice {}", parts.join(", "))
}

/// A fixed coordinate for a title: integers plainly, others to 4 digits.
fn short_value(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:.4}")
    }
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
    let minus_psi = psi.negated();
    let phi = Grid::sample(window, grid, |a, b| loop_.phi(&[a, b]));

    let (width, height) = plane_size(opts, window);
    svg_figure(width, height, |root| {
        let (mut chart, scale) = plane_chart(
            root,
            opts.title(&format!(
                "certified set {{Ψ > 0}} on the {}, for several μ",
                slice_name(loop_, slice, window)
            )),
            window,
        )?;
        let pad = seam_pad(scale, psi.cell());
        draw_unsafe(&mut chart, &minus_psi, pad)?;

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

        draw_mesh(
            &mut chart,
            window,
            (&loop_.output_name(0), &loop_.output_name(1)),
            0.35,
        )?;
        draw_safe_boundary(&mut chart, &psi)?;
        let target = BLACK.stroke_width(px(1.5));
        let lines = phi
            .zero_level()
            .into_iter()
            .map(|l| DashedLineSeries::new(l, pxi(6.0), pxi(4.0), target));
        draw_listed_once(
            &mut chart,
            lines,
            "φ = 0 (target boundary)",
            move |(x, y)| legend_dash((x, y), target),
        )?;
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    })
}
