//! Statements that declare things: parameters, lets, equations, outputs, sets and domain facts.

use super::*;
use num_traits::Zero;

impl<'s> Lowerer<'s> {
    /// Declares an input and checks its limits: constants with `lo < hi`.
    pub(super) fn input(&mut self, item: &InputItem) {
        let limits = item.limits.as_ref().and_then(|(lo, hi, span)| {
            let what = format!("a limit of `{}`", item.name.text);
            let lo_value = self.constant(lo, &what);
            let hi_value = self.constant(hi, &what);
            let (lo_value, hi_value) = (lo_value?, hi_value?);
            if lo_value >= hi_value {
                self.error(
                    Diagnostic::new(
                        *span,
                        format!(
                            "empty limits for `{}`: the lower limit {} is not below the upper limit {}",
                            item.name.text,
                            short_number(&lo_value),
                            short_number(&hi_value)
                        ),
                    )
                    .with_primary("empty")
                    .with_help("write `input u in [lo, hi]` with lo < hi"),
                );
                return None;
            }
            Some((lo_value, hi_value))
        });
        let index = self.inputs.len();
        if self.declare(&item.name, Entity::Input(index)) {
            self.inputs.push(symbol(&item.name));
            self.input_limits.push(limits);
        }
    }

    /// Declares a disturbance and checks its bound: a constant box
    /// `[-D, D]` with `D > 0`, the form the tolerance is certified for.
    pub(super) fn disturbance(&mut self, item: &InputItem) {
        let bound = item.limits.as_ref().and_then(|(lo, hi, span)| {
            let what = format!("a bound of `{}`", item.name.text);
            let lo_value = self.constant(lo, &what);
            let hi_value = self.constant(hi, &what);
            let (lo_value, hi_value) = (lo_value?, hi_value?);
            if hi_value <= BigRational::zero() || lo_value != -hi_value.clone() {
                self.error(
                    Diagnostic::new(
                        *span,
                        format!(
                            "the bounds of `{}` are [{}, {}]: rasp certifies symmetric boxes [-D, D] with D > 0",
                            item.name.text,
                            short_number(&lo_value),
                            short_number(&hi_value)
                        ),
                    )
                    .with_primary("not of the form [-D, D]")
                    .with_help(format!(
                        "write `disturbance {} in [-D, D]`; an offset belongs in the dynamics",
                        item.name.text
                    )),
                );
                return None;
            }
            Some(hi_value)
        });
        let index = self.disturbances.len();
        if self.declare(&item.name, Entity::Disturbance(index)) {
            self.disturbances.push(symbol(&item.name));
            self.disturbance_bounds.push(bound);
        }
    }

    pub(super) fn param(&mut self, b: &Binding) {
        let Some(value) = self.constant(&b.value, &format!("the parameter `{}`", b.name.text))
        else {
            self.declare(&b.name, Entity::Failed);
            return;
        };
        let index = self.params.len();
        if self.declare(&b.name, Entity::Param(index)) {
            self.params.push(Param {
                name: b.name.text.clone(),
                value,
                span: b.name.span,
            });
        }
    }

    pub(super) fn let_binding(&mut self, b: &Binding) {
        match self.let_value(b) {
            Some(value) => self.declare(&b.name, Entity::Let(Rc::new(value))),
            None => self.declare(&b.name, Entity::Failed),
        };
    }

    pub(super) fn let_value(&mut self, b: &Binding) -> Option<Value> {
        self.slots.enabled = true;
        let value = self.lower(&b.value)?;
        let mixed = value.scalars().into_iter().find_map(|s| {
            let other = s.info.state.as_ref().or(s.info.input.as_ref())?;
            Some((s.info.output.clone()?, other.clone()))
        });
        if let Some((output, other)) = mixed {
            self.error(
                Diagnostic::new(
                    b.value.span,
                    format!(
                        "`{}` mixes outputs and states: it uses {} and {}",
                        b.name.text,
                        output.describe(),
                        other.describe()
                    ),
                )
                .with_label(output.span, "output used here")
                .with_label(other.span, "state or input used here")
                .with_help(
                    "a let is either a function of the states (and inputs) or of the outputs",
                ),
            );
            return None;
        }
        let name = &b.name.text;
        let value = match value {
            Value::Scalar(s) => Value::Scalar(self.slot_entry(s, name.clone(), b.span)),
            Value::Matrix {
                rows,
                cols,
                entries,
            } => Value::Matrix {
                rows,
                cols,
                entries: entries
                    .into_iter()
                    .enumerate()
                    .map(|(k, s)| {
                        let entry = matrix::entry_name(name, rows, cols, k / cols, k % cols);
                        self.slot_entry(s, entry, b.span)
                    })
                    .collect(),
            },
        };
        Some(value)
    }

    /// Stores one scalar of a let in a slot unless it is a leaf or a
    /// function of the outputs (which is inlined where it is used).
    pub(super) fn slot_entry(&mut self, s: Scalar, name: String, span: Span) -> Scalar {
        if s.is_atom() || s.info.output.is_some() {
            s
        } else {
            self.slots.push(s, name, span)
        }
    }

    pub(super) fn resolve_state(&mut self, name: &Name) -> Option<usize> {
        match self.scope.get(&name.text) {
            Some((Entity::State(i), _)) => Some(*i),
            Some((entity, decl)) => {
                let (kind, decl) = (entity.kind(), *decl);
                self.error(
                    Diagnostic::new(
                        name.span,
                        format!("der() of `{}`, which is {kind}, not a state", name.text),
                    )
                    .with_primary("not a state")
                    .with_label(decl, "declared here")
                    .with_help("only states have equations `der(x) = ...`"),
                );
                None
            }
            None => {
                let d = Diagnostic::new(name.span, format!("unknown state `{}`", name.text))
                    .with_primary("not declared");
                let d = self.unknown_help(d, &name.text);
                self.error(d);
                None
            }
        }
    }

    /// The states of a let that is a vector of states, as names at `name`'s span.
    pub(super) fn state_vector(&self, name: &Name) -> Option<Vec<Name>> {
        let Some((Entity::Let(value), _)) = self.scope.get(&name.text) else {
            return None;
        };
        let Value::Matrix {
            rows,
            cols,
            entries,
        } = value.as_ref()
        else {
            return None;
        };
        if *rows != 1 && *cols != 1 {
            return None;
        }
        entries
            .iter()
            .map(|s| match s.expr {
                Expr::State(i) => Some(Name {
                    text: self.states[i].name.clone(),
                    span: name.span,
                }),
                _ => None,
            })
            .collect()
    }

    pub(super) fn der(&mut self, target: &DerTarget, rhs: &Ast, span: Span) {
        // `der(q) = qd` where `let q = [q1, q2]` names a vector of states.
        if let DerTarget::One(name) = target
            && let Some(names) = self.state_vector(name)
        {
            return self.der(&DerTarget::Many(names, name.span), rhs, span);
        }
        let targets: Vec<(Option<usize>, Span)> = match target {
            DerTarget::One(name) => vec![(self.resolve_state(name), name.span)],
            DerTarget::Many(names, _) => names
                .iter()
                .map(|n| (self.resolve_state(n), n.span))
                .collect(),
        };
        for (index, _) in &targets {
            if let Some(i) = index {
                self.der_written[*i] = true;
            }
        }
        self.slots.enabled = true;
        let Some(value) = self.lower(rhs) else {
            return;
        };
        let scalars: Vec<Scalar> = match (target, value) {
            (DerTarget::One(_), Value::Scalar(s)) => vec![s],
            (
                DerTarget::Many(names, _),
                Value::Matrix {
                    rows,
                    cols,
                    entries,
                },
            ) if (cols == 1 && rows == names.len()) || (rows == 1 && cols == names.len()) => {
                entries
            }
            (target, value) => {
                let wanted = match target {
                    DerTarget::One(_) => "a scalar".to_string(),
                    DerTarget::Many(names, _) => format!("a {}x1 vector", names.len()),
                };
                let target_span = match target {
                    DerTarget::One(n) => n.span,
                    DerTarget::Many(_, s) => *s,
                };
                self.error(
                    Diagnostic::new(
                        rhs.span,
                        format!(
                            "dimension mismatch: the left side needs {wanted}, the right side is {}",
                            value.shape()
                        ),
                    )
                    .with_primary(value.shape())
                    .with_label(target_span, format!("needs {wanted}")),
                );
                return;
            }
        };
        for ((index, target_span), s) in targets.into_iter().zip(scalars) {
            let Some(index) = index else { continue };
            let state = self.states[index].name.clone();
            if !self.check(&s, Context::Dynamics, &format!("der({state})")) {
                continue;
            }
            if let Some((first, _, _)) = &self.ders[index] {
                let first = *first;
                self.error(
                    Diagnostic::new(
                        target_span,
                        format!("`{state}` has more than one equation der({state}) = ..."),
                    )
                    .with_primary("second equation")
                    .with_label(first, "first equation here"),
                );
                continue;
            }
            self.ders[index] = Some((span, rhs.span, s.expr));
        }
    }

    /// An output is declared even when its expression is wrong, so that its
    /// uses and the output count do not produce follow-up errors.
    pub(super) fn output(&mut self, b: &Binding) {
        let expr = self.output_expr(b);
        let index = self.outputs.len();
        if self.declare(&b.name, Entity::Output(index)) {
            let expr = expr.unwrap_or_else(|| Expr::Const(BigRational::from_integer(0.into())));
            self.outputs.push((symbol(&b.name), expr));
            self.output_spans.push(b.value.span);
        }
    }

    pub(super) fn output_expr(&mut self, b: &Binding) -> Option<Expr> {
        self.slots.enabled = true;
        let value = self.lower(&b.value)?;
        let Value::Scalar(s) = value else {
            self.error(
                Diagnostic::new(
                    b.value.span,
                    format!("an output must be a scalar, found {}", value.shape()),
                )
                .with_primary(value.shape())
                .with_help("declare one output per component, as in `output y1 = ..., y2 = ...`"),
            );
            return None;
        };
        let subject = format!("the output `{}`", b.name.text);
        self.check(&s, Context::OutputDef, &subject)
            .then_some(s.expr)
    }

    /// Lowers a function of the outputs: scalar, polynomial, no states.
    pub fn output_function(&mut self, ast: &Ast, subject: &str) -> Option<Scalar> {
        self.slots.enabled = false;
        let value = self.lower(ast)?;
        let Value::Scalar(s) = value else {
            self.error(Diagnostic::new(
                ast.span,
                format!("{subject} must be a scalar, found {}", value.shape()),
            ));
            return None;
        };
        self.check(&s, Context::OutputFn, subject).then_some(s)
    }

    pub(super) fn set(&mut self, kind: SetKind, b: &Binding) {
        let (slot, word) = match kind {
            SetKind::Safe => (0, "safe set"),
            SetKind::Target => (1, "target set"),
            SetKind::Guide => (2, "guide"),
        };
        self.set_written[slot] = true;
        let subject = format!("the {word} `{}`", b.name.text);
        let Some(s) = self.output_function(&b.value, &subject) else {
            return;
        };
        if let Some(first) = &self.sets[slot] {
            let first = first.span;
            self.error(
                Diagnostic::new(b.name.span, format!("a second {word}"))
                    .with_label(first, "the first one is here")
                    .with_help(format!("a model has one {word}")),
            );
            return;
        }
        if !self.function_name(&b.name) {
            return;
        }
        self.sets[slot] = Some(OutputFn {
            name: b.name.text.clone(),
            expr: s.expr,
            span: b.name.span,
        });
    }

    /// Names of sets and domain facts must differ from each other.
    pub(super) fn function_name(&mut self, name: &Name) -> bool {
        if let Some(first) = self.fn_names.get(&name.text) {
            let first = *first;
            self.error(
                Diagnostic::new(name.span, format!("the name `{}` is used twice", name.text))
                    .with_label(first, "first used here"),
            );
            return false;
        }
        self.fn_names.insert(name.text.clone(), name.span);
        true
    }

    pub(super) fn domain(
        &mut self,
        name: &Name,
        lhs: &Ast,
        cmp: Comparison,
        rhs: &Ast,
        span: Span,
    ) {
        let subject = format!("the domain fact `{}`", name.text);
        let l = self.output_function(lhs, &subject);
        let r = self.output_function(rhs, &subject);
        let (Some(l), Some(r)) = (l, r) else { return };
        let difference = match cmp {
            Comparison::AtLeast => l.sub(r),
            Comparison::AtMost => r.sub(l),
        };
        let s = match difference {
            Ok(s) => s,
            Err(e) => {
                self.error(Diagnostic::new(span, e.to_string()));
                return;
            }
        };
        if !self.function_name(name) {
            return;
        }
        self.domain.push(OutputFn {
            name: name.text.clone(),
            expr: s.expr,
            span: name.span,
        });
    }
}
