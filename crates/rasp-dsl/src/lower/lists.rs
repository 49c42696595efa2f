//! Vectors and matrices: bracket lists, indexing and transposes.

use super::*;

impl<'s> Lowerer<'s> {
    pub(super) fn list(&mut self, items: &[Ast], span: Span) -> Option<Value> {
        if items.is_empty() {
            self.error(Diagnostic::new(span, "empty list").with_primary("nothing inside"));
            return None;
        }
        if items.len() > MAX_SIDE {
            self.error(Diagnostic::new(
                span,
                format!(
                    "list too long ({} entries; at most {MAX_SIDE})",
                    items.len()
                ),
            ));
            return None;
        }
        let values: Vec<Option<Value>> = items.iter().map(|a| self.lower(a)).collect();
        let values: Vec<Value> = values.into_iter().collect::<Option<_>>()?;
        let rows_literal = items.iter().all(|a| matches!(a.kind, AstKind::List(_)));
        if !rows_literal {
            let mut entries = Vec::with_capacity(values.len());
            let mut ok = true;
            for (v, a) in values.into_iter().zip(items) {
                match v {
                    Value::Scalar(s) => entries.push(s),
                    other => {
                        ok = false;
                        self.error(
                            Diagnostic::new(
                                a.span,
                                format!(
                                    "a list entry must be a scalar (or every entry a row `[...]`), found {}",
                                    other.shape()
                                ),
                            )
                            .with_primary(other.shape()),
                        );
                    }
                }
            }
            let rows = entries.len();
            return ok.then_some(Value::Matrix {
                rows,
                cols: 1,
                entries,
            });
        }
        // A list of literal lists: each inner list is one row.
        let mut width = None;
        let mut entries = Vec::new();
        let mut ok = true;
        for (v, a) in values.into_iter().zip(items) {
            let Value::Matrix {
                rows: n,
                cols: 1,
                entries: row,
            } = v
            else {
                ok = false;
                self.error(Diagnostic::new(
                    a.span,
                    format!("a matrix row must hold scalars, found {}", v.shape()),
                ));
                continue;
            };
            match width {
                None => width = Some((n, a.span)),
                Some((w, first)) if w != n => {
                    ok = false;
                    self.error(
                        Diagnostic::new(
                            a.span,
                            format!(
                                "matrix rows differ in length: this row has {}, the first has {}",
                                entries_text(n),
                                entries_text(w)
                            ),
                        )
                        .with_primary(entries_text(n))
                        .with_label(first, entries_text(w)),
                    );
                    continue;
                }
                Some(_) => {}
            }
            entries.extend(row);
        }
        let (cols, _) = width?;
        ok.then_some(Value::Matrix {
            rows: items.len(),
            cols,
            entries,
        })
    }

    pub(super) fn postfix(&mut self, base: &Ast, ops: &[Postfix]) -> Option<Value> {
        let mut value = self.lower(base);
        let mut value_span = base.span;
        for op in ops {
            match op {
                Postfix::Transpose(s) => {
                    value = value.map(matrix::transpose);
                    value_span.end = s.end;
                }
                Postfix::Index(indices, s) => {
                    let ints: Vec<Option<BigRational>> = indices
                        .iter()
                        .map(|a| self.integer(a, "an index"))
                        .collect();
                    let v = value.take()?;
                    let ints: Vec<BigRational> = ints.into_iter().collect::<Option<_>>()?;
                    let ints: Vec<i64> = ints
                        .iter()
                        .map(|q| number::to_integer(q).unwrap_or(i64::MAX))
                        .collect();
                    let shape = v.shape();
                    match matrix::index(v, &ints) {
                        Ok(v) => value = Some(v),
                        Err(e) => {
                            self.matrix_error_at(*s, e, &[(value_span, shape)], "this index");
                            return None;
                        }
                    }
                    value_span.end = s.end;
                }
            }
        }
        value
    }
}
