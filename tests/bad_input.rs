//! The bad-input matrix of docs/RELIABILITY.md, as a user meets it: each test hands the `a2v`
//! binary one wrong thing — an argument, a launch or params file, a model, a motion, a photo, a
//! bag — and expects it refused with one line that names the problem, a non-zero exit, and no
//! panic.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A folder of its own for the test `tag`, empty, removed when dropped.
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(tag: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("a2v-bad-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path.to_string_lossy().into_owned()
}

/// Runs `a2v args` and checks that it is refused: non-zero exit, no panic, and an `error:` line
/// naming every one of `names`. Returns that line.
fn refused(args: &[&str], names: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_a2v"))
        .args(args)
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("ROS_DOMAIN_ID", "97")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let command = format!("a2v {}", args.join(" "));
    assert!(
        !stderr.contains("panicked"),
        "{command} panicked:\n{stderr}"
    );
    assert!(
        out.status.code().is_some_and(|c| c != 0),
        "{command} exited {:?}:\n{stderr}",
        out.status
    );
    let line = stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("{command}: no error line in\n{stderr}"));
    for name in names {
        assert!(
            line.contains(name),
            "{command}: {name:?} is not in {line:?}"
        );
    }
    line.to_owned()
}

/// A .npy file (format 1.0) of `descr` values with `shape`, from raw little-endian bytes.
fn npy(descr: &str, shape: &[usize], data: &[u8]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let tuple = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {tuple}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((header.len() as u16).to_le_bytes());
    out.extend(header.as_bytes());
    out.extend(data);
    out
}

fn f32s(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values.into_iter().flat_map(f32::to_le_bytes).collect()
}

/// `a2v launch` of a file `<tag>.launch.yaml` holding `text`.
fn launch_refused(tag: &str, text: &str, names: &[&str]) {
    let dir = scratch(tag);
    let file = write(&dir, &format!("{tag}.launch.yaml"), text);
    refused(&["launch", &file], names);
}

// CLI and launch.

#[test]
fn an_unknown_node_is_named_with_the_known_ones() {
    refused(
        &["run", "no_such_node"],
        &["no_such_node", "motion_generator"],
    );
}

#[test]
fn an_unknown_parameter_is_named_with_the_known_ones() {
    refused(
        &["run", "motion_generator", "--ros-args", "-p", "speed:=2"],
        &["speed", "rate"],
    );
}

#[test]
fn an_ill_typed_parameter_value_is_named_with_the_type_expected() {
    refused(
        &["run", "motion_generator", "--ros-args", "-p", "rate:=fast"],
        &["rate", "fast"],
    );
}

#[test]
fn an_out_of_range_parameter_value_is_named_with_the_range() {
    refused(
        &["run", "motion_generator", "--ros-args", "-p", "rate:=0.0"],
        &["rate", "0.1"],
    );
}

#[test]
fn an_unknown_action_is_named_before_the_node_streams() {
    refused(
        &["run", "motion_generator", "--ros-args", "-p", "action:=fly"],
        &["fly"],
    );
}

#[test]
fn an_unknown_ros_argument_is_named() {
    refused(
        &["run", "recorder", "--ros-args", "--parameter", "x:=1"],
        &["--parameter"],
    );
}

#[test]
fn an_unknown_training_variant_is_named() {
    let dir = scratch("variant");
    let out = dir.join("m").to_string_lossy().into_owned();
    refused(
        &["train", "--variant", "glmi_x", "--out", &out],
        &["glmi_x", "--variant"],
    );
}

#[test]
fn a_missing_launch_file_is_named() {
    refused(
        &["launch", "/nonexistent/demo.launch.yaml"],
        &["demo.launch.yaml"],
    );
}

#[test]
fn a_launch_file_that_is_not_yaml_is_named_with_its_line() {
    launch_refused(
        "syntax",
        "launch:\n- node:\n    pkg: a2v\n    exec: [recorder\n",
        &["syntax.launch.yaml", "line"],
    );
}

#[test]
fn an_unknown_key_in_a_launch_file_is_named_with_its_line() {
    launch_refused(
        "key",
        "launch:\n- node:\n    pkg: a2v\n    exec: recorder\n    paramz: []\n",
        &["key.launch.yaml", "paramz", "line 5"],
    );
}

#[test]
fn a_launch_file_that_includes_itself_is_refused() {
    let dir = scratch("launch-cycle");
    let a = write(
        &dir,
        "a.launch.yaml",
        "launch:\n- include:\n    file: b.launch.yaml\n",
    );
    write(
        &dir,
        "b.launch.yaml",
        "launch:\n- include:\n    file: a.launch.yaml\n",
    );
    refused(&["launch", &a], &["cycle"]);
}

#[test]
fn a_launch_file_including_a_missing_one_names_it() {
    launch_refused(
        "include",
        "launch:\n- include:\n    file: gone.launch.yaml\n",
        &["gone.launch.yaml"],
    );
}

#[test]
fn a_launch_with_an_unknown_node_stops_before_any_starts() {
    launch_refused(
        "node",
        "launch:\n- node:\n    pkg: a2v\n    exec: recorder\n- node:\n    pkg: a2v\n    exec: rendrer\n",
        &["rendrer"],
    );
}

#[test]
fn a_launch_with_an_ill_typed_parameter_stops_before_any_node_starts() {
    launch_refused(
        "param",
        "launch:\n- node:\n    pkg: a2v\n    exec: motion_generator\n    param:\n    - {name: rate, value: fast}\n",
        &["rate", "fast"],
    );
}

#[test]
fn a_launch_argument_that_is_not_declared_is_named() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/demo.launch.yaml");
    refused(
        &["launch", &file.to_string_lossy(), "no_such_arg:=1"],
        &["no_such_arg", "declares no argument"],
    );
}

/// `a2v run motion_generator` with a params file `<tag>.yaml` holding `text`.
fn params_refused(tag: &str, text: &str, names: &[&str]) {
    let dir = scratch(tag);
    let file = write(&dir, &format!("{tag}.yaml"), text);
    let args = [
        "run",
        "motion_generator",
        "--ros-args",
        "--params-file",
        &file,
    ];
    refused(&args, names);
}

#[test]
fn a_params_file_for_another_node_is_named() {
    params_refused(
        "other-node",
        "renderer:\n  ros__parameters:\n    width: 3\n",
        &["other-node.yaml", "renderer", "motion_generator"],
    );
}

#[test]
fn a_params_file_that_is_not_yaml_is_named() {
    params_refused(
        "not-yaml",
        "motion_generator: [\n",
        &["not-yaml.yaml", "YAML"],
    );
}

// Model and data files.

/// A copy of the shipped GLMI-M's checkpoint folder, for a test to spoil.
fn model_copy(tag: &str) -> Scratch {
    let dir = scratch(tag);
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/bandai_namco/glmi_m");
    for f in ["model.safetensors", "train.json"] {
        std::fs::copy(shipped.join(f), dir.join(f)).unwrap();
    }
    dir
}

/// `a2v generate` from the checkpoint folder `model`.
fn generate_refused(model: &Path, names: &[&str]) {
    let out = model.join("out").to_string_lossy().into_owned();
    let model = model.to_string_lossy();
    refused(&["generate", "--model", &model, "--out", &out], names);
}

#[test]
fn a_missing_model_folder_is_named() {
    refused(
        &["generate", "--model", "/nonexistent/glmi_m"],
        &["/nonexistent/glmi_m", "neither"],
    );
}

#[test]
fn a_truncated_safetensors_is_named() {
    let dir = model_copy("truncated-model");
    let weights = std::fs::read(dir.join("model.safetensors")).unwrap();
    std::fs::write(dir.join("model.safetensors"), &weights[..weights.len() / 2]).unwrap();
    generate_refused(&dir, &["model.safetensors", "lies outside the file"]);
}

#[test]
fn a_safetensors_of_another_model_is_named() {
    let dir = model_copy("foreign-model");
    let classifier = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models/bandai_namco/classifier/classifier.safetensors");
    std::fs::copy(classifier, dir.join("model.safetensors")).unwrap();
    generate_refused(
        &dir,
        &["model.safetensors is not train.json's glmi_m model"],
    );
}

#[test]
fn a_train_json_of_another_variant_is_named() {
    let dir = model_copy("variant-json");
    let json = std::fs::read_to_string(dir.join("train.json")).unwrap();
    assert!(json.contains("\"glmi_m\""), "{json}");
    std::fs::write(
        dir.join("train.json"),
        json.replace("\"glmi_m\"", "\"plain\""),
    )
    .unwrap();
    generate_refused(&dir, &["model.safetensors is not train.json's plain model"]);
}

#[test]
fn a_train_json_that_is_not_json_is_named() {
    let dir = model_copy("bad-json");
    std::fs::write(dir.join("train.json"), "{\"variant\": ").unwrap();
    generate_refused(&dir, &["train.json is not a checkpoint's", "line 1"]);
}

#[test]
fn an_action_the_model_does_not_know_is_named_with_those_it_does() {
    refused(&["generate", "--action", "fly"], &["fly", "walk"]);
}

/// `a2v generate --outpaint` of the .npy `bytes`.
fn outpaint(tag: &str, bytes: Vec<u8>, names: &[&str]) {
    let dir = scratch(tag);
    let motion = write(&dir, "motion.npy", bytes);
    let out = dir.join("out").to_string_lossy().into_owned();
    let mut expected = vec!["motion.npy"];
    expected.extend(names);
    refused(
        &["generate", "--outpaint", &motion, "--out", &out],
        &expected,
    );
}

#[test]
fn a_motion_npy_of_the_wrong_shape_is_named_with_the_shape() {
    outpaint(
        "npy-shape",
        npy("<f4", &[20, 17, 3], &f32s(vec![0.0; 20 * 17 * 3])),
        &["17"],
    );
}

#[test]
fn a_motion_npy_of_the_wrong_dtype_is_named_with_the_dtype() {
    outpaint(
        "npy-dtype",
        npy("<i4", &[20, 24, 3], &vec![0; 20 * 24 * 3 * 4]),
        &["<i4"],
    );
}

#[test]
fn a_motion_npy_holding_nan_is_named() {
    let mut values = vec![0.1f32; 20 * 24 * 3];
    values[100] = f32::NAN;
    outpaint("npy-nan", npy("<f4", &[20, 24, 3], &f32s(values)), &["NaN"]);
}

#[test]
fn a_motion_npy_cut_short_is_named() {
    let full = npy("<f4", &[20, 24, 3], &f32s(vec![0.1; 20 * 24 * 3]));
    outpaint("npy-short", full[..full.len() - 40].to_vec(), &[]);
}

#[test]
fn a_file_that_is_not_npy_is_named() {
    outpaint("npy-text", b"frame,x,y,z\n".to_vec(), &[]);
}

#[test]
fn a_motion_npy_too_short_to_keep_is_named() {
    let dir = scratch("npy-keep");
    let motion = write(
        &dir,
        "motion.npy",
        npy("<f4", &[5, 24, 3], &f32s(vec![0.1; 5 * 24 * 3])),
    );
    refused(
        &["generate", "--outpaint", &motion, "--keep", "10"],
        &["5", "10"],
    );
}

#[test]
fn posing_the_avatar_by_a_motion_of_the_wrong_shape_is_named() {
    let dir = scratch("pose-shape");
    let motion = write(
        &dir,
        "motion.npy",
        npy("<f4", &[20, 24, 2], &f32s(vec![0.0; 20 * 24 * 2])),
    );
    refused(&["avatar", "pose", "--motion", &motion], &["motion.npy"]);
}

#[test]
fn an_empty_dataset_folder_is_named() {
    let dir = scratch("empty-dataset");
    let data = dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    let (data, out) = (
        data.to_string_lossy(),
        dir.join("m").to_string_lossy().into_owned(),
    );
    refused(
        &[
            "train",
            "--dataset",
            &data,
            "--out",
            &out,
            "--iterations",
            "1",
        ],
        &[&data],
    );
}

#[test]
fn a_dataset_checkout_without_its_bvh_folders_is_named() {
    let dir = scratch("bvh-checkout");
    let repo = dir.to_string_lossy().into_owned();
    let out = dir.join("out").to_string_lossy().into_owned();
    refused(
        &["dataset", "import", "--bandai-namco", &repo, "--out", &out],
        &["Bandai-Namco-Research-Motiondataset"],
    );
}

// Photos.

#[test]
fn a_photo_that_is_not_an_image_is_named() {
    let dir = scratch("photo-text");
    let photo = write(&dir, "me.png", "not a picture");
    let out = dir.join("a.glb").to_string_lossy().into_owned();
    refused(
        &["avatar", "build", "--image", &photo, "--out", &out],
        &["me.png", "cannot decode"],
    );
}

#[test]
fn a_missing_photo_is_named() {
    refused(
        &["avatar", "build", "--image", "/nonexistent/me.png"],
        &["/nonexistent/me.png"],
    );
}

// Bags.

#[test]
fn a_folder_that_is_not_a_bag_is_named() {
    let dir = scratch("not-a-bag");
    refused(
        &["bag", "info", &dir.to_string_lossy()],
        &["no .mcap files"],
    );
}

#[test]
fn a_file_that_is_not_mcap_is_named() {
    let dir = scratch("not-mcap");
    let file = write(&dir, "x.mcap", "not an mcap file at all");
    refused(&["bag", "info", &file], &["x.mcap", "not an MCAP file"]);
}

#[test]
fn a_playback_rate_that_is_not_positive_is_named() {
    let dir = scratch("rate");
    let file = write(&dir, "x.mcap", "");
    refused(&["bag", "play", &file, "--rate", "0"], &["--rate", "0"]);
}

#[test]
fn recording_into_a_bag_that_exists_is_refused_and_the_bag_kept() {
    let dir = scratch("record-exists");
    let bag = dir.join("bag");
    std::fs::create_dir_all(&bag).unwrap();
    write(&bag, "keep.mcap", "recorded before");
    refused(
        &["bag", "record", "--all", "-o", &bag.to_string_lossy()],
        &["exists"],
    );
    assert_eq!(
        std::fs::read(bag.join("keep.mcap")).unwrap(),
        b"recorded before"
    );
}

#[test]
fn playing_a_topic_the_bag_lacks_is_named_with_those_it_has() {
    let bag = Path::new(env!("CARGO_MANIFEST_DIR")).join("bags");
    let bag = std::fs::read_dir(&bag)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.join("metadata.yaml").exists())
        .expect("a committed bag");
    refused(
        &[
            "bag",
            "play",
            &bag.to_string_lossy(),
            "--topics",
            "/jiont_states",
        ],
        &["/jiont_states", "/joint_states"],
    );
}

#[test]
fn a_missing_split_file_and_a_metadata_yaml_that_lies_are_said_and_the_rest_read() {
    let dir = scratch("lying-bag");
    let bag = dir.join("bag");
    std::fs::create_dir_all(&bag).unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("bags/demo_walk");
    std::fs::copy(shipped.join("bag_0.mcap"), bag.join("bag_0.mcap")).unwrap();
    let meta = std::fs::read_to_string(shipped.join("metadata.yaml")).unwrap();
    let meta = meta
        .replacen("  message_count: 354", "  message_count: 999", 1)
        .replacen(
            "  relative_file_paths:\n  - bag_0.mcap\n",
            "  relative_file_paths:\n  - bag_0.mcap\n  - bag_1.mcap\n",
            1,
        );
    std::fs::write(bag.join("metadata.yaml"), meta).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_a2v"))
        .args(["bag", "info", &bag.to_string_lossy()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let info = String::from_utf8_lossy(&out.stdout);
    assert!(info.contains("Messages:          354"), "{info}");
    assert!(
        info.contains("bag_1.mcap is listed in metadata.yaml but missing"),
        "{info}"
    );
    assert!(
        info.contains("metadata.yaml says 999 messages but the files hold 354"),
        "{info}"
    );
}
