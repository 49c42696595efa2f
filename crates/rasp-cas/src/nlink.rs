//! The n-link planar arm, built in the CAS from its Lagrangian: the
//! benchmark system for DAG growth.

use rasp_poly::Q;

use crate::analysis::ControlSystem;
use crate::cas::Cas;
use crate::error::CasError;
use crate::node::Id;

/// Exact physical parameters of every link (uniform rods).
#[derive(Clone, Debug)]
pub struct LinkParams {
    /// Mass.
    pub mass: Q,
    /// Length.
    pub length: Q,
    /// Distance of the centre of mass from the joint.
    pub com: Q,
    /// Moment of inertia about the centre of mass.
    pub inertia: Q,
}

impl Default for LinkParams {
    fn default() -> Self {
        let q = |n: i64, d: i64| Q::new(n.into(), d.into());
        LinkParams {
            mass: q(1, 1),
            length: q(1, 1),
            com: q(1, 2),
            inertia: q(1, 12),
        }
    }
}

/// States `q1..qn, dq1..dqn`, inputs `tau1..taun`, dynamics
/// `M(q) qdd + C(q, qd) qd + G(q) = tau` (Lagrangian derivatives on the DAG,
/// `qdd` by Gaussian elimination on DAG nodes), outputs: end-effector x, y,
/// then its orientation, then the joint angles `q4..qn`.
pub fn nlink_arm(cas: &mut Cas, n: usize, link: &LinkParams) -> Result<ControlSystem, CasError> {
    let q: Vec<Id> = (1..=n).map(|i| cas.symbol(&format!("q{i}"))).collect();
    let dq: Vec<Id> = (1..=n).map(|i| cas.symbol(&format!("dq{i}"))).collect();
    let tau: Vec<Id> = (1..=n).map(|i| cas.symbol(&format!("tau{i}"))).collect();
    let gravity = Q::new(981.into(), 100.into());
    // Absolute angles theta_i = q1 + ... + qi.
    let mut theta = Vec::with_capacity(n);
    for i in 0..n {
        let t = cas.sum(&q[..=i]);
        theta.push(t);
    }
    let cos: Vec<Id> = theta.iter().map(|&t| cas.cos(t)).collect();
    let sin: Vec<Id> = theta.iter().map(|&t| cas.sin(t)).collect();
    // Centres of mass.
    let mut px = Vec::with_capacity(n);
    let mut py = Vec::with_capacity(n);
    for i in 0..n {
        let mut xs: Vec<(Q, Id)> = (0..i).map(|k| (link.length.clone(), cos[k])).collect();
        let mut ys: Vec<(Q, Id)> = (0..i).map(|k| (link.length.clone(), sin[k])).collect();
        xs.push((link.com.clone(), cos[i]));
        ys.push((link.com.clone(), sin[i]));
        px.push(cas.linear(Q::from_integer(0.into()), xs));
        py.push(cas.linear(Q::from_integer(0.into()), ys));
    }
    let jx: Vec<Vec<Id>> = px.iter().map(|&p| cas.gradient(p, &q)).collect();
    let jy: Vec<Vec<Id>> = py.iter().map(|&p| cas.gradient(p, &q)).collect();
    // Mass matrix.
    let mut mass = vec![vec![cas.zero(); n]; n];
    for j in 0..n {
        for k in j..n {
            let mut terms = Vec::new();
            for i in 0..n {
                let a = cas.mul(jx[i][j], jx[i][k]);
                let b = cas.mul(jy[i][j], jy[i][k]);
                terms.push((link.mass.clone(), a));
                terms.push((link.mass.clone(), b));
            }
            let rot = Q::from_integer(((n - k) as i64).into()) * &link.inertia;
            let e = cas.linear(rot, terms);
            mass[j][k] = e;
            mass[k][j] = e;
        }
    }
    // Coriolis and centrifugal terms c_j = sum_kl (dM_jk/dq_l - dM_kl/dq_j / 2) dq_k dq_l.
    let half = Q::new(1.into(), 2.into());
    let mut rhs = Vec::with_capacity(n);
    let potential = {
        let terms: Vec<(Q, Id)> = py.iter().map(|&p| (&link.mass * &gravity, p)).collect();
        cas.linear(Q::from_integer(0.into()), terms)
    };
    for j in 0..n {
        let mut terms = Vec::new();
        for k in 0..n {
            for l in 0..n {
                let a = cas.deriv(mass[j][k], q[l]);
                let b = cas.deriv(mass[k][l], q[j]);
                let hb = cas.scale(&half, b);
                let coef = cas.sub(a, hb);
                let v = cas.product(&[coef, dq[k], dq[l]]);
                terms.push(v);
            }
        }
        let c = cas.sum(&terms);
        let g = cas.deriv(potential, q[j]);
        let cg = cas.add(c, g);
        rhs.push(cas.sub(tau[j], cg));
    }
    let qdd = cas.solve(&mass, &rhs)?;
    let mut xdot = dq.clone();
    xdot.extend(qdd);
    let ex: Vec<(Q, Id)> = cos.iter().map(|&c| (link.length.clone(), c)).collect();
    let ey: Vec<(Q, Id)> = sin.iter().map(|&s| (link.length.clone(), s)).collect();
    let mut h = vec![
        cas.linear(Q::from_integer(0.into()), ex),
        cas.linear(Q::from_integer(0.into()), ey),
    ];
    let mut names = vec!["x".to_string(), "y".to_string()];
    if n >= 3 {
        h.push(theta[n - 1]);
        names.push("phi".into());
    }
    for (i, &qi) in q.iter().enumerate().skip(3) {
        h.push(qi);
        names.push(format!("q{}", i + 1));
    }
    h.truncate(n);
    names.truncate(n);
    let mut states = q;
    states.extend(dq);
    Ok(ControlSystem {
        xdot_spans: vec![None; states.len()],
        output_spans: vec![None; h.len()],
        states,
        inputs: tau,
        disturbances: Vec::new(),
        xdot,
        output_names: names,
        h,
    })
}
