//! Clarabel's packing of a symmetric matrix for `PSDTriangleConeT`: the upper
//! triangle by columns, off-diagonal entries scaled by sqrt(2) so that the
//! packed inner product equals the trace inner product.
//!
//! Every other module goes through these functions; nothing else knows the
//! order or the scaling.

/// Length of the packed vector of an `n` by `n` matrix.
pub fn packed_len(n: usize) -> usize {
    n * (n + 1) / 2
}

/// Position of entry `(i, j)` (either order) in the packed vector.
pub fn packed_index(i: usize, j: usize) -> usize {
    let (r, c) = if i <= j { (i, j) } else { (j, i) };
    c * (c + 1) / 2 + r
}

/// Factor between a matrix entry and its packed value (1 or sqrt 2).
pub fn packed_scale(i: usize, j: usize) -> f64 {
    if i == j {
        1.0
    } else {
        std::f64::consts::SQRT_2
    }
}

/// The `(row, column)` of every packed position, in packed order.
pub fn packed_entries(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n).flat_map(|c| (0..=c).map(move |r| (r, c)))
}

/// Packs the upper triangle of a square matrix given by rows.
pub fn pack(m: &[Vec<f64>]) -> Vec<f64> {
    packed_entries(m.len())
        .map(|(r, c)| m[r][c] * packed_scale(r, c))
        .collect()
}

/// Unpacks into a full symmetric matrix; `None` if the length is not triangular.
pub fn unpack(v: &[f64]) -> Option<Vec<Vec<f64>>> {
    let n = side_of(v.len())?;
    let mut m = vec![vec![0.0; n]; n];
    for (k, (r, c)) in packed_entries(n).enumerate() {
        let x = v[k] / packed_scale(r, c);
        m[r][c] = x;
        m[c][r] = x;
    }
    Some(m)
}

/// The side `n` with `packed_len(n) == len`, if there is one.
pub fn side_of(len: usize) -> Option<usize> {
    let mut n = ((2.0 * len as f64).sqrt()) as usize;
    while packed_len(n) > len {
        n -= 1;
    }
    while packed_len(n) < len {
        n += 1;
    }
    (packed_len(n) == len).then_some(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_matches_entry_order() {
        for n in 0..7 {
            for (k, (r, c)) in packed_entries(n).enumerate() {
                assert_eq!(packed_index(r, c), k);
                assert_eq!(packed_index(c, r), k);
            }
            assert_eq!(packed_entries(n).count(), packed_len(n));
            assert_eq!(side_of(packed_len(n)), Some(n));
        }
        assert_eq!(side_of(4), None);
    }

    #[test]
    fn known_packing_of_3x3() {
        let m = vec![
            vec![1.0, 2.0, 4.0],
            vec![2.0, 3.0, 5.0],
            vec![4.0, 5.0, 6.0],
        ];
        let s = std::f64::consts::SQRT_2;
        assert_eq!(pack(&m), vec![1.0, 2.0 * s, 3.0, 4.0 * s, 5.0 * s, 6.0]);
    }

    #[test]
    fn round_trip_and_inner_product() {
        let a = vec![
            vec![2.0, -1.0, 0.5, 3.0],
            vec![-1.0, 4.0, 1.5, 0.0],
            vec![0.5, 1.5, 1.0, -2.0],
            vec![3.0, 0.0, -2.0, 5.0],
        ];
        let b: Vec<Vec<f64>> = (0..4)
            .map(|i| {
                (0..4)
                    .map(|j| (i + j) as f64 - 0.25 * (i * j) as f64)
                    .collect()
            })
            .collect();
        let back = unpack(&pack(&a)).unwrap();
        for i in 0..4 {
            for j in 0..4 {
                assert!((back[i][j] - a[i][j]).abs() < 1e-14);
            }
        }
        let trace: f64 = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * b[i][j])
            .sum();
        let packed: f64 = pack(&a).iter().zip(pack(&b)).map(|(x, y)| x * y).sum();
        assert!((trace - packed).abs() < 1e-12);
    }
}
