//! The launcher's tests: YAML launch files, arguments, includes, errors that name the place.

use super::*;
use crate::launcher::{check_params, to_ros_args, NodeKind};
use crate::params::ParamSpec;
use crate::ParameterValue as P;
use std::path::PathBuf;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn tmp(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("a2v-launch-{tag}-{}", std::process::id()))
}

#[test]
fn reads_nodes_args_includes_and_substitutions() {
    let dir = tmp("ok");
    write(&dir, "inner.launch.yaml", "launch:\n- arg: {name: ns}\n- node:\n    pkg: a2v\n    exec: player\n    namespace: $(var ns)\n    param:\n    - {name: rate, value: 2}\n    on_exit: shutdown\n");
    let main = write(
        &dir,
        "main.launch.yaml",
        "launch:\n- arg: {name: out, default: bags/demo}\n- arg: {name: rate, default: '30.0'}\n- node:\n    pkg: a2v\n    exec: recorder\n    name: rec\n    respawn: 'true'\n    param:\n    - {name: output, value: $(var out)}\n    - {name: duration, value: $(var rate)}\n    - {name: topics, value: [/a, /b]}\n    remap:\n    - {from: x, to: /y}\n- include:\n    file: inner.launch.yaml\n    arg:\n    - {name: ns, value: walk}\n",
    );
    let nodes = load(&main, &BTreeMap::from([("out".into(), "elsewhere".into())])).unwrap();
    assert_eq!(nodes.len(), 2);
    assert_eq!(nodes[0].name.as_deref(), Some("rec"));
    assert!(nodes[0].respawn);
    assert_eq!(
        nodes[0].args.params[0],
        ("output".into(), P::String("elsewhere".into()))
    );
    assert_eq!(
        nodes[0].args.params[1],
        ("duration".into(), P::Double(30.0))
    );
    assert_eq!(
        nodes[0].args.params[2],
        (
            "topics".into(),
            P::StringArray(vec!["/a".into(), "/b".into()])
        )
    );
    assert_eq!(nodes[0].args.remaps, [("x".to_string(), "/y".to_string())]);
    assert_eq!(
        (nodes[1].exec.as_str(), nodes[1].args.namespace.as_str()),
        ("player", "/walk")
    );
    assert!(nodes[1].shutdown_on_exit && !nodes[0].shutdown_on_exit);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_name_file_line_and_key() {
    let dir = tmp("bad");
    let f = write(
        &dir,
        "bad.launch.yaml",
        "launch:\n- node:\n    pkg: a2v\n    exec: recorder\n    paramz: []\n",
    );
    let e = format!("{:#}", load(&f, &BTreeMap::new()).unwrap_err());
    assert!(
        e.contains("bad.launch.yaml") && e.contains("paramz") && e.contains("line 5"),
        "{e}"
    );
    let f = write(
        &dir,
        "var.launch.yaml",
        "launch:\n- node:\n    pkg: a2v\n    exec: $(var nope)\n",
    );
    let e = format!("{:#}", load(&f, &BTreeMap::new()).unwrap_err());
    assert!(e.contains("line 4") && e.contains("$(var nope)"), "{e}");
    let f = write(
        &dir,
        "exit.launch.yaml",
        "launch:\n- node:\n    pkg: a2v\n    exec: recorder\n    on_exit: restart\n",
    );
    let e = format!("{:#}", load(&f, &BTreeMap::new()).unwrap_err());
    assert!(
        e.contains("on_exit \"restart\"") && e.contains("line 5"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_parameter_stops_the_launch_before_any_node_starts() {
    fn recorder_params() -> Vec<ParamSpec> {
        vec![ParamSpec::new("output", "bag", "bag folder")]
    }
    let kinds = [NodeKind {
        exec: "recorder",
        description: "",
        params: recorder_params,
        configure: |_| Box::pin(async { panic!("checking configures no node") }),
    }];
    let dir = tmp("params");
    let good = write(&dir, "good.launch.yaml", "launch:\n- node:\n    pkg: a2v\n    exec: recorder\n    param:\n    - {name: output, value: b}\n");
    check_params(&kinds, &load(&good, &BTreeMap::new()).unwrap()).unwrap();
    let bad = write(&dir, "bad.launch.yaml", "launch:\n- node:\n    pkg: a2v\n    exec: recorder\n    name: rec\n    param:\n    - {name: outptu, value: b}\n");
    let e = format!(
        "{:#}",
        check_params(&kinds, &load(&bad, &BTreeMap::new()).unwrap()).unwrap_err()
    );
    assert!(
        e.contains("/rec") && e.contains("outptu") && e.contains("output"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ros_args_round_trip() {
    let args = NodeArgs {
        name: Some("n".into()),
        namespace: "/a".into(),
        params: vec![
            ("s".into(), P::String("1.0".into())),
            ("d".into(), P::Double(2.0)),
            ("l".into(), P::StringArray(vec!["/x".into()])),
        ],
        enclave: Some("/a2v/n".into()),
        ..Default::default()
    };
    let (parsed, _) = NodeArgs::parse(&to_ros_args(&args)).unwrap();
    assert_eq!(parsed, args);
}

#[test]
fn a_nodes_ros_args_give_its_enclave() {
    let dir = tmp("ros_args");
    let f = write(
        &dir,
        "main.launch.yaml",
        "launch:\n- node:\n    pkg: a2v\n    exec: avatar\n    ros_args: \"--enclave /a2v/avatar -p x:=1\"\n",
    );
    let nodes = load(&f, &BTreeMap::new()).unwrap();
    assert_eq!(nodes[0].args.enclave.as_deref(), Some("/a2v/avatar"));
    assert_eq!(nodes[0].args.params, [("x".into(), P::Integer(1))]);
    std::fs::remove_dir_all(&dir).unwrap();
}
