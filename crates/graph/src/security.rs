//! DDS Security as SROS2 sets it up: `ROS_SECURITY_ENABLE`, `ROS_SECURITY_STRATEGY`,
//! `ROS_SECURITY_KEYSTORE`, and the enclave (`--enclave`, or `ROS_SECURITY_ENCLAVE_OVERRIDE`),
//! whose folder `<keystore>/enclaves/<enclave>` holds the files rmw reads.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use rustdds::DomainParticipantSecurityConfigFiles;

/// The files of an enclave's folder, as rmw_dds_common names them.
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Security {
    /// `ROS_SECURITY_ENABLE=true` (rcl takes that value only).
    pub enable: bool,
    /// `ROS_SECURITY_STRATEGY=Enforce`: no keys, no start; otherwise (Permissive) a node
    /// without keys runs unsecured.
    pub enforce: bool,
    pub keystore: Option<PathBuf>,
    /// The enclave: `ROS_SECURITY_ENCLAVE_OVERRIDE`, else the node's `--enclave`, else "/".
    pub enclave: String,
    enclave_override: bool,
}

impl Security {
    pub fn from_vars(var: &impl Fn(&str) -> Option<String>) -> Self {
        let overridden = var("ROS_SECURITY_ENCLAVE_OVERRIDE").filter(|e| !e.is_empty());
        Security {
            enable: var("ROS_SECURITY_ENABLE").as_deref() == Some("true"),
            enforce: var("ROS_SECURITY_STRATEGY").as_deref() == Some("Enforce"),
            keystore: var("ROS_SECURITY_KEYSTORE")
                .filter(|k| !k.is_empty())
                .map(PathBuf::from),
            enclave_override: overridden.is_some(),
            enclave: overridden.unwrap_or_else(|| "/".into()),
        }
    }

    /// Security on, enforced, with the keys of `enclave` in `keystore`.
    pub fn enforced(keystore: impl Into<PathBuf>, enclave: &str) -> Self {
        Security {
            enable: true,
            enforce: true,
            keystore: Some(keystore.into()),
            enclave: enclave.to_owned(),
            enclave_override: false,
        }
    }

    /// The node's `--enclave`, unless ROS_SECURITY_ENCLAVE_OVERRIDE names one.
    pub fn with_enclave(mut self, enclave: Option<&str>) -> Self {
        if let (Some(e), false) = (enclave, self.enclave_override) {
            self.enclave = e.to_owned();
        }
        self
    }

    /// The enclave's files when security is on, None when it is off; an error where Enforce
    /// finds them missing, a warning (`warn`) and None where Permissive does.
    pub fn config(
        &self,
        warn: impl Fn(&str),
    ) -> Result<Option<DomainParticipantSecurityConfigFiles>> {
        if !self.enable {
            return Ok(None);
        }
        let missing = match self.keystore.as_deref() {
            None => {
                Err("ROS_SECURITY_ENABLE=true, but ROS_SECURITY_KEYSTORE is not set".to_owned())
            }
            Some(keystore) => self.enclave_dir(keystore),
        };
        match missing {
            Ok(dir) => Ok(Some(
                DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new()),
            )),
            Err(why) if self.enforce => {
                bail!("{why}; ROS_SECURITY_STRATEGY=Enforce refuses to start without them")
            }
            Err(why) => {
                warn(&format!(
                    "{why}; running unsecured (ROS_SECURITY_STRATEGY=Permissive)"
                ));
                Ok(None)
            }
        }
    }

    /// The enclave's folder, once each of its files is there.
    fn enclave_dir(&self, keystore: &Path) -> Result<PathBuf, String> {
        if !self.enclave.starts_with('/') {
            return Err(format!(
                "enclave {:?} is not an absolute name (/a/b)",
                self.enclave
            ));
        }
        let dir = keystore
            .join("enclaves")
            .join(self.enclave.trim_start_matches('/'));
        let absent: Vec<&str> = ENCLAVE_FILES
            .into_iter()
            .filter(|f| !dir.join(f).is_file())
            .collect();
        if absent.is_empty() {
            Ok(dir)
        } else {
            Err(format!(
                "enclave {} has no {} in {} (`a2v security create-enclave {} {}` makes them)",
                self.enclave,
                absent.join(", "),
                dir.display(),
                keystore.display(),
                self.enclave
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn security(vars: &[(&str, &str)]) -> Security {
        Security::from_vars(&|n| {
            vars.iter()
                .find(|(k, _)| *k == n)
                .map(|(_, v)| v.to_string())
        })
    }

    #[test]
    fn off_unless_enable_is_true() {
        assert!(!security(&[("ROS_SECURITY_ENABLE", "1")]).enable);
        let s = security(&[("ROS_SECURITY_ENABLE", "true")]);
        assert!(s.enable && !s.enforce);
        assert_eq!(
            s.config(|_| {}).unwrap().map(|_| ()),
            None,
            "no keystore: permissive"
        );
    }

    #[test]
    fn the_override_wins_over_the_nodes_enclave() {
        let s = security(&[]).with_enclave(Some("/a/b"));
        assert_eq!(s.enclave, "/a/b");
        let s = security(&[("ROS_SECURITY_ENCLAVE_OVERRIDE", "/c")]).with_enclave(Some("/a/b"));
        assert_eq!(s.enclave, "/c");
    }

    #[test]
    fn enforce_names_what_is_missing() {
        let s = security(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
            ("ROS_SECURITY_KEYSTORE", "/nonexistent/keystore"),
        ])
        .with_enclave(Some("/a2v/renderer"));
        let err = s.config(|_| {}).map(|_| ()).unwrap_err().to_string();
        assert!(
            err.contains("/a2v/renderer") && err.contains("cert.pem") && err.contains("Enforce"),
            "{err}"
        );
    }
}
