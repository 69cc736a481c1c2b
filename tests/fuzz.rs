//! Mutation fuzzing on stable Rust: every parser that takes outside bytes is fed valid inputs
//! with bits flipped, bytes set to edge values, slices cut, repeated or inserted, and numbers
//! made huge, and must answer with a value or an error — never a panic. `A2V_FUZZ_CASES`
//! (default 300) sets the cases per parser; `A2V_FUZZ_SEED` the first seed. A crash found is
//! printed with its seed, so it can be replayed and kept as a regression case below.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use a2v_kinematics::{urdf, Skeleton};
use a2v_msgs::action2video_msgs::{ActionCommand, AvatarTopology, DeformedMesh, MotionClipInfo};
use a2v_msgs::sensor_msgs::{Image, JointState};
use a2v_msgs::tf2_msgs::TFMessage;
use a2v_msgs::{from_cdr, to_cdr};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// xorshift64*: enough randomness to mutate, and replayable from its seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One to four mutations of `seed`.
fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(bytes.len());
        match rng.below(8) {
            0 if !bytes.is_empty() => bytes[at] ^= 1 << rng.below(8),
            1 if !bytes.is_empty() => bytes[at] = [0, 0xff, 0x7f, 0x80][rng.below(4)],
            2 => bytes.truncate(at),
            3 => {
                let len = rng.below(64).min(bytes.len() - at);
                let copy = bytes[at..at + len].to_vec();
                bytes.splice(at..at, copy);
            }
            4 => {
                let len = rng.below(64).min(bytes.len() - at);
                bytes.drain(at..at + len);
            }
            5 => {
                let junk: Vec<u8> = (0..rng.below(16)).map(|_| rng.next() as u8).collect();
                bytes.splice(at..at, junk);
            }
            // Four bytes as a huge or negative length, little-endian (CDR, MCAP, .npy).
            6 if bytes.len() >= at + 4 => {
                let v = [u32::MAX, 0x8000_0000, 0x7fff_ffff, 0x0100_0000][rng.below(4)];
                bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            // A digit of text made into a long number.
            _ => {
                if let Some(d) = bytes[at..].iter().position(u8::is_ascii_digit) {
                    let big = ["99999999999999999999", "-1", "1e308", "nan"][rng.below(4)];
                    bytes.splice(at + d..at + d + 1, big.bytes());
                }
            }
        }
    }
    bytes
}

/// Feeds mutants of `seeds` to `parse` (which says whether it took the input); fails naming
/// every case that panicked, or if no mutant was refused (a fuzzer that tests nothing).
fn fuzz(name: &str, seeds: &[Vec<u8>], parse: impl Fn(&[u8]) -> bool) {
    let cases: u64 = std::env::var("A2V_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let first: u64 = std::env::var("A2V_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    for seed in seeds {
        assert!(
            catch_unwind(AssertUnwindSafe(|| parse(seed))).is_ok_and(|took| took),
            "{name}: the valid seed is not taken"
        );
    }
    let (mut crashes, mut refused) = (Vec::new(), 0);
    for case in first..first + cases {
        let mut rng = Rng(case.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
        let seed = &seeds[rng.below(seeds.len())];
        let input = mutate(&mut rng, seed);
        match catch_unwind(AssertUnwindSafe(|| parse(&input))) {
            Ok(took) => refused += usize::from(!took),
            Err(_) => crashes.push(case),
        }
    }
    assert!(refused > 0, "{name}: no mutant of {cases} was refused");
    assert!(
        crashes.is_empty(),
        "{name}: {} of {cases} cases panicked; replay with A2V_FUZZ_SEED=<case> A2V_FUZZ_CASES=1: {crashes:?}",
        crashes.len()
    );
}

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("a2v-fuzz-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn repo(path: &str) -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn cdr<T: Serialize + DeserializeOwned>(name: &str, value: T) {
    fuzz(name, &[to_cdr(&value)], |b| from_cdr::<T>(b).is_ok());
}

#[test]
fn cdr_decoding_of_each_message_type_never_panics() {
    cdr(
        "JointState",
        JointState {
            name: vec!["pelvis".into(), "left_hip".into()],
            position: vec![0.1, -0.2],
            velocity: vec![1.0],
            ..Default::default()
        },
    );
    cdr(
        "Image",
        Image {
            height: 2,
            width: 3,
            encoding: "rgb8".into(),
            step: 9,
            data: vec![7; 18],
            ..Default::default()
        },
    );
    cdr("TFMessage", TFMessage::default());
    cdr(
        "ActionCommand",
        ActionCommand {
            action: "walk".into(),
            ..Default::default()
        },
    );
    cdr("MotionClipInfo", MotionClipInfo::default());
    cdr(
        "DeformedMesh",
        DeformedMesh {
            topology_id: 3,
            positions: vec![0.1; 9],
            normals: vec![0.0; 9],
            ..Default::default()
        },
    );
    cdr(
        "AvatarTopology",
        AvatarTopology {
            vertex_count: 3,
            triangles: vec![0, 1, 2],
            uvs: vec![0.5; 6],
            ..Default::default()
        },
    );
}

#[test]
fn npy_and_bvh_motions_never_panic() {
    let dir = scratch("npy");
    let skeleton = Skeleton::humanact12();
    let frames: Vec<Vec<nalgebra::Vector3<f64>>> = (0..4)
        .map(|f| {
            (0..24)
                .map(|j| nalgebra::Vector3::new(f as f64 * 0.1, j as f64 * 0.05, 0.2))
                .collect()
        })
        .collect();
    let path = dir.join("m.npy");
    a2v_motion_generator::data::humanact12::write_file(&path, &frames).unwrap();
    let npy = std::fs::read(&path).unwrap();
    fuzz("npy", &[npy], |b| {
        a2v_motion_generator::data::npy::parse(b).is_ok()
    });
    let bvh = a2v_motion_generator::data::bvh::write(&skeleton, &frames[..], 20.0);
    fuzz("BVH", &[bvh.into_bytes()], |b| {
        a2v_motion_generator::data::bvh::Bvh::parse(&text(b))
            .is_ok_and(|bvh| bvh.frame_count() > 0 && bvh.duration().is_finite())
    });
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn launch_files_params_files_and_ros_args_never_panic() {
    let dir = scratch("launch");
    let launches: Vec<Vec<u8>> = ["demo", "skeletons", "motion_generators"]
        .iter()
        .map(|n| repo(&format!("launch_configs/{n}.launch.yaml")))
        .collect();
    let file = dir.join("f.launch.yaml");
    // skeletons includes motion_generators beside it: the real one is there to be found.
    let included = "motion_generators.launch.yaml";
    std::fs::write(
        dir.join(included),
        repo(&format!("launch_configs/{included}")),
    )
    .unwrap();
    fuzz("launch YAML", &launches, |b| {
        std::fs::write(&file, b).unwrap();
        a2v_graph::launch::load(&file, &BTreeMap::new()).is_ok()
    });
    let params = b"/**:\n  ros__parameters:\n    rate: 10.0\n/walk/gen:\n  ros__parameters:\n    action: walk\n    model: {path: m.safetensors}\n    seeds: [1, 2, 3]\n".to_vec();
    let file = dir.join("p.yaml");
    fuzz("params YAML", &[params], |b| {
        std::fs::write(&file, b).unwrap();
        a2v_graph::params::from_params_file(&file, "/walk/gen").is_ok()
    });
    let args = b"--ros-args -p rate:=10.0 -p action:=walk -r __node:=gen -r __ns:=/walk --params-file p.yaml --log-level debug -e /enclave --".to_vec();
    fuzz("--ros-args", &[args], |b| {
        let words: Vec<String> = text(b).split(' ').map(str::to_owned).collect();
        a2v_graph::NodeArgs::parse(&words).is_ok()
    });
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn mcap_bags_never_panic_the_reader() {
    let dir = scratch("mcap");
    let file = dir.join("f.mcap");
    fuzz("MCAP", &[repo("bags/sample_walk/sample_walk.mcap")], |b| {
        std::fs::write(&file, b).unwrap();
        let whole = a2v_bag::reader::contents(&file).is_ok_and(|c| c.truncated.is_none());
        let read = a2v_bag::reader::messages(&file, None).is_ok_and(|mut messages| {
            messages.by_ref().for_each(drop);
            messages.truncated.is_none() && messages.damaged.is_empty()
        });
        whole && read
    });
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn urdf_and_glb_avatars_never_panic() {
    let s = Skeleton::humanact12();
    let xml = urdf::to_urdf(&s, &s.rest_lengths);
    fuzz("URDF", &[xml.into_bytes()], |b| {
        a2v_avatar::formats::urdf::Urdf::parse(&text(b)).is_ok()
    });
    fuzz("glb", &[repo("assets/avatar/default.glb")], |b| {
        a2v_avatar::formats::gltf::read(b).is_ok()
    });
}

#[test]
fn photos_obj_meshes_and_safetensors_never_panic() {
    // Photos: 200² (the least a person may be tall) as PNG and as JPEG.
    let picture = image::RgbImage::from_fn(200, 200, |x, y| {
        image::Rgb([x as u8, y as u8, (x ^ y) as u8])
    });
    let encoded = |format| {
        let mut out = std::io::Cursor::new(Vec::new());
        picture.write_to(&mut out, format).unwrap();
        out.into_inner()
    };
    let photos = [image::ImageFormat::Png, image::ImageFormat::Jpeg].map(encoded);
    fuzz("photo", &photos, |b| a2v_avatar::photo::decode(b).is_ok());
    // OBJ, as the MakeHuman assets write it; what it takes, every index of it is then looked up
    // (one out of bounds panics, a crash).
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\ng body\nf 1/1 2/2 3/3 4/1\ng top\nf -4 -3//1 -2/3/1\n";
    fuzz("OBJ", &[obj.as_bytes().to_vec()], |b| {
        let Ok(o) = a2v_avatar::formats::obj::Obj::parse(&text(b)) else {
            return false;
        };
        for (group, corners) in o.triangles() {
            let _ = &o.groups[group];
            for (p, uv) in corners {
                let _ = o.positions[p];
                let _ = uv.map(|uv| o.uvs[uv]);
            }
        }
        true
    });
    // safetensors, read into a model's variables as a checkpoint is.
    let vs = tch::nn::VarStore::new(tch::Device::Cpu);
    let layer = vs.root().sub("layer");
    let _ = layer.zeros("weight", &[4, 3]);
    let _ = layer.zeros("bias", &[4]);
    let dir = scratch("safetensors");
    let path = dir.join("model.safetensors");
    vs.save(&path).unwrap();
    fuzz("safetensors", &[std::fs::read(&path).unwrap()], |b| {
        a2v_motion_generator::model::checkpoint::fill_from_safetensors(&vs, b).is_ok()
    });
    let _ = std::fs::remove_dir_all(dir);
}

/// Found by the glb fuzzer: a _SOURCE index of a billion had the reader allocate 14 GB.
#[test]
fn a_glb_naming_a_vertex_past_its_mesh_is_refused_without_allocating_it() {
    let mut glb = repo("assets/avatar/default.glb");
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let accessor = &doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["_SOURCE"]
        .as_u64()
        .unwrap() as usize];
    let view = &doc["bufferViews"][accessor["bufferView"].as_u64().unwrap() as usize];
    let at = 20 + json_len + 8 + view["byteOffset"].as_u64().unwrap_or(0) as usize;
    glb[at..at + 4].copy_from_slice(&1e9f32.to_le_bytes());
    let why = a2v_avatar::formats::gltf::read(&glb)
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    assert!(
        why.contains("_SOURCE names body vertex 1000000000"),
        "{why}"
    );
}
