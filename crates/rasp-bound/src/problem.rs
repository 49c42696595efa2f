//! The control law and its certificate compiled for bounding: one tape over
//! the states, the structure of `Psi` that encloses the level sets, and how
//! each state is confined.

use rasp_backstep::Backstepping;
use rasp_cas::{Cas, Fun, Id, Node, SystemAnalysis};
use rasp_poly::{Poly, Q};

use crate::error::BoundError;
use crate::tape::{Slot, Tape};

/// Largest number of inputs for which the tape solves by Cramer's rule.
const CRAMER_MAX: usize = 3;

/// The determinant of a matrix of at most 3 by 3 tape values, by cofactors.
fn det_tape(t: &mut Tape, m: &[Vec<Slot>]) -> Slot {
    let minor2 = |t: &mut Tape, a: Slot, b: Slot, c: Slot, d: Slot| {
        let (x, y) = (t.mul(a, d), t.mul(b, c));
        t.sub(x, y)
    };
    match m.len() {
        1 => m[0][0],
        2 => minor2(t, m[0][0], m[0][1], m[1][0], m[1][1]),
        _ => {
            let c0 = minor2(t, m[1][1], m[1][2], m[2][1], m[2][2]);
            let c1 = minor2(t, m[1][0], m[1][2], m[2][0], m[2][2]);
            let c2 = minor2(t, m[1][0], m[1][1], m[2][0], m[2][1]);
            let (p0, p1, p2) = (t.mul(m[0][0], c0), t.mul(m[0][1], c1), t.mul(m[0][2], c2));
            let d = t.sub(p0, p1);
            t.add(d, p2)
        }
    }
}

/// How the level set confines a state.
#[derive(Clone, Debug, PartialEq)]
pub enum StateKind {
    /// The state is chain coordinate `eta[j]` itself.
    Chain(usize),
    /// Every expression is `2 pi`-periodic in the state: one period suffices.
    Angle,
    /// The state enters the chain coordinates affinely: it is solved for.
    Solved,
}

/// The state that is chain coordinate `eta[j]`, if one is.
pub(crate) fn chain_state(kinds: &[StateKind], j: usize) -> Option<usize> {
    kinds.iter().position(|k| *k == StateKind::Chain(j))
}

/// What a bound needs to know about a synthesis.
pub struct LawData<'a> {
    /// The expression arena (gains derivatives on the way).
    pub cas: &'a mut Cas,
    /// The analysed system: states, chains, `A(x)`, `alpha(x)`.
    pub system: &'a SystemAnalysis,
    /// The backstepping result: virtual controls, errors, `v`, `Psi`.
    pub backstep: &'a Backstepping,
    /// `mu[i][l-1]`.
    pub mu: &'a [Vec<Q>],
    /// The certificate's rate `lambda`.
    pub lambda: &'a Q,
    /// The guiding function `psi` (or the guide) over the outputs.
    pub psi: &'a Poly,
    /// The target function `phi` over the outputs.
    pub phi: &'a Poly,
    /// The domain facts `d_r(y) >= 0`.
    pub domain: &'a [Poly],
}

/// The compiled problem.
pub struct Problem {
    pub(crate) nx: usize,
    pub(crate) nu: usize,
    /// Number of disturbances.
    pub(crate) nd: usize,
    pub(crate) neta: usize,
    pub(crate) state_names: Vec<String>,
    pub(crate) input_names: Vec<String>,
    pub(crate) kinds: Vec<StateKind>,
    /// The law, the certificate and the sets over the search coordinates.
    pub(crate) tape: Tape,
    /// The same with its polynomials also expanded about the peak of `psi`
    /// (`None` when that is the origin), for levels near the top.
    pub(crate) tape_about: Option<Tape>,
    /// Outputs: for each row of `rows`, `J[row][u]` for the solved states,
    /// then `c[row]`: `eta[row] = J x_solved + c`.
    pub(crate) linear: Tape,
    pub(crate) rows: Vec<usize>,
    pub(crate) solved: Vec<usize>,
    pub(crate) output_vars: Vec<usize>,
    /// `(chain, level, k^i_l, mu^i_l)` in order of increasing level.
    pub(crate) virtuals: Vec<(usize, usize, Poly, Q)>,
    pub(crate) psi: Poly,
    pub(crate) domain: Vec<Poly>,
    pub(crate) lambda: Q,
    /// Whether the search coordinates are the outputs and the errors.
    pub(crate) errors_coords: bool,
    /// Over the outputs and the errors: the search coordinate of each chain
    /// coordinate.
    pub(crate) z_of: Vec<usize>,
    /// The heading and speed searched as a velocity, and the mirror branch.
    pub(crate) polar: Option<crate::polar::Polar>,
    /// Over the outputs: psi, phi, then the domain facts.
    pub(crate) sets: Tape,
}

/// Layout of the main tape's outputs: eta, A row-major, `v - alpha`, Psi,
/// phi, psi(y), domain facts, the states, then (up to three inputs) u and
/// det A.
impl Problem {
    pub(crate) fn a_at(&self) -> usize {
        self.neta
    }
    pub(crate) fn rhs_at(&self) -> usize {
        self.neta + self.nu * self.nu
    }
    pub(crate) fn psi_at(&self) -> usize {
        self.rhs_at() + self.nu
    }
    pub(crate) fn phi_at(&self) -> usize {
        self.psi_at() + 1
    }
    /// `psi(y(x))`, which bounds `Psi` from above.
    pub(crate) fn psi_y_at(&self) -> usize {
        self.phi_at() + 1
    }
    pub(crate) fn domain_at(&self) -> usize {
        self.phi_at() + 2
    }
    /// Where the states start (the search may run over other coordinates).
    pub(crate) fn x_at(&self) -> usize {
        self.domain_at() + self.domain.len()
    }
    /// Where `u` (then `det A`) start, when the tape computes them.
    pub(crate) fn u_at(&self) -> Option<usize> {
        (self.nu <= CRAMER_MAX).then(|| self.x_at() + self.nx)
    }

    /// Where `D Psi - lambda Psi / 2` (then `L_{p_k} Psi` per disturbance)
    /// start, when the model has disturbances.
    pub(crate) fn dist_at(&self) -> usize {
        let solved = if self.nu <= CRAMER_MAX {
            self.nu + 1
        } else {
            0
        };
        self.x_at() + self.nx + solved
    }

    /// The tape the searches of a region evaluate.
    pub(crate) fn tape_for(&self, r: &crate::region::Region) -> &Tape {
        match &self.tape_about {
            Some(t) if r.about => t,
            _ => &self.tape,
        }
    }

    /// The certificate's rate `lambda`.
    pub fn lambda(&self) -> &Q {
        &self.lambda
    }

    /// Number of disturbances.
    pub fn nd(&self) -> usize {
        self.nd
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.nu
    }

    /// How each state is confined.
    pub fn kinds(&self) -> &[StateKind] {
        &self.kinds
    }

    /// Compiles the law of a synthesis; checks that `Psi` has the form the
    /// enclosures rely on, exactly.
    pub fn new(d: LawData<'_>) -> Result<Problem, BoundError> {
        let sys = d.system;
        let b = d.backstep;
        let states = &sys.states;
        let nx = states.len();
        let nu = sys.inputs.len();
        let eta: Vec<Id> = sys.eta.iter().flatten().copied().collect();
        let neta = eta.len();
        let output_vars = b.chains.output_vars();
        let name = |id: Id| d.cas.symbol_name(id).unwrap_or("x").to_string();
        let state_names: Vec<String> = states.iter().map(|&s| name(s)).collect();
        let input_names: Vec<String> = sys.inputs.iter().map(|&s| name(s)).collect();

        // Psi = psi - sum e^2/(2 mu), the form the enclosures use, exactly.
        let to_eta = |p: &Poly| p.remap(neta, &output_vars);
        let psi_eta = to_eta(d.psi);
        let mut psi_check = psi_eta.clone();
        let mut virtuals = Vec::new();
        for (i, errs) in b.errors.iter().enumerate() {
            for (l, e) in errs.iter().enumerate() {
                let mu = d.mu[i][l].clone();
                let half = Q::from_integer(1.into()) / (Q::from_integer(2.into()) * &mu);
                psi_check = &psi_check - &e.pow(2).scale(&half);
                virtuals.push((i, l + 1, b.k[i][l].clone(), mu));
            }
        }
        if psi_check != b.certificate {
            return Err(BoundError::Structure(
                "Psi is not psi minus the weighted squared errors".into(),
            ));
        }
        virtuals.sort_by_key(|v| v.1);

        let kinds = classify(d.cas, sys, &eta)?;
        // A second tape has every polynomial expanded about the peak of psi,
        // for the level sets near the top (tape::Tape::poly_about).
        let centre_y = peak(d.psi, d.domain);
        let mut centre_eta = vec![Q::from_integer(0.into()); neta];
        for (&j, c) in output_vars.iter().zip(&centre_y) {
            centre_eta[j] = c.clone();
        }
        // Where every state is a chain coordinate, the search runs over the
        // outputs and the errors e^i_l instead of the states: the level set
        // is round there, and the map (x = e + k(lower levels)) has a unit
        // triangular Jacobian, so uniform samples stay uniform. So it does
        // where the others are one heading and one speed (crate::polar).
        let all_chains = kinds.iter().all(|k| matches!(k, StateKind::Chain(_)));
        let polar = if all_chains {
            None
        } else {
            crate::polar::detect(d.cas, sys, &eta, &kinds)
        };
        let errors_coords = all_chains || polar.is_some();
        // The search coordinate of each chain coordinate (errors only).
        let z_of: Vec<usize> = (0..neta)
            .map(|j| match &polar {
                Some(p) if j == p.cos_row => p.angle,
                Some(p) if j == p.sin_row => p.speed,
                _ => chain_state(&kinds, j).unwrap_or(j),
            })
            .collect();
        let (psi_p, phi_p, dom_p, lambda_p) = (d.psi, d.phi, d.domain, d.lambda);
        let nd = sys.p.len();
        let build = |cas: &mut Cas, centre_eta: &[Q], centre_y: &[Q]| -> Tape {
            let mut tape = Tape::new(nx);
            // The errors themselves, where they are search coordinates.
            let mut errs: Vec<Option<Slot>> = vec![None; neta];
            let (eta_s, x_s): (Vec<Slot>, Vec<Slot>) = if errors_coords {
                let mut es: Vec<Option<Slot>> = vec![None; neta];
                for &j in &output_vars {
                    es[j] = Some(tape.input(z_of[j]));
                }
                // Levels not built yet; the virtual controls never read them.
                let unknown = tape.entire();
                for (i, l, k, _) in &virtuals {
                    let j = output_vars[*i] + l;
                    let lower: Vec<Slot> = es.iter().map(|e| e.unwrap_or(unknown)).collect();
                    let kv = tape.poly_about(k, &lower, centre_eta);
                    let e = tape.input(z_of[j]);
                    errs[j] = Some(e);
                    es[j] = Some(tape.add(e, kv));
                }
                let es: Vec<Slot> = es
                    .into_iter()
                    .map(|e| e.expect("every level is built"))
                    .collect();
                let mut xs: Vec<Option<Slot>> = kinds
                    .iter()
                    .map(|k| match k {
                        StateKind::Chain(j) => Some(es[*j]),
                        _ => None,
                    })
                    .collect();
                if let Some(p) = &polar {
                    // The branch s >= 0: s = |w|, theta its angle.
                    let (wc, ws) = (es[p.cos_row], es[p.sin_row]);
                    let (c2, s2) = (tape.pow(wc, 2), tape.pow(ws, 2));
                    let r2 = tape.add(c2, s2);
                    xs[p.speed] = Some(tape.sqrt(r2));
                    xs[p.angle] = Some(tape.angle(ws, wc));
                }
                let xs: Vec<Slot> = xs
                    .into_iter()
                    .map(|x| x.expect("every state is built"))
                    .collect();
                tape.set_state_slots(xs.clone());
                (es, xs)
            } else {
                let es = eta.iter().map(|&e| tape.cas(cas, e, states)).collect();
                (es, (0..nx).map(|k| tape.input(k)).collect())
            };
            let a_s: Vec<Slot> = sys
                .a
                .iter()
                .flatten()
                .map(|&e| tape.cas(cas, e, states))
                .collect();
            let alpha_s: Vec<Slot> = sys
                .alpha
                .iter()
                .map(|&e| tape.cas(cas, e, states))
                .collect();
            let rhs: Vec<Slot> =
                b.v.iter()
                    .zip(&alpha_s)
                    .map(|(v, &al)| {
                        let v = tape.poly_about(v, &eta_s, centre_eta);
                        tape.sub(v, al)
                    })
                    .collect();
            let mut cert = tape.poly_about(&psi_eta, &eta_s, centre_eta);
            for &(i, l, _, ref mu) in &virtuals {
                // An error that is a search coordinate is read as it is: from
                // eta it is `(e + k) - k`, whose enclosure over a box does
                // not cancel, and `e^2 / (2 mu)` magnifies that (mixed13's
                // search settles in 10,352 boxes, 0.71 s, against 29,380,
                // 1.24 s; pointmass3's bounds 24.8 / 23.5 / 33.4 against
                // 25.1 / 23.5 / 34.0 in the same 200,000).
                let e = match errs[output_vars[i] + l] {
                    Some(e) => e,
                    None => tape.poly_about(&b.errors[i][l - 1], &eta_s, centre_eta),
                };
                let e2 = tape.pow(e, 2);
                let w = tape.constant(&(Q::from_integer(2.into()) * mu));
                let t = tape.div(e2, w);
                cert = tape.sub(cert, t);
            }
            let y: Vec<Slot> = output_vars.iter().map(|&j| eta_s[j]).collect();
            let phi = tape.poly_about(phi_p, &y, centre_y);
            let psi_y = tape.poly_about(psi_p, &y, centre_y);
            let dom: Vec<Slot> = dom_p
                .iter()
                .map(|p| tape.poly_about(p, &y, centre_y))
                .collect();
            let mut outs = eta_s.clone();
            outs.extend(&a_s);
            outs.extend(&rhs);
            outs.push(cert);
            outs.push(phi);
            outs.push(psi_y);
            outs.extend(&dom);
            outs.extend(&x_s);
            if nu <= CRAMER_MAX {
                // u by Cramer's rule inside the tape, so that the centred form
                // sees u itself rather than A and v - alpha apart.
                let rows: Vec<Vec<Slot>> = (0..nu)
                    .map(|i| a_s[i * nu..(i + 1) * nu].to_vec())
                    .collect();
                let det = det_tape(&mut tape, &rows);
                for i in 0..nu {
                    let mut ri = rows.clone();
                    for (r, row) in ri.iter_mut().enumerate() {
                        row[i] = rhs[r];
                    }
                    let num = det_tape(&mut tape, &ri);
                    outs.push(tape.div(num, det));
                }
                outs.push(det);
            }
            if nd > 0 {
                outs.extend(disturbance_outputs(
                    &mut tape, &mut *cas, sys, b, lambda_p, &eta, &eta_s,
                ));
            }
            tape.set_outputs(&outs);
            tape
        };
        let zero = Q::from_integer(0.into());
        let tape = build(
            d.cas,
            &vec![zero.clone(); neta],
            &vec![zero; centre_y.len()],
        );
        let tape_about = (!centre_y.iter().all(num_traits::Zero::is_zero))
            .then(|| build(d.cas, &centre_eta, &centre_y));

        let solved: Vec<usize> = (0..nx).filter(|&k| kinds[k] == StateKind::Solved).collect();
        let (linear, rows) = linear_part(d.cas, states, &eta, &solved, &state_names)?;
        Ok(Problem {
            nx,
            nu,
            nd,
            neta,
            state_names,
            input_names,
            kinds,
            tape,
            tape_about,
            linear,
            rows,
            solved,
            output_vars,
            virtuals,
            psi: d.psi.clone(),
            domain: d.domain.to_vec(),
            lambda: d.lambda.clone(),
            errors_coords,
            z_of,
            polar,
            sets: sets_tape(d.psi, d.phi, d.domain, b.chains.len()),
        })
    }

    /// Whether the searches run over the outputs and the errors of a
    /// velocity, with a heading and a speed (`crate::polar`).
    pub fn over_velocity(&self) -> bool {
        self.polar.is_some()
    }

    /// Instructions of the law's tape (a measure of the work per box).
    pub fn tape_len(&self) -> usize {
        self.tape.len()
    }

    /// State names.
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// Input names.
    pub fn input_names(&self) -> &[String] {
        &self.input_names
    }
}

/// The tape values the disturbance tolerance needs: the nominal rate's
/// excess `D Psi - lambda Psi / 2` (a polynomial in eta, from the exact
/// identity), then for each disturbance `L_{p_k} Psi = sum_j dPsi/deta_j
/// L_{p_k} eta_j(x)`: along `xdot = f + g u + p w` each chain coordinate
/// moves by `D eta_j + L_p eta_j w`, so `dPsi/dt = D Psi + L_p Psi w`.
fn disturbance_outputs(
    tape: &mut Tape,
    cas: &mut Cas,
    sys: &SystemAnalysis,
    b: &Backstepping,
    lambda: &Q,
    eta: &[Id],
    eta_s: &[Slot],
) -> Vec<Slot> {
    let half = lambda / Q::from_integer(2.into());
    let excess = &b.certificate_rate + &b.certificate.scale(&half);
    let mut outs = vec![tape.poly(&excess, eta_s)];
    let grad: Vec<Poly> = (0..eta.len()).map(|j| b.certificate.deriv(j)).collect();
    let zero = cas.zero();
    for p in &sys.p {
        let mut terms = Vec::new();
        for (j, &e) in eta.iter().enumerate() {
            let lie = cas.lie(e, &sys.states, p);
            if lie == zero || grad[j].is_zero() {
                continue;
            }
            let dj = tape.poly(&grad[j], eta_s);
            let lj = tape.cas(cas, lie, &sys.states);
            terms.push(tape.mul(dj, lj));
        }
        let sum = match terms.split_first() {
            None => tape.constant(&Q::from_integer(0.into())),
            Some((&first, rest)) => rest.iter().fold(first, |acc, &t| tape.add(acc, t)),
        };
        outs.push(sum);
    }
    outs
}

/// Draws of the peak search of [`peak`].
const PEAK_DRAWS: usize = 4096;

/// A point near the largest value of `psi` where the domain facts hold, on a
/// grid of `1/64` so that polynomials expanded about it keep small exact
/// coefficients; the origin when `psi` is not coercive. Seeded draws in the
/// box of [`crate::region::coercive_radius`], then coordinate steps: any
/// point is sound, a good one only tightens the enclosures.
fn peak(psi: &Poly, domain: &[Poly]) -> Vec<Q> {
    use rand::{Rng, SeedableRng};
    let m = psi.nvars();
    let zero = || vec![Q::from_integer(0.into()); m];
    let radius = crate::region::outputs_radius(psi, domain, 0.0).filter(|r| r.is_finite());
    let Some(r) = radius else {
        return zero();
    };
    let f = psi.to_f64_poly();
    let dom: Vec<_> = domain.iter().map(Poly::to_f64_poly).collect();
    let value = |y: &[f64]| {
        if dom.iter().all(|d| d.eval(y) >= 0.0) {
            f.eval(y)
        } else {
            f64::NEG_INFINITY
        }
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let mut best = vec![0.0; m];
    let mut top = value(&best);
    for _ in 0..PEAK_DRAWS {
        let y: Vec<f64> = (0..m).map(|_| rng.gen_range(-r..=r)).collect();
        let v = value(&y);
        if v > top {
            (best, top) = (y, v);
        }
    }
    let mut step = r / 8.0;
    while step > 1.0 / 256.0 {
        let mut moved = false;
        for i in 0..m {
            for s in [step, -step] {
                let mut y = best.clone();
                y[i] += s;
                let v = value(&y);
                if v > top {
                    (best, top, moved) = (y, v, true);
                }
            }
        }
        if !moved {
            step /= 2.0;
        }
    }
    if !top.is_finite() {
        return zero();
    }
    best.iter()
        .map(|y| {
            Q::new(
                num_bigint::BigInt::from((y * 64.0).round() as i64),
                64.into(),
            )
        })
        .collect()
}

/// psi, phi and the domain facts over the outputs.
fn sets_tape(psi: &Poly, phi: &Poly, domain: &[Poly], m: usize) -> Tape {
    let mut t = Tape::new(m);
    let y: Vec<Slot> = (0..m).map(|i| t.input(i)).collect();
    let mut outs = vec![t.poly(psi, &y), t.poly(phi, &y)];
    outs.extend(domain.iter().map(|d| t.poly(d, &y)));
    t.set_outputs(&outs);
    t
}

/// The kind of every state; an error for a state the chain map does not
/// confine.
fn classify(cas: &mut Cas, sys: &SystemAnalysis, eta: &[Id]) -> Result<Vec<StateKind>, BoundError> {
    let mut roots: Vec<Id> = eta.to_vec();
    roots.extend(sys.a.iter().flatten());
    roots.extend(&sys.alpha);
    let mut kinds = Vec::new();
    for &s in &sys.states {
        if let Some(j) = eta.iter().position(|&e| e == s) {
            kinds.push(StateKind::Chain(j));
        } else if cas.reachable(&roots).contains(&s) && periodic(cas, &roots, s) {
            kinds.push(StateKind::Angle);
        } else if eta.iter().any(|&e| cas.depends_on(e, &[s])) {
            kinds.push(StateKind::Solved);
        } else {
            return Err(BoundError::OutsideChains {
                state: cas.symbol_name(s).unwrap_or("?").to_string(),
            });
        }
    }
    Ok(kinds)
}

/// Whether every root reaches `s` only through `sin` or `cos` of an
/// argument that is `k s + (terms free of s)` with an integer `k`.
pub(crate) fn periodic(cas: &Cas, roots: &[Id], s: Id) -> bool {
    let order = cas.reachable(roots);
    let mut bare = std::collections::HashMap::new();
    for &id in &order {
        let b = match cas.node(id) {
            Node::Sym(_) => id == s,
            Node::Func(Fun::Sin | Fun::Cos, a) if wraps(cas, *a, s) => false,
            n => n.children().any(|c| bare[&c]),
        };
        bare.insert(id, b);
    }
    roots.iter().all(|r| !bare[r])
}

fn wraps(cas: &Cas, arg: Id, s: Id) -> bool {
    if arg == s {
        return true;
    }
    match cas.node(arg) {
        Node::Sum { terms, .. } => terms.iter().all(|(c, t)| {
            if *t == s {
                c.is_integer()
            } else {
                !cas.depends_on(*t, &[s])
            }
        }),
        Node::Prod { coeff, factors } => {
            coeff.is_integer() && factors.len() == 1 && factors[0] == (s, 1)
        }
        _ => !cas.depends_on(arg, &[s]),
    }
}

/// `eta[row] = J x_solved + c` for the rows that involve solved states; an
/// error when one enters non-affinely.
fn linear_part(
    cas: &mut Cas,
    states: &[Id],
    eta: &[Id],
    solved: &[usize],
    names: &[String],
) -> Result<(Tape, Vec<usize>), BoundError> {
    let mut tape = Tape::new(states.len());
    let us: Vec<Id> = solved.iter().map(|&k| states[k]).collect();
    let rows: Vec<usize> = (0..eta.len())
        .filter(|&j| us.iter().any(|&u| cas.depends_on(eta[j], &[u])))
        .collect();
    if !solved.is_empty() && rows.len() != solved.len() && solved.len() != 1 {
        return Err(BoundError::NotSolvable {
            states: solved.iter().map(|&k| names[k].clone()).collect(),
            why: format!(
                "they enter {} chain coordinates; rasp solves one state, or as many as the coordinates",
                rows.len()
            ),
        });
    }
    let zero = cas.zero();
    let mut outs = Vec::new();
    let mut consts = Vec::new();
    for &j in &rows {
        for (&u, &k) in us.iter().zip(solved) {
            let jac = cas.deriv(eta[j], u);
            if cas.depends_on(jac, &us) {
                return Err(BoundError::NotSolvable {
                    states: vec![names[k].clone()],
                    why: "it enters the chain coordinates non-affinely".into(),
                });
            }
            outs.push(tape.cas(cas, jac, states));
        }
        let map: Vec<(Id, Id)> = us.iter().map(|&u| (u, zero)).collect();
        let c = cas.subst1(eta[j], &map);
        consts.push(tape.cas(cas, c, states));
    }
    outs.extend(consts);
    tape.set_outputs(&outs);
    Ok((tape, rows))
}
