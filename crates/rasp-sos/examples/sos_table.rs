//! Prints the benchmark table (markdown) of random dense lower-bound problems.
//!
//! `cargo run --release -p rasp-sos --example sos_table [max_vars_at_degree_6]`

#[path = "../benches/problems.rs"]
mod problems;

fn ms(d: std::time::Duration) -> String {
    format!("{:.1}", d.as_secs_f64() * 1e3)
}

fn main() {
    let max_deg6_vars: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    println!(
        "| vars | deg | basis | build ms | kernel set-up ms | kernel solve ms (it) | image set-up ms | image solve ms (it) | bound | margin solve ms | certify ms | certified |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (nvars, degree) in problems::cases(max_deg6_vars) {
        let r = problems::measure(nvars, degree, 7 + nvars as u64);
        let (ks, kv, ki, _) = r.forms[0];
        let (is, iv, ii, bound) = r.forms[1];
        println!(
            "| {} | {} | {} | {} | {} | {} ({ki}) | {} | {} ({ii}) | {bound:.6} | {} | {} | {} |",
            r.nvars,
            r.degree,
            r.basis,
            ms(r.build),
            ms(ks),
            ms(kv),
            ms(is),
            ms(iv),
            ms(r.margin_solve),
            ms(r.certify),
            r.certified
        );
    }
}
