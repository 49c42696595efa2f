//! Writing an output directory all at once: files go to a fresh sibling
//! directory which replaces the target only when every file is written, so a
//! failed run never leaves a half-written directory behind.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// A directory being filled; [`Staged::commit`] moves it into place.
pub struct Staged {
    target: PathBuf,
    staging: PathBuf,
}

impl Staged {
    /// Starts a staging directory next to `target`.
    pub fn new(target: &Path) -> io::Result<Staged> {
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::create_dir_all(parent)?;
        let name = target.file_name().and_then(|n| n.to_str()).unwrap_or("out");
        let staging = parent.join(format!(".{name}.rasp-staging-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging)?;
        }
        fs::create_dir(&staging)?;
        Ok(Staged {
            target: target.to_path_buf(),
            staging,
        })
    }

    /// The directory to write into.
    pub fn dir(&self) -> &Path {
        &self.staging
    }

    /// Writes one file into the staging directory.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> io::Result<()> {
        fs::write(self.staging.join(name), contents)
    }

    /// Replaces the target directory with the staged one.
    pub fn commit(self) -> io::Result<PathBuf> {
        let target = self.target.clone();
        if target.exists() {
            let old = self.staging.with_extension("old");
            fs::rename(&target, &old)?;
            fs::rename(&self.staging, &target)?;
            fs::remove_dir_all(&old)?;
        } else {
            fs::rename(&self.staging, &target)?;
        }
        std::mem::forget(self);
        Ok(target)
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        // A run that did not commit leaves nothing behind.
        let _ = fs::remove_dir_all(&self.staging);
    }
}
