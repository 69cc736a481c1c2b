//! As-rigid-as-possible deformation (Sorkine & Alexa 2007) towards control targets, as the
//! paper deforms its body (Eq. L_def): minimise
//!
//! E(R, x) = Σ_i Σ_{j∈N(i)} w_ij ‖(x_i − x_j) − R_i (p_i − p_j)‖² + Σ_i μ_i ‖x_i − t_i‖²
//!
//! with cotangent weights w_ij, rest positions p, targets t (the skinned body plus its
//! displacement map) and per-vertex target weights μ_i. Local step: each R_i is the rotation
//! nearest to Σ_j w_ij (x_i − x_j)(p_i − p_j)ᵀ; global step: (2L + diag μ) x =
//! Σ_j w_ij (R_i + R_j)(p_i − p_j) + μ t, whose matrix does not change, so it is factored once
//! and each step is one pair of triangular solves.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::deform::sparse::{minimum_degree, Cholesky, Symmetric};

/// At most this many rotation-fit steps per vertex and local step; a fit stops after a step
/// of under 1e-3 rad, which takes 1.8 Newton steps on average (swinging arms and legs, 2
/// iterations a frame) when warm-started from the last iteration or frame.
const ROTATION_STEPS: usize = 6;

pub struct Arap {
    rest: Vec<Vector3<f64>>,
    /// Neighbours of each vertex in compressed rows: (j, w_ij (p_i − p_j)).
    row_start: Vec<usize>,
    neighbours: Vec<(u32, Vector3<f64>)>,
    /// w_ij of each of those neighbours, for [`Arap::energy`].
    weights: Vec<f64>,
    /// Σ_j w_ij (p_i − p_j) of each vertex: the R_i part of its global-step right-hand side.
    edge_sums: Vec<Vector3<f64>>,
    target_weights: Vec<f64>,
    factor: Cholesky,
    /// The last local step's rotations: the global step's, and the next fits' warm start.
    rotations: Vec<Matrix3<f64>>,
    rhs: Vec<Vector3<f64>>,
    work: Vec<Vector3<f64>>,
}

impl Arap {
    /// Precomputes weights and factors the global step's matrix. `target_weights` (μ, one per
    /// vertex, ≥ 0) must pin at least one vertex of every connected piece.
    pub fn new(
        rest: &[Vector3<f64>],
        triangles: &[[u32; 3]],
        target_weights: Vec<f64>,
    ) -> anyhow::Result<Self> {
        let n = rest.len();
        if target_weights.len() != n {
            anyhow::bail!("{} target weights for {n} vertices", target_weights.len());
        }
        let weights = cotangent_weights(rest, triangles)?;
        let mut off: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for &((i, j), w) in &weights {
            off[i].push((j, w));
            off[j].push((i, w));
        }
        let mut row_start = vec![0];
        let (mut neighbours, mut weights) = (Vec::new(), Vec::new());
        for (i, row) in off.iter().enumerate() {
            neighbours.extend(
                row.iter()
                    .map(|&(j, w)| (j as u32, (rest[i] - rest[j]) * w)),
            );
            weights.extend(row.iter().map(|e| e.1));
            row_start.push(neighbours.len());
        }
        let edge_sums = (0..n)
            .map(|i| {
                neighbours[row_start[i]..row_start[i + 1]]
                    .iter()
                    .map(|e| e.1)
                    .sum()
            })
            .collect();
        let matrix = Symmetric {
            diagonal: (0..n)
                .map(|i| 2.0 * off[i].iter().map(|e| e.1).sum::<f64>() + target_weights[i])
                .collect(),
            off_diagonal: off
                .iter()
                .map(|row| row.iter().map(|&(j, w)| (j, -2.0 * w)).collect())
                .collect(),
        };
        let factor = Cholesky::factor(&matrix, minimum_degree(&matrix.off_diagonal))
            .map_err(|e| e.context("ARAP system (are there mesh pieces without target weight?)"))?;
        Ok(Arap {
            rest: rest.to_vec(),
            row_start,
            neighbours,
            weights,
            edge_sums,
            target_weights,
            factor,
            rotations: vec![Matrix3::identity(); n],
            rhs: vec![Vector3::zeros(); n],
            work: Vec::new(),
        })
    }

    pub fn len(&self) -> usize {
        self.rest.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// Entries of the Cholesky factor (its memory and the solve's cost).
    pub fn factor_entries(&self) -> usize {
        self.factor.factor_entries()
    }

    /// `iterations` local/global steps from `x` (the warm start, e.g. the skinned body) towards
    /// `targets`; `x` holds the result.
    pub fn deform(&mut self, x: &mut [Vector3<f64>], targets: &[Vector3<f64>], iterations: usize) {
        for _ in 0..iterations {
            self.local_step(x);
            self.global_step(x, targets);
        }
    }

    fn local_step(&mut self, x: &[Vector3<f64>]) {
        for i in 0..self.rest.len() {
            let mut covariance = Matrix3::zeros();
            for &(j, e) in &self.neighbours[self.row_start[i]..self.row_start[i + 1]] {
                covariance += (x[i] - x[j as usize]) * e.transpose();
            }
            nearest_rotation(&covariance, &mut self.rotations[i], ROTATION_STEPS);
        }
    }

    fn global_step(&mut self, x: &mut [Vector3<f64>], targets: &[Vector3<f64>]) {
        let rotations = &self.rotations;
        for i in 0..self.rest.len() {
            let mut b = targets[i] * self.target_weights[i] + rotations[i] * self.edge_sums[i];
            for &(j, e) in &self.neighbours[self.row_start[i]..self.row_start[i + 1]] {
                b += rotations[j as usize] * e;
            }
            self.rhs[i] = b;
        }
        self.factor.solve(&self.rhs, x, &mut self.work);
    }

    /// E(R, x) with each R_i the exact optimum for `x` (by SVD), for tests and diagnostics.
    pub fn energy(&self, x: &[Vector3<f64>], targets: &[Vector3<f64>]) -> f64 {
        let mut total = 0.0;
        for i in 0..self.rest.len() {
            let range = self.row_start[i]..self.row_start[i + 1];
            let edges = || {
                self.neighbours[range.clone()]
                    .iter()
                    .zip(&self.weights[range.clone()])
                    .map(|(&(j, _), &w)| (j as usize, w))
            };
            let covariance: Matrix3<f64> = edges()
                .map(|(j, w)| (x[i] - x[j]) * ((self.rest[i] - self.rest[j]) * w).transpose())
                .sum();
            let r = polar_rotation(&covariance);
            total += edges()
                .map(|(j, w)| w * (x[i] - x[j] - r * (self.rest[i] - self.rest[j])).norm_squared())
                .sum::<f64>();
            total += self.target_weights[i] * (x[i] - targets[i]).norm_squared();
        }
        total
    }
}

/// An edge (i, j), i < j, and its weight.
type WeightedEdge = ((usize, usize), f64);

/// Cotangent weights (cot α + cot β)/2 of every edge, clamped to a small positive floor: the
/// local step's rotation fit is only a least-squares fit for non-negative weights.
fn cotangent_weights(
    p: &[Vector3<f64>],
    triangles: &[[u32; 3]],
) -> anyhow::Result<Vec<WeightedEdge>> {
    let mut sums: std::collections::HashMap<(usize, usize), f64> = std::collections::HashMap::new();
    for t in triangles {
        let t = t.map(|i| i as usize);
        if t.iter().any(|&i| i >= p.len()) {
            anyhow::bail!("triangle {t:?} names a vertex beyond the {}", p.len());
        }
        for k in 0..3 {
            let (o, a, b) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let (u, v) = (p[a] - p[o], p[b] - p[o]);
            let cot = u.dot(&v) / u.cross(&v).norm().max(1e-12);
            *sums.entry((a.min(b), a.max(b))).or_default() += 0.5 * cot;
        }
    }
    // Summed in edge order, not the map's (which changes from run to run), so that the same
    // mesh gets the same weights to the last bit.
    let mut weights: Vec<_> = sums.into_iter().collect();
    weights.sort_unstable_by_key(|e| e.0);
    let mean = weights.iter().map(|(_, w)| w.abs()).sum::<f64>() / weights.len().max(1) as f64;
    weights
        .iter_mut()
        .for_each(|(_, w)| *w = w.max(1e-3 * mean));
    Ok(weights)
}

/// The rotation R maximising tr(Rᵀ A), refined from `r` in place by Newton steps on SO(3):
/// with B = A Rᵀ, the gradient of tr(Rᵀ A) under R ← exp([ω]) R is the torque vee(B − Bᵀ) and
/// its Hessian −(tr B · I − sym B), so ω = (tr B · I − sym B)⁻¹ torque. Near the optimum that
/// matrix has the eigenvalues σ₂+σ₃, σ₁+σ₃, σ₁+σ₂, and the steps converge quadratically even for
/// a flat one-ring (σ₃ ≈ 0), where Müller et al.'s scalar step (2016, tr B alone) converges
/// linearly at σ₁/(σ₁+σ₂) per step; far from it, or when the matrix is not positive definite,
/// the scalar step is taken instead. A warm start from the last fit needs a step or two instead
/// of an SVD per vertex; `steps` bounds the work.
///
/// Each step turns R by the quaternion (1, ω/2) — the axis of ω, an angle of 2·atan(|ω|/2) —
/// scaled by the solve's determinant so that no step divides but the one in the quaternion's
/// rotation matrix, which is exactly orthogonal whatever the quaternion's length. R is kept as
/// a matrix: rounding in the products R ← T R drifts its orthogonality only slowly (‖RRᵀ − I‖
/// 1.3e-13 after 100k fits, in the test).
fn nearest_rotation(a: &Matrix3<f64>, r: &mut Matrix3<f64>, steps: usize) {
    for _ in 0..steps {
        let b = a * r.transpose();
        let torque = Vector3::new(
            b[(2, 1)] - b[(1, 2)],
            b[(0, 2)] - b[(2, 0)],
            b[(1, 0)] - b[(0, 1)],
        );
        let trace = b.trace();
        let hessian = Matrix3::identity() * trace - (b + b.transpose()) * 0.5;
        // ω = v / scale.
        let (v, scale) = match solve_positive_definite(&hessian, &torque) {
            Some(solution) if trace > 0.0 => solution,
            _ => (torque, trace.abs() + 1e-12),
        };
        *r = quaternion_rotation(2.0 * scale, &v) * *r;
        // Quadratic convergence: after a Newton step of under 1e-3 rad the fit is off by ~1e-6.
        if v.norm_squared() < 1e-6 * scale * scale {
            break;
        }
    }
}

/// The rotation matrix of the quaternion w + v (any non-zero length).
fn quaternion_rotation(w: f64, v: &Vector3<f64>) -> Matrix3<f64> {
    let s = 2.0 / (w * w + v.norm_squared());
    let (x, y, z) = (v.x, v.y, v.z);
    let (xx, yy, zz, xy, xz, yz, wx, wy, wz) = (
        x * x,
        y * y,
        z * z,
        x * y,
        x * z,
        y * z,
        w * x,
        w * y,
        w * z,
    );
    Matrix3::new(
        1.0 - s * (yy + zz),
        s * (xy - wz),
        s * (xz + wy),
        s * (xy + wz),
        1.0 - s * (xx + zz),
        s * (yz - wx),
        s * (xz - wy),
        s * (yz + wx),
        1.0 - s * (xx + yy),
    )
}

/// H⁻¹ t for a symmetric 3×3 H as (adj(H) t, det H), by its adjugate, or None unless H is
/// positive definite (its leading minors positive) — a closed form, as this runs for every
/// vertex and step, and without the division, which the caller folds into its own.
fn solve_positive_definite(h: &Matrix3<f64>, t: &Vector3<f64>) -> Option<(Vector3<f64>, f64)> {
    let (a, b, c, d, e, f) = (
        h[(0, 0)],
        h[(1, 1)],
        h[(2, 2)],
        h[(0, 1)],
        h[(0, 2)],
        h[(1, 2)],
    );
    let adjugate = Matrix3::new(
        b * c - f * f,
        e * f - d * c,
        d * f - b * e,
        e * f - d * c,
        a * c - e * e,
        d * e - a * f,
        d * f - b * e,
        d * e - a * f,
        a * b - d * d,
    );
    let determinant = a * adjugate[(0, 0)] + d * adjugate[(0, 1)] + e * adjugate[(0, 2)];
    (a > 0.0 && adjugate[(2, 2)] > 0.0 && determinant > 0.0).then(|| (adjugate * t, determinant))
}

/// The same rotation by SVD (with the reflection case handled).
fn polar_rotation(a: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = a.svd(true, true);
    let (u, v_t) = (svd.u.unwrap(), svd.v_t.unwrap());
    let mut r = u * v_t;
    if r.determinant() < 0.0 {
        let mut fix = Matrix3::identity();
        fix[(2, 2)] = -1.0;
        r = u * fix * v_t;
    }
    Rotation3::from_matrix_unchecked(r).into_inner()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_solve_matches_cholesky_and_refuses_indefinite_matrices() {
        let h = Matrix3::new(3.0, 0.4, -0.2, 0.4, 2.0, 0.3, -0.2, 0.3, 1.5);
        let t = Vector3::new(0.3, -1.0, 2.0);
        let expected = h.cholesky().unwrap().solve(&t);
        let (v, determinant) = solve_positive_definite(&h, &t).unwrap();
        assert!((v / determinant - expected).norm() < 1e-12);
        assert!(solve_positive_definite(
            &Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0),
            &t
        )
        .is_none());
        assert!(solve_positive_definite(
            &Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0),
            &t
        )
        .is_none());
    }

    #[test]
    fn warm_started_rotation_fit_matches_the_svd() {
        let truth = Rotation3::from_euler_angles(0.4, -1.1, 2.0);
        let a = truth.matrix() * Matrix3::new(2.0, 0.1, 0.0, 0.1, 1.5, 0.2, 0.0, 0.2, 0.7);
        let mut r = Matrix3::identity();
        // From cold (the identity) it converges linearly; warm starts need a step or two.
        nearest_rotation(&a, &mut r, 100);
        assert!((r - polar_rotation(&a)).norm() < 1e-5);
        assert!(
            (r * r.transpose() - Matrix3::identity()).norm() < 1e-14,
            "R is orthogonal"
        );
    }

    /// The node keeps each R across an unbounded stream of frames: following a slowly turning
    /// target for 100k fits leaves it orthogonal and on the target.
    #[test]
    fn rotations_kept_over_a_long_stream_stay_orthogonal() {
        let stretch = Matrix3::new(2.0, 0.1, 0.0, 0.1, 1.5, 0.2, 0.0, 0.2, 0.01);
        let truth = |k: f64| Rotation3::from_euler_angles(k * 1e-3, (k * 7e-4).sin(), k * -3e-4);
        let mut r = Matrix3::identity();
        for k in 0..100_000 {
            nearest_rotation(
                &(truth(k as f64).matrix() * stretch),
                &mut r,
                ROTATION_STEPS,
            );
        }
        let drift = (r * r.transpose() - Matrix3::identity()).norm();
        assert!(drift < 1e-12, "drifted to {drift}");
        assert!((r - truth(99_999.0).matrix()).norm() < 1e-5);
    }

    /// A bar of quads bent by its targets: energy never rises, and a rigidly moved body is
    /// reproduced exactly.
    #[test]
    fn energy_never_increases_and_rigid_motions_are_exact() {
        let (w, h) = (12usize, 3usize);
        let mut rest = Vec::new();
        for z in 0..2 {
            for y in 0..h {
                for x in 0..w {
                    rest.push(Vector3::new(x as f64 * 0.1, y as f64 * 0.1, z as f64 * 0.1));
                }
            }
        }
        let id = |x: usize, y: usize, z: usize| (z * h + y) * w + x;
        let mut tris = Vec::new();
        for z in 0..2 {
            for y in 0..h - 1 {
                for x in 0..w - 1 {
                    let [a, b, c, d] = [
                        id(x, y, z),
                        id(x + 1, y, z),
                        id(x + 1, y + 1, z),
                        id(x, y + 1, z),
                    ]
                    .map(|v| v as u32);
                    tris.push([a, b, c]);
                    tris.push([a, c, d]);
                }
            }
        }
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                let [a, b, c, d] =
                    [id(x, y, 0), id(x + 1, y, 0), id(x, y, 1), id(x + 1, y, 1)].map(|v| v as u32);
                tris.push([a, b, d]);
                tris.push([a, d, c]);
            }
        }
        let mu: Vec<f64> = (0..rest.len())
            .map(|v| {
                if v % w == 0 || v % w == w - 1 {
                    10.0
                } else {
                    0.0
                }
            })
            .collect();
        let mut arap = Arap::new(&rest, &tris, mu.clone()).unwrap();
        // Bend: the right end turned 90° about z through the bar's middle, the left end kept.
        let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let middle = Vector3::new(0.55, 0.0, 0.0);
        let targets: Vec<_> = rest
            .iter()
            .map(|p| {
                if p.x > 0.55 {
                    middle + turn * (p - middle)
                } else {
                    *p
                }
            })
            .collect();
        let mut x = targets.clone();
        let mut last = arap.energy(&x, &targets);
        for _ in 0..10 {
            arap.deform(&mut x, &targets, 1);
            let e = arap.energy(&x, &targets);
            assert!(
                e <= last * (1.0 + 1e-9) + 1e-12,
                "energy rose from {last} to {e}"
            );
            last = e;
        }
        let motion =
            nalgebra::Isometry3::new(Vector3::new(0.3, -1.0, 2.0), Vector3::new(0.2, 0.5, -0.4));
        let moved: Vec<_> = rest
            .iter()
            .map(|p| motion * nalgebra::Point3::from(*p))
            .map(|p| p.coords)
            .collect();
        let mut arap = Arap::new(&rest, &tris, mu).unwrap();
        let mut x = moved.clone();
        arap.deform(&mut x, &moved, 3);
        let worst = x
            .iter()
            .zip(&moved)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-5, "rigid motion reproduced to {worst} m");
    }
}
