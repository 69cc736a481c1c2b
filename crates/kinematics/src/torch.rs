//! Batched, differentiable SO(3) exp and forward kinematics on libtorch tensors (feature `tch`),
//! the same maps as [`crate::so3::exp`] and [`crate::fk::forward`], for training.

use tch::Tensor;

use crate::Skeleton;

/// exp for a batch of axis-angle vectors `[..., 3]` → rotation matrices `[..., 3, 3]`. The
/// small-angle branch uses the Taylor series so gradients stay finite at 0.
pub fn exp(w: &Tensor) -> Tensor {
    let theta2 = (w * w).sum_dim_intlist(-1, true, w.kind()).unsqueeze(-1);
    let small = theta2.lt(1e-8);
    // Keep the large-angle branch away from 0 so its gradient is never NaN where it is unused.
    let safe2 = theta2.where_self(&small.logical_not(), &theta2.ones_like());
    let theta = safe2.sqrt();
    let a = (theta.sin() / &theta).where_self(&small.logical_not(), &(1.0 - &theta2 / 6.0));
    let one_minus_cos: Tensor = 1.0 - theta.cos();
    let b = (one_minus_cos / &safe2).where_self(&small.logical_not(), &(0.5 - &theta2 / 24.0));
    let k = skew(w);
    let eye = Tensor::eye(3, (w.kind(), w.device())).expand_as(&k);
    eye + &a * &k + &b * k.matmul(&k)
}

/// The cross-product matrices of `[..., 3]` vectors.
fn skew(w: &Tensor) -> Tensor {
    let (x, y, z) = (w.select(-1, 0), w.select(-1, 1), w.select(-1, 2));
    let zero = x.zeros_like();
    Tensor::stack(&[&zero, &(-&z), &y, &z, &zero, &(-&x), &(-&y), &x, &zero], -1).reshape_as_rows(w)
}

trait ReshapeRows {
    fn reshape_as_rows(&self, like: &Tensor) -> Tensor;
}

impl ReshapeRows for Tensor {
    fn reshape_as_rows(&self, like: &Tensor) -> Tensor {
        let mut shape = like.size();
        shape.pop();
        shape.extend([3, 3]);
        self.reshape(&shape)
    }
}

/// Forward kinematics for a batch: `lie` `[B, J, 3]`, `lengths` `[B, J]`, `root` `[B, 3]` →
/// joint positions `[B, J, 3]`, differentiable in all three.
pub fn forward(skeleton: &Skeleton, lie: &Tensor, lengths: &Tensor, root: &Tensor) -> Tensor {
    let (batch, kind, device) = (lie.size()[0], lie.kind(), lie.device());
    let offsets: Vec<f32> = skeleton.raw_offsets.iter().flat_map(|o| o.normalize().iter().map(|&v| v as f32).collect::<Vec<_>>()).collect();
    let offsets = Tensor::from_slice(&offsets).reshape([skeleton.len() as i64, 3]).to_kind(kind).to_device(device);
    let rotations = exp(lie);
    let mut joints: Vec<Option<Tensor>> = (0..skeleton.len()).map(|_| None).collect();
    joints[skeleton.root()] = Some(root.shallow_clone());
    for chain in &skeleton.chains {
        let mut r = Tensor::eye(3, (kind, device)).expand([batch, 3, 3], false);
        for pair in chain.windows(2) {
            let (p, c) = (pair[0] as i64, pair[1] as i64);
            r = r.matmul(&rotations.select(1, c));
            let bone = offsets.get(c).unsqueeze(0) * lengths.select(1, c).unsqueeze(-1);
            let step = r.matmul(&bone.unsqueeze(-1)).squeeze_dim(-1);
            let parent = joints[p as usize].as_ref().expect("chains run outwards from placed joints");
            joints[c as usize] = Some(parent + step);
        }
    }
    Tensor::stack(&joints.into_iter().map(|j| j.expect("every joint is on a chain")).collect::<Vec<_>>(), 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use tch::Kind;

    fn to_tensor(v: &[f64], shape: &[i64]) -> Tensor {
        Tensor::from_slice(v).reshape(shape)
    }

    #[test]
    fn batched_forward_matches_nalgebra() {
        let s = Skeleton::humanact12();
        let lie: Vec<Vector3<f64>> = (0..s.len()).map(|j| Vector3::new((j as f64 * 0.9).sin(), (j as f64 * 0.4).cos() * 0.5, 0.2)).collect();
        let root = Vector3::new(0.1, 0.9, 0.3);
        let expected = crate::fk::forward(&s, &lie, &s.rest_lengths, root);
        let flat: Vec<f64> = lie.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        let got = forward(&s, &to_tensor(&flat, &[1, s.len() as i64, 3]), &to_tensor(&s.rest_lengths, &[1, s.len() as i64]), &to_tensor(&[root.x, root.y, root.z], &[1, 3]));
        let got: Vec<f64> = Vec::try_from(got.flatten(0, -1)).unwrap();
        for (j, e) in expected.iter().enumerate() {
            for k in 0..3 {
                assert!((got[3 * j + k] - e[k]).abs() < 1e-9, "joint {j}");
            }
        }
    }

    #[test]
    fn exp_has_finite_gradients_at_zero() {
        let w = Tensor::zeros([4, 3], (Kind::Double, tch::Device::Cpu)).set_requires_grad(true);
        let r = exp(&w);
        r.sum(Kind::Double).backward();
        let g: Vec<f64> = Vec::try_from(w.grad().flatten(0, -1)).unwrap();
        assert!(g.iter().all(|v| v.is_finite()));
        let eye: Vec<f64> = Vec::try_from(r.get(0).flatten(0, -1)).unwrap();
        assert_eq!(eye, [1., 0., 0., 0., 1., 0., 0., 0., 1.]);
    }
}
