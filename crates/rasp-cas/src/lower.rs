//! Lowering `rasp_dsl::Model` expressions into the DAG.

use rasp_dsl::{Expr, Func, Model};

use crate::cas::{Cas, UndefinedReason};
use crate::node::Id;

/// The model's symbols and expressions as DAG ids.
#[derive(Clone, Debug)]
pub struct Lowered {
    /// State symbols, declaration order.
    pub states: Vec<Id>,
    /// Input symbols.
    pub inputs: Vec<Id>,
    /// Disturbance symbols.
    pub disturbances: Vec<Id>,
    /// Output symbols (the variables of `psi`, `phi`, guides and domain facts).
    pub outputs: Vec<Id>,
    /// One id per scalar let-slot (a slot used twice is one shared node).
    pub slots: Vec<Id>,
    /// `xdot[i]`, the right-hand side of `der(states[i])`.
    pub xdot: Vec<Id>,
    /// Output maps `h_i(x)`.
    pub h: Vec<Id>,
    /// Expressions that came out undefined by their own fault (not through
    /// a slot they use), with why, in lowering order.
    pub undefined: Vec<(Site, UndefinedReason)>,
}

/// Which expression of the model a lowered id stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Site {
    /// Scalar let-slot number `i`.
    Let(usize),
    /// The right-hand side of `der(states[i])`.
    Dynamics(usize),
    /// Output number `i`.
    Output(usize),
}

/// Symbols and slots an expression may refer to.
struct Scope<'a> {
    states: &'a [Id],
    inputs: &'a [Id],
    disturbances: &'a [Id],
    outputs: &'a [Id],
    slots: &'a [Id],
}

impl Cas {
    /// Lowers every expression of a model (slots first, in order).
    pub fn lower_model(&mut self, model: &Model) -> Lowered {
        let states: Vec<Id> = model.states.iter().map(|s| self.symbol(&s.name)).collect();
        let inputs: Vec<Id> = model.inputs.iter().map(|s| self.symbol(&s.name)).collect();
        let disturbances: Vec<Id> = model
            .disturbances
            .iter()
            .map(|s| self.symbol(&s.name))
            .collect();
        let outputs: Vec<Id> = model
            .outputs
            .iter()
            .map(|(s, _)| self.symbol(&s.name))
            .collect();
        let mut slots = Vec::with_capacity(model.lets.len());
        let mut undefined = Vec::new();
        self.take_undefined_reason();
        for (i, l) in model.lets.iter().enumerate() {
            let scope = Scope {
                states: &states,
                inputs: &inputs,
                disturbances: &disturbances,
                outputs: &outputs,
                slots: &slots,
            };
            let id = self.lower_expr(&l.expr, &scope);
            if let Some(reason) = self.take_undefined_reason() {
                undefined.push((Site::Let(i), reason));
            }
            slots.push(id);
        }
        let scope = Scope {
            states: &states,
            inputs: &inputs,
            disturbances: &disturbances,
            outputs: &outputs,
            slots: &slots,
        };
        let mut lower_all =
            |cas: &mut Cas, exprs: &mut dyn Iterator<Item = &Expr>, site: fn(usize) -> Site| {
                let mut ids = Vec::new();
                for (i, e) in exprs.enumerate() {
                    ids.push(cas.lower_expr(e, &scope));
                    if let Some(reason) = cas.take_undefined_reason() {
                        undefined.push((site(i), reason));
                    }
                }
                ids
            };
        let xdot = lower_all(self, &mut model.dynamics.iter(), Site::Dynamics);
        let h = lower_all(
            self,
            &mut model.outputs.iter().map(|(_, e)| e),
            Site::Output,
        );
        Lowered {
            states,
            inputs,
            disturbances,
            outputs,
            slots,
            xdot,
            h,
            undefined,
        }
    }

    /// Lowers an expression over the model's outputs only (set functions).
    pub fn lower_output_expr(&mut self, e: &Expr, outputs: &[Id]) -> Id {
        let scope = Scope {
            states: &[],
            inputs: &[],
            disturbances: &[],
            outputs,
            slots: &[],
        };
        self.lower_expr(e, &scope)
    }

    /// Post-order lowering with an explicit stack, so deeply nested input
    /// cannot overflow the call stack.
    fn lower_expr(&mut self, e: &Expr, scope: &Scope) -> Id {
        enum Step<'e> {
            Visit(&'e Expr),
            Build(&'e Expr),
        }
        let mut todo = vec![Step::Visit(e)];
        let mut vals: Vec<Id> = Vec::new();
        while let Some(step) = todo.pop() {
            match step {
                Step::Visit(e) => match e {
                    Expr::Const(q) => vals.push(self.constant(q.clone())),
                    Expr::Pi => vals.push(self.pi()),
                    Expr::State(i) => vals.push(self.pick(scope.states, *i)),
                    Expr::Input(i) => vals.push(self.pick(scope.inputs, *i)),
                    Expr::Disturbance(i) => vals.push(self.pick(scope.disturbances, *i)),
                    Expr::Output(i) => vals.push(self.pick(scope.outputs, *i)),
                    Expr::Let(i) => vals.push(self.pick(scope.slots, *i)),
                    Expr::Neg(a) | Expr::Pow(a, _) | Expr::Func(_, a) => {
                        todo.push(Step::Build(e));
                        todo.push(Step::Visit(a));
                    }
                    Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                        todo.push(Step::Build(e));
                        todo.push(Step::Visit(b));
                        todo.push(Step::Visit(a));
                    }
                },
                Step::Build(e) => {
                    let mut pop = || vals.pop().unwrap_or(Id(0));
                    let v = match e {
                        Expr::Neg(_) => {
                            let a = pop();
                            self.neg(a)
                        }
                        Expr::Pow(_, k) => {
                            let a = pop();
                            self.pow(a, *k)
                        }
                        Expr::Func(f, _) => {
                            let a = pop();
                            match f {
                                Func::Sin => self.sin(a),
                                Func::Cos => self.cos(a),
                                Func::Tan => self.tan(a),
                                Func::Exp => self.exp(a),
                                Func::Log => self.log(a),
                                Func::Sqrt => self.sqrt(a),
                            }
                        }
                        _ => {
                            let b = pop();
                            let a = pop();
                            match e {
                                Expr::Add(..) => self.add(a, b),
                                Expr::Sub(..) => self.sub(a, b),
                                Expr::Mul(..) => self.mul(a, b),
                                _ => self.div(a, b),
                            }
                        }
                    };
                    vals.push(v);
                }
            }
        }
        vals.pop().unwrap_or(Id(0))
    }

    /// `ids[i]`, or `Undefined` for an index the model should never contain.
    fn pick(&mut self, ids: &[Id], i: usize) -> Id {
        match ids.get(i) {
            Some(&id) => id,
            None => self.undefined(),
        }
    }
}
