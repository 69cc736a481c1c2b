//! TensorFlow Lite float graphs on libtorch: a `.tflite` file's flatbuffer read ([`schema`]),
//! its constants decoded (float16 dequantised, sparse weights densified, once, at load) and each
//! operator run as tch ops ([`Graph::run`]), in TFLite's NHWC layout. Enough of TFLite for
//! MediaPipe's person segmentation, pose detection and pose landmark models; any other operator
//! is refused by name when the file is read.

mod flatbuffer;
mod graph;
pub mod schema;

pub use graph::Graph;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("the file is cut off or corrupt: an offset at byte {0} points outside it")]
    Truncated(usize),
    #[error("not a TensorFlow Lite model: {0}")]
    Corrupt(String),
    #[error("unsupported by this runner: {0}")]
    Unsupported(String),
    #[error("bad input: {0}")]
    Input(String),
}
