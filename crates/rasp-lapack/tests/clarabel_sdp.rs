//! End to end: Clarabel solves SDPs whose PSD blocks (size >= 4) go through
//! this crate's routines, which is also what proves they link.
//!
//! The problem is: minimise trace(C X) subject to trace(X) = 1, X PSD, whose
//! optimum is the least eigenvalue of C.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::*};
use rasp_lapack as _;

/// Builds and solves the problem for the symmetric `c` (row-major, n x n);
/// returns the status and optimal value.
fn solve_min_eig(c: &[Vec<f64>]) -> (SolverStatus, f64) {
    let n = c.len();
    let nvec = n * (n + 1) / 2;
    let sqrt2 = 2f64.sqrt();
    // x holds X's upper triangle by columns, the packing order of
    // PSDTriangleConeT; the cone slack is that triangle with off-diagonals
    // scaled by sqrt 2, so s = -A x needs -sqrt 2 there.
    let (mut rows, mut cols, mut vals) = (vec![], vec![], vec![]);
    let mut q = vec![0.0; nvec];
    let mut k = 0;
    for j in 0..n {
        for (i, row) in c.iter().enumerate().take(j + 1) {
            let diag = i == j;
            rows.push(k);
            cols.push(k);
            vals.push(if diag { -1.0 } else { -sqrt2 });
            q[k] = if diag { row[j] } else { 2.0 * row[j] };
            if diag {
                rows.push(nvec);
                cols.push(k);
                vals.push(1.0);
            }
            k += 1;
        }
    }
    let a = CscMatrix::new_from_triplets(nvec + 1, nvec, rows, cols, vals);
    let p = CscMatrix::<f64>::zeros((nvec, nvec));
    let mut b = vec![0.0; nvec];
    b.push(1.0);
    let cones = [PSDTriangleConeT(n), ZeroConeT(1)];
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = match DefaultSolver::new(&p, &q, &a, &b, &cones, settings) {
        Ok(s) => s,
        Err(e) => panic!("problem rejected: {e:?}"),
    };
    solver.solve();
    (solver.solution.status, solver.solution.obj_val)
}

fn check(c: Vec<Vec<f64>>, least_eigenvalue: f64) {
    let (status, obj) = solve_min_eig(&c);
    assert_eq!(status, SolverStatus::Solved, "n = {}", c.len());
    assert!(
        (obj - least_eigenvalue).abs() < 1e-7,
        "n = {}: optimum {obj}, expected {least_eigenvalue}",
        c.len()
    );
}

/// Q diag(d) Q^T with the Householder reflection Q = I - 2 v v^T / v^T v,
/// v = (1, ..., 1): eigenvalues d, eigenvectors far from the axes.
fn householder_similar(d: &[f64]) -> Vec<Vec<f64>> {
    let n = d.len();
    let q = |i: usize, j: usize| f64::from(u8::from(i == j)) - 2.0 / n as f64;
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| (0..n).map(|k| q(i, k) * d[k] * q(j, k)).sum())
                .collect()
        })
        .collect()
}

/// The second-difference matrix tridiag(-1, 2, -1), eigenvalues
/// 2 - 2 cos(k pi / (n + 1)).
fn second_difference(n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| match i.abs_diff(j) {
                    0 => 2.0,
                    1 => -1.0,
                    _ => 0.0,
                })
                .collect()
        })
        .collect()
}

#[test]
fn least_eigenvalue_through_householder_matrices() {
    check(householder_similar(&[3.0, -2.0, 1.0, 4.0]), -2.0);
    check(householder_similar(&[7.0, 1.0, -2.5, 4.0, 3.0]), -2.5);
    check(
        householder_similar(&[0.5, 0.25, 2.0, 1.0, 9.0, 0.75, 3.0]),
        0.25,
    );
}

#[test]
fn least_eigenvalue_of_second_difference_matrices() {
    for n in [4, 6, 10, 16] {
        let expected = 2.0 - 2.0 * (std::f64::consts::PI / (n as f64 + 1.0)).cos();
        check(second_difference(n), expected);
    }
}
