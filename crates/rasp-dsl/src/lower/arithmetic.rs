//! Arithmetic: sums, products and integer powers with capped exponents.

use super::*;

impl<'s> Lowerer<'s> {
    pub(super) fn sum(&mut self, first: &Ast, rest: &[(bool, Ast)]) -> Option<Value> {
        let head = self.lower(first);
        let tail: Vec<Option<Value>> = rest.iter().map(|(_, a)| self.lower(a)).collect();
        let head = head?;
        let tail: Vec<Value> = tail.into_iter().collect::<Option<_>>()?;
        let all_scalar =
            matches!(head, Value::Scalar(_)) && tail.iter().all(|v| matches!(v, Value::Scalar(_)));
        if all_scalar {
            let mut terms = Vec::with_capacity(tail.len() + 1);
            for (minus, v) in
                std::iter::once((false, head)).chain(rest.iter().map(|(m, _)| *m).zip(tail))
            {
                if let Value::Scalar(s) = v {
                    terms.push((minus, s));
                }
            }
            let span = Span {
                start: first.span.start,
                end: rest.last().map_or(first.span.end, |(_, a)| a.span.end),
            };
            return value::sum(terms)
                .map(Value::Scalar)
                .map_err(|e| self.fold_error(span, e))
                .ok();
        }
        let mut acc = head;
        let mut acc_span = first.span;
        for ((minus, ast), v) in rest.iter().zip(tail) {
            let labels = [(acc_span, acc.shape()), (ast.span, v.shape())];
            let whole = Span {
                start: acc_span.start,
                end: ast.span.end,
            };
            acc = match matrix::add(acc, v, *minus) {
                Ok(v) => v,
                Err(e) => {
                    self.matrix_error(whole, e, &labels);
                    return None;
                }
            };
            acc_span = whole;
        }
        Some(acc)
    }

    pub(super) fn product(&mut self, first: &Ast, rest: &[(MulOp, Ast)]) -> Option<Value> {
        let head = self.lower(first);
        let tail: Vec<Option<Value>> = rest.iter().map(|(_, a)| self.lower(a)).collect();
        let mut acc = head?;
        let tail: Vec<Value> = tail.into_iter().collect::<Option<_>>()?;
        // A long run of scalar products is multiplied as a balanced tree,
        // like long sums, so that its depth stays logarithmic.
        let all_scalar = matches!(acc, Value::Scalar(_))
            && tail.iter().all(|v| matches!(v, Value::Scalar(_)))
            && rest.iter().all(|(op, _)| *op == MulOp::Mul);
        if all_scalar && rest.len() > 16 {
            let mut factors: Vec<Scalar> = std::iter::once(acc)
                .chain(tail)
                .filter_map(|v| match v {
                    Value::Scalar(s) => Some(s),
                    Value::Matrix { .. } => None,
                })
                .collect();
            let span = Span {
                start: first.span.start,
                end: rest.last().map_or(first.span.end, |(_, a)| a.span.end),
            };
            while factors.len() > 1 {
                let mut next = Vec::with_capacity(factors.len().div_ceil(2));
                let mut iter = factors.into_iter();
                while let Some(a) = iter.next() {
                    match iter.next() {
                        Some(b) => match a.mul(b) {
                            Ok(p) => next.push(p),
                            Err(e) => {
                                self.fold_error(span, e);
                                return None;
                            }
                        },
                        None => next.push(a),
                    }
                }
                factors = next;
            }
            return factors.pop().map(Value::Scalar);
        }
        let mut acc_span = first.span;
        for ((op, ast), v) in rest.iter().zip(tail) {
            let labels = [(acc_span, acc.shape()), (ast.span, v.shape())];
            let whole = Span {
                start: acc_span.start,
                end: ast.span.end,
            };
            // Labels name helper slots; only matrix operands need them, and
            // computing them for every factor of a long product is quadratic.
            let needs_labels =
                matches!(acc, Value::Matrix { .. }) || matches!(v, Value::Matrix { .. });
            let (left, right) = if needs_labels {
                (self.label(acc_span), self.label(ast.span))
            } else {
                (String::new(), String::new())
            };
            let result = match op {
                MulOp::Mul => matrix::mul(acc, v, &mut self.slots, (&left, &right), whole),
                MulOp::Div => matrix::div(acc, v, &mut self.slots, &right, ast.span),
            };
            acc = match result {
                Ok(v) => v,
                Err(e) => {
                    let at = if *op == MulOp::Div { ast.span } else { whole };
                    self.matrix_error(at, e, &labels);
                    return None;
                }
            };
            acc_span = whole;
        }
        Some(acc)
    }

    /// An integer constant for an exponent or an index.
    pub(super) fn integer(&mut self, ast: &Ast, what: &str) -> Option<BigRational> {
        let saved = self.slots.enabled;
        let q = self.constant(ast, what);
        self.slots.enabled = saved;
        let q = q?;
        if !q.is_integer() {
            let mut d = Diagnostic::new(
                ast.span,
                format!(
                    "{what} must be an integer, not {}",
                    number::format_rational(&q)
                ),
            )
            .with_primary("not an integer");
            if what == "an exponent" && q == BigRational::new(1.into(), 2.into()) {
                d = d.with_help("write `sqrt(x)` for a square root");
            }
            self.error(d);
            return None;
        }
        Some(q)
    }

    pub(super) fn capped_power(&mut self, q: &BigRational, span: Span) -> Option<i64> {
        match number::to_integer(q) {
            Some(n) if n.abs() <= MAX_POWER => Some(n),
            _ => {
                self.error(
                    Diagnostic::new(
                        span,
                        format!(
                            "exponent {} is too large (at most {MAX_POWER} in absolute value)",
                            short_number(q)
                        ),
                    )
                    .with_primary("too large"),
                );
                None
            }
        }
    }

    pub(super) fn power(
        &mut self,
        base: &Ast,
        exponents: &[Exponent],
        span: Span,
    ) -> Option<Value> {
        let base_value = self.lower(base);
        // Right-associative: fold the exponents from the right, all constants.
        let mut exponent: Option<(BigRational, Span)> = None;
        let mut failed = false;
        // The first failure ends the chain: later exponents would only
        // repeat it (a chain may be very long).
        for e in exponents.iter().rev() {
            if failed {
                break;
            }
            let Some(mut q) = self.integer(&e.value, "an exponent") else {
                failed = true;
                continue;
            };
            let mut qspan = e.value.span;
            if let Some((upper, uspan)) = exponent.take() {
                let Some(n) = self.capped_power(&upper, uspan) else {
                    failed = true;
                    continue;
                };
                qspan = Span {
                    start: qspan.start,
                    end: uspan.end,
                };
                match number::pow(&q, n) {
                    Ok(v) => q = v,
                    Err(err) => {
                        self.fold_error(qspan, err.into());
                        failed = true;
                        continue;
                    }
                }
            }
            if e.negated {
                q = -q;
            }
            exponent = Some((q, qspan));
        }
        let base_value = base_value?;
        if failed {
            return None;
        }
        let (q, qspan) = exponent?;
        let n = self.capped_power(&q, qspan)?;
        match base_value {
            Value::Scalar(s) => s
                .pow(n, span)
                .map(Value::Scalar)
                .map_err(|e| self.fold_error(span, e))
                .ok(),
            other => {
                self.error(
                    Diagnostic::new(
                        base.span,
                        format!("powers apply to scalars, not to {}", other.shape()),
                    )
                    .with_primary(other.shape())
                    .with_help("write matrix products out, as in `A*A`"),
                );
                None
            }
        }
    }
}
