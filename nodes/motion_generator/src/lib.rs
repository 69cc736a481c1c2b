//! action2motion (Guo et al.): datasets, the Lie-algebra conditional temporal VAE in tch,
//! training, evaluation, and the motion-generator node.

pub mod data;
pub mod model;
pub mod plot;
pub mod render;
pub mod sample;
pub mod train;
