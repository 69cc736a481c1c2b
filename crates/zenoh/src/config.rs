//! Session and router configurations as rmw_zenoh reads them: a JSON5 file named by
//! `ZENOH_SESSION_CONFIG_URI` (or `ZENOH_ROUTER_CONFIG_URI` for a router), else rmw_zenoh's
//! defaults, then `ZENOH_CONFIG_OVERRIDE`'s `key=value;…` on top.
//!
//! The defaults are rmw_zenoh's but for where the router listens: a session is a peer that
//! connects to the router at tcp/localhost:7447 and to the peers it gossips about, with
//! multicast scouting off; the router listens on the loopback (rmw_zenohd: every interface),
//! as nothing of this project leaves the machine unless a user asks.

use anyhow::{Context as _, Result};
use zenoh::Config;

/// Where sessions find the router unless configured otherwise.
pub const ROUTER_ENDPOINT: &str = "tcp/localhost:7447";

const SESSION_DEFAULTS: &str = r#"{
  mode: "peer",
  connect: { endpoints: ["tcp/localhost:7447"] },
  listen: { endpoints: ["tcp/localhost:0"] },
  scouting: {
    multicast: { enabled: false },
    gossip: { enabled: true, multihop: false, autoconnect: { router: [], peer: ["router", "peer"] } },
  },
  timestamping: { enabled: { router: true, peer: true, client: false } },
  queries_default_timeout: 600000,
}"#;

const ROUTER_DEFAULTS: &str = r#"{
  mode: "router",
  listen: { endpoints: ["tcp/localhost:7447"] },
  scouting: {
    multicast: { enabled: false },
    gossip: { enabled: true, multihop: false, autoconnect: { router: [], peer: ["router", "peer"] } },
  },
  timestamping: { enabled: { router: true, peer: true, client: false } },
}"#;

pub fn session_from_env() -> Result<Config> {
    session_from_vars(|n| std::env::var(n).ok())
}

/// [`session_from_env`] from a variable lookup, so that tests need not touch the process env.
pub fn session_from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Config> {
    from_vars(SESSION_DEFAULTS, "ZENOH_SESSION_CONFIG_URI", var)
}

/// How many times a node looks for its router before it goes on without (rmw_zenoh's
/// `ZENOH_ROUTER_CHECK_ATTEMPTS`, default 1; 0: until one answers; below 0: it does not look).
pub fn router_check_attempts(var: impl Fn(&str) -> Option<String>) -> Result<i64> {
    match var("ZENOH_ROUTER_CHECK_ATTEMPTS").filter(|v| !v.trim().is_empty()) {
        None => Ok(1),
        Some(v) => v
            .trim()
            .parse()
            .with_context(|| format!("ZENOH_ROUTER_CHECK_ATTEMPTS={v:?} is not a whole number")),
    }
}

pub fn router_from_env() -> Result<Config> {
    from_vars(ROUTER_DEFAULTS, "ZENOH_ROUTER_CONFIG_URI", |n| {
        std::env::var(n).ok()
    })
}

fn from_vars(
    defaults: &str,
    file_var: &str,
    var: impl Fn(&str) -> Option<String>,
) -> Result<Config> {
    let mut config = match var(file_var).filter(|v| !v.trim().is_empty()) {
        Some(path) => Config::from_file(path.trim())
            .map_err(|e| anyhow::anyhow!("{file_var}={path:?}: {e}"))?,
        None => Config::from_json5(defaults).map_err(|e| anyhow::anyhow!("{e}"))?,
    };
    for entry in var("ZENOH_CONFIG_OVERRIDE")
        .unwrap_or_default()
        .split(';')
        .map(str::trim)
        .filter(|e| !e.is_empty())
    {
        let (key, value) = entry
            .split_once('=')
            .with_context(|| format!("ZENOH_CONFIG_OVERRIDE: {entry:?} is not key=value"))?;
        config
            .insert_json5(key.trim(), value.trim())
            .map_err(|e| anyhow::anyhow!("ZENOH_CONFIG_OVERRIDE: {entry:?}: {e}"))?;
    }
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session(vars: &[(&str, &str)]) -> Result<Config> {
        from_vars(SESSION_DEFAULTS, "ZENOH_SESSION_CONFIG_URI", |n| {
            vars.iter()
                .find(|(k, _)| *k == n)
                .map(|(_, v)| v.to_string())
        })
    }

    #[test]
    fn defaults_connect_to_the_router_on_this_host() {
        let config = session(&[]).unwrap();
        assert_eq!(config.get_json("mode").unwrap(), "\"peer\"");
        assert_eq!(
            config.get_json("connect/endpoints").unwrap(),
            format!("[\"{ROUTER_ENDPOINT}\"]")
        );
        assert_eq!(
            config.get_json("scouting/multicast/enabled").unwrap(),
            "false"
        );
    }

    #[test]
    fn router_check_attempts_default_to_one_and_bad_ones_are_named() {
        let lookup = |value: &'static str| move |_: &str| Some(value.to_owned());
        assert_eq!(router_check_attempts(|_| None).unwrap(), 1);
        assert_eq!(router_check_attempts(lookup("-1")).unwrap(), -1);
        let bad = router_check_attempts(lookup("often")).unwrap_err();
        assert!(
            bad.to_string()
                .contains("ZENOH_ROUTER_CHECK_ATTEMPTS=\"often\""),
            "{bad}"
        );
    }

    #[test]
    fn overrides_apply_on_top_and_bad_ones_are_named() {
        let config = session(&[(
            "ZENOH_CONFIG_OVERRIDE",
            "mode=\"client\"; connect/endpoints=[\"tcp/10.0.0.1:7447\"]",
        )])
        .unwrap();
        assert_eq!(config.get_json("mode").unwrap(), "\"client\"");
        assert_eq!(
            config.get_json("connect/endpoints").unwrap(),
            "[\"tcp/10.0.0.1:7447\"]"
        );
        let err = session(&[("ZENOH_CONFIG_OVERRIDE", "mode")]).unwrap_err();
        assert!(
            err.to_string().contains("\"mode\" is not key=value"),
            "{err}"
        );
        let err = session(&[("ZENOH_SESSION_CONFIG_URI", "/nonexistent.json5")]).unwrap_err();
        assert!(err.to_string().contains("/nonexistent.json5"), "{err}");
    }
}
