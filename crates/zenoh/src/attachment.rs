//! What rides beside every sample's CDR: the publisher's sequence number, the source time
//! stamp and the publisher's GID, in Zenoh's serialization as rmw_zenoh writes it
//! (`| seq i64 LE | time i64 LE | 0x10 | gid 16 bytes |`).

use anyhow::{ensure, Context as _, Result};
use zenoh::bytes::ZBytes;
use zenoh_ext::{ZDeserializer, ZSerializer};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Attachment {
    pub sequence: i64,
    /// Nanoseconds since the epoch.
    pub source_time: i64,
    pub gid: [u8; 16],
}

impl Attachment {
    pub fn to_bytes(self) -> ZBytes {
        let mut out = ZSerializer::new();
        out.serialize(self.sequence);
        out.serialize(self.source_time);
        out.serialize(self.gid);
        out.finish()
    }

    pub fn from_bytes(bytes: &ZBytes) -> Result<Attachment> {
        let mut input = ZDeserializer::new(bytes);
        let bad = "not an rmw_zenoh attachment (sequence, time stamp, GID)";
        let sequence = input.deserialize::<i64>().context(bad)?;
        let source_time = input.deserialize::<i64>().context(bad)?;
        let gid = input.deserialize::<[u8; 16]>().context(bad)?;
        ensure!(input.done(), "{bad}: {} bytes too many", bytes.len() - 33);
        Ok(Attachment {
            sequence,
            source_time,
            gid,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lays_out_33_bytes_as_rmw_zenoh_does() {
        let a = Attachment {
            sequence: 2,
            source_time: 0x0102,
            gid: [7; 16],
        };
        let bytes = a.to_bytes().to_bytes().into_owned();
        let mut expected = vec![2, 0, 0, 0, 0, 0, 0, 0, 2, 1, 0, 0, 0, 0, 0, 0, 16];
        expected.extend([7; 16]);
        assert_eq!(bytes, expected);
        assert_eq!(Attachment::from_bytes(&ZBytes::from(bytes)).unwrap(), a);
        assert!(Attachment::from_bytes(&ZBytes::from(vec![1, 2, 3])).is_err());
    }
}
