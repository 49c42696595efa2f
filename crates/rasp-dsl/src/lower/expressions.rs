//! Expressions: names and calls, and how lowering errors are reported.

use super::*;

impl<'s> Lowerer<'s> {
    // ------------------------------------------------------------ expressions

    pub(super) fn fold_error(&mut self, span: Span, e: FoldError) {
        let d = Diagnostic::new(span, e.to_string());
        let d = match e {
            FoldError::Number(number::NumberError::DivisionByZero) => {
                d.with_primary("divides by zero")
            }
            FoldError::Number(_) => d.with_primary("too large"),
            FoldError::TooLarge => d.with_help("name shared parts with `let` in the states"),
        };
        self.error(d);
    }

    pub(super) fn matrix_error(&mut self, span: Span, e: MatrixError, labels: &[(Span, String)]) {
        self.matrix_error_at(span, e, labels, "");
    }

    pub(super) fn matrix_error_at(
        &mut self,
        span: Span,
        e: MatrixError,
        labels: &[(Span, String)],
        primary: &str,
    ) {
        match e {
            MatrixError::Fold(f) => self.fold_error(span, f),
            other => {
                let mut d = Diagnostic::new(span, other.to_string()).with_primary(primary);
                for (s, text) in labels {
                    d = d.with_label(*s, text.clone());
                }
                self.error(d);
            }
        }
    }

    /// Lowers an expression, reporting errors; `None` once anything failed.
    pub fn lower(&mut self, ast: &Ast) -> Option<Value> {
        let span = ast.span;
        match &ast.kind {
            AstKind::Number(text) => match number::parse_decimal(text) {
                Ok(q) => Some(Value::Scalar(Scalar::constant(q))),
                Err(e) => {
                    self.error(Diagnostic::new(span, e.to_string()).with_primary("this number"));
                    None
                }
            },
            AstKind::Name(name) => self.name(name, span),
            AstKind::Call(name, args) => self.call(name, args, span),
            AstKind::List(items) => self.list(items, span),
            AstKind::Sum(first, rest) => self.sum(first, rest),
            AstKind::Product(first, rest) => self.product(first, rest),
            AstKind::Neg(inner) => {
                let v = self.lower(inner)?;
                matrix::neg(v)
                    .map_err(|e| self.matrix_error(span, e, &[]))
                    .ok()
            }
            AstKind::Power(base, exponents) => self.power(base, exponents, span),
            AstKind::Postfix(base, ops) => self.postfix(base, ops),
        }
    }

    pub(super) fn name(&mut self, name: &str, span: Span) -> Option<Value> {
        if name == "pi" {
            let info = Info {
                nonpoly: Some(Origin::new(span, "`pi`, which is not rational")),
                ..Info::default()
            };
            return Some(Value::Scalar(Scalar::leaf(Expr::Pi, info)));
        }
        let leaf = |expr: Expr, field: fn(&mut Info) -> &mut Option<Origin>, what: String| {
            let mut info = Info::default();
            *field(&mut info) = Some(Origin::new(span, what));
            Some(Value::Scalar(Scalar::leaf(expr, info)))
        };
        match self.scope.get(name) {
            Some((Entity::State(i), _)) => leaf(
                Expr::State(*i),
                |i| &mut i.state,
                format!("the state `{name}`"),
            ),
            Some((Entity::Input(i), _)) => leaf(
                Expr::Input(*i),
                |i| &mut i.input,
                format!("the input `{name}`"),
            ),
            // Checked like an input: never in outputs, sets or constants.
            Some((Entity::Disturbance(i), _)) => leaf(
                Expr::Disturbance(*i),
                |i| &mut i.input,
                format!("the disturbance `{name}`"),
            ),
            Some((Entity::Output(i), _)) => leaf(
                Expr::Output(*i),
                |i| &mut i.output,
                format!("the output `{name}`"),
            ),
            Some((Entity::Param(i), _)) => Some(Value::Scalar(Scalar::constant(
                self.params[*i].value.clone(),
            ))),
            Some((Entity::Failed, _)) => None,
            Some((Entity::Let(value), _)) => {
                let through = |s: &Scalar| Scalar::leaf(s.expr.clone(), s.info.through(name, span));
                Some(match value.as_ref() {
                    Value::Scalar(s) => Value::Scalar(through(s)),
                    Value::Matrix {
                        rows,
                        cols,
                        entries,
                    } => Value::Matrix {
                        rows: *rows,
                        cols: *cols,
                        entries: entries.iter().map(through).collect(),
                    },
                })
            }
            None => {
                let d = if SCALAR_FUNCTIONS.iter().any(|(f, _)| *f == name)
                    || MATRIX_FUNCTIONS.contains(&name)
                {
                    Diagnostic::new(span, format!("`{name}` is a function"))
                        .with_primary("used without arguments")
                        .with_help(format!("call it, as in `{name}(x)`"))
                } else {
                    let d = Diagnostic::new(span, format!("unknown name `{name}`"))
                        .with_primary("not declared");
                    self.unknown_help(d, name)
                };
                self.error(d);
                None
            }
        }
    }

    /// Help for an unknown name: declared later, or a near miss.
    pub(super) fn unknown_help(&self, d: Diagnostic, name: &str) -> Diagnostic {
        // Past the errors that will be shown, suggestions are wasted work.
        if self.diags.len() > crate::diagnostic::MAX_DIAGNOSTICS {
            return d;
        }
        if let Some(later) = self.declared_anywhere.get(name) {
            let (line, _) = crate::diagnostic::line_col(self.source, later.start);
            return d
                .with_label(*later, "declared here, later")
                .with_help(format!("`{name}` is declared on line {line}; names must be declared before they are used"));
        }
        let mut candidates: Vec<&str> = self.scope.keys().map(String::as_str).collect();
        candidates.extend(SCALAR_FUNCTIONS.iter().map(|(f, _)| *f));
        candidates.extend(MATRIX_FUNCTIONS);
        candidates.push("pi");
        match did_you_mean(name, &candidates) {
            Some(best) => d.with_help(format!("did you mean `{best}`?")),
            None => d,
        }
    }

    pub(super) fn call(&mut self, name: &Name, args: &[Ast], span: Span) -> Option<Value> {
        let f = name.text.as_str();
        let scalar_fn = SCALAR_FUNCTIONS
            .iter()
            .find(|(n, _)| *n == f)
            .map(|(_, f)| *f);
        if scalar_fn.is_none() && !MATRIX_FUNCTIONS.contains(&f) {
            let d = match self.scope.get(f) {
                Some((entity, _)) => Diagnostic::new(
                    name.span,
                    format!("`{f}` is {}, not a function", entity.kind()),
                )
                .with_primary("called here")
                .with_help(format!(
                    "multiplication is written explicitly, as in `{f}*(...)`"
                )),
                None => {
                    let d = Diagnostic::new(name.span, format!("unknown function `{f}`"))
                        .with_primary("not a function");
                    let mut all: Vec<&str> = SCALAR_FUNCTIONS.iter().map(|(f, _)| *f).collect();
                    all.extend(MATRIX_FUNCTIONS);
                    match did_you_mean(f, &all) {
                        Some(best) => d.with_help(format!("did you mean `{best}`?")),
                        None => d.with_help(format!("the functions are {}", all.join(", "))),
                    }
                }
            };
            // Lower the arguments anyway so their errors are reported too.
            for a in args {
                self.lower(a);
            }
            self.error(d);
            return None;
        }
        let values: Vec<Option<Value>> = args.iter().map(|a| self.lower(a)).collect();
        if args.len() != 1 {
            self.error(
                Diagnostic::new(
                    span,
                    format!("`{f}` takes one argument, {} given", args.len()),
                )
                .with_primary("wrong number of arguments"),
            );
            return None;
        }
        let arg = values.into_iter().next()??;
        let arg_span = args[0].span;
        if let Some(func) = scalar_fn {
            let Value::Scalar(s) = arg else {
                self.error(
                    Diagnostic::new(
                        arg_span,
                        format!("`{f}` applies to a scalar, not to {}", arg.shape()),
                    )
                    .with_primary(arg.shape()),
                );
                return None;
            };
            return s
                .func(func, f, name.span)
                .map(Value::Scalar)
                .map_err(|e| self.fold_error(span, e))
                .ok();
        }
        let label = self.label(arg_span);
        let shape = arg.shape();
        let result = match f {
            "transpose" => Ok(matrix::transpose(arg)),
            "det" => matrix::det(arg, &mut self.slots, &label, span).map(Value::Scalar),
            _ => matrix::inv(arg, &mut self.slots, &label, span),
        };
        result
            .map_err(|e| self.matrix_error(span, e, &[(arg_span, shape)]))
            .ok()
    }
}
