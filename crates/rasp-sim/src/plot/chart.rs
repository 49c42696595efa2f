//! The chart frame (canvas, axes, legend box) and the series that several
//! figures draw alike, so the figures match each other by construction.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::{CoordMapper, Drawable, PointCollection};
use plotters::prelude::*;

use super::PlotOptions;
use super::contour::Grid;
use super::style::*;
use crate::error::PlotError;
use crate::trajectory::{Outcome, Path, Trajectory};

/// Every figure plots reals against reals, so the helpers take this one chart type.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Label areas `(x, y)` of the output-plane figures, which share one layout so
/// that they can be laid side by side.
const PLANE_LABELS: (f64, f64) = (55.0, 70.0);
/// Outer margin, the same in every figure so that they line up.
const MARGIN: f64 = 16.0;
/// Height taken by a caption, which the equal-aspect layout must leave room for.
const CAPTION: f64 = 44.0;

/// Width in drawing units, never so narrow that labels and legend collide.
pub(crate) fn drawn_width(opts: &PlotOptions) -> u32 {
    px(opts.width.max(300) as f64)
}

/// Size in drawing units of an output-plane figure, whose height gives both
/// axes the same scale so that shapes in the plane are not distorted.
pub(crate) fn plane_size(opts: &PlotOptions, window: [(f64, f64); 2]) -> (u32, u32) {
    let width = drawn_width(opts);
    let (label_x, label_y) = (px(PLANE_LABELS.0), px(PLANE_LABELS.1));
    let (margin, caption) = (px(MARGIN), px(CAPTION));
    let height = equal_aspect_height(
        width,
        window,
        (label_y + 2 * margin, label_x + caption + 2 * margin),
    );
    (width, height)
}

/// Draws a figure on a white canvas of `width` by `height` drawing units and
/// returns the SVG declared at its nominal size, so no figure forgets either.
pub(crate) fn svg_figure(
    width: u32,
    height: u32,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    Ok(nominal_size(svg, width, height))
}

/// A captioned chart over `window` with label areas `labels` (nominal pixels),
/// so every figure has the same caption font and margin.
pub(crate) fn chart_on<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    caption: String,
    window: [(f64, f64); 2],
    labels: (f64, f64),
) -> Result<Chart<'a, DB>, PlotError> {
    ChartBuilder::on(root)
        .caption(caption, font(22.0))
        .margin(px(MARGIN))
        .x_label_area_size(px(labels.0))
        .y_label_area_size(px(labels.1))
        .build_cartesian_2d(window[0].0..window[0].1, window[1].0..window[1].1)
        .map_err(draw_err)
}

/// The chart of an output-plane figure and its pixels per unit, which the
/// fills' seam overlap and the arrows need.
pub(crate) fn plane_chart<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    caption: String,
    window: [(f64, f64); 2],
) -> Result<(Chart<'a, DB>, (f64, f64)), PlotError> {
    let chart = chart_on(root, caption, window, PLANE_LABELS)?;
    let scale = pixel_scale(chart.plotting_area().get_pixel_range(), window);
    Ok((chart, scale))
}

/// Overlap of neighbouring fill pieces, a little over half a pixel (never more
/// than a grid cell), which hides the seams between them.
pub(crate) fn seam_pad(scale: (f64, f64), cell: (f64, f64)) -> (f64, f64) {
    (
        (0.6 / scale.0.max(1e-12)).min(cell.0),
        (0.6 / scale.1.max(1e-12)).min(cell.1),
    )
}

/// Axes, ticks and grid styled alike in every figure, only the grid's opacity
/// `grid_alpha` being the figure's choice.
pub(crate) fn draw_mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    window: [(f64, f64); 2],
    desc: (&str, &str),
    grid_alpha: f64,
) -> Result<(), PlotError> {
    let (xfmt, yfmt) = (
        tick_formatter(window[0].1 - window[0].0),
        tick_formatter(window[1].1 - window[1].0),
    );
    chart
        .configure_mesh()
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .axis_style(BLACK.stroke_width(px(1.0)))
        .x_desc(desc.0)
        .y_desc(desc.1)
        .axis_desc_style(font(18.0))
        .label_style(font(14.0))
        .light_line_style(TRANSPARENT)
        .bold_line_style(GRID_LINE.mix(grid_alpha))
        .draw()
        .map_err(draw_err)
}

/// The legend box at `position`, styled alike in every figure.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(position)
        .margin(px(10.0))
        .legend_area_size(px(26.0))
        .background_style(WHITE.mix(0.9))
        .border_style(GRID_LINE)
        .label_font(font(13.0))
        .draw()
        .map_err(draw_err)
}

/// The region where `grid` is positive, filled, with a box swatch because a
/// line would read as a boundary.
pub(crate) fn draw_region<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    grid: &Grid,
    pad: (f64, f64),
    color: RGBColor,
    label: &str,
) -> Result<(), PlotError> {
    chart
        .draw_series(
            grid.positive_region(pad)
                .into_iter()
                .map(|p| Polygon::new(p, color.filled())),
        )
        .map_err(draw_err)?
        .label(label)
        .legend(move |(x, y)| legend_box((x, y), color.filled()));
    Ok(())
}

/// The outside of the safe set, given `-psi` sampled, worded alike in every figure.
pub(crate) fn draw_unsafe<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    minus_psi: &Grid,
    pad: (f64, f64),
) -> Result<(), PlotError> {
    draw_region(
        chart,
        minus_psi,
        pad,
        UNSAFE,
        "outside the safe set (ψ ≤ 0)",
    )
}

/// The zero level of `grid`, a boundary, as solid lines with a matching line swatch.
pub(crate) fn draw_level<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    grid: &Grid,
    style: ShapeStyle,
    label: &str,
) -> Result<(), PlotError> {
    chart
        .draw_series(
            grid.zero_level()
                .into_iter()
                .map(|l| PathElement::new(l, style)),
        )
        .map_err(draw_err)?
        .label(label)
        .legend(move |(x, y)| legend_line((x, y), style));
    Ok(())
}

/// The boundary `psi = 0` of the safe set, worded alike in every figure.
pub(crate) fn draw_safe_boundary<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    psi: &Grid,
) -> Result<(), PlotError> {
    draw_level(
        chart,
        psi,
        BLACK.stroke_width(px(2.0)),
        "ψ = 0 (safe-set boundary)",
    )
}

/// Crosses of `size` at `points`, listed with a cross of `legend_size` centred
/// on the swatch (large markers would crowd the legend).
pub(crate) fn draw_crosses<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    points: impl IntoIterator<Item = (f64, f64)>,
    (size, legend_size): (f64, f64),
    style: ShapeStyle,
    label: &str,
) -> Result<(), PlotError> {
    chart
        .draw_series(points.into_iter().map(|p| Cross::new(p, px(size), style)))
        .map_err(draw_err)?
        .label(label)
        .legend(move |(x, y)| Cross::new((x + pxi(9.0), y), px(legend_size), style));
    Ok(())
}

/// Draws each of `series` and lists only the first, so that many alike
/// lines make one legend entry.
pub(crate) fn draw_listed_once<'a, DB, B, E, R, S, L>(
    chart: &mut Chart<'a, DB>,
    series: impl IntoIterator<Item = S>,
    label: impl Into<String>,
    legend: impl Fn((i32, i32)) -> L + 'a,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    B: CoordMapper,
    for<'b> &'b E: PointCollection<'b, (f64, f64), B>,
    E: Drawable<DB, B>,
    R: std::borrow::Borrow<E>,
    S: IntoIterator<Item = R>,
    L: IntoDynElement<'a, DB, (i32, i32)>,
{
    let mut listing = Some((label, legend));
    for s in series {
        let anno = chart.draw_series(s).map_err(draw_err)?;
        if let Some((label, legend)) = listing.take() {
            anno.label(label).legend(legend);
        }
    }
    Ok(())
}

/// Green crosses at the `end` of the paths that reached the target and red
/// ones at the others, the red entry only when some failed so that a clean
/// run's legend does not advertise failures.
pub(crate) fn draw_ends<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    shown: &[&Trajectory],
    end: impl Fn(&Path) -> Option<(f64, f64)>,
    labels: (&str, &str),
) -> Result<(), PlotError> {
    let ends = |reached: bool| {
        shown
            .iter()
            .filter(|t| (t.outcome == Outcome::Reached) == reached)
            .filter_map(|t| end(t.path.as_ref()?))
            .collect::<Vec<_>>()
    };
    draw_crosses(
        chart,
        ends(true),
        (4.0, 4.0),
        END.stroke_width(px(2.0)),
        labels.0,
    )?;
    let failed = ends(false);
    if !failed.is_empty() {
        draw_crosses(
            chart,
            failed,
            (4.0, 4.0),
            FAILURE.stroke_width(px(2.0)),
            labels.1,
        )?;
    }
    Ok(())
}
