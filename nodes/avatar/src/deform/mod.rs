//! Per-frame deformation of the body: linear blend skinning, or ARAP with every skinned vertex
//! as a control target of equal weight, as the paper does (Eq. L_def).

pub mod arap;
pub mod retarget;
pub mod skin;
pub mod sparse;

use anyhow::{Context as _, Result};
use nalgebra::Vector3;

use crate::body::Body;
use arap::Arap;
use skin::Pose;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    Lbs,
    Arap { iterations: usize },
}

impl Method {
    pub fn parse(name: &str, iterations: usize) -> Result<Self> {
        match name {
            "lbs" => Ok(Method::Lbs),
            "arap" => Ok(Method::Arap { iterations }),
            other => anyhow::bail!("unknown deformation '{other}'; valid: lbs, arap"),
        }
    }
}

/// The weight of ARAP's target term relative to its cotangent-weighted rigidity term: 0.1
/// halves skinning's edge-length distortion at bent joints and keeps the body on its targets
/// (measured in tests/body.rs, whose comment has the figures).
pub const DEFAULT_TARGET_WEIGHT: f64 = 0.1;

pub struct Deformer {
    pub method: Method,
    arap: Option<Arap>,
    skinned: Vec<Vector3<f64>>,
    /// The last frame's skinned body: `deformed` less this is what ARAP added to it.
    last_skinned: Vec<Vector3<f64>>,
    deformed: Vec<Vector3<f64>>,
}

impl Deformer {
    /// `target_weight`: μ of every vertex (see [`DEFAULT_TARGET_WEIGHT`]).
    pub fn new(body: &Body, method: Method, target_weight: f64) -> Result<Self> {
        let arap = match method {
            Method::Lbs => None,
            Method::Arap { .. } => {
                anyhow::ensure!(
                    target_weight > 0.0 && target_weight.is_finite(),
                    "ARAP target weight {target_weight} must be positive"
                );
                Some(
                    Arap::new(
                        &body.positions,
                        &body.triangles,
                        vec![target_weight; body.positions.len()],
                    )
                    .context("cannot set up ARAP for this mesh")?,
                )
            }
        };
        Ok(Deformer {
            method,
            arap,
            skinned: Vec::new(),
            last_skinned: Vec::new(),
            deformed: Vec::new(),
        })
    }

    /// Entries of ARAP's Cholesky factor, if it has one.
    pub fn factor_entries(&self) -> Option<usize> {
        self.arap.as_ref().map(Arap::factor_entries)
    }

    /// The body's vertices in `pose`. ARAP starts from this pose's skinning plus what it added
    /// to the last one's: consecutive frames need nearly the same correction, so one iteration
    /// from there ends nearer the optimum than two from the skinned body (docs/BENCHMARKS.md).
    pub fn deform(&mut self, body: &Body, pose: &Pose) -> &[Vector3<f64>] {
        std::mem::swap(&mut self.skinned, &mut self.last_skinned);
        skin::blend(body, &skin::bone_transforms(body, pose), &mut self.skinned);
        match (&mut self.arap, self.method) {
            (Some(arap), Method::Arap { iterations }) => {
                if self.deformed.len() == self.skinned.len()
                    && self.last_skinned.len() == self.skinned.len()
                {
                    for ((x, now), last) in self
                        .deformed
                        .iter_mut()
                        .zip(&self.skinned)
                        .zip(&self.last_skinned)
                    {
                        *x += now - last;
                    }
                } else {
                    self.deformed.clone_from(&self.skinned);
                }
                arap.deform(&mut self.deformed, &self.skinned, iterations);
                &self.deformed
            }
            _ => &self.skinned,
        }
    }
}
