//! Node parameters: declarations with types, defaults and descriptions, and their values from
//! a ROS 2 params YAML file, a launch file or `-p name:=value`, checked against the
//! declarations with errors that name the parameter, the node and what was expected.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{bail, Context as _, Result};
pub use ros2_client::parameters::ParameterValue;

/// One declared parameter.
#[derive(Clone, Debug)]
pub struct ParamSpec {
    pub name: &'static str,
    pub default: ParameterValue,
    description: String,
    pub range: Option<Range>,
    /// The values a string may take (empty: any).
    pub choices: &'static [&'static str],
}

/// The closed interval a number must lie in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    Integer(i64, i64),
    Double(f64, f64),
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Range::Integer(lo, i64::MAX) => write!(f, "at least {lo}"),
            Range::Integer(lo, hi) => write!(f, "{lo} to {hi}"),
            Range::Double(lo, f64::INFINITY) => write!(f, "at least {lo}"),
            Range::Double(lo, hi) => write!(f, "{lo} to {hi}"),
        }
    }
}

impl ParamSpec {
    pub fn new(name: &'static str, default: impl Into<Value>, description: &str) -> Self {
        ParamSpec {
            name,
            default: default.into().0,
            // Doc comments arrive as lines with their leading spaces.
            description: description.split_whitespace().collect::<Vec<_>>().join(" "),
            range: None,
            choices: &[],
        }
    }

    /// A parameter read as `T`, with the range `T` implies.
    pub fn typed<T: crate::config::ParamType>(
        name: &'static str,
        default: T,
        description: &str,
    ) -> Self {
        ParamSpec {
            range: T::implied_range(),
            ..ParamSpec::new(name, Value(default.to_value()), description)
        }
    }

    /// Values must lie in `lo..=hi` (integers for an integer parameter).
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some(match self.default {
            ParameterValue::Integer(_) => Range::Integer(lo as i64, hi as i64),
            _ => Range::Double(lo, hi),
        });
        self
    }

    pub fn choices(mut self, choices: &'static [&'static str]) -> Self {
        self.choices = choices;
        self
    }

    pub fn description(&self) -> &str {
        &self.description
    }

    /// What a value must be beyond its type, in words (empty: nothing).
    pub fn constraints(&self) -> String {
        match (self.range, self.choices) {
            (Some(range), _) => range.to_string(),
            (None, []) => String::new(),
            (None, choices) => one_of(choices),
        }
    }

    fn check(&self, value: &ParameterValue) -> Result<()> {
        let fits = match (self.range, value) {
            (Some(Range::Integer(lo, hi)), ParameterValue::Integer(v)) => (lo..=hi).contains(v),
            (Some(Range::Double(lo, hi)), ParameterValue::Double(v)) => (lo..=hi).contains(v),
            _ => true,
        };
        if !fits {
            bail!(
                "{} is out of range: expects {}",
                show(value),
                self.constraints()
            );
        }
        if let (ParameterValue::String(s), [_, ..]) = (value, self.choices) {
            if !self.choices.contains(&s.as_str()) {
                bail!(
                    "{s:?} is not one of its values: expects {}",
                    one_of(self.choices)
                );
            }
        }
        Ok(())
    }
}

fn one_of(choices: &[&str]) -> String {
    match choices {
        [] => String::new(),
        [one] => (*one).to_owned(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}

/// Conversion helper so declarations read `ParamSpec::new("rate", 20.0, "...")`.
pub struct Value(pub ParameterValue);
impl From<bool> for Value {
    fn from(v: bool) -> Self {
        Value(ParameterValue::Boolean(v))
    }
}
impl From<i64> for Value {
    fn from(v: i64) -> Self {
        Value(ParameterValue::Integer(v))
    }
}
impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Value(ParameterValue::Double(v))
    }
}
impl From<&str> for Value {
    fn from(v: &str) -> Self {
        Value(ParameterValue::String(v.into()))
    }
}
impl From<Vec<String>> for Value {
    fn from(v: Vec<String>) -> Self {
        Value(ParameterValue::StringArray(v))
    }
}

/// The resolved parameters of one node.
#[derive(Clone, Debug, Default)]
pub struct Params {
    values: BTreeMap<String, ParameterValue>,
}

impl Params {
    /// Defaults from `specs`, overridden in order by `overrides`; every override must name a
    /// declared parameter and have its type (an integer is accepted for a double).
    pub fn resolve(
        node: &str,
        specs: &[ParamSpec],
        overrides: &[(String, ParameterValue)],
    ) -> Result<Self> {
        let mut values: BTreeMap<String, ParameterValue> = specs
            .iter()
            .map(|s| (s.name.to_owned(), s.default.clone()))
            .collect();
        for (name, value) in overrides {
            let Some(spec) = specs.iter().find(|s| s.name == name) else {
                let known: Vec<&str> = specs.iter().map(|s| s.name).collect();
                bail!(
                    "node {node} has no parameter '{name}' (it declares: {})",
                    if known.is_empty() {
                        "none".into()
                    } else {
                        known.join(", ")
                    }
                );
            };
            let value = coerce(value.clone(), &spec.default)
                .and_then(|v| spec.check(&v).map(|()| v))
                .with_context(|| format!("parameter '{name}' of node {node}"))?;
            values.insert(name.clone(), value);
        }
        Ok(Params { values })
    }

    pub fn iter(&self) -> impl Iterator<Item = (&str, &ParameterValue)> {
        self.values.iter().map(|(k, v)| (k.as_str(), v))
    }

    pub fn get(&self, name: &str) -> Option<&ParameterValue> {
        self.values.get(name)
    }

    /// The value of a declared parameter, read as its declared type.
    pub fn get_as<T: crate::config::ParamType>(&self, name: &str) -> T {
        match self.values.get(name) {
            Some(value) => T::from_value(value),
            None => panic!("parameter '{name}' is not declared"),
        }
    }
}

pub fn type_name(v: &ParameterValue) -> &'static str {
    match v {
        ParameterValue::NotSet => "not set",
        ParameterValue::Boolean(_) => "bool",
        ParameterValue::Integer(_) => "integer",
        ParameterValue::Double(_) => "double",
        ParameterValue::String(_) => "string",
        ParameterValue::ByteArray(_) => "byte array",
        ParameterValue::BooleanArray(_) => "bool array",
        ParameterValue::IntegerArray(_) => "integer array",
        ParameterValue::DoubleArray(_) => "double array",
        ParameterValue::StringArray(_) => "string array",
    }
}

fn coerce(value: ParameterValue, like: &ParameterValue) -> Result<ParameterValue> {
    use ParameterValue as P;
    Ok(match (value, like) {
        (P::Integer(i), P::Double(_)) => P::Double(i as f64),
        (P::IntegerArray(a), P::DoubleArray(_)) => {
            P::DoubleArray(a.into_iter().map(|i| i as f64).collect())
        }
        (v, l) if std::mem::discriminant(&v) == std::mem::discriminant(l) => v,
        (v, l) => bail!(
            "expects {}, got {} {}",
            type_name(l),
            type_name(&v),
            show(&v)
        ),
    })
}

fn show(v: &ParameterValue) -> String {
    match v {
        ParameterValue::String(s) => format!("{s:?}"),
        other => format!("{other:?}"),
    }
}

/// A value as ROS 2 reads one from the command line or YAML: `true`, `3`, `2.5`, `[a, b]`, text.
pub fn parse_value(text: &str) -> Result<ParameterValue> {
    let yaml: serde_yaml::Value =
        serde_yaml::from_str(text).unwrap_or_else(|_| serde_yaml::Value::String(text.into()));
    from_yaml(&yaml).with_context(|| format!("cannot read {text:?} as a parameter value"))
}

/// A parameter value from a YAML node.
pub fn from_yaml(v: &serde_yaml::Value) -> Result<ParameterValue> {
    use serde_yaml::Value as Y;
    use ParameterValue as P;
    Ok(match v {
        Y::Bool(b) => P::Boolean(*b),
        Y::Number(n) if n.is_i64() => P::Integer(n.as_i64().unwrap()),
        Y::Number(n) => P::Double(n.as_f64().unwrap_or(f64::NAN)),
        Y::String(s) => P::String(s.clone()),
        Y::Null => P::String(String::new()),
        Y::Sequence(items) => {
            let values = items.iter().map(from_yaml).collect::<Result<Vec<_>>>()?;
            let all = |f: fn(&P) -> bool| values.iter().all(f);
            if values.is_empty() {
                P::StringArray(vec![])
            } else if all(|v| matches!(v, P::Boolean(_))) {
                P::BooleanArray(
                    values
                        .into_iter()
                        .map(|v| matches!(v, P::Boolean(true)))
                        .collect(),
                )
            } else if all(|v| matches!(v, P::Integer(_))) {
                P::IntegerArray(
                    values
                        .into_iter()
                        .map(|v| if let P::Integer(i) = v { i } else { 0 })
                        .collect(),
                )
            } else if all(|v| matches!(v, P::Integer(_) | P::Double(_))) {
                P::DoubleArray(
                    values
                        .into_iter()
                        .map(|v| match v {
                            P::Integer(i) => i as f64,
                            P::Double(d) => d,
                            _ => 0.0,
                        })
                        .collect(),
                )
            } else if all(|v| matches!(v, P::String(_))) {
                P::StringArray(
                    values
                        .into_iter()
                        .map(|v| {
                            if let P::String(s) = v {
                                s
                            } else {
                                String::new()
                            }
                        })
                        .collect(),
                )
            } else {
                bail!("an array must hold values of one type")
            }
        }
        Y::Mapping(_) | Y::Tagged(_) => bail!("a parameter value cannot be a mapping"),
    })
}

/// The parameters a ROS 2 params file sets for `node_fqn` (e.g. `/walk/motion_generator`):
/// sections keyed by the node's full name, its base name, or a `/**` wildcard, each with a
/// `ros__parameters` map whose nested keys join with dots.
pub fn from_params_file(path: &Path, node_fqn: &str) -> Result<Vec<(String, ParameterValue)>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read params file {}", path.display()))?;
    let doc: serde_yaml::Value = serde_yaml::from_str(&text)
        .with_context(|| format!("params file {} is not valid YAML", path.display()))?;
    let Some(sections) = doc.as_mapping() else {
        bail!(
            "params file {}: the top level must map node names to parameters",
            path.display()
        )
    };
    let base = node_fqn.rsplit('/').next().unwrap_or(node_fqn);
    let mut out = Vec::new();
    let keys: Vec<&str> = sections
        .keys()
        .map(|k| k.as_str().unwrap_or_default())
        .collect();
    // rclcpp passes over such a file in silence; it is most often a file for another node.
    if !keys.iter().any(|k| node_pattern_matches(k, node_fqn, base)) {
        bail!(
            "params file {} has parameters for {}, none for {node_fqn}",
            path.display(),
            keys.join(", ")
        );
    }
    for (key, section) in sections {
        let key = key.as_str().unwrap_or_default();
        if !node_pattern_matches(key, node_fqn, base) {
            continue;
        }
        let Some(params) = section.get("ros__parameters") else {
            bail!(
                "params file {}: section '{key}' has no 'ros__parameters'",
                path.display()
            );
        };
        flatten(params, "", &mut out)
            .with_context(|| format!("params file {}, section '{key}'", path.display()))?;
    }
    Ok(out)
}

fn node_pattern_matches(pattern: &str, fqn: &str, base: &str) -> bool {
    let pattern = pattern.trim_end_matches('/');
    if pattern == "/**"
        || pattern == "**"
        || pattern == fqn
        || pattern == base
        || pattern.trim_start_matches('/') == fqn.trim_start_matches('/')
    {
        return true;
    }
    // `/**/name` matches the node in any namespace; `/ns/*` any node directly in /ns.
    if let Some(name) = pattern.strip_prefix("/**/") {
        return name == base;
    }
    if let Some(ns) = pattern.strip_suffix("/*") {
        return fqn
            .rsplit_once('/')
            .map(|(n, _)| if n.is_empty() { "/" } else { n })
            == Some(if ns.is_empty() { "/" } else { ns });
    }
    false
}

fn flatten(
    v: &serde_yaml::Value,
    prefix: &str,
    out: &mut Vec<(String, ParameterValue)>,
) -> Result<()> {
    match v.as_mapping() {
        Some(map) => {
            for (k, child) in map {
                let k = k.as_str().map(str::to_owned).unwrap_or_else(|| {
                    serde_yaml::to_string(k)
                        .unwrap_or_default()
                        .trim()
                        .to_owned()
                });
                let name = if prefix.is_empty() {
                    k
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(child, &name, out)?;
            }
            Ok(())
        }
        None => {
            out.push((
                prefix.to_owned(),
                from_yaml(v).with_context(|| format!("parameter '{prefix}'"))?,
            ));
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ParameterValue as P;

    fn specs() -> Vec<ParamSpec> {
        vec![
            ParamSpec::new("rate", 20.0, "Hz"),
            ParamSpec::new("action", "walk", ""),
            ParamSpec::new("loop", true, ""),
            ParamSpec::new("seed", 0i64, ""),
        ]
    }

    #[test]
    fn values_parse_like_ros() {
        assert_eq!(parse_value("true").unwrap(), P::Boolean(true));
        assert_eq!(parse_value("3").unwrap(), P::Integer(3));
        assert_eq!(parse_value("2.5").unwrap(), P::Double(2.5));
        assert_eq!(
            parse_value("[1, 2.5]").unwrap(),
            P::DoubleArray(vec![1.0, 2.5])
        );
        assert_eq!(parse_value("walk").unwrap(), P::String("walk".into()));
        assert_eq!(parse_value("a: [").unwrap(), P::String("a: [".into()));
    }

    #[test]
    fn overrides_are_checked_against_declarations() {
        let p = Params::resolve(
            "/g",
            &specs(),
            &[
                ("rate".into(), P::Integer(30)),
                ("action".into(), P::String("run".into())),
            ],
        )
        .unwrap();
        assert_eq!(
            (
                p.get_as::<f64>("rate"),
                p.get_as::<String>("action"),
                p.get_as::<bool>("loop")
            ),
            (30.0, "run".to_owned(), true)
        );
        let unknown = Params::resolve("/g", &specs(), &[("speed".into(), P::Integer(1))])
            .unwrap_err()
            .to_string();
        assert!(
            unknown.contains("'speed'") && unknown.contains("rate, action, loop, seed"),
            "{unknown}"
        );
        let wrong = format!(
            "{:#}",
            Params::resolve("/g", &specs(), &[("seed".into(), P::String("x".into()))]).unwrap_err()
        );
        assert!(
            wrong.contains("'seed'") && wrong.contains("expects integer, got string \"x\""),
            "{wrong}"
        );
    }

    #[test]
    fn params_file_sections_match_like_rcl() {
        let dir = std::env::temp_dir().join(format!("a2v-params-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.yaml");
        std::fs::write(&path, "/**:\n  ros__parameters:\n    rate: 10.0\n/walk/gen:\n  ros__parameters:\n    action: walk\n    model: {path: m.safetensors}\nother:\n  ros__parameters:\n    rate: 99.0\n").unwrap();
        let got = from_params_file(&path, "/walk/gen").unwrap();
        assert_eq!(
            got,
            vec![
                ("rate".into(), P::Double(10.0)),
                ("action".into(), P::String("walk".into())),
                ("model.path".into(), P::String("m.safetensors".into()))
            ]
        );
        std::fs::write(&path, "gen:\n  rate: 1\n").unwrap();
        assert!(
            format!("{:#}", from_params_file(&path, "/gen").unwrap_err())
                .contains("no 'ros__parameters'")
        );
        std::fs::write(&path, "renderer:\n  ros__parameters:\n    width: 3\n").unwrap();
        let wrong = format!("{:#}", from_params_file(&path, "/gen").unwrap_err());
        assert!(
            wrong.contains("parameters for renderer, none for /gen"),
            "{wrong}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
