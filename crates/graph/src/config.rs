//! A node's typed configuration: each parameter declared once, in one struct, with its type,
//! default, range or choices and description; read once, after [`crate::Params::resolve`] has
//! checked every value against its declaration. See [`node_config!`](crate::node_config).

use crate::params::{ParamSpec, ParameterValue, Params};

/// A node's parameters as one struct: what it declares, and the values it was started with.
pub trait Config: Sized {
    fn declare() -> Vec<ParamSpec>;
    /// The resolved values; `params` must have been resolved against [`Config::declare`].
    fn read(params: &Params) -> Self;
}

/// A Rust type a parameter is read as, and the ROS 2 parameter type it travels as.
pub trait ParamType: Sized {
    fn to_value(self) -> ParameterValue;
    /// `value` has the declared type: resolving checked it.
    fn from_value(value: &ParameterValue) -> Self;
    /// What the type itself rules out (a count is not negative).
    fn implied_range() -> Option<crate::params::Range> {
        None
    }
}

macro_rules! param_type {
    ($ty:ty, $variant:ident, $to:expr, $from:expr) => {
        impl ParamType for $ty {
            fn to_value(self) -> ParameterValue {
                ParameterValue::$variant($to(self))
            }
            fn from_value(value: &ParameterValue) -> Self {
                match value {
                    ParameterValue::$variant(v) => $from(v),
                    other => unreachable!("a declared {} read as {other:?}", stringify!($ty)),
                }
            }
        }
    };
}
param_type!(bool, Boolean, |v| v, |v: &bool| *v);
param_type!(i64, Integer, |v| v, |v: &i64| *v);
param_type!(f64, Double, |v| v, |v: &f64| *v);
param_type!(String, String, |v| v, |v: &String| v.clone());
param_type!(Vec<String>, StringArray, |v| v, |v: &Vec<String>| v.clone());

impl ParamType for usize {
    fn to_value(self) -> ParameterValue {
        ParameterValue::Integer(i64::try_from(self).unwrap_or(i64::MAX))
    }
    fn from_value(value: &ParameterValue) -> Self {
        usize::try_from(i64::from_value(value)).expect("a count's range starts at 0")
    }
    fn implied_range() -> Option<crate::params::Range> {
        Some(crate::params::Range::Integer(0, i64::MAX))
    }
}

/// Lets a declaration's default be written as its value reads: `"auto"` for a `String`.
pub trait IntoParam<T> {
    fn into_param(self) -> T;
}
impl<T> IntoParam<T> for T {
    fn into_param(self) -> T {
        self
    }
}
impl IntoParam<String> for &str {
    fn into_param(self) -> String {
        self.to_owned()
    }
}

/// Declares a node's configuration struct and its [`Config`] impl from one list of fields,
/// each with its doc comment (the parameter's description, shown by `a2v nodes` and
/// `ros2 param describe`), type, default, and optionally a range or choices:
///
/// ```
/// a2v_graph::node_config! {
///     pub struct Config {
///         /// Frames per second.
///         rate: f64 = 20.0, range(0.1, 1000.0),
///         /// Video format.
///         video: String = "auto", choices("mp4", "gif", "auto"),
///         /// Start again at the end.
///         looped("loop"): bool = true,
///     }
/// }
/// ```
///
/// A field named after a Rust keyword gives its parameter's name in parentheses.
#[macro_export]
macro_rules! node_config {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $(
                $(#[doc = $doc:literal])+
                $field:ident $(($param:literal))? : $ty:ty = $default:expr
                    $(, range($lo:expr, $hi:expr))?
                    $(, choices($($choice:literal),+ $(,)?))?
            ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug)]
        $vis struct $name {
            $( $(#[doc = $doc])+ pub $field: $ty, )+
        }

        impl $crate::config::Config for $name {
            fn declare() -> Vec<$crate::ParamSpec> {
                vec![$(
                    $crate::ParamSpec::typed::<$ty>(
                        $crate::node_config!(@name $field $($param)?),
                        $crate::config::IntoParam::<$ty>::into_param($default),
                        concat!($($doc),+),
                    )
                    $(.range($lo as f64, $hi as f64))?
                    $(.choices(&[$($choice),+]))?
                ),+]
            }

            fn read(params: &$crate::Params) -> Self {
                $name {$(
                    $field: params.get_as::<$ty>($crate::node_config!(@name $field $($param)?)),
                )+}
            }
        }
    };
    (@name $field:ident) => { stringify!($field) };
    (@name $field:ident $param:literal) => { $param };
}

#[cfg(test)]
mod tests {
    use super::Config as _;
    use crate::params::{ParameterValue as P, Params};

    crate::node_config! {
        struct Example {
            /// Frames
            /// per second.
            rate: f64 = 20.0, range(0.5, 100.0),
            /// Frames per clip.
            length: usize = 60, range(1, 1000),
            /// Threads (0: one per core).
            threads: usize = 0,
            /// Video format.
            video: String = "auto", choices("mp4", "gif", "auto"),
            /// Start again at the end.
            looped("loop"): bool = true,
        }
    }

    fn resolve(overrides: &[(&str, P)]) -> anyhow::Result<Example> {
        let overrides: Vec<(String, P)> = overrides
            .iter()
            .map(|(n, v)| ((*n).to_owned(), v.clone()))
            .collect();
        Ok(Example::read(&Params::resolve(
            "/n",
            &Example::declare(),
            &overrides,
        )?))
    }

    #[test]
    fn one_declaration_gives_names_defaults_and_descriptions() {
        let specs = Example::declare();
        let names: Vec<&str> = specs.iter().map(|s| s.name).collect();
        assert_eq!(names, ["rate", "length", "threads", "video", "loop"]);
        assert_eq!(specs[0].description(), "Frames per second.");
        let e = resolve(&[]).unwrap();
        assert_eq!(
            (e.rate, e.length, e.threads, e.video.as_str(), e.looped),
            (20.0, 60, 0, "auto", true)
        );
        let e = resolve(&[("loop", P::Boolean(false)), ("length", P::Integer(5))]).unwrap();
        assert_eq!((e.looped, e.length), (false, 5));
    }

    #[test]
    fn values_out_of_range_or_choice_are_refused_by_name() {
        let err = |o: &[(&str, P)]| format!("{:#}", resolve(o).unwrap_err());
        let e = err(&[("length", P::Integer(0))]);
        assert!(e.contains("'length'") && e.contains("1 to 1000"), "{e}");
        let e = err(&[("rate", P::Double(f64::NAN))]);
        assert!(e.contains("'rate'") && e.contains("0.5 to 100"), "{e}");
        let e = err(&[("threads", P::Integer(-1))]);
        assert!(e.contains("'threads'") && e.contains("at least 0"), "{e}");
        let e = err(&[("video", P::String("avi".into()))]);
        assert!(
            e.contains("'video'") && e.contains("mp4, gif or auto"),
            "{e}"
        );
    }
}
