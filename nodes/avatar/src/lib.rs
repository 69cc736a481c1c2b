//! motion2video's body (the paper's Step Two up to rendering): the MakeHuman template, skinning
//! and as-rigid-as-possible deformation, retargeting from the motion skeleton's URDF, and the
//! avatar node.

pub mod obj;
pub mod sparse;
pub mod shape;
pub mod body;
pub mod nearest;
pub mod skin;
pub mod arap;
pub mod urdf;
pub mod retarget;
pub mod deform;
pub mod avatar;
pub mod ros;
pub mod node;
pub mod raster;
pub mod photo;
pub mod person;
pub mod fit;
pub mod synthetic;
pub mod texture;
pub mod gltf;
pub mod build;
pub mod preview;
pub mod posture;
