//! What configures one node: name, namespace, parameters, remappings and log level, from
//! `--ros-args ...` on a command line or from a launch file.

use std::path::PathBuf;

use anyhow::{bail, Context as _, Result};

use crate::params::{parse_value, ParameterValue};

/// Everything that configures one node instance, in the order rcl applies it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeArgs {
    /// Overrides the node's default name (`__node:=`).
    pub name: Option<String>,
    /// Namespace, absolute (`__ns:=`); empty means `/`.
    pub namespace: String,
    /// Params files, read before the single parameters.
    pub params_files: Vec<PathBuf>,
    /// `name:=value` parameters, in the order given (later wins).
    pub params: Vec<(String, ParameterValue)>,
    /// Topic remappings `from:=to`.
    pub remaps: Vec<(String, String)>,
    pub log_level: Option<LogLevel>,
    /// The SROS2 enclave whose keys the node's participant uses (`--enclave`).
    pub enclave: Option<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    Debug = 10,
    Info = 20,
    Warn = 30,
    Error = 40,
    Fatal = 50,
}

impl std::str::FromStr for LogLevel {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s.to_ascii_lowercase().as_str() {
            "debug" => LogLevel::Debug,
            "info" => LogLevel::Info,
            "warn" | "warning" => LogLevel::Warn,
            "error" => LogLevel::Error,
            "fatal" => LogLevel::Fatal,
            _ => bail!("unknown log level {s:?}: expected debug, info, warn, error or fatal"),
        })
    }
}

impl NodeArgs {
    /// These arguments followed by `more`, as if given after them on one command line.
    pub fn extend(&mut self, more: NodeArgs) {
        self.name = more.name.or(self.name.take());
        if !more.namespace.is_empty() {
            self.namespace = more.namespace;
        }
        self.params_files.extend(more.params_files);
        self.params.extend(more.params);
        self.remaps.extend(more.remaps);
        self.log_level = more.log_level.or(self.log_level);
        self.enclave = more.enclave.or(self.enclave.take());
    }

    /// Parses the arguments of a node command line. Everything between `--ros-args` and `--`
    /// (or the end) is a ROS argument; other arguments are returned for the caller.
    pub fn parse<S: AsRef<str>>(args: &[S]) -> Result<(NodeArgs, Vec<String>)> {
        let mut out = NodeArgs::default();
        let mut rest = Vec::new();
        let mut in_ros = false;
        let mut it = args.iter().map(AsRef::as_ref);
        while let Some(arg) = it.next() {
            if arg == "--ros-args" {
                in_ros = true;
                continue;
            }
            if !in_ros {
                rest.push(arg.to_owned());
                continue;
            }
            let mut value = |flag: &str| {
                it.next()
                    .map(str::to_owned)
                    .with_context(|| format!("{flag} needs a value"))
            };
            match arg {
                "--" => in_ros = false,
                "-p" | "--param" => out.push_param(&value(arg)?)?,
                "-r" | "--remap" => out.push_remap(&value(arg)?)?,
                "--params-file" => out.params_files.push(value(arg)?.into()),
                "--log-level" => {
                    let v = value(arg)?;
                    // rcl also takes `logger:=level`; one process-wide level is all we keep.
                    out.log_level = Some(v.rsplit(":=").next().unwrap_or(&v).parse()?);
                }
                "-e" | "--enclave" => out.enclave = Some(value(arg)?),
                other => bail!("unknown ROS argument {other:?} (known: -p, -r, --params-file, --log-level, -e/--enclave, --)"),
            }
        }
        Ok((out, rest))
    }

    fn push_param(&mut self, rule: &str) -> Result<()> {
        let (name, value) = rule
            .split_once(":=")
            .with_context(|| format!("parameter {rule:?} must be name:=value"))?;
        if name.is_empty() {
            bail!("parameter {rule:?} has no name");
        }
        self.params.push((name.to_owned(), parse_value(value)?));
        Ok(())
    }

    fn push_remap(&mut self, rule: &str) -> Result<()> {
        let (from, to) = rule
            .split_once(":=")
            .with_context(|| format!("remapping {rule:?} must be from:=to"))?;
        // `node_name:from:=to` targets one node; in a single-node command line it is that node.
        let from = from.rsplit(':').next().unwrap_or(from);
        match from {
            "__node" | "__name" => self.name = Some(to.to_owned()),
            "__ns" => self.namespace = absolute_namespace(to),
            _ if from.is_empty() || to.is_empty() => bail!("remapping {rule:?} has an empty side"),
            _ => self.remaps.push((from.to_owned(), to.to_owned())),
        }
        Ok(())
    }
}

pub fn absolute_namespace(ns: &str) -> String {
    let trimmed = ns.trim_matches('/');
    if trimmed.is_empty() {
        "/".into()
    } else {
        format!("/{trimmed}")
    }
}

/// Resolves a topic name as rcl does: absolute names stay, `~/x` is private to the node,
/// relative names go under the namespace.
pub fn resolve_name(name: &str, namespace: &str, node_name: &str) -> String {
    let ns = absolute_namespace(namespace);
    let join = |a: &str, b: &str| {
        if a == "/" {
            format!("/{b}")
        } else {
            format!("{a}/{b}")
        }
    };
    if name.starts_with('/') {
        name.to_owned()
    } else if let Some(private) = name.strip_prefix("~/") {
        join(&join(&ns, node_name), private)
    } else if name == "~" {
        join(&ns, node_name)
    } else {
        join(&ns, name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_ros_args_command_line() {
        let (args, rest) = NodeArgs::parse(&[
            "--verbose",
            "--ros-args",
            "-p",
            "rate:=30",
            "--param",
            "action:=run",
            "-r",
            "joint_states:=/walk/js",
            "-r",
            "__ns:=/walk",
            "-r",
            "__node:=gen",
            "--params-file",
            "p.yaml",
            "--log-level",
            "debug",
            "--",
            "x",
        ])
        .unwrap();
        assert_eq!(rest, ["--verbose", "x"]);
        assert_eq!(args.name.as_deref(), Some("gen"));
        assert_eq!(args.namespace, "/walk");
        assert_eq!(
            args.params,
            [
                ("rate".into(), ParameterValue::Integer(30)),
                ("action".into(), ParameterValue::String("run".into()))
            ]
        );
        assert_eq!(
            args.remaps,
            [("joint_states".to_string(), "/walk/js".to_string())]
        );
        assert_eq!(args.params_files, [PathBuf::from("p.yaml")]);
        assert_eq!(args.log_level, Some(LogLevel::Debug));
    }

    #[test]
    fn bad_arguments_are_named() {
        assert!(NodeArgs::parse(&["--ros-args", "-p", "rate"])
            .unwrap_err()
            .to_string()
            .contains("name:=value"));
        assert!(NodeArgs::parse(&["--ros-args", "-x"])
            .unwrap_err()
            .to_string()
            .contains("\"-x\""));
        assert!(NodeArgs::parse(&["--ros-args", "-p"])
            .unwrap_err()
            .to_string()
            .contains("-p needs a value"));
    }

    #[test]
    fn names_resolve_like_rcl() {
        assert_eq!(
            resolve_name("joint_states", "/walk", "gen"),
            "/walk/joint_states"
        );
        assert_eq!(resolve_name("/tf", "/walk", "gen"), "/tf");
        assert_eq!(resolve_name("~/status", "/", "gen"), "/gen/status");
        assert_eq!(resolve_name("image", "", "cam"), "/image");
    }
}
