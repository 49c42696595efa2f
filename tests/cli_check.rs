//! End-to-end tests of `rasp check`: exit status, summary, diagnostics, JSON.

mod common;

use common::root;
use std::process::Command;

/// What a run of the binary produced.
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn rasp(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_rasp"))
        .args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .output()
        .expect("the rasp binary runs");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Expected outcome: exit code and text that must appear on stdout / stderr.
struct Expect<'a> {
    code: i32,
    stdout: &'a [&'a str],
    stderr: &'a [&'a str],
}

fn check(args: &[&str], expect: Expect<'_>) {
    let run = rasp(args);
    assert_eq!(
        run.code,
        Some(expect.code),
        "rasp {args:?}\nstdout:\n{}\nstderr:\n{}",
        run.stdout,
        run.stderr
    );
    for s in expect.stdout {
        assert!(
            run.stdout.contains(s),
            "rasp {args:?}: stdout lacks {s:?}:\n{}",
            run.stdout
        );
    }
    for s in expect.stderr {
        assert!(
            run.stderr.contains(s),
            "rasp {args:?}: stderr lacks {s:?}:\n{}",
            run.stderr
        );
    }
}

#[test]
fn examples_are_valid() {
    check(
        &["check", "examples/poly4.rasp"],
        Expect {
            code: 0,
            stdout: &[
                "model poly4 is valid",
                "states   x1, x2, x3, x4",
                "safe     psi = 1 - y1^2 - y2^2",
            ],
            stderr: &[],
        },
    );
    check(
        &["check", "examples/dubins.rasp"],
        Expect {
            code: 0,
            stdout: &[
                "model dubins is valid",
                "inputs   omega, a",
                "target   phi = (y1 + 1/2)^2 + 4*(y2 + 19/10)^2 - 1",
            ],
            stderr: &[],
        },
    );
    check(
        &["check", "examples/arm2.rasp"],
        Expect {
            code: 0,
            stdout: &[
                "g = 981/100",
                "I1 = 1/50",
                "domain   reach = 64 - y1^2 - y2^2 >= 0",
            ],
            stderr: &[],
        },
    );
}

#[test]
fn every_invalid_corpus_file_is_rejected_with_a_location() {
    let dir = root().join("tests/corpus/invalid");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).expect("corpus directory") {
        let path = entry.expect("entry").path();
        let rel = format!(
            "tests/corpus/invalid/{}",
            path.file_name().and_then(|s| s.to_str()).unwrap_or("")
        );
        let run = rasp(&["check", &rel]);
        assert_eq!(run.code, Some(1), "{rel}: {}", run.stderr);
        assert!(
            run.stderr.contains(&format!("{rel}:")),
            "{rel}: {}",
            run.stderr
        );
        assert!(run.stdout.is_empty(), "{rel}: nothing on stdout");
        count += 1;
    }
    assert!(count >= 25, "only {count} invalid corpus files");
}

#[test]
fn usage_and_io_errors_exit_2() {
    check(
        &["check", "no/such/file.rasp"],
        Expect {
            code: 2,
            stdout: &[],
            stderr: &["cannot read no/such/file.rasp"],
        },
    );
    check(
        &["check"],
        Expect {
            code: 2,
            stdout: &[],
            stderr: &["<FILE>"],
        },
    );
    check(
        &["frobnicate"],
        Expect {
            code: 2,
            stdout: &[],
            stderr: &["unrecognized subcommand"],
        },
    );
    check(
        &["check", "examples/poly4.rasp", "--bogus"],
        Expect {
            code: 2,
            stdout: &[],
            stderr: &["--bogus"],
        },
    );
    check(
        &[],
        Expect {
            code: 2,
            stdout: &[],
            stderr: &["Usage"],
        },
    );
}

#[test]
fn help_exits_0() {
    check(
        &["--help"],
        Expect {
            code: 0,
            stdout: &["check"],
            stderr: &[],
        },
    );
    check(
        &["check", "--help"],
        Expect {
            code: 0,
            stdout: &["--json"],
            stderr: &[],
        },
    );
}

fn json(args: &[&str], code: i32) -> serde_json::Value {
    let run = rasp(args);
    assert_eq!(run.code, Some(code), "{}", run.stderr);
    serde_json::from_str(&run.stdout)
        .unwrap_or_else(|e| panic!("one JSON object on stdout ({e}):\n{}", run.stdout))
}

#[test]
fn json_of_a_valid_model() {
    let v = json(&["check", "examples/arm2.rasp", "--json"], 0);
    assert_eq!(v["valid"], true);
    assert_eq!(v["model"], "arm2");
    assert_eq!(v["states"], serde_json::json!(["q1", "q2", "dq1", "dq2"]));
    assert_eq!(v["inputs"], serde_json::json!(["tau1", "tau2"]));
    assert_eq!(v["outputs"], serde_json::json!(["y1", "y2"]));
    assert_eq!(v["errors"], serde_json::json!([]));
    let g = v["params"]
        .as_array()
        .and_then(|p| p.iter().find(|p| p["name"] == "g"))
        .cloned();
    assert_eq!(
        g.map(|g| g["value"].clone()),
        Some(serde_json::json!("981/100"))
    );
}

#[test]
fn json_of_an_invalid_model_lists_every_error() {
    let v = json(
        &[
            "check",
            "tests/corpus/invalid/multiple_errors.rasp",
            "--json",
        ],
        1,
    );
    assert_eq!(v["valid"], false);
    assert_eq!(v["model"], "multiple_errors");
    let errors = v["errors"].as_array().cloned().unwrap_or_default();
    assert!(errors.len() >= 5, "{errors:?}");
    let first = &errors[0];
    assert_eq!(
        (first["line"].as_u64(), first["column"].as_u64()),
        (Some(7), Some(35))
    );
    assert_eq!(first["message"], "unknown name `mass`");
    for e in &errors {
        assert!(
            e["line"].as_u64().is_some()
                && e["column"].as_u64().is_some()
                && e["message"].is_string()
        );
    }
}

#[test]
fn files_that_are_not_text_are_invalid_models() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bytes.rasp");
    std::fs::write(&path, b"state x\n\xff\xfe").expect("write");
    let p = path.to_str().expect("utf-8 path");
    check(
        &["check", p],
        Expect {
            code: 1,
            stdout: &[],
            stderr: &["2:1: the file is not UTF-8 text"],
        },
    );
    let v = json(&["check", p, "--json"], 1);
    assert_eq!(v["errors"][0]["line"], 2);
}
