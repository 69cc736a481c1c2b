//! Human skeletons and their kinematics in action2motion's Lie-algebra formulation: skeleton
//! data (HumanAct12, CMU MoCap, NTU), SO(3) exp/log, forward kinematics and its inverse in
//! nalgebra for the nodes, batched and differentiable in tch for training (feature `tch`), and
//! URDF export for robot_state_publisher and RViz.

pub mod fk;
mod skeleton;
pub mod so3;
#[cfg(feature = "tch")]
pub mod torch;
pub mod urdf;

pub use skeleton::Skeleton;
