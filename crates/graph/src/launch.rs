//! ROS 2 YAML launch files: the `launch:` list of `arg`, `node` and `include` entities, read
//! into the nodes to launch (see [`crate::launcher`] for running them).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use anyhow::{bail, Context as _, Result};
use serde::Deserialize;

use crate::args::{absolute_namespace, NodeArgs};
use crate::params::from_yaml;

/// One node as a launch file describes it, substitutions resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct LaunchNode {
    pub exec: String,
    pub name: Option<String>,
    pub args: NodeArgs,
    pub respawn: bool,
    pub respawn_delay: Duration,
    /// `on_exit: shutdown`: when this node ends, the whole launch stops (as launch_ros's
    /// Node(on_exit=Shutdown())).
    pub shutdown_on_exit: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LaunchFile {
    launch: Vec<EntityEntry>,
}

/// One entry of the `launch:` list: a map with exactly one of these keys.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EntityEntry {
    arg: Option<ArgEntity>,
    node: Option<NodeEntity>,
    include: Option<IncludeEntity>,
}

enum Entity {
    Arg(ArgEntity),
    Node(Box<NodeEntity>),
    Include(IncludeEntity),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ArgEntity {
    name: String,
    default: Option<serde_yaml::Value>,
    #[serde(default)]
    description: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeEntity {
    pkg: String,
    exec: String,
    name: Option<String>,
    namespace: Option<String>,
    #[serde(default)]
    param: Vec<ParamEntity>,
    #[serde(default)]
    remap: Vec<RemapEntity>,
    respawn: Option<serde_yaml::Value>,
    respawn_delay: Option<f64>,
    on_exit: Option<String>,
    #[serde(default)]
    output: Option<String>,
    #[serde(default)]
    args: Option<String>,
    /// ROS arguments, as ros2 launch takes them: `ros_args: "--enclave /a2v/avatar"`.
    ros_args: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamEntity {
    name: Option<String>,
    value: Option<serde_yaml::Value>,
    from: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RemapEntity {
    from: String,
    to: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IncludeEntity {
    file: String,
    #[serde(default)]
    arg: Vec<IncludeArg>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IncludeArg {
    name: String,
    value: serde_yaml::Value,
}

/// Reads a launch file with `args` given on the command line (`name:=value`), following includes.
pub fn load(path: &Path, args: &BTreeMap<String, String>) -> Result<Vec<LaunchNode>> {
    let mut nodes = Vec::new();
    load_into(path, args, &mut nodes, 0)?;
    Ok(nodes)
}

fn load_into(
    path: &Path,
    given: &BTreeMap<String, String>,
    out: &mut Vec<LaunchNode>,
    depth: usize,
) -> Result<()> {
    if depth > 16 {
        bail!(
            "{}: includes nest deeper than 16 levels (a cycle?)",
            path.display()
        );
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read launch file {}", path.display()))?;
    let file: LaunchFile =
        serde_yaml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let here = |key: &str| format!("{}, line {}: {key}", path.display(), line_of(&text, key));
    let mut vars = given.clone();
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut declared = Vec::new();
    for (index, entry) in file.launch.into_iter().enumerate() {
        let entity = match (entry.arg, entry.node, entry.include) {
            (Some(a), None, None) => Entity::Arg(a),
            (None, Some(n), None) => Entity::Node(Box::new(n)),
            (None, None, Some(i)) => Entity::Include(i),
            _ => bail!(
                "{}: launch[{index}] must hold exactly one of arg, node, include",
                path.display()
            ),
        };
        match entity {
            Entity::Arg(a) => {
                declared.push(a.name.clone());
                if !vars.contains_key(&a.name) {
                    let Some(default) = a.default else {
                        bail!(
                            "{}: argument '{}' has no default and was not given (pass {}:=VALUE){}",
                            here(&format!("name: {}", a.name)),
                            a.name,
                            a.name,
                            a.description
                                .map(|d| format!("; it is {d}"))
                                .unwrap_or_default()
                        );
                    };
                    let default =
                        substitute(&scalar(&default), &vars).with_context(|| here(&a.name))?;
                    vars.insert(a.name, default);
                }
            }
            Entity::Include(inc) => {
                let file = substitute(&inc.file, &vars).with_context(|| here("include"))?;
                let mut inner = BTreeMap::new();
                for a in inc.arg {
                    inner.insert(
                        a.name,
                        substitute(&scalar(&a.value), &vars).with_context(|| here("include"))?,
                    );
                }
                let target = dir.join(file);
                load_into(&target, &inner, out, depth + 1)
                    .with_context(|| format!("included from {}", path.display()))?;
            }
            Entity::Node(n) => {
                let sub = |s: &str| {
                    substitute(s, &vars).with_context(|| here(&format!("exec: {}", n.exec)))
                };
                if n.pkg != "a2v" && n.pkg != "action2video" {
                    bail!(
                        "{}: package '{}' is not one this launcher runs (use pkg: a2v)",
                        here(&format!("pkg: {}", n.pkg)),
                        n.pkg
                    );
                }
                let mut args = NodeArgs {
                    namespace: absolute_namespace(&sub(n.namespace.as_deref().unwrap_or("/"))?),
                    ..NodeArgs::default()
                };
                args.name = n.name.as_deref().map(sub).transpose()?;
                for p in n.param {
                    match (p.name, p.value, p.from) {
                        (Some(name), Some(value), None) => {
                            let value = substitute_yaml(&value, &vars)
                                .with_context(|| here(&format!("name: {name}")))?;
                            let value = from_yaml(&value)
                                .with_context(|| here(&format!("name: {name}")))?;
                            args.params.push((name, value));
                        }
                        (None, None, Some(from)) => args.params_files.push(dir.join(sub(&from)?)),
                        _ => bail!(
                            "{}: a param needs either name and value, or from",
                            here("param")
                        ),
                    }
                }
                for r in n.remap {
                    args.remaps.push((sub(&r.from)?, sub(&r.to)?));
                }
                if let Some(ros_args) = n.ros_args.as_deref().map(sub).transpose()? {
                    let words = std::iter::once("--ros-args").chain(ros_args.split_whitespace());
                    let (more, _) = NodeArgs::parse(&words.collect::<Vec<_>>())
                        .with_context(|| here("ros_args"))?;
                    args.extend(more);
                }
                let respawn = match n
                    .respawn
                    .map(|v| substitute(&scalar(&v), &vars))
                    .transpose()?
                    .as_deref()
                {
                    None | Some("false") | Some("False") => false,
                    Some("true") | Some("True") => true,
                    Some(other) => bail!(
                        "{}: respawn must be true or false, got {other:?}",
                        here("respawn")
                    ),
                };
                let shutdown_on_exit = match n.on_exit.as_deref().map(sub).transpose()?.as_deref() {
                    None => false,
                    Some("shutdown") => true,
                    Some(other) => bail!(
                        "{}: on_exit {other:?}: only shutdown is supported",
                        here("on_exit")
                    ),
                };
                // `output` (screen/log) and `args` (extra command-line arguments) are accepted for
                // compatibility with ros2 launch files; a2v nodes log to stderr and take none.
                let _ = (n.output, n.args);
                out.push(LaunchNode {
                    exec: sub(&n.exec)?,
                    name: args.name.clone(),
                    args,
                    respawn,
                    respawn_delay: Duration::from_secs_f64(n.respawn_delay.unwrap_or(1.0).max(0.0)),
                    shutdown_on_exit,
                });
            }
        }
    }
    // ros2 launch takes any name:=value; a misspelt argument would leave its default in force.
    let undeclared: Vec<&str> = given
        .keys()
        .filter(|k| !declared.contains(k))
        .map(String::as_str)
        .collect();
    if !undeclared.is_empty() {
        bail!(
            "{} declares no argument {} (it declares: {})",
            path.display(),
            undeclared.join(", "),
            declared.join(", ")
        );
    }
    Ok(())
}

fn scalar(v: &serde_yaml::Value) -> String {
    match v {
        serde_yaml::Value::String(s) => s.clone(),
        other => serde_yaml::to_string(other)
            .unwrap_or_default()
            .trim()
            .to_owned(),
    }
}

fn substitute_yaml(
    v: &serde_yaml::Value,
    vars: &BTreeMap<String, String>,
) -> Result<serde_yaml::Value> {
    Ok(match v {
        // A whole-string substitution is re-read as YAML, so `$(var rate)` can be a number.
        serde_yaml::Value::String(s) if s.contains("$(") => {
            let text = substitute(s, vars)?;
            serde_yaml::from_str(&text).unwrap_or(serde_yaml::Value::String(text))
        }
        serde_yaml::Value::Sequence(items) => serde_yaml::Value::Sequence(
            items
                .iter()
                .map(|i| substitute_yaml(i, vars))
                .collect::<Result<_>>()?,
        ),
        other => other.clone(),
    })
}

/// Expands `$(var NAME)` and `$(env NAME [default])`.
pub fn substitute(text: &str, vars: &BTreeMap<String, String>) -> Result<String> {
    let mut out = String::new();
    let mut rest = text;
    while let Some(start) = rest.find("$(") {
        out.push_str(&rest[..start]);
        let end = rest[start..]
            .find(')')
            .with_context(|| format!("unclosed substitution in {text:?}"))?
            + start;
        let inner: Vec<&str> = rest[start + 2..end].split_whitespace().collect();
        match inner.as_slice() {
            ["var", name] => out.push_str(vars.get(*name).with_context(|| {
                format!(
                    "$(var {name}) names no argument (known: {})",
                    vars.keys().cloned().collect::<Vec<_>>().join(", ")
                )
            })?),
            ["env", name] => out.push_str(
                &std::env::var(name)
                    .with_context(|| format!("$(env {name}): the variable is not set"))?,
            ),
            ["env", name, default] => {
                out.push_str(&std::env::var(name).unwrap_or_else(|_| default.to_string()));
            }
            _ => bail!(
                "unsupported substitution $({}) (supported: var, env)",
                inner.join(" ")
            ),
        }
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .map(|i| i + 1)
        .unwrap_or(0)
}

#[cfg(test)]
mod tests;
