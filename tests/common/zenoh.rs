//! A Zenoh router for a test (`a2v zenohd`, as rmw_zenohd) and the variables that put an `a2v`
//! on it as rmw_zenoh's are put.

use std::io::{BufRead as _, BufReader};
use std::process::{Child, Command, Stdio};

use super::A2V;

/// A router on `port` of the loopback, killed when dropped.
pub struct Router(Child);

impl Router {
    pub fn start(port: u16) -> Router {
        let mut child = Command::new(A2V)
            .arg("zenohd")
            .env(
                "ZENOH_CONFIG_OVERRIDE",
                format!("listen/endpoints=[\"{}\"]", endpoint(port)),
            )
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut said = String::new();
        BufReader::new(child.stderr.take().unwrap())
            .read_line(&mut said)
            .unwrap();
        assert!(
            said.contains("listening on"),
            "the router did not start: {said:?}"
        );
        Router(child)
    }
}

impl Drop for Router {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

pub fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// What makes an `a2v` run its nodes over Zenoh, as a peer of the router at `endpoint`.
pub fn over_zenoh(endpoint: &str) -> [(&'static str, String); 2] {
    [
        ("RMW_IMPLEMENTATION", "rmw_zenoh_cpp".into()),
        (
            "ZENOH_CONFIG_OVERRIDE",
            format!("connect/endpoints=[\"{endpoint}\"]"),
        ),
    ]
}
