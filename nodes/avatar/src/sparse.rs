//! Sparse Cholesky factorisation of symmetric positive definite matrices, for ARAP's global
//! step: factored once per avatar, then each frame costs two triangular solves. Up-looking
//! factorisation over the elimination tree (as in Davis' CSparse), after a geometric
//! nested-dissection ordering of the mesh vertices that keeps the factor's fill low.

use nalgebra::Vector3;

/// A symmetric matrix given by its diagonal and its off-diagonal entries per row (each pair
/// (i, j) listed in both rows).
pub struct Symmetric {
    pub diagonal: Vec<f64>,
    pub off_diagonal: Vec<Vec<(usize, f64)>>,
}

/// L·Lᵀ = P·A·Pᵀ, with L lower triangular in compressed columns, the diagonal first in each.
pub struct Cholesky {
    /// `order[k]` is the original index of the k-th unknown.
    order: Vec<usize>,
    col_start: Vec<usize>,
    rows: Vec<usize>,
    values: Vec<f64>,
}

const NONE: usize = usize::MAX;

impl Cholesky {
    /// Factors `a` with the unknowns taken in `order` (a permutation of 0..n).
    pub fn factor(a: &Symmetric, order: Vec<usize>) -> Result<Self, String> {
        let n = a.diagonal.len();
        if order.len() != n {
            return Err(format!("ordering has {} entries for {n} unknowns", order.len()));
        }
        let mut position = vec![NONE; n];
        for (k, &i) in order.iter().enumerate() {
            position[i] = k;
        }
        // The strictly upper part by columns in the new order: rows i < k of column k.
        let upper: Vec<Vec<(usize, f64)>> = order
            .iter()
            .enumerate()
            .map(|(k, &old)| a.off_diagonal[old].iter().map(|&(j, v)| (position[j], v)).filter(|&(i, _)| i < k).collect())
            .collect();
        let parent = elimination_tree(&upper);

        // Column counts: row k of L has an entry in every column on the tree paths from each
        // i of column k's pattern up to k.
        let mut counts = vec![1usize; n];
        let mut mark = vec![NONE; n];
        for (k, column) in upper.iter().enumerate() {
            mark[k] = k;
            for &(i, _) in column {
                let mut i = i;
                while mark[i] != k {
                    counts[i] += 1;
                    mark[i] = k;
                    i = parent[i];
                }
            }
        }
        let mut col_start = Vec::with_capacity(n + 1);
        col_start.push(0);
        for c in &counts {
            col_start.push(col_start.last().unwrap() + c);
        }
        let nnz = col_start[n];
        let (mut rows, mut values) = (vec![0usize; nnz], vec![0.0; nnz]);
        let mut next: Vec<usize> = col_start[..n].iter().map(|s| s + 1).collect();
        let (mut x, mut stack, mut path) = (vec![0.0; n], vec![0usize; n], Vec::new());
        mark.fill(NONE);
        for k in 0..n {
            // Row k's pattern, in an order where every column comes before its tree ancestors.
            mark[k] = k;
            let mut top = n;
            x[k] = a.diagonal[order[k]];
            for &(i, v) in &upper[k] {
                x[i] += v;
                let mut i = i;
                while mark[i] != k {
                    path.push(i);
                    mark[i] = k;
                    i = parent[i];
                }
                while let Some(p) = path.pop() {
                    top -= 1;
                    stack[top] = p;
                }
            }
            let mut d = x[k];
            x[k] = 0.0;
            for &i in &stack[top..] {
                let lki = x[i] / values[col_start[i]];
                x[i] = 0.0;
                for q in col_start[i] + 1..next[i] {
                    x[rows[q]] -= values[q] * lki;
                }
                d -= lki * lki;
                rows[next[i]] = k;
                values[next[i]] = lki;
                next[i] += 1;
            }
            // A pivot lost to rounding (relative to its diagonal) means a singular matrix.
            if !(d > 1e-12 * a.diagonal[order[k]].abs()) {
                return Err(format!("matrix is not positive definite (pivot {d:e} at unknown {})", order[k]));
            }
            rows[col_start[k]] = k;
            values[col_start[k]] = d.sqrt();
        }
        Ok(Cholesky { order, col_start, rows, values })
    }

    /// Entries of L (the fill the ordering left).
    pub fn factor_entries(&self) -> usize {
        self.values.len()
    }

    /// Solves A·x = b for three right-hand sides at once; `work` is scratch of the same length.
    pub fn solve(&self, b: &[Vector3<f64>], x: &mut [Vector3<f64>], work: &mut Vec<Vector3<f64>>) {
        let n = self.order.len();
        work.clear();
        work.extend(self.order.iter().map(|&i| b[i]));
        for j in 0..n {
            let yj = work[j] / self.values[self.col_start[j]];
            work[j] = yj;
            for q in self.col_start[j] + 1..self.col_start[j + 1] {
                work[self.rows[q]] -= yj * self.values[q];
            }
        }
        for j in (0..n).rev() {
            let mut s = work[j];
            for q in self.col_start[j] + 1..self.col_start[j + 1] {
                s -= work[self.rows[q]] * self.values[q];
            }
            work[j] = s / self.values[self.col_start[j]];
        }
        for (k, &i) in self.order.iter().enumerate() {
            x[i] = work[k];
        }
    }
}

/// parent[k] of each column in the elimination tree (NONE for roots), with path compression.
fn elimination_tree(upper: &[Vec<(usize, f64)>]) -> Vec<usize> {
    let n = upper.len();
    let (mut parent, mut ancestor) = (vec![NONE; n], vec![NONE; n]);
    for (k, column) in upper.iter().enumerate() {
        for &(i, _) in column {
            let mut i = i;
            while i != NONE && i < k {
                let up = ancestor[i];
                ancestor[i] = k;
                if up == NONE {
                    parent[i] = k;
                }
                i = up;
            }
        }
    }
    parent
}

/// A fill-reducing order of mesh vertices: split the vertices at the median of their widest
/// axis, number each half first (recursively) and the separator (the vertices of one half
/// touching the other) last. Surfaces behave like planar graphs here, so the factor stays
/// near O(n log n).
pub fn nested_dissection(points: &[Vector3<f64>], neighbours: &[Vec<(usize, f64)>]) -> Vec<usize> {
    let mut side = vec![0u8; points.len()];
    let mut order = Vec::with_capacity(points.len());
    dissect((0..points.len()).collect(), points, neighbours, &mut side, &mut order);
    order
}

fn dissect(mut set: Vec<usize>, points: &[Vector3<f64>], neighbours: &[Vec<(usize, f64)>], side: &mut [u8], order: &mut Vec<usize>) {
    const LEAF: usize = 64;
    if set.len() <= LEAF {
        order.extend(set);
        return;
    }
    let (mut lo, mut hi) = (points[set[0]], points[set[0]]);
    for &v in &set {
        lo = lo.inf(&points[v]);
        hi = hi.sup(&points[v]);
    }
    let axis = (hi - lo).imax();
    let mid = set.len() / 2;
    set.select_nth_unstable_by(mid, |&a, &b| points[a][axis].total_cmp(&points[b][axis]));
    let right = set.split_off(mid);
    for &v in &set {
        side[v] = 1;
    }
    for &v in &right {
        side[v] = 2;
    }
    let (separator, right): (Vec<usize>, Vec<usize>) = right.into_iter().partition(|&v| neighbours[v].iter().any(|&(u, _)| side[u] == 1));
    for &v in set.iter().chain(&right).chain(&separator) {
        side[v] = 0;
    }
    dissect(set, points, neighbours, side, order);
    dissect(right, points, neighbours, side, order);
    order.extend(separator);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The graph Laplacian of a w × h grid plus `shift` on the diagonal.
    fn grid(w: usize, h: usize, shift: f64) -> (Vec<Vector3<f64>>, Symmetric) {
        let id = |x: usize, y: usize| y * w + x;
        let mut off = vec![Vec::new(); w * h];
        for y in 0..h {
            for x in 0..w {
                for (dx, dy) in [(1, 0), (0, 1)] {
                    if x + dx < w && y + dy < h {
                        off[id(x, y)].push((id(x + dx, y + dy), -1.0));
                        off[id(x + dx, y + dy)].push((id(x, y), -1.0));
                    }
                }
            }
        }
        let diagonal = off.iter().map(|r| shift - r.iter().map(|e| e.1).sum::<f64>()).collect();
        let points = (0..w * h).map(|i| Vector3::new((i % w) as f64, (i / w) as f64, 0.0)).collect();
        (points, Symmetric { diagonal, off_diagonal: off })
    }

    fn multiply(a: &Symmetric, x: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        (0..x.len()).map(|i| x[i] * a.diagonal[i] + a.off_diagonal[i].iter().map(|&(j, v)| x[j] * v).sum::<Vector3<f64>>()).collect()
    }

    #[test]
    fn solves_what_it_factored_in_any_order() {
        let (points, a) = grid(23, 17, 0.01);
        let n = points.len();
        let b: Vec<Vector3<f64>> = (0..n).map(|i| Vector3::new((i as f64).sin(), (i as f64 * 0.3).cos(), 1.0)).collect();
        for order in [(0..n).collect(), (0..n).rev().collect(), nested_dissection(&points, &a.off_diagonal)] {
            let chol = Cholesky::factor(&a, order).unwrap();
            let mut x = vec![Vector3::zeros(); n];
            chol.solve(&b, &mut x, &mut Vec::new());
            let r = multiply(&a, &x);
            let worst = r.iter().zip(&b).map(|(r, b)| (r - b).norm()).fold(0.0, f64::max);
            assert!(worst < 1e-9, "residual {worst}");
        }
    }

    #[test]
    fn nested_dissection_is_a_permutation_with_less_fill_than_rows_in_order() {
        let (points, a) = grid(60, 60, 0.01);
        let order = nested_dissection(&points, &a.off_diagonal);
        let mut sorted = order.clone();
        sorted.sort();
        assert_eq!(sorted, (0..points.len()).collect::<Vec<_>>());
        let natural = Cholesky::factor(&a, (0..points.len()).collect()).unwrap().factor_entries();
        let dissected = Cholesky::factor(&a, order).unwrap().factor_entries();
        assert!(dissected * 2 < natural, "nested dissection {dissected} entries, natural order {natural}");
    }

    #[test]
    fn refuses_a_matrix_that_is_not_positive_definite() {
        let (_, a) = grid(5, 5, 0.0); // a Laplacian alone is singular
        let err = Cholesky::factor(&a, (0..25).collect()).err().unwrap();
        assert!(err.contains("not positive definite"), "{err}");
    }
}
