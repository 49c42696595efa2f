//! The output rule through the binary: rasp creates or replaces only the
//! files it writes, by name; a run that does not succeed changes nothing;
//! `-o FILE` is a usage error; `-o .` works; an interrupted run leaves no
//! litter. And "certified" only when the controller works in floating point.

mod common;

use common::{root, text};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn model(rel: &str) -> String {
    root().join(rel).to_str().unwrap().to_string()
}

/// Runs rasp in `cwd` with a private temporary directory.
fn rasp_in(cwd: &Path, tmp: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rasp"))
        .args(args)
        .current_dir(cwd)
        .env("TMPDIR", tmp)
        .output()
        .expect("rasp runs")
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

/// Every file below `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// A scratch area: a working directory and an empty temporary directory.
struct Area {
    _root: tempfile::TempDir,
    work: PathBuf,
    tmp: PathBuf,
}

impl Area {
    fn new() -> Area {
        let root = tempfile::tempdir().unwrap();
        let work = root.path().join("work");
        let tmp = root.path().join("tmp");
        std::fs::create_dir(&work).unwrap();
        std::fs::create_dir(&tmp).unwrap();
        Area {
            _root: root,
            work,
            tmp,
        }
    }

    fn rasp(&self, args: &[&str]) -> Output {
        rasp_in(&self.work, &self.tmp, args)
    }

    fn tmp_is_empty(&self) -> bool {
        std::fs::read_dir(&self.tmp).unwrap().next().is_none()
    }
}

#[test]
fn unrelated_files_survive_every_command_byte_for_byte() {
    let a = Area::new();
    let out = a.work.join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("main.c"), "int main(void) { return 0; }\n").unwrap();
    std::fs::write(out.join("NOTES.txt"), "mine\n").unwrap();
    std::fs::create_dir(out.join("sub")).unwrap();
    std::fs::write(out.join("sub/data.bin"), [0u8, 1, 2, 255]).unwrap();
    let mine = snapshot(&out);
    let poly4 = model("examples/poly4.rasp");
    let o = out.to_str().unwrap();
    for args in [
        vec!["synth", &poly4, "-o", o, "--samples", "10"],
        vec!["emit", &poly4, "--lang", "c", "-o", o],
        vec!["simulate", &poly4, "--samples", "10", "-o", o],
    ] {
        let r = a.rasp(&args);
        assert_eq!(code(&r), 0, "{args:?}: {}", text(&r));
        let now = snapshot(&out);
        for (name, bytes) in &mine {
            assert_eq!(now.get(name), Some(bytes), "{args:?} changed {name:?}");
        }
    }
    // The synthesis files stay when simulate adds its own.
    for f in ["certificate.json", "k1.json", "poly4_controller.rs"] {
        assert!(out.join(f).exists(), "{f}");
    }
    assert!(out.join("simulation.json").exists());
    // A failed run changes nothing at all.
    let before = snapshot(&out);
    let bad = a.work.join("bad.rasp");
    std::fs::write(&bad, "state x\ninput u\nder(x) = u*u\n").unwrap();
    let r = a.rasp(&["synth", bad.to_str().unwrap(), "-o", o]);
    assert_eq!(code(&r), 1, "{}", text(&r));
    assert_eq!(snapshot(&out), before);
    assert!(a.tmp_is_empty(), "scratch directories are removed");
}

#[test]
fn a_certified_directory_survives_an_uncertified_run() {
    let a = Area::new();
    let out = a.work.join("out");
    let o = out.to_str().unwrap();
    let r = a.rasp(&[
        "synth",
        &model("examples/poly4.rasp"),
        "-o",
        o,
        "--no-simulate",
    ]);
    assert_eq!(code(&r), 0, "{}", text(&r));
    let certified = snapshot(&out);
    let r = a.rasp(&["synth", &model("examples/dubins.rasp"), "-o", o]);
    assert_eq!(code(&r), 3, "{}", text(&r));
    assert!(text(&r).contains("nothing written"), "{}", text(&r));
    assert_eq!(
        snapshot(&out),
        certified,
        "an exit-3 run changed the directory"
    );
    // With --allow-uncertified the uncertified files are written as documented,
    // and the certified run's other files stay.
    let r = a.rasp(&[
        "synth",
        &model("examples/dubins.rasp"),
        "-o",
        o,
        "--allow-uncertified",
        "--no-simulate",
    ]);
    assert_eq!(code(&r), 3, "{}", text(&r));
    let now = snapshot(&out);
    assert_eq!(
        now.get(Path::new("poly4_controller.c")),
        certified.get(Path::new("poly4_controller.c"))
    );
    let h = String::from_utf8(now[Path::new("dubins_controller.h")].clone()).unwrap();
    assert!(h.contains("NOT certified"));
}

#[test]
fn output_option_naming_a_file_is_a_usage_error() {
    let a = Area::new();
    let f = a.work.join("notes.txt");
    std::fs::write(&f, "keep me\n").unwrap();
    let poly4 = model("examples/poly4.rasp");
    for args in [
        vec!["synth", &poly4, "-o", "notes.txt"],
        vec!["emit", &poly4, "--lang", "rust", "-o", "notes.txt"],
        vec!["simulate", &poly4, "-o", "notes.txt"],
        vec!["synth", &poly4, "-o", "notes.txt/below"],
    ] {
        let r = a.rasp(&args);
        assert_eq!(code(&r), 2, "{args:?}: {}", text(&r));
        assert!(text(&r).contains("not a directory"), "{}", text(&r));
    }
    assert_eq!(std::fs::read_to_string(&f).unwrap(), "keep me\n");
    assert_eq!(std::fs::read_dir(&a.work).unwrap().count(), 1);
}

#[test]
fn output_option_dot_writes_into_the_current_directory() {
    let a = Area::new();
    std::fs::write(
        a.work.join("model.rasp"),
        std::fs::read(model("examples/mixed13.rasp")).unwrap(),
    )
    .unwrap();
    let r = a.rasp(&["synth", "model.rasp", "-o", ".", "--samples", "10"]);
    assert_eq!(code(&r), 0, "{}", text(&r));
    for f in [
        "model.rasp",
        "report.json",
        "certificate.json",
        "mixed13_controller.c",
    ] {
        assert!(a.work.join(f).exists(), "{f}");
    }
    let r = a.rasp(&["emit", "model.rasp", "--lang", "c", "-o", "."]);
    assert_eq!(code(&r), 0, "{}", text(&r));
}

#[test]
fn sigterm_in_the_middle_of_a_run_leaves_no_staging_files() {
    let a = Area::new();
    let out = a.work.join("out");
    // A long simulation, so the run is interrupted while its files are staged.
    let mut child = Command::new(env!("CARGO_BIN_EXE_rasp"))
        .args([
            "synth",
            &model("examples/dubins-guided.rasp"),
            "-o",
            out.to_str().unwrap(),
            "--samples",
            "10000000",
        ])
        .current_dir(&a.work)
        .env("TMPDIR", &a.tmp)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while a.tmp_is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no staging directory appeared"
        );
        assert!(child.try_wait().unwrap().is_none(), "rasp ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert!(a.tmp_is_empty(), "staging left in the temporary directory");
    assert!(
        !out.exists(),
        "the interrupted run created its output directory"
    );
}

#[test]
fn a_constant_beyond_double_range_is_not_certified() {
    let a = Area::new();
    let o = a.work.join("out");
    let r = a.rasp(&[
        "synth",
        &model("tests/systems/huge_coefficient.rasp"),
        "-o",
        o.to_str().unwrap(),
    ]);
    assert_eq!(code(&r), 3, "{}", text(&r));
    let t = text(&r);
    assert!(t.contains("about 10^1000"), "{t}");
    assert!(t.contains("the drift alpha(x)"), "{t}");
    assert!(!t.contains("CERTIFIED: exact"), "{t}");
    assert!(!o.exists());
    let r = a.rasp(&[
        "emit",
        &model("tests/systems/huge_coefficient.rasp"),
        "--lang",
        "c",
        "-o",
        "c",
    ]);
    assert_eq!(code(&r), 3, "{}", text(&r));
    assert!(!a.work.join("c").exists());
}

#[test]
fn simulate_is_clean_only_when_every_trajectory_reaches_the_target() {
    let a = Area::new();
    let r = a.rasp(&[
        "simulate",
        &model("tests/systems/singular_start.rasp"),
        "--json",
        "-o",
        "sim",
    ]);
    assert_eq!(code(&r), 3, "{}", text(&r));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["singular"], v["samples"]);
    assert!(
        !a.work.join("sim").exists(),
        "a run that is not clean writes nothing"
    );
    // synth says so too: the proof holds, but the controller does not run there.
    let r = a.rasp(&["synth", &model("tests/systems/singular_start.rasp")]);
    assert_eq!(code(&r), 3, "{}", text(&r));
    assert!(text(&r).contains("simulation is not clean"), "{}", text(&r));
}

#[test]
fn ten_outputs_certify_and_oversized_programs_are_refused() {
    let a = Area::new();
    let r = a.rasp(&[
        "synth",
        &model("tests/systems/ten_double_integrators.rasp"),
        "-o",
        "out",
    ]);
    assert_eq!(code(&r), 0, "{}", text(&r));
    assert!(
        text(&r).contains("simulation: 50 trajectories"),
        "{}",
        text(&r)
    );
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.work.join("out/report.json")).unwrap()).unwrap();
    assert_eq!(
        report["sos"]["k1_degree"], 1,
        "the lowest degree that certifies"
    );
    let src = std::fs::read_to_string(model("tests/systems/ten_double_integrators.rasp")).unwrap();
    let big = a.work.join("big.rasp");
    std::fs::write(&big, src.replace("  mu = 1", "  mu = 1\n  k1_degree = 5")).unwrap();
    let r = a.rasp(&["synth", big.to_str().unwrap(), "-o", "big"]);
    assert_eq!(code(&r), 3, "{}", text(&r));
    let t = text(&r);
    assert!(t.contains("side 286, above the limit of 120"), "{t}");
    assert!(t.contains("lower k1_degree"), "{t}");
    assert!(!t.contains("internal error"), "{t}");
}

#[test]
fn sample_counts_obey_the_language_bounds() {
    let a = Area::new();
    let poly4 = model("examples/poly4.rasp");
    for n in ["0", "100000000", "-3", "many"] {
        for cmd in ["synth", "simulate"] {
            let r = a.rasp(&[cmd, &poly4, &format!("--samples={n}")]);
            assert_eq!(code(&r), 2, "{cmd} {n}: {}", text(&r));
            assert!(
                text(&r).contains(&format!(
                    "--samples must be an integer from 1 to 10000000, found {n}"
                )),
                "{}",
                text(&r)
            );
        }
    }
    let r = a.rasp(&["bench", &poly4, "--runs", "0"]);
    assert_eq!(code(&r), 2, "{}", text(&r));
    for n in ["999", "0", "lots"] {
        for cmd in ["synth", "simulate"] {
            let r = a.rasp(&[cmd, &poly4, &format!("--decision-boxes={n}")]);
            assert_eq!(code(&r), 2, "{cmd} {n}: {}", text(&r));
            let want =
                format!("--decision-boxes must be an integer from 1000 to 1000000000, found {n}");
            assert!(text(&r).contains(&want), "{}", text(&r));
        }
    }
}
