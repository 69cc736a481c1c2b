//! The avatar as the node runs it, without I/O: a body and its deformer, the skeleton it is
//! retargeted from (set by each robot_description), and the joint positions heard so far.

use std::collections::HashMap;

use anyhow::Result;
use nalgebra::{Isometry3, Vector3};

use crate::body::Body;
use crate::deform::retarget::{check_joint_state, Retarget};
use crate::deform::Deformer;
use crate::formats::urdf::Urdf;

pub struct Avatar {
    pub body: Body,
    deformer: Deformer,
    retarget: Option<Retarget>,
    /// JointState may name a subset of the joints; the others keep their last positions.
    positions: HashMap<String, f64>,
}

impl Avatar {
    pub fn new(body: Body, deformer: Deformer) -> Self {
        Avatar {
            body,
            deformer,
            retarget: None,
            positions: HashMap::new(),
        }
    }

    /// Takes a new skeleton; a URDF that cannot drive the body leaves the old one in place.
    pub fn set_description(&mut self, urdf: &str) -> Result<&str> {
        let retarget = Retarget::new(&self.body, Urdf::parse(urdf)?)?;
        self.positions.clear();
        Ok(&self.retarget.insert(retarget).urdf.name)
    }

    pub fn has_skeleton(&self) -> bool {
        self.retarget.is_some()
    }

    /// The body posed by one JointState, the skeleton's root at `root` in the world. A bad
    /// joint state changes nothing and says why.
    pub fn pose(
        &mut self,
        names: &[String],
        positions: &[f64],
        root: &Isometry3<f64>,
    ) -> Result<&[Vector3<f64>], String> {
        let retarget = self
            .retarget
            .as_ref()
            .ok_or("no robot_description received yet")?;
        for (name, value) in check_joint_state(&retarget.urdf, names, positions)? {
            self.positions.insert(name.to_owned(), value);
        }
        let positions: HashMap<&str, f64> = self
            .positions
            .iter()
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let pose = retarget.pose(&self.body, &positions, root);
        Ok(self.deformer.deform(&self.body, &pose))
    }
}

/// How far back a stamp may jump and still be the stream starting over (a generator
/// restarted) rather than a message out of order.
const STARTED_OVER: i64 = 1_000_000_000;

/// The stamps of the joint states posed so far, to tell one out of order from the stream
/// starting over.
#[derive(Default)]
pub struct Stamps {
    first: Option<i64>,
    last: Option<i64>,
}

impl Stamps {
    /// Whether a joint state stamped `stamp` (ns) may be posed next: not with the last one's
    /// stamp again, nor an earlier one, unless it goes back to where the stream began or before
    /// (a bag played in a loop), or [`STARTED_OVER`] or more.
    pub fn check(&self, stamp: i64) -> Result<(), String> {
        let (Some(first), Some(last)) = (self.first, self.last) else {
            return Ok(());
        };
        let seconds = |ns: i64| {
            format!(
                "{}.{:09}",
                ns.div_euclid(1_000_000_000),
                ns.rem_euclid(1_000_000_000)
            )
        };
        if stamp == last {
            Err(format!("stamp {} repeats the last one", seconds(stamp)))
        } else if stamp < last && stamp > first && last - stamp < STARTED_OVER {
            Err(format!(
                "stamp {} is {:.3} s before the last one, {}",
                seconds(stamp),
                (last - stamp) as f64 * 1e-9,
                seconds(last)
            ))
        } else {
            Ok(())
        }
    }

    /// A joint state stamped `stamp` was posed.
    pub fn posed(&mut self, stamp: i64) {
        if self.last.is_none_or(|last| stamp < last) {
            self.first = Some(stamp);
        }
        self.last = Some(stamp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_and_earlier_stamps_are_out_of_order_and_a_loop_or_a_restart_starts_over() {
        let s = 1_000_000_000;
        let mut stamps = Stamps::default();
        assert!(stamps.check(5 * s).is_ok());
        stamps.posed(5 * s);
        stamps.posed(6 * s);
        assert_eq!(
            stamps.check(6 * s).unwrap_err(),
            "stamp 6.000000000 repeats the last one"
        );
        assert_eq!(
            stamps.check(6 * s - s / 20).unwrap_err(),
            "stamp 5.950000000 is 0.050 s before the last one, 6.000000000"
        );
        // A bag played in a loop goes back to its start, however short it is.
        assert!(stamps.check(5 * s).is_ok());
        stamps.posed(5 * s);
        stamps.posed(5 * s + s / 2);
        assert!(stamps.check(5 * s + s / 4).is_err());
        // A generator restarted: far back (or on, later).
        stamps.posed(7 * s);
        assert!(stamps.check(5 * s + s / 2 + 1).is_ok());
    }
}
