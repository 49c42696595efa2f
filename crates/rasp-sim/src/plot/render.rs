//! Files out: the embedded font, SVG to PNG with resvg, atomic writes.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Once, OnceLock};

use resvg::{tiny_skia, usvg};

use crate::error::PlotError;

/// DejaVu Sans, shipped in `assets/fonts` (Bitstream Vera licence).
static FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

/// Family name used in the SVG; bound to DejaVu Sans for layout and rendering.
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers the font with plotters once, so text is measured with real metrics.
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static REGISTER: Once = Once::new();
    static FAILED: OnceLock<bool> = OnceLock::new();
    REGISTER.call_once(|| {
        let failed =
            plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, FONT)
                .is_err();
        let _ = FAILED.set(failed);
    });
    if FAILED.get().copied().unwrap_or(true) {
        Err(PlotError::Render(
            "the embedded font could not be loaded".into(),
        ))
    } else {
        Ok(())
    }
}

fn font_db() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        Arc::new(db)
    })
    .clone()
}

/// Renders an SVG document to PNG bytes at `scale` times its size, on white.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>, PlotError> {
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(PlotError::Render(format!("invalid scale {scale}")));
    }
    let options = usvg::Options {
        font_family: "DejaVu Sans".into(),
        fontdb: font_db(),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| PlotError::Render(e.to_string()))?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * scale).ceil() as u32,
        (size.height() * scale).ceil() as u32,
    );
    let mut pixmap = tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| PlotError::Render(format!("cannot allocate a {w}x{h} image")))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| PlotError::Render(e.to_string()))
}

/// Writes `bytes` to `dir/name` through a temporary file and a rename, so a
/// reader never sees half a file.
pub(crate) fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, PlotError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PlotError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let target = dir.join(name);
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let unique = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.{}.{unique}.tmp", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(io(&tmp))?;
    if let Err(e) = std::fs::rename(&tmp, &target) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(&target)(e));
    }
    Ok(target)
}

/// One file of a figure rendered in memory: its name (`stem.svg` or
/// `stem.png`) and its bytes, exactly what the `plot_*` functions write.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FigureFile {
    /// The file name.
    pub name: String,
    /// The file's contents.
    pub bytes: Vec<u8>,
}

/// `stem.svg` and its rendering `stem.png`, as files in memory.
pub(crate) fn figure_files(
    stem: &str,
    svg: &str,
    scale: f32,
) -> Result<Vec<FigureFile>, PlotError> {
    let png = svg_to_png(svg, scale)?;
    Ok(vec![
        FigureFile {
            name: format!("{stem}.svg"),
            bytes: svg.as_bytes().to_vec(),
        },
        FigureFile {
            name: format!("{stem}.png"),
            bytes: png,
        },
    ])
}

/// Writes `stem.svg` and its rendering `stem.png`, returning both paths.
pub(crate) fn write_figure(
    dir: &Path,
    stem: &str,
    svg: &str,
    scale: f32,
) -> Result<Vec<PathBuf>, PlotError> {
    figure_files(stem, svg, scale)?
        .iter()
        .map(|f| write_atomic(dir, &f.name, &f.bytes))
        .collect()
}
