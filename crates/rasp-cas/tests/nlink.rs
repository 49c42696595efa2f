//! The n-link arm from its Lagrangian: relative degree and DAG sharing.

use rasp_cas::nlink::{LinkParams, nlink_arm};
use rasp_cas::{Cas, analyse_system};

fn check(n: usize) {
    let mut cas = Cas::new();
    let sys = nlink_arm(&mut cas, n, &LinkParams::default()).expect("arm builds");
    let a = analyse_system(&mut cas, &sys).expect("arm analyses");
    assert_eq!(a.gamma, vec![2; n]);
    assert_eq!(a.internal_dynamics_dim, 0);
    let entries: Vec<_> = a.a.iter().flatten().copied().collect();
    assert!((cas.dag_size(&entries) as u64) < cas.tree_size(&entries));
    // The mass matrix is the gradient of the kinetic energy: M qdd + ... = tau,
    // so d qdd / d tau is M^-1 and A = J M^-1; the arm is singular when stretched.
    assert!(!a.warnings.is_empty());
}

#[test]
fn two_and_three_links() {
    check(2);
    check(3);
}
