//! Motion data: the HumanAct12 and CMU BVH loaders, the bundled synthetic action dataset, and
//! the labels they share.

pub mod bvh;
pub mod humanact12;
pub mod labels;
pub mod npy;
pub mod synthetic;

use nalgebra::Vector3;

/// A motion: joint positions (HumanAct12 joint order) per frame.
pub type Motion = Vec<Vec<Vector3<f64>>>;

/// One motion clip: joint positions per frame (HumanAct12 joint order), with its labels.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    pub name: String,
    pub coarse: usize,
    pub fine: usize,
    pub frames: Motion,
}
