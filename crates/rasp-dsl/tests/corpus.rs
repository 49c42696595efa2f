//! Corpus tests: every `tests/corpus/valid/*.rasp` renders to a snapshot of
//! its model, every `tests/corpus/invalid/*.rasp` to a snapshot of its
//! diagnostics (no colour). Snapshots live in `snapshots/dsl/`.

use std::path::Path;

/// The name a corpus file is shown under in messages: `invalid/foo.rasp`.
fn display_path(path: &Path) -> String {
    let dir = path
        .parent()
        .and_then(|p| p.file_name())
        .and_then(|s| s.to_str())
        .unwrap_or("");
    let file = path.file_name().and_then(|s| s.to_str()).unwrap_or("");
    format!("{dir}/{file}")
}

fn with_snapshot_settings(f: impl FnOnce()) {
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../../../snapshots/dsl");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(f);
}

#[test]
fn valid() {
    with_snapshot_settings(|| {
        insta::glob!("../../../tests/corpus", "valid/*.rasp", |path| {
            let source = std::fs::read_to_string(path).expect("corpus file is readable");
            let shown = display_path(path);
            let rendered = match rasp_dsl::parse_model(&source, &shown) {
                Ok(model) => rasp_dsl::render_model(&model),
                Err(d) => panic!(
                    "{shown} should be valid:\n{}",
                    d.render(&source, &shown, false)
                ),
            };
            insta::assert_snapshot!(rendered);
        });
    });
}

#[test]
fn invalid() {
    with_snapshot_settings(|| {
        insta::glob!("../../../tests/corpus", "invalid/*.rasp", |path| {
            let source = std::fs::read_to_string(path).expect("corpus file is readable");
            let shown = display_path(path);
            let rendered = match rasp_dsl::parse_model(&source, &shown) {
                Ok(model) => panic!(
                    "{shown} should be invalid, got:\n{}",
                    rasp_dsl::render_model(&model)
                ),
                Err(d) => {
                    assert!(!d.is_empty(), "{shown}: an error needs a diagnostic");
                    d.render(&source, &shown, false)
                }
            };
            insta::assert_snapshot!(rendered);
        });
    });
}
