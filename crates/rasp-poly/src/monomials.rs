//! Monomial orders and enumeration.

use std::cmp::Ordering;

/// Graded lexicographic comparison: total degree first, then lexicographic.
pub fn graded_cmp(a: &[u32], b: &[u32]) -> Ordering {
    let da: u64 = a.iter().map(|&k| k as u64).sum();
    let db: u64 = b.iter().map(|&k| k as u64).sum();
    da.cmp(&db).then_with(|| a.cmp(b))
}

/// All monomials in `nvars` variables with total degree in `lo..=hi`, in graded order.
pub fn monomials(nvars: usize, lo: u32, hi: u32) -> Vec<Vec<u32>> {
    let mut out = Vec::new();
    for d in lo..=hi {
        let mut cur = vec![0u32; nvars];
        of_degree(nvars, d, 0, &mut cur, &mut out);
    }
    out.sort_by(|a, b| graded_cmp(a, b));
    out
}

fn of_degree(nvars: usize, left: u32, i: usize, cur: &mut Vec<u32>, out: &mut Vec<Vec<u32>>) {
    if nvars == 0 {
        if left == 0 {
            out.push(Vec::new());
        }
        return;
    }
    if i == nvars - 1 {
        cur[i] = left;
        out.push(cur.clone());
        cur[i] = 0;
        return;
    }
    for k in 0..=left {
        cur[i] = k;
        of_degree(nvars, left - k, i + 1, cur, out);
    }
    cur[i] = 0;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_match_binomials() {
        // C(n + d, d) monomials of degree <= d in n variables.
        assert_eq!(monomials(2, 0, 2).len(), 6);
        assert_eq!(monomials(3, 0, 3).len(), 20);
        assert_eq!(monomials(3, 2, 2).len(), 6);
        assert_eq!(monomials(0, 0, 3), vec![Vec::<u32>::new()]);
        let m = monomials(2, 0, 2);
        assert_eq!(m[0], vec![0, 0]);
        assert!(
            m.windows(2)
                .all(|w| graded_cmp(&w[0], &w[1]) == Ordering::Less)
        );
    }
}
