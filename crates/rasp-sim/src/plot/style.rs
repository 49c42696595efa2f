//! Colours, window helpers and small drawing elements shared by the figures.

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::error::PlotError;

/// Trajectories (matplotlib's blue, as in the paper's figures).
pub(crate) const TRAJECTORY: RGBColor = RGBColor(31, 119, 180);
/// Start markers.
pub(crate) const START: RGBColor = RGBColor(255, 127, 14);
/// End markers of trajectories that reached the target.
pub(crate) const END: RGBColor = RGBColor(44, 160, 44);
/// End markers of trajectories that did not.
pub(crate) const FAILURE: RGBColor = RGBColor(214, 39, 40);
/// The `k1` field.
pub(crate) const ARROW: RGBColor = RGBColor(150, 150, 150);
/// Fill outside the safe set.
pub(crate) const UNSAFE: RGBColor = RGBColor(228, 228, 228);
/// Fill of the target.
pub(crate) const TARGET_FILL: RGBColor = RGBColor(214, 239, 208);
/// Outline of the target.
pub(crate) const TARGET_LINE: RGBColor = RGBColor(27, 120, 55);
/// Background grid lines.
pub(crate) const GRID_LINE: RGBColor = RGBColor(200, 200, 200);
/// Boundary of a guide's set `psi_g = 0`.
pub(crate) const GUIDE_LINE: RGBColor = RGBColor(148, 103, 189);
/// Obstruction markers (critical points of `psi`).
pub(crate) const OBSTRUCTION: RGBColor = RGBColor(140, 20, 20);

pub(crate) fn draw_err(e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Checks that a window is finite and not degenerate.
pub(crate) fn check_window(w: [(f64, f64); 2]) -> Result<[(f64, f64); 2], PlotError> {
    for (lo, hi) in w {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(PlotError::Unsupported(format!(
                "the window [{lo}, {hi}] is empty or not finite"
            )));
        }
    }
    Ok(w)
}

/// The bounding box of points, grown by `pad` of its size on each side.
pub(crate) fn extent(
    points: impl IntoIterator<Item = (f64, f64)>,
    pad: f64,
) -> Option<[(f64, f64); 2]> {
    let mut b = [(f64::INFINITY, f64::NEG_INFINITY); 2];
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            b[0] = (b[0].0.min(x), b[0].1.max(x));
            b[1] = (b[1].0.min(y), b[1].1.max(y));
        }
    }
    if !(b[0].0 <= b[0].1 && b[1].0 <= b[1].1) {
        return None;
    }
    Some(b.map(|(lo, hi)| {
        let span = (hi - lo).max(1e-9 * (1.0 + lo.abs().max(hi.abs())));
        let d = pad * span + if hi > lo { 0.0 } else { 0.5 * span };
        (lo - d, hi + d)
    }))
}

/// Height of a figure whose plot area shows the window at equal scales on
/// both axes, within sensible bounds.
pub(crate) fn equal_aspect_height(width: u32, window: [(f64, f64); 2], chrome: (u32, u32)) -> u32 {
    let plot_w = width.saturating_sub(chrome.0).max(100) as f64;
    let ratio = (window[1].1 - window[1].0) / (window[0].1 - window[0].0);
    let h = plot_w * ratio + chrome.1 as f64;
    h.clamp(0.55 * width as f64, 1.4 * width as f64).round() as u32
}

/// Shaft and head of an arrow from `from` along `dir_px` (pixels), of `len_px`
/// pixels, as polylines in data coordinates given `scale` pixels per unit.
pub(crate) fn arrow(
    from: (f64, f64),
    dir_px: (f64, f64),
    len_px: f64,
    scale: (f64, f64),
) -> [Vec<(f64, f64)>; 2] {
    let norm = dir_px.0.hypot(dir_px.1);
    let (ux, uy) = (dir_px.0 / norm, dir_px.1 / norm);
    let to_data = |px: f64, py: f64| (px / scale.0, py / scale.1);
    let d = to_data(ux * len_px, uy * len_px);
    let tip = (from.0 + d.0, from.1 + d.1);
    let head = (0.35 * len_px).clamp(3.0 * SS as f64, 7.0 * SS as f64);
    let side = |angle: f64| {
        let (s, c) = angle.sin_cos();
        // The head's barbs point back from the tip, turned by +-angle.
        let (bx, by) = (-(ux * c - uy * s), -(ux * s + uy * c));
        let b = to_data(bx * head, by * head);
        (tip.0 + b.0, tip.1 + b.1)
    };
    [vec![from, tip], vec![side(0.45), tip, side(-0.45)]]
}

/// Shade `k` of `n`, from dark (k = 0) to light green.
pub(crate) fn green_shade(k: usize, n: usize) -> RGBColor {
    let (dark, light) = ((0.0, 109.0, 44.0), (199.0, 233.0, 192.0));
    let s = if n <= 1 {
        0.5
    } else {
        k as f64 / (n - 1) as f64
    };
    let mix = |a: f64, b: f64| (a + (b - a) * s).round() as u8;
    RGBColor(
        mix(dark.0, light.0),
        mix(dark.1, light.1),
        mix(dark.2, light.2),
    )
}

/// Pixels per data unit of the plotting area of a chart over `window`.
pub(crate) fn pixel_scale(
    pixel_range: (std::ops::Range<i32>, std::ops::Range<i32>),
    window: [(f64, f64); 2],
) -> (f64, f64) {
    let (px, py) = pixel_range;
    (
        (px.end - px.start) as f64 / (window[0].1 - window[0].0),
        (py.end - py.start) as f64 / (window[1].1 - window[1].0),
    )
}

/// Drawing units per SVG pixel: figures are drawn at this multiple of their
/// nominal size and the SVG declares the nominal size, so plotters' integer
/// coordinates still give sub-pixel precision.
pub(crate) const SS: u32 = 2;

/// A nominal length in drawing units.
pub(crate) fn px(v: f64) -> u32 {
    (v * SS as f64).round() as u32
}

/// A nominal offset in drawing units.
pub(crate) fn pxi(v: f64) -> i32 {
    (v * SS as f64).round() as i32
}

/// A font of nominal size `size`.
pub(crate) fn font(size: f64) -> (&'static str, f64) {
    (super::render::FAMILY, size * SS as f64)
}

/// Declares the nominal size on the root element, keeping the drawing's viewBox.
pub(crate) fn nominal_size(svg: String, width: u32, height: u32) -> String {
    let drawn = format!("<svg width=\"{width}\" height=\"{height}\"");
    let nominal = format!("<svg width=\"{}\" height=\"{}\"", width / SS, height / SS);
    svg.replacen(&drawn, &nominal, 1)
}

/// Tick labels with as many decimals as a tenth of the axis span needs, and
/// no negative zero.
pub(crate) fn tick_formatter(span: f64) -> impl Fn(&f64) -> String {
    // Axes carry about eight to ten ticks.
    let step = span / 8.0;
    let decimals = if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        2
    };
    move |v: &f64| {
        let s = format!("{:.*}", decimals, v);
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => s,
        }
    }
}

/// A legend swatch: a box.
pub(crate) fn legend_box(at: (i32, i32), style: impl Into<ShapeStyle>) -> Rectangle<(i32, i32)> {
    Rectangle::new(
        [(at.0, at.1 - pxi(6.0)), (at.0 + pxi(18.0), at.1 + pxi(6.0))],
        style,
    )
}

/// A legend swatch: a solid line.
pub(crate) fn legend_line(at: (i32, i32), style: impl Into<ShapeStyle>) -> PathElement<(i32, i32)> {
    PathElement::new(vec![at, (at.0 + pxi(18.0), at.1)], style)
}

/// A legend swatch: a dashed line.
pub(crate) fn legend_dash(
    at: (i32, i32),
    style: impl Into<ShapeStyle>,
) -> DashedPathElement<std::vec::IntoIter<(i32, i32)>, i32> {
    DashedPathElement::new(
        vec![at, (at.0 + pxi(18.0), at.1)],
        pxi(5.0),
        pxi(3.0),
        style,
    )
}
