//! What `rasp check` reports of a model: parsed, validated and analysed.
//!
//! Everything the command reports is gathered in one [`CheckReport`], built by
//! [`build_report`]; the text summary and the JSON object are two views of
//! it, so later stages add their findings in one place.

use std::fmt::Write as _;

use rasp_dsl::{Diagnostics, Model, format_expr, line_col, number::format_rational};
use serde::Serialize;

/// One error, located for machines.
#[derive(Debug, Serialize)]
pub struct ErrorReport {
    /// 1-based line of the start.
    pub line: usize,
    /// 1-based column (characters) of the start.
    pub column: usize,
    /// 1-based line of the end.
    pub end_line: usize,
    /// 1-based column of the end (exclusive).
    pub end_column: usize,
    /// The headline.
    pub message: String,
    /// The hint, if any.
    pub help: Option<String>,
}

/// A parameter and its exact value (`981/100`).
#[derive(Debug, Serialize)]
pub struct ParamReport {
    /// Name.
    pub name: String,
    /// Exact value as a fraction.
    pub value: String,
}

/// A named function of the outputs and its expression.
#[derive(Debug, Serialize)]
pub struct FunctionReport {
    /// Name as written.
    pub name: String,
    /// Expression in the outputs.
    pub expr: String,
}

/// Everything `rasp check` reports about one file.
#[derive(Debug, Serialize)]
pub struct CheckReport {
    /// The file as given.
    pub path: String,
    /// Model name (`model NAME`, else the file stem).
    pub model: String,
    /// Whether the model is valid.
    pub valid: bool,
    /// State names.
    pub states: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Output definitions `y = h(x)`, in output order.
    pub output_exprs: Vec<String>,
    /// Parameters with exact values.
    pub params: Vec<ParamReport>,
    /// Number of scalar let-slots.
    pub lets: usize,
    /// Safe set `psi > 0`.
    pub safe: Option<FunctionReport>,
    /// Target set `phi < 0`.
    pub target: Option<FunctionReport>,
    /// Guide, if any.
    pub guide: Option<FunctionReport>,
    /// Domain facts `expr >= 0`.
    pub domain: Vec<FunctionReport>,
    /// Errors, in source order (empty when valid).
    pub errors: Vec<ErrorReport>,
    /// The analysis's warnings that point into the source, located like the errors.
    pub located_warnings: Vec<ErrorReport>,
    /// What the CAS found: relative degree, decoupling matrix, warnings.
    #[serde(flatten)]
    pub cas: Option<rasp_cas::CheckSummary>,
}

fn function(model: &Model, f: &rasp_dsl::OutputFn) -> FunctionReport {
    FunctionReport {
        name: f.name.clone(),
        expr: model.display(&f.expr),
    }
}

/// Builds the report of one parsed (or rejected) file.
pub fn build_report(path: &str, source: &str, result: &Result<Model, Diagnostics>) -> CheckReport {
    let stem = std::path::Path::new(path)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .to_string();
    match result {
        Ok(model) => {
            let names = model.names();
            CheckReport {
                path: path.to_string(),
                model: model.name.clone(),
                valid: true,
                states: model.states.iter().map(|s| s.name.clone()).collect(),
                inputs: model.inputs.iter().map(|s| s.name.clone()).collect(),
                outputs: model.outputs.iter().map(|(s, _)| s.name.clone()).collect(),
                output_exprs: model
                    .outputs
                    .iter()
                    .map(|(_, e)| format_expr(e, &names))
                    .collect(),
                params: model
                    .params
                    .iter()
                    .map(|p| ParamReport {
                        name: p.name.clone(),
                        value: format_rational(&p.value),
                    })
                    .collect(),
                lets: model.lets.len(),
                safe: Some(function(model, &model.safe)),
                target: Some(function(model, &model.target)),
                guide: model.guide.as_ref().map(|g| function(model, g)),
                domain: model.domain.iter().map(|d| function(model, d)).collect(),
                errors: Vec::new(),
                located_warnings: Vec::new(),
                cas: None,
            }
        }
        Err(diagnostics) => CheckReport::invalid(path, stem, error_reports(diagnostics, source)),
    }
}

impl CheckReport {
    /// The report of a file that is not a valid model: only its errors.
    pub fn invalid(path: &str, model: String, errors: Vec<ErrorReport>) -> CheckReport {
        CheckReport {
            path: path.to_string(),
            model,
            valid: false,
            states: Vec::new(),
            inputs: Vec::new(),
            outputs: Vec::new(),
            output_exprs: Vec::new(),
            params: Vec::new(),
            lets: 0,
            safe: None,
            target: None,
            guide: None,
            domain: Vec::new(),
            errors,
            located_warnings: Vec::new(),
            cas: None,
        }
    }
}

fn error_reports(diagnostics: &Diagnostics, source: &str) -> Vec<ErrorReport> {
    diagnostics
        .iter()
        .map(|d| {
            let (line, column) = d.line_col(source);
            let (end_line, end_column) = line_col(source, d.span.end);
            ErrorReport {
                line,
                column,
                end_line,
                end_column,
                message: d.message.clone(),
                help: d.help.clone(),
            }
        })
        .collect()
}

/// Runs the CAS on a valid model: adds its summary and located warnings, or
/// its errors (which make the model invalid). Returns what to render: the
/// errors, or the warnings.
pub fn add_analysis(
    report: &mut CheckReport,
    model: &Model,
    source: &str,
) -> Result<Diagnostics, Diagnostics> {
    let mut cas = rasp_cas::Cas::new();
    match rasp_cas::analyse(model, &mut cas) {
        Ok(a) => {
            let ops = rasp_cas::model_operations(&mut cas, model, &a);
            report.cas = Some(rasp_cas::CheckSummary::new(&a, &mut cas).with_conditions(&ops));
            let warnings = rasp_cas::warning_diagnostics(&a.system.warnings);
            report.located_warnings = error_reports(&warnings, source);
            Ok(warnings)
        }
        Err(errors) => {
            let d = rasp_cas::error_diagnostics(&errors);
            report.valid = false;
            report.errors = error_reports(&d, source);
            Err(d)
        }
    }
}

/// The readable summary of a valid model.
pub fn render_summary(report: &CheckReport) -> String {
    let mut out = String::new();
    let none = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let _ = writeln!(out, "{}: model {} is valid", report.path, report.model);
    let _ = writeln!(out, "  states   {}", none(&report.states));
    let _ = writeln!(out, "  inputs   {}", none(&report.inputs));
    for (i, (name, expr)) in report.outputs.iter().zip(&report.output_exprs).enumerate() {
        let head = if i == 0 { "outputs" } else { "" };
        let _ = writeln!(out, "  {head:<8} {name} = {expr}");
    }
    let params: Vec<String> = report
        .params
        .iter()
        .map(|p| format!("{} = {}", p.name, p.value))
        .collect();
    let _ = writeln!(out, "  params   {}", none(&params));
    let _ = writeln!(
        out,
        "  lets     {} scalar slot{}",
        report.lets,
        if report.lets == 1 { "" } else { "s" }
    );
    let set = |f: &Option<FunctionReport>, meaning: &str| match f {
        Some(f) => format!("{} = {}   ({} {meaning})", f.name, f.expr, f.name),
        None => "none".to_string(),
    };
    let _ = writeln!(out, "  safe     {}", set(&report.safe, "> 0"));
    let _ = writeln!(out, "  target   {}", set(&report.target, "< 0"));
    let _ = writeln!(
        out,
        "  guide    {}",
        set(&report.guide, "> 0 inside the safe set")
    );
    if report.domain.is_empty() {
        let _ = writeln!(out, "  domain   none");
    }
    for (i, d) in report.domain.iter().enumerate() {
        let head = if i == 0 { "domain" } else { "" };
        let _ = writeln!(out, "  {head:<8} {} = {} >= 0", d.name, d.expr);
    }
    out
}

/// The JSON `rasp check --json` prints for a file with these errors.
pub fn invalid_json(path: &str, source: &str, diagnostics: &Diagnostics) -> String {
    let report = build_report(path, source, &Err(diagnostics.clone()));
    serde_json::to_string_pretty(&report).unwrap_or_default()
}

/// Parses, validates and analyses `source`: the report, and what to
/// render beside it, the warnings of a valid model or the errors of an
/// invalid one.
pub fn check(path: &str, source: &str) -> (CheckReport, Result<Diagnostics, Diagnostics>) {
    let result = rasp_dsl::parse_model(source, path);
    let mut report = build_report(path, source, &result);
    let rendered = match result {
        Ok(model) => add_analysis(&mut report, &model, source),
        Err(d) => Err(d),
    };
    (report, rendered)
}

/// The readable summary of a valid model with what the CAS found, and
/// its `warnings` rendered against the source.
pub fn render_valid(
    report: &CheckReport,
    warnings: &Diagnostics,
    source: &str,
    color: bool,
) -> String {
    let mut out = render_summary(report);
    if let Some(cas) = &report.cas {
        for line in cas.to_string().lines() {
            let _ = writeln!(out, "  {line}");
        }
        // Warnings without a place in the source stay in the summary.
        for w in &cas.warnings {
            if !report.located_warnings.iter().any(|l| &l.message == w) {
                let _ = writeln!(out, "  warning: {w}");
            }
        }
        out.push_str(&warnings.render(source, &report.path, color));
    }
    out
}

/// The report of a file that is not UTF-8 text: an invalid model, located
/// at the first bad byte, `valid_up_to` bytes in.
pub fn not_utf8(path: &str, bytes: &[u8], valid_up_to: usize) -> CheckReport {
    let prefix = String::from_utf8_lossy(&bytes[..valid_up_to]).into_owned();
    let (line, column) = line_col(&prefix, prefix.len());
    let message = format!("the file is not UTF-8 text (invalid byte at offset {valid_up_to})");
    let stem = std::path::Path::new(path)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .to_string();
    CheckReport::invalid(
        path,
        stem,
        vec![ErrorReport {
            line,
            column,
            end_line: line,
            end_column: column + 1,
            message,
            help: None,
        }],
    )
}
