//! Writing generated sources to disk, atomically.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use crate::law::ControlLaw;
use crate::lowered::{Config, LoweredLaw};

/// Target language of [`write_sources`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Lang {
    /// C99: `NAME_controller.h` and `NAME_controller.c`.
    C,
    /// Rust: `NAME_controller.rs`.
    Rust,
}

/// The files of one language as `(file name, contents)`, in a fixed order.
pub fn sources(law: &LoweredLaw, lang: Lang) -> Vec<(String, String)> {
    let id = &law.info().ident;
    match lang {
        Lang::C => {
            let (h, c) = crate::c::emit(law);
            vec![
                (format!("{id}_controller.h"), h),
                (format!("{id}_controller.c"), c),
            ]
        }
        Lang::Rust => vec![(format!("{id}_controller.rs"), crate::rust::emit(law))],
    }
}

/// Generates the sources of `law` in `lang` and writes them into `dir`
/// (created if missing). Each file is written to a temporary name in `dir`
/// and renamed into place, so no half-written file is ever visible.
/// Returns the paths written.
pub fn write_sources(law: &ControlLaw, lang: Lang, dir: &Path) -> io::Result<Vec<PathBuf>> {
    let lowered = LoweredLaw::with_config(law, Config::default())
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
    write_lowered(&lowered, lang, dir)
}

/// [`write_sources`] for a law that is already lowered.
pub fn write_lowered(law: &LoweredLaw, lang: Lang, dir: &Path) -> io::Result<Vec<PathBuf>> {
    fs::create_dir_all(dir)?;
    let mut written = Vec::new();
    for (name, text) in sources(law, lang) {
        let path = dir.join(&name);
        write_atomic(&path, &name, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

fn write_atomic(path: &Path, name: &str, bytes: &[u8]) -> io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    // The process id keeps two concurrent writers from sharing a temporary.
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = fs::write(&tmp, bytes).and_then(|()| fs::rename(&tmp, path));
    if result.is_err() {
        // Best effort: the temporary may not exist if the write failed early.
        let _ = fs::remove_file(&tmp);
    }
    result
}
