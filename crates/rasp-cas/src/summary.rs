//! The part of `rasp check` the CAS contributes: a serialisable summary and
//! its human rendering.

use std::fmt;

use serde::Serialize;

use crate::analysis::Analysis;
use crate::cas::Cas;

/// What `rasp check --json` reports from the CAS.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckSummary {
    /// Vector relative degree, output order.
    pub relative_degree: Vec<u32>,
    /// `det A(x)`, simplified, in the language syntax.
    pub decoupling_det: String,
    /// `A(x)`, entries in the language syntax.
    pub decoupling_matrix: Vec<Vec<String>>,
    /// Where `A(x)` is singular (`... = 0`), when it is somewhere.
    pub singular_set: Option<String>,
    /// How `det A(x) != 0` everywhere was proven, when it was.
    pub nonsingular: Option<String>,
    /// `n - sum gamma`.
    pub internal_dynamics_dim: usize,
    /// Warnings as sentences.
    pub warnings: Vec<String>,
    /// Output names, for the human rendering (the model's own list is in the report).
    #[serde(skip)]
    pub outputs: Vec<String>,
    /// DAG nodes of `A(x)` (all entries, shared).
    pub decoupling_dag_nodes: usize,
    /// The conditions under which the model's `sqrt`, `log` and divisions
    /// are defined, each with the exact proof that it holds at every state
    /// when there is one (the others must hold on the certified set).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub defined_where: Vec<DefinedWhere>,
}

/// One condition of a partial operation, as `rasp check` lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DefinedWhere {
    /// `sqrt in der(h1)`.
    pub operation: String,
    /// `2*g*h1 >= 0`.
    pub condition: String,
    /// How it holds at every state, when proven.
    pub everywhere: Option<String>,
}

impl CheckSummary {
    /// Builds the summary (printing needs the arena).
    pub fn new(analysis: &Analysis, cas: &mut Cas) -> CheckSummary {
        let analysis = &analysis.system;
        let decoupling_matrix = analysis
            .a
            .iter()
            .map(|row| row.iter().map(|&e| cas.display(e).text).collect())
            .collect();
        let singular_set = analysis.warnings.iter().find_map(|w| match w {
            crate::analysis::CasWarning::Singular { equation, .. } => Some(equation.clone()),
            _ => None,
        });
        let all: Vec<_> = analysis.a.iter().flatten().copied().collect();
        CheckSummary {
            relative_degree: analysis.gamma.clone(),
            decoupling_det: analysis.det_a_text.clone(),
            decoupling_matrix,
            singular_set,
            nonsingular: analysis.nonsingular.clone(),
            internal_dynamics_dim: analysis.internal_dynamics_dim,
            warnings: analysis.warnings.iter().map(|w| w.to_string()).collect(),
            outputs: analysis.output_names.clone(),
            decoupling_dag_nodes: cas.dag_size(&all),
            defined_where: Vec::new(),
        }
    }

    /// Adds the conditions of the model's partial operations.
    pub fn with_conditions(mut self, ops: &[crate::partial::PartialOp]) -> CheckSummary {
        self.defined_where = ops
            .iter()
            .map(|p| DefinedWhere {
                operation: format!("{} in {}", p.operation, p.site),
                condition: format!("{} {}", p.text, p.requirement.relation()),
                everywhere: p.everywhere.clone(),
            })
            .collect();
        self
    }
}

impl fmt::Display for CheckSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let degrees: Vec<String> = self
            .outputs
            .iter()
            .zip(&self.relative_degree)
            .map(|(o, g)| format!("{o}: {g}"))
            .collect();
        writeln!(
            f,
            "relative degree: {{{}}} ({})",
            self.relative_degree
                .iter()
                .map(|g| g.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            degrees.join(", ")
        )?;
        writeln!(f, "decoupling matrix A(x):")?;
        for row in &self.decoupling_matrix {
            writeln!(f, "  [{}]", row.join(", "))?;
        }
        writeln!(f, "det A(x) = {}", self.decoupling_det)?;
        if let Some(s) = &self.singular_set {
            writeln!(f, "A(x) is singular where {s}")?;
        }
        if let Some(proof) = &self.nonsingular {
            writeln!(
                f,
                "A(x) is nonsingular everywhere: det A(x) never vanishes ({proof})"
            )?;
        }
        writeln!(
            f,
            "internal dynamics: dimension {}",
            self.internal_dynamics_dim
        )?;
        for d in &self.defined_where {
            match &d.everywhere {
                Some(how) => writeln!(
                    f,
                    "defined where {} ({}): holds at every state ({how})",
                    d.condition, d.operation
                )?,
                None => writeln!(
                    f,
                    "defined where {} ({}): synthesis must prove it on the certified set",
                    d.condition, d.operation
                )?,
            }
        }
        Ok(())
    }
}
