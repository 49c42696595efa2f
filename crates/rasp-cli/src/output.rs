//! The output rule, in one place: rasp only ever creates or replaces the
//! files it writes itself, by their names, and never deletes or moves
//! anything else.
//!
//! A run collects its files in a private scratch directory under the system
//! temporary directory (plots are drawn there too). Only when the run has
//! succeeded does [`Outputs::commit`] create the output directory if needed
//! and put each file in place: written to a temporary sibling
//! (`.NAME.rasp-tmp-PID`) and renamed over `NAME`, so a reader never sees half
//! a file. A run that fails simply drops its scratch directory, so it changes
//! nothing in the output directory. On SIGINT and SIGTERM the handler
//! installed by [`install_signal_cleanup`] removes the scratch directory and
//! any temporary sibling before exiting; what a SIGKILL leaves behind is swept
//! by the next run ([`sweep_stale`]), recognised by its name and the PID of a
//! process that no longer runs.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Prefix of scratch directories in the system temporary directory.
const SCRATCH_PREFIX: &str = "rasp-staging-";
/// Infix of a file being put in place in the output directory.
const TMP_INFIX: &str = ".rasp-tmp-";

/// Paths to remove if the process is interrupted.
static CLEANUP: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn register(p: &Path) {
    if let Ok(mut list) = CLEANUP.lock() {
        list.push(p.to_path_buf());
    }
}

fn unregister(p: &Path) {
    if let Ok(mut list) = CLEANUP.lock() {
        list.retain(|q| q != p);
    }
}

fn remove_path(p: &Path) {
    if p.is_dir() {
        let _ = fs::remove_dir_all(p);
    } else {
        let _ = fs::remove_file(p);
    }
}

/// Exit status after an interrupt (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: i32 = 130;

/// Installs the SIGINT/SIGTERM handler that removes every scratch directory
/// and temporary file of this process, then exits.
pub fn install_signal_cleanup() {
    // Failing to install (a handler already set) only loses the clean-up;
    // the next run's sweep still removes the litter.
    let _ = ctrlc::set_handler(|| {
        // Holding the lock also waits for a file being put in place, so no
        // output file is left half-renamed.
        if let Ok(list) = CLEANUP.lock() {
            for p in list.iter() {
                remove_path(p);
            }
        }
        eprintln!("rasp: interrupted; the output directory was not changed");
        std::process::exit(EXIT_INTERRUPTED);
    });
}

/// Why an output directory cannot be used.
#[derive(Debug)]
pub enum OutputError {
    /// `-o` names something that is not a directory (exit 2, nothing touched).
    NotADirectory(PathBuf),
    /// Reading or writing failed.
    Io(PathBuf, io::Error),
}

impl std::fmt::Display for OutputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OutputError::NotADirectory(p) => write!(
                f,
                "{} exists and is not a directory; -o must name a directory (it was left as it is)",
                p.display()
            ),
            OutputError::Io(p, e) => write!(f, "cannot write {}: {e}", p.display()),
        }
    }
}

/// Checks that `dir` is a directory or can become one: it, or its nearest
/// existing ancestor, must be a directory. Touches nothing.
pub fn check_target(dir: &Path) -> Result<(), OutputError> {
    let mut p = dir.to_path_buf();
    loop {
        match fs::metadata(&p) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) => return Err(OutputError::NotADirectory(p)),
            // A path below a regular file reports "not a directory": walk
            // up to that file to name it.
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::NotFound | io::ErrorKind::NotADirectory
                ) =>
            {
                if !p.pop() || p.as_os_str().is_empty() {
                    return Ok(());
                }
            }
            Err(e) => return Err(OutputError::Io(p, e)),
        }
    }
}

/// Checks `-o` before any work; prints the usage error (exit status 2).
pub fn usable(dir: Option<&Path>) -> Result<(), std::process::ExitCode> {
    match dir.map(check_target) {
        Some(Err(e)) => {
            eprintln!("rasp: {e}");
            Err(std::process::ExitCode::from(2))
        }
        _ => Ok(()),
    }
}

/// Files of a run, collected in a scratch directory until the run succeeds.
pub struct Outputs {
    target: PathBuf,
    scratch: tempfile::TempDir,
}

impl Outputs {
    /// Starts collecting files for `target`, which must be a directory or not
    /// exist yet (nothing is created there before [`Outputs::commit`]).
    pub fn new(target: &Path) -> Result<Outputs, OutputError> {
        check_target(target)?;
        sweep_stale(target);
        let scratch = tempfile::Builder::new()
            .prefix(&format!("{SCRATCH_PREFIX}{}-", std::process::id()))
            .tempdir()
            .map_err(|e| OutputError::Io(std::env::temp_dir(), e))?;
        register(scratch.path());
        Ok(Outputs {
            target: target.to_path_buf(),
            scratch,
        })
    }

    /// The scratch directory the files are collected in.
    #[cfg(test)]
    pub fn dir(&self) -> &Path {
        self.scratch.path()
    }

    /// Adds one file (a plain name, no directories).
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> io::Result<()> {
        fs::write(self.scratch.path().join(plain_name(name)?), contents)
    }

    /// Puts every collected file in place in the target directory, each by
    /// a rename from a temporary sibling; returns their names, sorted.
    pub fn commit(self) -> Result<Vec<String>, OutputError> {
        let io_at = |p: &Path| {
            let p = p.to_path_buf();
            move |e| OutputError::Io(p, e)
        };
        check_target(&self.target)?;
        fs::create_dir_all(&self.target).map_err(io_at(&self.target))?;
        let mut names: Vec<String> = fs::read_dir(self.scratch.path())
            .map_err(io_at(self.scratch.path()))?
            .filter_map(|e| e.ok())
            .filter(|e| e.file_type().map(|t| t.is_file()).unwrap_or(false))
            .filter_map(|e| e.file_name().into_string().ok())
            .collect();
        names.sort();
        let pid = std::process::id();
        for name in &names {
            let from = self.scratch.path().join(name);
            let to = self.target.join(name);
            if to.is_dir() {
                return Err(OutputError::Io(
                    to.clone(),
                    io::Error::other("a directory of that name is in the way"),
                ));
            }
            let tmp = self.target.join(format!(".{name}{TMP_INFIX}{pid}"));
            // Under the lock, so an interrupt waits for this file; the
            // temporary is listed for the handler in case the copy fails.
            let mut guard = CLEANUP.lock().ok();
            if let Some(list) = guard.as_mut() {
                list.push(tmp.clone());
            }
            let result = fs::copy(&from, &tmp)
                .and_then(|_| fs::File::open(&tmp).and_then(|f| f.sync_all()))
                .and_then(|_| fs::rename(&tmp, &to));
            if result.is_err() {
                let _ = fs::remove_file(&tmp);
            }
            if let Some(list) = guard.as_mut() {
                list.retain(|q| q != &tmp);
            }
            drop(guard);
            result.map_err(io_at(&to))?;
        }
        Ok(names)
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        unregister(self.scratch.path());
    }
}

/// `name` if it is a plain file name.
fn plain_name(name: &str) -> io::Result<&str> {
    let ok = !name.is_empty()
        && name != "."
        && name != ".."
        && !name.contains(['/', '\\'])
        && Path::new(name).file_name().is_some();
    if ok {
        Ok(name)
    } else {
        Err(io::Error::other(format!("not a plain file name: {name:?}")))
    }
}

/// Removes what interrupted runs of dead processes left: scratch directories
/// in the temporary directory and temporary siblings in `target`.
pub fn sweep_stale(target: &Path) {
    let sweep = |dir: &Path, owner: &dyn Fn(&str) -> Option<u32>| {
        let Ok(entries) = fs::read_dir(dir) else {
            return;
        };
        for e in entries.filter_map(|e| e.ok()) {
            let Some(name) = e.file_name().to_str().map(String::from) else {
                continue;
            };
            if owner(&name).is_some_and(|pid| !process_alive(pid)) {
                remove_path(&e.path());
            }
        }
    };
    sweep(&std::env::temp_dir(), &|name| {
        let rest = name.strip_prefix(SCRATCH_PREFIX)?;
        rest.split('-').next()?.parse().ok()
    });
    sweep(target, &|name| {
        let (head, pid) = name.rsplit_once(TMP_INFIX)?;
        head.starts_with('.').then_some(())?;
        pid.parse().ok()
    });
    // Earlier versions staged whole directories beside the target, as
    // `.NAME.rasp-staging-PID` (and `.old`); their litter goes too.
    let Some(own) = target.file_name().and_then(|n| n.to_str()) else {
        return;
    };
    let prefix = format!(".{own}.rasp-staging-");
    let parent = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    sweep(parent, &|name| {
        let rest = name.strip_prefix(&prefix)?;
        rest.strip_suffix(".old").unwrap_or(rest).parse().ok()
    });
}

/// Whether a process with this PID runs (only where `/proc` tells; elsewhere
/// every PID counts as alive, so nothing is swept).
fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc_root = Path::new("/proc/self");
    if !proc_root.exists() {
        return true;
    }
    Path::new("/proc").join(pid.to_string()).exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_names_only() {
        for bad in ["", ".", "..", "a/b", "../x", "a\\b"] {
            assert!(plain_name(bad).is_err(), "{bad:?}");
        }
        assert_eq!(plain_name("report.json").unwrap(), "report.json");
    }

    #[test]
    fn commit_adds_files_and_leaves_others() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("mine.txt"), "keep").unwrap();
        fs::write(dir.join("a.json"), "old").unwrap();
        let o = Outputs::new(&dir).unwrap();
        o.write("a.json", "new").unwrap();
        o.write("b.json", "b").unwrap();
        assert_eq!(o.commit().unwrap(), ["a.json", "b.json"]);
        assert_eq!(fs::read_to_string(dir.join("mine.txt")).unwrap(), "keep");
        assert_eq!(fs::read_to_string(dir.join("a.json")).unwrap(), "new");
        let left: Vec<_> = fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 3);
    }

    #[test]
    fn dropped_outputs_change_nothing() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("never");
        let o = Outputs::new(&dir).unwrap();
        o.write("x", "1").unwrap();
        let scratch = o.dir().to_path_buf();
        drop(o);
        assert!(!dir.exists());
        assert!(!scratch.exists());
    }

    #[test]
    fn a_file_is_not_a_directory() {
        let root = tempfile::tempdir().unwrap();
        let f = root.path().join("file");
        fs::write(&f, "data").unwrap();
        assert!(matches!(
            Outputs::new(&f),
            Err(OutputError::NotADirectory(_))
        ));
        assert!(matches!(
            check_target(&f.join("below")),
            Err(OutputError::NotADirectory(_))
        ));
        assert_eq!(fs::read_to_string(&f).unwrap(), "data");
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_swept() {
        let root = tempfile::tempdir().unwrap();
        // PID 4194304 is above Linux's PID_MAX_LIMIT, so it never runs.
        let stale = root.path().join(format!(".k1.json{TMP_INFIX}4194304"));
        let live = root
            .path()
            .join(format!(".k1.json{TMP_INFIX}{}", std::process::id()));
        let other = root.path().join(".k1.json.rasp-tmp-notapid");
        for p in [&stale, &live, &other] {
            fs::write(p, "x").unwrap();
        }
        let old_style = root.path().join(".out.rasp-staging-4194304");
        let old_moved = root.path().join(".out.rasp-staging-4194304.old");
        let unrelated = root.path().join(".other.rasp-staging-4194304");
        for p in [&old_style, &old_moved, &unrelated] {
            fs::create_dir(p).unwrap();
        }
        sweep_stale(root.path());
        sweep_stale(&root.path().join("out"));
        if Path::new("/proc/self").exists() {
            assert!(!stale.exists());
            assert!(!old_style.exists());
            assert!(!old_moved.exists());
        }
        assert!(live.exists());
        assert!(other.exists());
        assert!(unrelated.exists(), "only the target's own litter");
    }
}
