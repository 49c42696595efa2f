//! Marching squares on a sampled grid: the zero level set as polylines, and
//! the positive region as polygons for filling.

use std::collections::HashMap;

use rayon::prelude::*;

/// A scalar function sampled on a regular grid over a rectangle.
#[derive(Clone, Debug)]
pub(crate) struct Grid {
    x: (f64, f64),
    y: (f64, f64),
    nx: usize,
    ny: usize,
    v: Vec<f64>,
}

// Edge of the grid: (i, j, 0) runs from node (i, j) to (i+1, j), (i, j, 1)
// from (i, j) to (i, j+1). Keys are exact, so chaining needs no float matching.
type EdgeKey = (usize, usize, u8);

impl Grid {
    /// Samples `f` at `n` by `n` nodes (at least 2) spanning the window.
    pub(crate) fn sample<F>(window: [(f64, f64); 2], n: usize, f: F) -> Grid
    where
        F: Fn(f64, f64) -> f64 + Sync,
    {
        let n = n.max(2);
        let mut g = Grid {
            x: window[0],
            y: window[1],
            nx: n,
            ny: n,
            v: Vec::new(),
        };
        let g_ref = &g;
        let v: Vec<f64> = (0..n * n)
            .into_par_iter()
            .map(|k| f(g_ref.xi(k % n), g_ref.yj(k / n)))
            .collect();
        g.v = v;
        g
    }

    /// The same grid with every value negated (exact in floating point), so
    /// that the outside of a set is filled without sampling it again.
    pub(crate) fn negated(&self) -> Grid {
        Grid {
            v: self.v.iter().map(|v| -v).collect(),
            ..*self
        }
    }

    fn xi(&self, i: usize) -> f64 {
        self.x.0 + (self.x.1 - self.x.0) * i as f64 / (self.nx - 1) as f64
    }

    fn yj(&self, j: usize) -> f64 {
        self.y.0 + (self.y.1 - self.y.0) * j as f64 / (self.ny - 1) as f64
    }

    fn at(&self, i: usize, j: usize) -> f64 {
        self.v[j * self.nx + i]
    }

    /// Width and height of one cell.
    pub(crate) fn cell(&self) -> (f64, f64) {
        (
            (self.x.1 - self.x.0) / (self.nx - 1) as f64,
            (self.y.1 - self.y.0) / (self.ny - 1) as f64,
        )
    }

    fn node(&self, i: usize, j: usize) -> (f64, f64) {
        (self.xi(i), self.yj(j))
    }

    fn crossing(&self, key: EdgeKey) -> (f64, f64) {
        let (i, j, dir) = key;
        let (i1, j1) = if dir == 0 { (i + 1, j) } else { (i, j + 1) };
        let (a, b) = (self.at(i, j), self.at(i1, j1));
        let s = (a / (a - b)).clamp(0.0, 1.0);
        let (p, q) = (self.node(i, j), self.node(i1, j1));
        (p.0 + s * (q.0 - p.0), p.1 + s * (q.1 - p.1))
    }

    // Corners counter-clockwise from the lower left, each followed by the edge
    // to the next corner.
    fn cell_layout(i: usize, j: usize) -> ([(usize, usize); 4], [EdgeKey; 4]) {
        (
            [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)],
            [(i, j, 0), (i + 1, j, 1), (i, j + 1, 0), (i, j, 1)],
        )
    }

    fn cell_values(&self, i: usize, j: usize) -> Option<[f64; 4]> {
        let (corners, _) = Self::cell_layout(i, j);
        let v = corners.map(|(a, b)| self.at(a, b));
        v.iter().all(|x| x.is_finite()).then_some(v)
    }

    // Corners cut off on their own by the level set: in a saddle cell the
    // ones whose sign differs from the cell centre, else none.
    fn isolated(v: &[f64; 4]) -> Option<[bool; 4]> {
        let pos = v.map(|x| x > 0.0);
        let saddle = pos[0] == pos[2] && pos[1] == pos[3] && pos[0] != pos[1];
        saddle.then(|| {
            let centre = (v.iter().sum::<f64>() / 4.0) > 0.0;
            pos.map(|p| p != centre)
        })
    }

    /// The zero level set as polylines (closed ones repeat their first point).
    pub(crate) fn zero_level(&self) -> Vec<Vec<(f64, f64)>> {
        let mut segments: Vec<[EdgeKey; 2]> = Vec::new();
        for j in 0..self.ny - 1 {
            for i in 0..self.nx - 1 {
                let Some(v) = self.cell_values(i, j) else {
                    continue;
                };
                let (_, edges) = Self::cell_layout(i, j);
                let pos = v.map(|x| x > 0.0);
                if let Some(iso) = Self::isolated(&v) {
                    // Corner k touches edge k-1 (before it) and edge k (after it).
                    for k in 0..4 {
                        if iso[k] {
                            segments.push([edges[(k + 3) % 4], edges[k]]);
                        }
                    }
                    continue;
                }
                let crossed: Vec<EdgeKey> = (0..4)
                    .filter(|&k| pos[k] != pos[(k + 1) % 4])
                    .map(|k| edges[k])
                    .collect();
                if let [a, b] = crossed[..] {
                    segments.push([a, b]);
                }
            }
        }
        self.chain(&segments)
    }

    fn chain(&self, segments: &[[EdgeKey; 2]]) -> Vec<Vec<(f64, f64)>> {
        let mut at_edge: HashMap<EdgeKey, Vec<usize>> = HashMap::new();
        for (s, seg) in segments.iter().enumerate() {
            for e in seg {
                at_edge.entry(*e).or_default().push(s);
            }
        }
        let mut used = vec![false; segments.len()];
        let mut lines = Vec::new();
        for start in 0..segments.len() {
            if used[start] {
                continue;
            }
            used[start] = true;
            let mut keys = vec![segments[start][0], segments[start][1]];
            // Grow forwards from the last key, then backwards from the first.
            for direction in 0..2 {
                loop {
                    let end = *keys.last().unwrap_or(&segments[start][1]);
                    let next = at_edge
                        .get(&end)
                        .and_then(|list| list.iter().copied().find(|&s| !used[s]));
                    let Some(s) = next else { break };
                    used[s] = true;
                    let other = if segments[s][0] == end {
                        segments[s][1]
                    } else {
                        segments[s][0]
                    };
                    keys.push(other);
                }
                if direction == 0 {
                    keys.reverse();
                }
            }
            lines.push(keys.into_iter().map(|k| self.crossing(k)).collect());
        }
        lines
    }

    /// Polygons covering `{v > 0}`, each grown by `pad` (data units per axis)
    /// so that neighbours overlap and no hairline seams show when filled.
    pub(crate) fn positive_region(&self, pad: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
        let mut polys = Vec::new();
        for j in 0..self.ny - 1 {
            let mut run: Option<usize> = None;
            for i in 0..self.nx - 1 {
                let v = self.cell_values(i, j);
                let full = v.is_some_and(|v| v.iter().all(|&x| x > 0.0));
                if full {
                    run.get_or_insert(i);
                    continue;
                }
                if let Some(i0) = run.take() {
                    polys.push(self.rect(i0, i, j, pad));
                }
                if let Some(v) = v {
                    self.partial_cell(i, j, &v, pad, &mut polys);
                }
            }
            if let Some(i0) = run {
                polys.push(self.rect(i0, self.nx - 1, j, pad));
            }
        }
        polys
    }

    fn rect(&self, i0: usize, i1: usize, j: usize, pad: (f64, f64)) -> Vec<(f64, f64)> {
        let (x0, x1) = (self.xi(i0) - pad.0, self.xi(i1) + pad.0);
        let (y0, y1) = (self.yj(j) - pad.1, self.yj(j + 1) + pad.1);
        vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    }

    fn partial_cell(
        &self,
        i: usize,
        j: usize,
        v: &[f64; 4],
        pad: (f64, f64),
        out: &mut Vec<Vec<(f64, f64)>>,
    ) {
        let (corners, edges) = Self::cell_layout(i, j);
        let pos = v.map(|x| x > 0.0);
        if !pos.iter().any(|&p| p) {
            return;
        }
        let (dx, dy) = self.cell();
        let centre = (self.xi(i) + 0.5 * dx, self.yj(j) + 0.5 * dy);
        let grow = |p: (f64, f64)| {
            (
                centre.0 + (p.0 - centre.0) * (1.0 + 2.0 * pad.0 / dx),
                centre.1 + (p.1 - centre.1) * (1.0 + 2.0 * pad.1 / dy),
            )
        };
        let corner = |k: usize| self.node(corners[k].0, corners[k].1);
        if let Some(iso) = Self::isolated(v)
            && iso.iter().zip(&pos).any(|(i, p)| *i && *p)
        {
            // The positive corners are cut off: one triangle each.
            for k in (0..4).filter(|&k| pos[k]) {
                let tri = [
                    self.crossing(edges[(k + 3) % 4]),
                    corner(k),
                    self.crossing(edges[k]),
                ];
                out.push(tri.into_iter().map(grow).collect());
            }
            return;
        }
        let mut poly = Vec::with_capacity(8);
        for k in 0..4 {
            if pos[k] {
                poly.push(grow(corner(k)));
            }
            if pos[k] != pos[(k + 1) % 4] {
                poly.push(grow(self.crossing(edges[k])));
            }
        }
        out.push(poly);
    }
}

#[cfg(test)]
mod tests {
    use super::Grid;

    fn disk(x: f64, y: f64) -> f64 {
        1.0 - x * x - y * y
    }

    fn polygon_area(p: &[(f64, f64)]) -> f64 {
        let n = p.len();
        (0..n)
            .map(|k| {
                let (a, b) = (p[k], p[(k + 1) % n]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<f64>()
            .abs()
            / 2.0
    }

    // One closed curve whose points lie on the circle, for a disk; none
    // for a function without zeros.
    fn check(f: fn(f64, f64) -> f64, lines: usize, radius: Option<f64>) {
        let g = Grid::sample([(-1.5, 1.5), (-1.5, 1.5)], 61, f);
        let level = g.zero_level();
        assert_eq!(level.len(), lines);
        if let Some(r) = radius {
            for line in &level {
                assert_eq!(line.first(), line.last(), "curve is closed");
                for &(x, y) in line {
                    assert!((x.hypot(y) - r).abs() < 2e-3, "point off the circle");
                }
            }
        }
    }

    #[test]
    fn level_sets() {
        check(disk, 1, Some(1.0));
        check(|x, y| x * x + y * y + 0.1, 0, None);
        check(
            |x, y| (x * x + y * y - 0.25) * (x * x + y * y - 1.0),
            2,
            None,
        );
    }

    #[test]
    fn filled_region_has_the_area_of_the_disk() {
        let g = Grid::sample([(-1.5, 1.5), (-1.5, 1.5)], 121, disk);
        let area: f64 = g
            .positive_region((0.0, 0.0))
            .iter()
            .map(|p| polygon_area(p))
            .sum();
        assert!((area - std::f64::consts::PI).abs() < 5e-3, "area {area}");
    }

    #[test]
    fn saddles_are_split_by_the_centre_value() {
        // Positive corners on one diagonal, centre negative: two triangles.
        let g = Grid::sample([(0.0, 1.0), (0.0, 1.0)], 2, |x, y| {
            if (x + y - 1.0).abs() > 0.5 { 1.0 } else { -3.0 }
        });
        assert_eq!(g.zero_level().len(), 2);
        assert_eq!(g.positive_region((0.0, 0.0)).len(), 2);
    }
}
