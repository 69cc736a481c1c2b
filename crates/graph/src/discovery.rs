//! How participants find each other, read from the environment variables ROS 2 Jazzy users set:
//! `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE` and `ROS_STATIC_PEERS`, and SROS2's
//! (`crate::security`). ros2-client reads none of them, so the participant is built here and
//! handed to it.
//!
//! This project's default range is LOCALHOST (rclcpp's is SUBNET): nothing it runs sends a
//! packet off the machine unless a user asks for SUBNET or names static peers.

use std::net::{IpAddr, Ipv4Addr, ToSocketAddrs as _};

use anyhow::{bail, Context as _, Result};
use rustdds::{DomainParticipant, DomainParticipantBuilder};

use crate::security::Security;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Peers on this host only: multicast and locators on the loopback interface.
    Localhost,
    /// Peers on every attached network, by multicast.
    Subnet,
    /// No automatic discovery: only ROS_STATIC_PEERS.
    Off,
}

/// The middleware the nodes speak, as `RMW_IMPLEMENTATION` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rmw {
    /// RTPS, as RustDDS speaks it: the peers of rmw_cyclonedds, rmw_fastrtps, rmw_connextdds.
    Dds,
    /// rmw_zenoh's mapping onto Zenoh (crates/zenoh), configured by Zenoh's own variables.
    Zenoh,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Discovery {
    pub rmw: Rmw,
    pub domain_id: u16,
    pub range: DiscoveryRange,
    pub static_peers: Vec<String>,
    /// Kernel receive buffer per UDP socket; large images arrive in bursts of fragments.
    pub receive_buffer: usize,
    pub security: Security,
}

/// The largest domain id whose ports stay below 65535 (REP 2005 / rmw's limit).
pub const MAX_DOMAIN_ID: u16 = 232;

/// The DDS RMWs, whose peers this runtime meets over RTPS.
const DDS_RMWS: [&str; 4] = [
    "rmw_cyclonedds_cpp",
    "rmw_fastrtps_cpp",
    "rmw_fastrtps_dynamic_cpp",
    "rmw_connextdds",
];

/// The middleware `RMW_IMPLEMENTATION` names (unset: DDS, as ROS 2's default is). One this
/// build does not speak fails now, rather than running where none of its peers listens.
fn rmw(name: Option<&str>) -> Result<Rmw> {
    match name.map(str::trim) {
        None | Some("") => Ok(Rmw::Dds),
        Some(dds) if DDS_RMWS.contains(&dds) => Ok(Rmw::Dds),
        Some("rmw_zenoh_cpp") => Ok(Rmw::Zenoh),
        Some(other) => bail!(
            "RMW_IMPLEMENTATION={other:?} is not one this build speaks: unset it, or name \
             rmw_zenoh_cpp or a DDS one: {}",
            DDS_RMWS.join(", ")
        ),
    }
}

impl Discovery {
    pub fn from_env() -> Result<Self> {
        Self::from_vars(|name| std::env::var(name).ok())
    }

    /// Parses the settings from a variable lookup, so tests need not touch the process env.
    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Self> {
        let rmw = rmw(var("RMW_IMPLEMENTATION").as_deref())?;
        let domain_id = match var("ROS_DOMAIN_ID").filter(|v| !v.trim().is_empty()) {
            None => 0,
            Some(v) => {
                let id: u16 = v
                    .trim()
                    .parse()
                    .with_context(|| format!("ROS_DOMAIN_ID={v:?} is not a number"))?;
                if id > MAX_DOMAIN_ID {
                    bail!("ROS_DOMAIN_ID={id} is out of range 0..={MAX_DOMAIN_ID}");
                }
                id
            }
        };
        let range = match var("ROS_AUTOMATIC_DISCOVERY_RANGE").unwrap_or_default().trim().to_ascii_uppercase().as_str() {
            "" | "LOCALHOST" | "SYSTEM_DEFAULT" => DiscoveryRange::Localhost,
            "SUBNET" => DiscoveryRange::Subnet,
            "OFF" => DiscoveryRange::Off,
            other => bail!("ROS_AUTOMATIC_DISCOVERY_RANGE={other:?}: expected LOCALHOST, SUBNET, OFF or SYSTEM_DEFAULT"),
        };
        let static_peers: Vec<String> = var("ROS_STATIC_PEERS")
            .unwrap_or_default()
            .split(';')
            .map(str::trim)
            .filter(|p| !p.is_empty())
            .map(str::to_owned)
            .collect();
        Ok(Discovery {
            rmw,
            domain_id,
            range,
            static_peers,
            receive_buffer: 16 << 20,
            security: Security::from_vars(&var),
        })
    }

    /// Domain `domain_id` on this host's loopback, unsecured: what tests and benchmarks use,
    /// whatever the environment says.
    pub fn localhost(domain_id: u16) -> Self {
        Discovery {
            rmw: Rmw::Dds,
            domain_id,
            range: DiscoveryRange::Localhost,
            static_peers: Vec::new(),
            receive_buffer: 16 << 20,
            security: Security::default(),
        }
    }

    /// These settings for a node of `enclave` (its `--enclave`).
    pub fn for_enclave(&self, enclave: Option<&str>) -> Self {
        Discovery {
            security: self.security.clone().with_enclave(enclave),
            ..self.clone()
        }
    }

    /// A DDS participant configured as these settings say. As rmw does: LOCALHOST with
    /// static peers discovers this host and those peers by unicast only (no multicast), and
    /// then uses every interface, since the peers answer to the addresses it advertises;
    /// SUBNET adds them to multicast; OFF ignores them.
    pub fn participant(&self) -> Result<DomainParticipant> {
        let builder = DomainParticipantBuilder::new(self.domain_id)
            .socket_receive_buffer_size(self.receive_buffer);
        let loopback = [IpAddr::V4(Ipv4Addr::LOCALHOST)];
        let peers = self.resolve_static_peers()?;
        let builder = match self.range {
            DiscoveryRange::Localhost if peers.is_empty() => builder.with_only_networks(loopback),
            DiscoveryRange::Localhost => builder.multicast(false).with_static_peers(peers),
            DiscoveryRange::Subnet => builder.with_static_peers(peers),
            DiscoveryRange::Off => {
                if !peers.is_empty() {
                    let msg = "ROS_STATIC_PEERS is ignored: ROS_AUTOMATIC_DISCOVERY_RANGE=OFF \
                               turns discovery off";
                    crate::logging::to_stderr(crate::LogLevel::Warn, "a2v.discovery", msg);
                }
                builder
                    .with_only_networks(loopback)
                    .same_host_loopback(false)
            }
        };
        let warn =
            |msg: &str| crate::logging::to_stderr(crate::LogLevel::Warn, "a2v.security", msg);
        let builder = match self.security.config(warn)? {
            Some(files) => builder.builtin_security(files),
            None => builder,
        };
        builder.build().with_context(|| {
            format!(
                "cannot create a DDS participant in domain {}",
                self.domain_id
            )
        })
    }

    /// Each static peer's IPv4 address: as written, or the first its host name resolves to.
    fn resolve_static_peers(&self) -> Result<Vec<IpAddr>> {
        self.static_peers
            .iter()
            .map(|peer| {
                let resolved = (peer.as_str(), 0)
                    .to_socket_addrs()
                    .with_context(|| format!("ROS_STATIC_PEERS: cannot resolve {peer:?}"))?
                    .map(|a| a.ip())
                    .find(IpAddr::is_ipv4);
                resolved.with_context(|| format!("ROS_STATIC_PEERS: {peer:?} has no IPv4 address"))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(vars: &[(&str, &str)]) -> Result<Discovery> {
        Discovery::from_vars(|n| {
            vars.iter()
                .find(|(k, _)| *k == n)
                .map(|(_, v)| v.to_string())
        })
    }

    #[test]
    fn defaults_to_domain_zero_on_localhost() {
        let d = parse(&[]).unwrap();
        assert_eq!((d.domain_id, d.range), (0, DiscoveryRange::Localhost));
    }

    #[test]
    fn reads_domain_range_and_peers() {
        let d = parse(&[
            ("ROS_DOMAIN_ID", "42"),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "subnet"),
            ("ROS_STATIC_PEERS", "10.0.0.2; host-b"),
        ])
        .unwrap();
        assert_eq!(d.domain_id, 42);
        assert_eq!(d.range, DiscoveryRange::Subnet);
        assert_eq!(d.static_peers, ["10.0.0.2", "host-b"]);
    }

    #[test]
    fn static_peers_resolve_to_ipv4_addresses() {
        let d = parse(&[("ROS_STATIC_PEERS", "10.0.0.2; localhost")]).unwrap();
        let ips = d.resolve_static_peers().unwrap();
        assert_eq!(
            ips,
            [IpAddr::from([10, 0, 0, 2]), IpAddr::from([127, 0, 0, 1])]
        );
    }

    #[test]
    fn dds_and_zenoh_rmws_are_taken_and_the_others_refused_by_name() {
        for name in ["", "rmw_cyclonedds_cpp", "rmw_fastrtps_cpp"] {
            let d = parse(&[("RMW_IMPLEMENTATION", name)]).unwrap();
            assert_eq!(d.rmw, Rmw::Dds, "{name}");
        }
        let zenoh = parse(&[("RMW_IMPLEMENTATION", "rmw_zenoh_cpp")]).unwrap();
        assert_eq!(zenoh.rmw, Rmw::Zenoh);
        let other = parse(&[("RMW_IMPLEMENTATION", "rmw_iceoryx_cpp")]).unwrap_err();
        assert!(other.to_string().contains("\"rmw_iceoryx_cpp\""), "{other}");
    }

    #[test]
    fn rejects_bad_values_by_name() {
        assert!(parse(&[("ROS_DOMAIN_ID", "233")])
            .unwrap_err()
            .to_string()
            .contains("ROS_DOMAIN_ID=233"));
        assert!(parse(&[("ROS_DOMAIN_ID", "x")])
            .unwrap_err()
            .to_string()
            .contains("ROS_DOMAIN_ID"));
        assert!(parse(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LAN")])
            .unwrap_err()
            .to_string()
            .contains("LAN"));
    }
}
