//! The middleware a process's nodes share: a DDS participant (ros2-client's context) or a
//! Zenoh session, as `RMW_IMPLEMENTATION` selects.

use anyhow::{anyhow, bail, Result};

use crate::discovery::{Discovery, Rmw};

#[derive(Clone)]
pub enum Context {
    Dds(ros2_client::Context),
    Zenoh(a2v_zenoh::Session),
}

impl Context {
    /// A context as the ROS_*, RMW_IMPLEMENTATION and Zenoh variables say.
    pub fn from_env() -> Result<Context> {
        Context::new(&Discovery::from_env()?)
    }

    /// A context configured by `discovery`: its RMW, domain, and for DDS its discovery range,
    /// peers and security; a Zenoh session reads Zenoh's own variables, as rmw_zenoh does.
    pub fn new(discovery: &Discovery) -> Result<Context> {
        match discovery.rmw {
            Rmw::Dds => ros2_client::Context::from_domain_participant(discovery.participant()?)
                .map(Context::Dds)
                .map_err(|e| anyhow!("cannot create the ROS 2 context: {e:?}")),
            Rmw::Zenoh => {
                if discovery.security.enable {
                    bail!(
                        "ROS_SECURITY_ENABLE=true with RMW_IMPLEMENTATION=rmw_zenoh_cpp: this \
                         build secures DDS only (SROS2); unset one of them"
                    );
                }
                let attempts = a2v_zenoh::config::router_check_attempts(|n| std::env::var(n).ok())?;
                let session = a2v_zenoh::Session::open(discovery.domain_id)?;
                if !session.router_check(attempts) {
                    let msg = "no Zenoh router answers (ZENOH_ROUTER_CHECK_ATTEMPTS, default 1): \
                               start one with `a2v zenohd` (or rmw_zenohd); until then only \
                               this process's nodes meet";
                    crate::logging::to_stderr(crate::LogLevel::Warn, "a2v.zenoh", msg);
                }
                Ok(Context::Zenoh(session))
            }
        }
    }

    pub fn domain_id(&self) -> u16 {
        match self {
            Context::Dds(dds) => dds.domain_id(),
            Context::Zenoh(zenoh) => zenoh.domain(),
        }
    }

    /// The DDS context, for what reads or writes raw RTPS (bags, benchmarks).
    pub fn dds(&self) -> Result<&ros2_client::Context> {
        match self {
            Context::Dds(dds) => Ok(dds),
            Context::Zenoh(_) => bail!("this needs DDS, and RMW_IMPLEMENTATION is rmw_zenoh_cpp"),
        }
    }
}
