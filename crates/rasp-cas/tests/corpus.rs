//! Analysis corpus: every `tests/corpus/analysis/*.rasp` is a valid model
//! whose analysis gives errors or warnings; each renders (summary, then the
//! diagnostics with their place in the source) to a snapshot in
//! `snapshots/dsl/`.

use std::path::Path;

fn rendered(path: &Path) -> String {
    let source = std::fs::read_to_string(path).expect("corpus file is readable");
    let shown = format!(
        "analysis/{}",
        path.file_name().and_then(|s| s.to_str()).unwrap_or("")
    );
    let model = rasp_dsl::parse_model(&source, &shown).unwrap_or_else(|d| {
        panic!(
            "{shown} should parse:\n{}",
            d.render(&source, &shown, false)
        )
    });
    let mut cas = rasp_cas::Cas::new();
    match rasp_cas::analyse(&model, &mut cas) {
        Ok(a) => {
            let summary = rasp_cas::CheckSummary::new(&a, &mut cas);
            let warnings = rasp_cas::warning_diagnostics(&a.system.warnings);
            assert_eq!(
                warnings.len(),
                a.system.warnings.len(),
                "{shown}: every warning has a place in the source"
            );
            format!("{summary}{}", warnings.render(&source, &shown, false))
        }
        Err(errors) => {
            let d = rasp_cas::error_diagnostics(&errors);
            assert!(!d.is_empty(), "{shown}: an error needs a diagnostic");
            d.render(&source, &shown, false)
        }
    }
}

#[test]
fn analysis() {
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../../../snapshots/dsl");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| {
        insta::glob!("../../../tests/corpus", "analysis/*.rasp", |path| {
            insta::assert_snapshot!(rendered(path));
        });
    });
}
