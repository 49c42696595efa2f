//! Documentation that cannot rot: the README, `docs/` and `CHANGELOG.md`
//! checked against the binary and the sources.
//!
//! What a page may contain, and what is checked:
//!
//! - ` ```rasp ` blocks are models: `rasp check` must accept them.
//!   ` ```rasp,fails ` blocks must be rejected (exit 1), and their first line
//!   `// error: TEXT` names text the diagnostics must contain.
//!   ` ```rasp,uncertified ` blocks must check and then end `rasp synth
//!   --no-simulate` with exit 3, and their first line `// reason: TEXT` names
//!   text the verdict must contain.
//! - ` ```sh ` and ` ```console ` blocks are run, page by page and in order,
//!   in a scratch directory where `examples/` and `tests/` are the
//!   checkout's and `rasp` is on the PATH. A `sh` line is a command
//!   (`cargo run --release -- ARGS` runs as `rasp ARGS`; other `cargo` and
//!   `scripts/` lines are not run); it must exit 0, or `N` when the line ends
//!   in `# exit N`. In a `console` block, `$ ` lines are commands and the
//!   lines after one are output that must appear in the command's output,
//!   in order (`...` stands for any lines).
//! - ` ```c file=NAME ` and ` ```rust file=NAME ` blocks are written to `NAME`
//!   in that scratch directory when the page reaches them.
//! - Every relative link (and its `#anchor`) resolves.
//! - `docs/language.md` documents every setting and statement the parser
//!   accepts; `docs/outputs.md` every key `rasp` writes in `report.json`,
//!   `certificate.json` and `check --json`; the README's command table
//!   matches `rasp --help`; the tutorial's figures are what rasp gives.

mod common;

use common::root;
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The pages whose code is run: the README and `docs/`.
fn pages() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    out.extend(docs);
    out
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The page's name for messages, relative to the checkout.
fn name(path: &Path) -> String {
    path.strip_prefix(root())
        .unwrap_or(path)
        .display()
        .to_string()
}

/// A fenced code block: its info string, its text and the line it starts on.
struct Block {
    info: String,
    text: String,
    line: usize,
}

impl Block {
    fn lang(&self) -> &str {
        self.info
            .split([',', ' '])
            .next()
            .unwrap_or_default()
            .trim()
    }
    fn has(&self, attr: &str) -> bool {
        self.info.split([',', ' ']).any(|a| a.trim() == attr)
    }
    fn file(&self) -> Option<&str> {
        self.info
            .split([',', ' '])
            .find_map(|a| a.trim().strip_prefix("file="))
    }
    /// The text after `// KEY:` on the first line.
    fn expectation(&self, key: &str) -> Option<String> {
        let first = self.text.lines().next()?;
        first
            .trim()
            .strip_prefix("//")?
            .trim()
            .strip_prefix(key)?
            .strip_prefix(':')
            .map(|s| s.trim().to_string())
    }
}

fn blocks(text: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, line) in text.lines().enumerate() {
        let fence = line.trim_start().strip_prefix("```");
        match (&mut open, fence) {
            (None, Some(info)) => {
                open = Some(Block {
                    info: info.trim().to_string(),
                    text: String::new(),
                    line: i + 1,
                });
            }
            (Some(_), Some(_)) => out.push(open.take().expect("open block")),
            (Some(b), None) => {
                b.text.push_str(line);
                b.text.push('\n');
            }
            (None, None) => {}
        }
    }
    assert!(open.is_none(), "a code block is not closed");
    out
}

/// The text outside code blocks and inline code spans.
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let mut code = false;
        for part in line.split('`') {
            if !code {
                out.push_str(part);
            }
            code = !code;
        }
        out.push('\n');
    }
    out
}

/// What a command printed, and how it ended.
struct Ran {
    code: i32,
    text: String,
}

/// Runs `command` in `dir` without colours.
fn run(command: &mut Command, dir: &Path) -> Ran {
    let out = command
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .output()
        .unwrap_or_else(|e| panic!("{command:?}: {e}"));
    Ran {
        code: out.status.code().unwrap_or(-1),
        text: common::text(&out),
    }
}

fn rasp_in(dir: &Path, args: &[&str]) -> Ran {
    run(Command::new(env!("CARGO_BIN_EXE_rasp")).args(args), dir)
}

/// A scratch directory that looks like the checkout to a command.
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    for sub in ["examples", "tests"] {
        std::os::unix::fs::symlink(root().join(sub), dir.path().join(sub)).expect("symlink");
    }
    dir
}

fn shell(dir: &Path, command: &str) -> Ran {
    let bin = Path::new(env!("CARGO_BIN_EXE_rasp"))
        .parent()
        .expect("bin dir")
        .to_path_buf();
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut dirs = vec![bin];
    dirs.extend(std::env::split_paths(&path));
    run(
        Command::new("sh")
            .arg("-c")
            .arg(command)
            .env("PATH", std::env::join_paths(dirs).expect("PATH")),
        dir,
    )
}

/// Writes a model block to `dir/NAME.rasp`, named after its `model` line.
fn model_file(dir: &Path, block: &Block) -> (String, PathBuf) {
    let model = block
        .text
        .lines()
        .find_map(|l| l.trim().strip_prefix("model "))
        .unwrap_or("block")
        .trim()
        .to_string();
    let path = dir.join(format!("{model}.rasp"));
    std::fs::write(&path, &block.text).expect("model written");
    (model, path)
}

#[test]
fn every_rasp_block_is_checked() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut seen = 0;
    for page in pages() {
        for b in blocks(&read(&page)).iter().filter(|b| b.lang() == "rasp") {
            seen += 1;
            let at = format!("{}:{}", name(&page), b.line);
            let (model, path) = model_file(dir.path(), b);
            let file = path.to_str().expect("path");
            let check = rasp_in(dir.path(), &["check", file]);
            if b.has("fails") {
                let want = b.expectation("error").unwrap_or_else(|| {
                    panic!("{at}: a failing block starts with `// error: TEXT`")
                });
                assert_eq!(check.code, 1, "{at}: meant to fail\n{}", check.text);
                assert!(
                    check.text.contains(&want),
                    "{at}: no `{want}` in\n{}",
                    check.text
                );
                continue;
            }
            assert_eq!(
                check.code, 0,
                "{at}: `rasp check` rejects it\n{}",
                check.text
            );
            if b.has("uncertified") {
                let want = b.expectation("reason").unwrap_or_else(|| {
                    panic!("{at}: an uncertified block starts with `// reason: TEXT`")
                });
                let out = dir.path().join(format!("out-{model}"));
                let synth = rasp_in(
                    dir.path(),
                    &[
                        "synth",
                        file,
                        "--no-simulate",
                        "-o",
                        out.to_str().expect("path"),
                    ],
                );
                assert_eq!(synth.code, 3, "{at}: meant not to certify\n{}", synth.text);
                assert!(
                    synth.text.contains(&want),
                    "{at}: no `{want}` in\n{}",
                    synth.text
                );
            }
        }
    }
    assert!(seen >= 8, "only {seen} rasp blocks found");
}

/// `cargo run --release -- ARGS` as `rasp ARGS`; `None` for what is not run.
fn runnable(line: &str) -> Option<String> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') {
        return None;
    }
    if let Some(rest) = line.strip_prefix("cargo run --release --") {
        return Some(format!("rasp{rest}"));
    }
    if line.starts_with("cargo ") || line.starts_with("scripts/") || line.starts_with("python3 ") {
        return None;
    }
    Some(line.to_string())
}

/// The status a line asks for: `# exit N` at its end, else 0.
fn wanted_status(command: &str) -> i32 {
    command
        .rsplit_once("# exit ")
        .and_then(|(_, n)| n.trim().parse().ok())
        .unwrap_or(0)
}

/// Every expected line appears in `actual`, in order; `...` skips any lines.
fn contains_in_order(actual: &str, expected: &[&str]) -> Result<(), String> {
    let lines: Vec<&str> = actual.lines().map(str::trim_end).collect();
    let mut at = 0;
    for want in expected.iter().map(|w| w.trim_end()) {
        if want == "..." || want.is_empty() {
            continue;
        }
        match lines[at..].iter().position(|l| *l == want) {
            Some(i) => at += i + 1,
            None => return Err(format!("`{want}` not found (in order)")),
        }
    }
    Ok(())
}

#[test]
fn every_shell_example_runs() {
    let mut commands = 0;
    for page in pages() {
        let text = read(&page);
        let dir = scratch();
        for b in blocks(&text) {
            let at = format!("{}:{}", name(&page), b.line);
            if let Some(file) = b.file() {
                std::fs::write(dir.path().join(file), &b.text).expect("file written");
                continue;
            }
            let steps: Vec<(String, Vec<&str>)> = match b.lang() {
                "sh" => b
                    .text
                    .lines()
                    .filter_map(runnable)
                    .map(|c| (c, Vec::new()))
                    .collect(),
                "console" => {
                    let mut steps: Vec<(String, Vec<&str>)> = Vec::new();
                    for line in b.text.lines() {
                        if let Some(c) = line.strip_prefix("$ ") {
                            steps.push((c.to_string(), Vec::new()));
                        } else if let Some(last) = steps.last_mut() {
                            last.1.push(line);
                        }
                    }
                    steps
                        .into_iter()
                        .filter_map(|(c, out)| runnable(&c).map(|c| (c, out)))
                        .collect()
                }
                _ => continue,
            };
            for (command, expected) in steps {
                commands += 1;
                let ran = shell(dir.path(), &command);
                assert_eq!(
                    ran.code,
                    wanted_status(&command),
                    "{at}: `{command}`\n{}",
                    ran.text
                );
                if let Err(why) = contains_in_order(&ran.text, &expected) {
                    panic!("{at}: `{command}`: {why}; it printed\n{}", ran.text);
                }
            }
        }
    }
    assert!(commands >= 10, "only {commands} commands found");
}

/// GitHub's anchor of a heading.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

fn anchors(text: &str) -> BTreeSet<String> {
    let mut fenced = false;
    let mut out = BTreeSet::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced && line.starts_with('#') {
            out.insert(slug(line.trim_start_matches('#')));
        }
    }
    out
}

/// The targets of `[text](target)` and `![alt](target)` in prose.
fn links(text: &str) -> Vec<String> {
    let prose = prose(text);
    let mut out = Vec::new();
    let mut rest = prose.as_str();
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        if let Some(end) = rest.find(')') {
            out.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    out
}

#[test]
fn every_relative_link_resolves() {
    let mut all = pages();
    all.push(root().join("CHANGELOG.md"));
    let mut checked = 0;
    for page in all {
        let text = read(&page);
        for target in links(&text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            checked += 1;
            let (file, anchor) = target.split_once('#').unwrap_or((&target, ""));
            let resolved = if file.is_empty() {
                page.clone()
            } else {
                page.parent().expect("dir").join(file)
            };
            assert!(
                resolved.exists(),
                "{}: the link `{target}` leads nowhere",
                name(&page)
            );
            if !anchor.is_empty() && resolved.extension().is_some_and(|e| e == "md") {
                assert!(
                    anchors(&read(&resolved)).contains(anchor),
                    "{}: `{target}`: no heading `#{anchor}` in {}",
                    name(&page),
                    name(&resolved)
                );
            }
        }
    }
    assert!(checked >= 30, "only {checked} links found");
}

#[test]
fn the_readme_is_short_and_undated() {
    let readme = read(&root().join("README.md"));
    let lines = readme.lines().count();
    assert!(lines <= 300, "README.md has {lines} lines; at most 300");
    // A dated measurement belongs on the benchmarks page or in the changelog.
    for (i, line) in readme.lines().enumerate() {
        let dated = line
            .split(|c: char| !c.is_ascii_digit() && c != '-')
            .any(|w| w.len() == 10 && w.as_bytes()[4] == b'-' && w.as_bytes()[7] == b'-');
        assert!(!dated, "README.md:{}: a date: {line}", i + 1);
    }
}

/// The string items of `const NAME: [&str; N] = [...]` in a source file.
fn const_list(source: &str, name: &str) -> Vec<String> {
    let start = source
        .find(&format!("const {name}"))
        .unwrap_or_else(|| panic!("no `const {name}` in the source"));
    let body = &source[start..];
    let open = body.find("= [").expect("a list") + 3;
    let close = open + body[open..].find("];").expect("the list's end");
    body[open..close]
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

/// The first cells of the table rows of a markdown text.
fn first_cells(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| l.replace("\\|", "\u{1}"))
        .filter_map(|l| l.trim().strip_prefix('|').map(String::from))
        .filter_map(|l| l.split('|').next().map(|c| c.replace('\u{1}', "|")))
        .map(|c| c.trim().to_string())
        .collect()
}

#[test]
fn every_setting_and_statement_is_in_the_language_reference() {
    let source = read(&root().join("crates/rasp-dsl/src/synthesis.rs"));
    let doc = read(&root().join("docs/language.md"));
    let rows = first_cells(&doc);
    let row_with = |cell: &str| rows.iter().any(|r| r == cell || r.starts_with(cell));
    let mut missing = Vec::new();
    for key in const_list(&source, "TOP_KEYS") {
        if !(row_with(&format!("`{key}`")) || row_with(&format!("`{key} {{"))) {
            missing.push(key);
        }
    }
    for (block, list) in [("search", "SEARCH_KEYS"), ("simulate", "SIMULATE_KEYS")] {
        for key in const_list(&source, list) {
            if !row_with(&format!("`{block} {{ {key} }}`")) {
                missing.push(format!("{block} {{ {key} }}"));
            }
        }
    }
    // Every statement keyword of the grammar.
    let grammar = read(&root().join("grammar/rasp.pest"));
    let reserved = grammar
        .lines()
        .skip_while(|l| !l.starts_with("reserved"))
        .scan(false, |closed, l| {
            let this = (!*closed).then_some(l);
            *closed |= l.contains('}');
            this
        })
        .collect::<Vec<_>>()
        .join(" ");
    let keywords: Vec<&str> = reserved
        .split('"')
        .skip(1)
        .step_by(2)
        .filter(|k| *k != "in")
        .collect();
    assert!(keywords.len() >= 10, "keywords not found: {keywords:?}");
    for k in keywords {
        if !row_with(&format!("`{k} ")) && !row_with(&format!("`{k}(")) {
            missing.push(format!("statement {k}"));
        }
    }
    assert!(
        missing.is_empty(),
        "docs/language.md does not document {missing:?}"
    );
    // And each setting's row gives a default (the third of four cells).
    for line in doc.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() == 6 {
            assert!(!cells[3].is_empty(), "no default in: {line}");
        }
    }
}

/// Every key path of a JSON object: `a.b`, with `[]` for arrays of objects.
fn key_paths(v: &Value, prefix: &str, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                let path = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                out.insert(path.clone());
                key_paths(x, &path, out);
            }
        }
        Value::Array(items) if items.iter().any(Value::is_object) => {
            for x in items.iter().filter(|x| x.is_object()) {
                key_paths(x, &format!("{prefix}[]"), out);
            }
        }
        _ => {}
    }
}

fn json_file(path: &Path) -> Value {
    serde_json::from_str(&read(path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn every_key_rasp_writes_is_in_the_outputs_page() {
    let doc = read(&root().join("docs/outputs.md"));
    // A key is documented by name, or as the object whose members are; the
    // obstructions of `psi` have the keys of the guiding function's.
    let named = |key: &str| {
        doc.contains(&format!("`{key}`"))
            || doc.contains(&format!("`{key}."))
            || doc.contains(&format!("`{key}[]."))
    };
    let documented = |key: &str| named(key) || key.strip_prefix("psi_").is_some_and(named);
    let dir = scratch();
    let mut report_keys = BTreeSet::new();
    let mut certificate_keys = BTreeSet::new();
    for (model, extra) in [
        ("vtol-guided", &[][..]),
        ("mixed13", &["--deploy"][..]),
        ("dubins", &["--no-simulate"][..]),
    ] {
        let out = dir.path().join(model);
        let mut args = vec![
            "synth".to_string(),
            format!("examples/{model}.rasp"),
            "--json".into(),
            "-o".into(),
            out.display().to_string(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let ran = Command::new(env!("CARGO_BIN_EXE_rasp"))
            .args(&args)
            .current_dir(dir.path())
            .output()
            .expect("rasp runs");
        let report: Value = serde_json::from_slice(&ran.stdout).expect("report on stdout");
        key_paths(&report, "", &mut report_keys);
        if out.join("certificate.json").exists() {
            let cert = json_file(&out.join("certificate.json"));
            for (k, v) in cert.as_object().expect("object") {
                certificate_keys.insert(k.clone());
                if k.ends_with("_sos") {
                    for inner in v.as_object().expect("a certificate").keys() {
                        certificate_keys.insert(inner.clone());
                    }
                }
            }
        }
    }
    // The timing keys are documented under their full names too.
    let missing: Vec<&String> = report_keys.iter().filter(|k| !documented(k)).collect();
    assert!(
        missing.is_empty(),
        "docs/outputs.md lacks report keys {missing:?}"
    );
    let missing: Vec<&String> = certificate_keys.iter().filter(|k| !documented(k)).collect();
    assert!(
        missing.is_empty(),
        "docs/outputs.md lacks certificate keys {missing:?}"
    );
    let check = rasp_in(&root(), &["check", "examples/vtol.rasp", "--json"]);
    let check: Value = serde_json::from_str(&check.text).expect("check --json");
    let missing: Vec<&String> = check
        .as_object()
        .expect("object")
        .keys()
        .filter(|k| !documented(k))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/outputs.md lacks check keys {missing:?}"
    );
}

/// The long options and short flags a text names.
fn flags(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for word in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-')) {
        let long = word.starts_with("--") && word.len() > 2;
        let short =
            word.len() == 2 && word.starts_with('-') && word.as_bytes()[1].is_ascii_alphabetic();
        if long || short {
            out.insert(word.to_string());
        }
    }
    out
}

/// The options `rasp SUB --help` lists (without -h/--help), each with its
/// aliases (`-o, --out`).
fn help_flags(sub: &str) -> Vec<BTreeSet<String>> {
    let help = rasp_in(&root(), &[sub, "--help"]);
    assert_eq!(help.code, 0, "{}", help.text);
    let mut out = Vec::new();
    for line in help.text.lines() {
        let line = line.trim_start();
        if !line.starts_with('-') {
            continue;
        }
        let spec = line.split("  ").next().unwrap_or_default();
        let names = flags(spec.split('<').next().unwrap_or_default());
        if !names.contains("--help") && !names.is_empty() {
            out.push(names);
        }
    }
    out
}

#[test]
fn the_command_table_matches_the_help() {
    let readme = read(&root().join("README.md"));
    let section = between(&readme, "## Commands", "\n## ");
    let mut table = std::collections::BTreeMap::new();
    for cell in first_cells(section) {
        let Some(rest) = cell.strip_prefix("`rasp ") else {
            continue;
        };
        let sub = rest
            .split([' ', '`'])
            .next()
            .expect("a subcommand")
            .to_string();
        table.insert(sub, flags(&cell));
    }
    let top = rasp_in(&root(), &["--help"]);
    let subs: BTreeSet<String> = top
        .text
        .split("Commands:")
        .nth(1)
        .expect("a command list")
        .split("\n\n")
        .next()
        .expect("list")
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|s| *s != "help")
        .map(String::from)
        .collect();
    let documented: BTreeSet<String> = table.keys().cloned().collect();
    assert_eq!(
        documented, subs,
        "README's command table against `rasp --help`"
    );
    for (sub, listed) in &table {
        let options = help_flags(sub);
        for option in &options {
            assert!(
                option.iter().any(|f| listed.contains(f)),
                "README's row of `rasp {sub}` lacks {option:?} of `rasp {sub} --help`"
            );
        }
        for f in listed {
            assert!(
                options.iter().any(|o| o.contains(f)),
                "README's row of `rasp {sub}` names {f}, which `rasp {sub} --help` does not know"
            );
        }
    }
}

/// The text after the first `start` up to the next `end`.
fn between<'a>(text: &'a str, start: &str, end: &str) -> &'a str {
    let from = text
        .find(start)
        .unwrap_or_else(|| panic!("no `{start}` in the page"))
        + start.len();
    let rest = &text[from..];
    &rest[..rest.find(end).unwrap_or(rest.len())]
}

/// Two significant digits, as the tutorial's tables print them.
fn two_digits(x: f64) -> String {
    let decimals = (1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

#[test]
fn the_tutorials_figures_are_what_rasp_gives() {
    let tutorial = read(&root().join("docs/tutorial.md"));
    let flat = |t: &str| t.split_whitespace().collect::<Vec<_>>().join(" ");
    let says = |fact: &str| flat(&tutorial).contains(&flat(fact));
    let model = read(&root().join("examples/vtol.rasp"));
    let table = between(&tutorial, "<!-- tuning table", "\n\n");
    let dir = scratch();
    let mut rows = 0;
    for line in table.lines().skip(3) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let settings: Vec<&str> = cells[1]
            .split('`')
            .skip(1)
            .step_by(2)
            .filter(|s| !s.trim().is_empty())
            .collect();
        let text = model.replacen(
            "synthesis {",
            &format!("synthesis {{\n  {}", settings.join("\n  ")),
            1,
        );
        let file = dir.path().join(format!("tuning{rows}.rasp"));
        std::fs::write(&file, text).expect("model written");
        let out = dir.path().join(format!("tuning{rows}"));
        let ran = rasp_in(
            dir.path(),
            &[
                "synth",
                file.to_str().expect("path"),
                "-o",
                out.to_str().expect("path"),
            ],
        );
        assert_eq!(ran.code, 0, "{line}\n{}", ran.text);
        let r = json_file(&out.join("report.json"));
        let s = &r["simulation"];
        let f = |k: &str| two_digits(s[k].as_f64().expect(k));
        let got = format!(
            "| {} | {} | {} | {} / {} | {} |",
            cells[1],
            r["backstepping"]["lambda"].as_str().expect("lambda"),
            f("acceptance_rate"),
            f("mean_time_to_target"),
            f("max_time_to_target"),
            f("max_abs_u"),
        );
        assert_eq!(line.trim(), got, "docs/tutorial.md's tuning table");
        assert_eq!(s["reached"], s["requested"], "{line}");
        if settings.is_empty() {
            // The tutorial's table of the report's first figures.
            for (key, value) in [
                ("`sos.k1_degree` | 1 |", r["sos"]["k1_degree"] == 1),
                ("`sos.lambda` | `1/500` |", r["sos"]["lambda"] == "1/500"),
                ("`coverage` | 1.0 |", r["coverage"] == 1.0),
                ("`simulation.reached` | 100 |", s["reached"] == 100),
                (
                    "`simulation.acceptance_rate` | 0.095 |",
                    f("acceptance_rate") == "0.095",
                ),
                (
                    "`simulation.max_time_to_target` | 3.6 |",
                    f("max_time_to_target") == "3.6",
                ),
            ] {
                assert!(says(key), "the tutorial lacks `{key}`");
                assert!(value, "the tutorial's `{key}` is not what rasp gives");
            }
        }
        rows += 1;
    }
    assert!(rows >= 4, "only {rows} rows in the tuning table");

    // The guide's figures.
    let out = dir.path().join("guided");
    let ran = rasp_in(
        dir.path(),
        &[
            "synth",
            "examples/vtol-guided.rasp",
            "--no-simulate",
            "-o",
            out.to_str().expect("path"),
        ],
    );
    assert_eq!(ran.code, 0, "{}", ran.text);
    let r = json_file(&out.join("report.json"));
    let coverage = format!("{:.1}%", 100.0 * r["coverage"].as_f64().expect("coverage"));
    let eps = format!(
        "`eps = {}`",
        r["guide_containment"]["eps"].as_str().expect("eps")
    );
    let lambda = format!(
        "`lambda = {}`",
        r["sos"]["lambda"].as_str().expect("lambda")
    );
    for fact in [coverage, eps, lambda] {
        assert!(says(&fact), "the tutorial lacks {fact}");
    }
    // The search finds no guide for the wall model, as the tutorial says.
    let wall = blocks(&tutorial)
        .into_iter()
        .find(|b| b.text.contains("model vtol_wall"))
        .expect("the wall model");
    let (_, path) = model_file(dir.path(), &wall);
    let ran = rasp_in(
        dir.path(),
        &[
            "synth",
            path.to_str().expect("path"),
            "--search-guide",
            "--no-simulate",
        ],
    );
    assert_eq!(ran.code, 3, "{}", ran.text);
    assert!(
        ran.text.contains("found no certified guide"),
        "{}",
        ran.text
    );
    assert!(says("it finds none that certifies"));
}

#[test]
fn the_benchmarks_page_is_generated_and_stamped() {
    let page = read(&root().join("docs/benchmarks.md"));
    assert!(
        page.contains("Generated by `scripts/benchmarks.sh`"),
        "docs/benchmarks.md must come from scripts/benchmarks.sh"
    );
    let sections: Vec<&str> = page.split("\n## ").skip(1).collect();
    assert!(sections.len() >= 4, "only {} sections", sections.len());
    for s in sections {
        let title = s.lines().next().unwrap_or_default();
        assert!(
            s.contains("Measured ") && s.contains(", commit ") && s.contains("Command: "),
            "docs/benchmarks.md, \"{title}\": no date, commit, machine and command"
        );
    }
}
