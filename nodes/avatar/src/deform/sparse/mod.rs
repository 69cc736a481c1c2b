//! Sparse Cholesky factorisation of symmetric positive definite matrices, for ARAP's global
//! step: factored once per avatar, then each frame costs two triangular solves. Up-looking
//! factorisation over the elimination tree (as in Davis' CSparse), after a minimum-degree
//! ordering of the unknowns that keeps the factor's fill low.

use nalgebra::Vector3;

mod ordering;

pub use ordering::minimum_degree;

/// A symmetric matrix given by its diagonal and its off-diagonal entries per row (each pair
/// (i, j) listed in both rows).
pub struct Symmetric {
    pub diagonal: Vec<f64>,
    pub off_diagonal: Vec<Vec<(usize, f64)>>,
}

/// L·Lᵀ = P·A·Pᵀ. The solve reads L's strictly lower part twice, by rows going forward and by
/// columns going back, so that both passes sum into registers instead of scattering updates
/// through memory; u32 indices keep the bytes it reads per entry at 12.
pub struct Cholesky {
    /// `order[k]` is the original index of the k-th unknown.
    order: Vec<usize>,
    inverse_diagonal: Vec<f64>,
    by_rows: Compressed,
    by_columns: Compressed,
}

/// A sparse triangle in compressed rows or columns: line k's entries are
/// `index[start[k]..start[k + 1]]` and `value[..]`.
struct Compressed {
    start: Vec<u32>,
    index: Vec<u32>,
    value: Vec<f64>,
}

impl Compressed {
    fn line(&self, k: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let range = self.start[k] as usize..self.start[k + 1] as usize;
        self.index[range.clone()]
            .iter()
            .zip(&self.value[range])
            .map(|(&i, &v)| (i as usize, v))
    }

    /// Σ value · x[index] over line k.
    fn dot(&self, k: usize, x: &[Vector3<f64>]) -> Vector3<f64> {
        self.line(k)
            .fold(Vector3::zeros(), |sum, (i, v)| sum + x[i] * v)
    }

    /// The same triangle with lines and indices swapped.
    fn transposed(&self) -> Compressed {
        let n = self.start.len() - 1;
        let mut counts = vec![0u32; n + 1];
        self.index.iter().for_each(|&i| counts[i as usize + 1] += 1);
        for k in 0..n {
            counts[k + 1] += counts[k];
        }
        let start = counts.clone();
        let (mut index, mut value) = (vec![0u32; self.index.len()], vec![0.0; self.index.len()]);
        for k in 0..n {
            for (i, v) in self.line(k) {
                let slot = counts[i] as usize;
                index[slot] = k as u32;
                value[slot] = v;
                counts[i] += 1;
            }
        }
        Compressed {
            start,
            index,
            value,
        }
    }
}

const NONE: usize = usize::MAX;

impl Cholesky {
    /// Factors `a` with the unknowns taken in `order` (a permutation of 0..n).
    pub fn factor(a: &Symmetric, order: Vec<usize>) -> anyhow::Result<Self> {
        let n = a.diagonal.len();
        if order.len() != n {
            anyhow::bail!("ordering has {} entries for {n} unknowns", order.len());
        }
        let mut position = vec![NONE; n];
        for (k, &i) in order.iter().enumerate() {
            position[i] = k;
        }
        // The strictly upper part by columns in the new order: rows i < k of column k.
        let upper: Vec<Vec<(usize, f64)>> = order
            .iter()
            .enumerate()
            .map(|(k, &old)| {
                a.off_diagonal[old]
                    .iter()
                    .map(|&(j, v)| (position[j], v))
                    .filter(|&(i, _)| i < k)
                    .collect()
            })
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
        if nnz > u32::MAX as usize {
            anyhow::bail!("the factor would have {nnz} entries, more than its u32 indices address");
        }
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
            if d.is_nan() || d <= 1e-12 * a.diagonal[order[k]].abs() {
                anyhow::bail!(
                    "matrix is not positive definite (pivot {d:e} at unknown {})",
                    order[k]
                );
            }
            rows[col_start[k]] = k;
            values[col_start[k]] = d.sqrt();
        }
        let inverse_diagonal = (0..n).map(|k| 1.0 / values[col_start[k]]).collect();
        let mut by_columns = Compressed {
            start: vec![0],
            index: Vec::with_capacity(nnz - n),
            value: Vec::with_capacity(nnz - n),
        };
        for k in 0..n {
            by_columns.index.extend(
                rows[col_start[k] + 1..col_start[k + 1]]
                    .iter()
                    .map(|&r| r as u32),
            );
            by_columns
                .value
                .extend_from_slice(&values[col_start[k] + 1..col_start[k + 1]]);
            by_columns.start.push(by_columns.index.len() as u32);
        }
        Ok(Cholesky {
            order,
            inverse_diagonal,
            by_rows: by_columns.transposed(),
            by_columns,
        })
    }

    /// Entries of L (the fill the ordering left).
    pub fn factor_entries(&self) -> usize {
        self.order.len() + self.by_columns.index.len()
    }

    /// Solves A·x = b for three right-hand sides at once; `work` is scratch of the same length.
    pub fn solve(&self, b: &[Vector3<f64>], x: &mut [Vector3<f64>], work: &mut Vec<Vector3<f64>>) {
        work.clear();
        work.extend(self.order.iter().map(|&i| b[i]));
        for k in 0..work.len() {
            work[k] = (work[k] - self.by_rows.dot(k, work)) * self.inverse_diagonal[k];
        }
        for k in (0..work.len()).rev() {
            work[k] = (work[k] - self.by_columns.dot(k, work)) * self.inverse_diagonal[k];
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
        let diagonal = off
            .iter()
            .map(|r| shift - r.iter().map(|e| e.1).sum::<f64>())
            .collect();
        let points = (0..w * h)
            .map(|i| Vector3::new((i % w) as f64, (i / w) as f64, 0.0))
            .collect();
        (
            points,
            Symmetric {
                diagonal,
                off_diagonal: off,
            },
        )
    }

    fn multiply(a: &Symmetric, x: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        (0..x.len())
            .map(|i| {
                x[i] * a.diagonal[i]
                    + a.off_diagonal[i]
                        .iter()
                        .map(|&(j, v)| x[j] * v)
                        .sum::<Vector3<f64>>()
            })
            .collect()
    }

    #[test]
    fn solves_what_it_factored_in_any_order() {
        let (points, a) = grid(23, 17, 0.01);
        let n = points.len();
        let b: Vec<Vector3<f64>> = (0..n)
            .map(|i| Vector3::new((i as f64).sin(), (i as f64 * 0.3).cos(), 1.0))
            .collect();
        for order in [
            (0..n).collect(),
            (0..n).rev().collect(),
            minimum_degree(&a.off_diagonal),
        ] {
            let chol = Cholesky::factor(&a, order).unwrap();
            let mut x = vec![Vector3::zeros(); n];
            chol.solve(&b, &mut x, &mut Vec::new());
            let r = multiply(&a, &x);
            let worst = r
                .iter()
                .zip(&b)
                .map(|(r, b)| (r - b).norm())
                .fold(0.0, f64::max);
            assert!(worst < 1e-9, "residual {worst}");
        }
    }

    #[test]
    fn minimum_degree_is_a_permutation_with_less_fill_than_rows_in_order() {
        let (points, a) = grid(60, 60, 0.01);
        let order = minimum_degree(&a.off_diagonal);
        let mut sorted = order.clone();
        sorted.sort();
        assert_eq!(sorted, (0..points.len()).collect::<Vec<_>>());
        let natural = Cholesky::factor(&a, (0..points.len()).collect())
            .unwrap()
            .factor_entries();
        let ordered = Cholesky::factor(&a, order).unwrap().factor_entries();
        assert!(
            ordered * 2 < natural,
            "minimum degree {ordered} entries, natural order {natural}"
        );
    }

    #[test]
    fn refuses_a_matrix_that_is_not_positive_definite() {
        let (_, a) = grid(5, 5, 0.0); // a Laplacian alone is singular
        let err = Cholesky::factor(&a, (0..25).collect())
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("not positive definite"), "{err}");
    }
}
