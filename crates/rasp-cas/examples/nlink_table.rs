//! Prints a markdown table of the n-link arm analysis (time, DAG size of
//! A(x) and the size it would have as a tree), the table recorded in
//! CHANGELOG.md.

use std::time::Instant;

use rasp_cas::nlink::{LinkParams, nlink_arm};
use rasp_cas::{Cas, analyse_system};

fn main() {
    let max: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    println!(
        "| n | states | relative degree | time (s) | DAG nodes of A | tree nodes of A | arena nodes |"
    );
    println!("|---|---|---|---|---|---|---|");
    for n in 2..=max {
        let start = Instant::now();
        let mut cas = Cas::new();
        let sys = match nlink_arm(&mut cas, n, &LinkParams::default()) {
            Ok(s) => s,
            Err(e) => {
                println!("| {n} | error: {e} |");
                continue;
            }
        };
        let built = start.elapsed().as_secs_f64();
        match analyse_system(&mut cas, &sys) {
            Ok(a) => {
                let secs = start.elapsed().as_secs_f64();
                let entries: Vec<_> = a.a.iter().flatten().copied().collect();
                let gamma: Vec<String> = a.gamma.iter().map(|g| g.to_string()).collect();
                println!(
                    "| {n} | {} | {{{}}} | {secs:.2} (model {built:.2}) | {} | {} | {} |",
                    2 * n,
                    gamma.join(","),
                    cas.dag_size(&entries),
                    cas.tree_size(&entries),
                    cas.len()
                );
            }
            Err(e) => println!("| {n} | error: {e:?} |"),
        }
    }
}
