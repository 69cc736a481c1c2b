//! BVH (Biovision hierarchy): the reader for CMU MoCap clips, mapped onto the paper's 22-joint CMU
//! skeleton, and the writer `a2v generate` uses so motions open in Blender.

use std::collections::HashMap;
use std::fmt::Write as _;

use anyhow::{bail, Context as _, Result};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};

use a2v_kinematics::{fk, Skeleton};

#[derive(Clone, Debug)]
struct BvhJoint {
    name: String,
    parent: Option<usize>,
    offset: Vector3<f64>,
    channels: Vec<String>,
}

/// A parsed BVH file: joint positions per frame, by BVH joint name.
#[derive(Clone, Debug)]
pub struct Bvh {
    joints: Vec<BvhJoint>,
    pub frame_time: f64,
    frames: Vec<Vec<f64>>,
}

/// One of `joint`'s `n` channels.
fn channel(token: Option<&str>, joint: &str, n: usize) -> Result<String> {
    const CHANNELS: [&str; 6] = [
        "Xposition",
        "Yposition",
        "Zposition",
        "Xrotation",
        "Yrotation",
        "Zrotation",
    ];
    match token {
        Some(t) if CHANNELS.contains(&t) => Ok(t.to_owned()),
        other => {
            bail!("joint {joint} declares {n} channels, but {other:?} is not one of {CHANNELS:?}")
        }
    }
}

impl Bvh {
    pub fn parse(text: &str) -> Result<Self> {
        let mut tokens = text.split_whitespace().peekable();
        let expect = |want: &str,
                      tokens: &mut std::iter::Peekable<std::str::SplitWhitespace>|
         -> Result<()> {
            match tokens.next() {
                Some(t) if t.eq_ignore_ascii_case(want) => Ok(()),
                other => bail!("expected {want}, found {other:?}"),
            }
        };
        expect("HIERARCHY", &mut tokens)?;
        let mut joints: Vec<BvhJoint> = Vec::new();
        let mut stack: Vec<usize> = Vec::new();
        let number = |t: Option<&str>| -> Result<f64> {
            t.context("unexpected end of file")?
                .parse()
                .context("expected a number")
        };
        loop {
            let token = tokens
                .next()
                .context("the hierarchy never reaches MOTION")?;
            match token {
                "ROOT" | "JOINT" => {
                    let name = tokens.next().context("a joint without a name")?.to_owned();
                    expect("{", &mut tokens)?;
                    joints.push(BvhJoint {
                        name,
                        parent: stack.last().copied(),
                        offset: Vector3::zeros(),
                        channels: vec![],
                    });
                    stack.push(joints.len() - 1);
                }
                "End" => {
                    tokens.next(); // "Site"
                    expect("{", &mut tokens)?;
                    expect("OFFSET", &mut tokens)?;
                    for _ in 0..3 {
                        number(tokens.next())?;
                    }
                    expect("}", &mut tokens)?;
                }
                "OFFSET" => {
                    let j = *stack.last().context("OFFSET outside a joint")?;
                    joints[j].offset = Vector3::new(
                        number(tokens.next())?,
                        number(tokens.next())?,
                        number(tokens.next())?,
                    );
                }
                "CHANNELS" => {
                    let j = *stack.last().context("CHANNELS outside a joint")?;
                    let n = number(tokens.next())? as usize;
                    joints[j].channels = (0..n)
                        .map(|_| channel(tokens.next(), &joints[j].name, n))
                        .collect::<Result<_>>()?;
                }
                "}" => {
                    stack.pop().context("unbalanced braces")?;
                }
                "MOTION" => break,
                other => bail!("unexpected token {other:?} in the hierarchy"),
            }
        }
        expect("Frames:", &mut tokens)?;
        let count = number(tokens.next())? as usize;
        expect("Frame", &mut tokens)?;
        expect("Time:", &mut tokens)?;
        let frame_time = number(tokens.next())?;
        let width: usize = joints.iter().map(|j| j.channels.len()).sum();
        let values: Vec<f64> = tokens
            .map(|t| {
                t.parse::<f64>()
                    .with_context(|| format!("bad motion value {t:?}"))
            })
            .collect::<Result<_>>()?;
        let needed = count.checked_mul(width);
        if needed.is_none_or(|needed| values.len() < needed) {
            bail!(
                "MOTION holds {} values, {count} frames of {width} channels need {}",
                values.len(),
                needed.map_or_else(|| "more".to_owned(), |n| n.to_string())
            );
        }
        let frames = values
            .chunks(width)
            .take(count)
            .map(<[f64]>::to_vec)
            .collect();
        Ok(Bvh {
            joints,
            frame_time,
            frames,
        })
    }

    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// The clip's length in seconds, from its first frame to its last.
    pub fn duration(&self) -> f64 {
        self.frames.len().saturating_sub(1) as f64 * self.frame_time
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// A joint's rest offset from its parent, in the file's units.
    pub fn offset(&self, joint: usize) -> Vector3<f64> {
        self.joints[joint].offset
    }

    /// World positions of every BVH joint at `frame`, by name.
    pub fn positions(&self, frame: usize) -> HashMap<String, Vector3<f64>> {
        self.joints
            .iter()
            .zip(self.world(frame, frame, 0.0))
            .map(|(j, (_, t))| (j.name.clone(), t))
            .collect()
    }

    /// Every joint's world rotation and position at `time` (s), in joint order: between two
    /// frames each joint's local rotation is interpolated on the sphere and its translation
    /// linearly, so the bones keep their lengths at any time.
    pub fn world_at(&self, time: f64) -> Vec<(Rotation3<f64>, Vector3<f64>)> {
        let at = (time / self.frame_time).clamp(0.0, self.frames.len().saturating_sub(1) as f64);
        let (a, w) = (at.floor() as usize, at.fract());
        self.world(a, (a + 1).min(self.frames.len() - 1), w)
    }

    /// World transforms `w` of the way from frame `a` to frame `b`.
    fn world(&self, a: usize, b: usize, w: f64) -> Vec<(Rotation3<f64>, Vector3<f64>)> {
        let (local_a, local_b) = (self.local(a), self.local(b));
        let mut world: Vec<(Rotation3<f64>, Vector3<f64>)> = Vec::with_capacity(self.joints.len());
        for (j, joint) in self.joints.iter().enumerate() {
            let ((ra, ta), (rb, tb)) = (local_a[j], local_b[j]);
            let rotation = if w == 0.0 {
                ra
            } else {
                UnitQuaternion::from_rotation_matrix(&ra)
                    .slerp(&UnitQuaternion::from_rotation_matrix(&rb), w)
                    .to_rotation_matrix()
            };
            let translation = ta.lerp(&tb, w);
            let (parent_r, parent_t) = joint
                .parent
                .map(|p| world[p])
                .unwrap_or((Rotation3::identity(), Vector3::zeros()));
            world.push((parent_r * rotation, parent_t + parent_r * translation));
        }
        world
    }

    /// Each joint's rotation and translation relative to its parent at `frame`.
    fn local(&self, frame: usize) -> Vec<(Rotation3<f64>, Vector3<f64>)> {
        let values = &self.frames[frame];
        let mut at = 0;
        self.joints
            .iter()
            .map(|joint| {
                let mut translation = joint.offset;
                let mut rotation = Rotation3::identity();
                for channel in &joint.channels {
                    let v = values[at];
                    at += 1;
                    match channel.as_str() {
                        "Xposition" => translation.x = v,
                        "Yposition" => translation.y = v,
                        "Zposition" => translation.z = v,
                        // Rotation channels apply in the order listed (intrinsic), in degrees.
                        "Xrotation" => {
                            rotation *=
                                Rotation3::from_axis_angle(&Vector3::x_axis(), v.to_radians());
                        }
                        "Yrotation" => {
                            rotation *=
                                Rotation3::from_axis_angle(&Vector3::y_axis(), v.to_radians());
                        }
                        "Zrotation" => {
                            rotation *=
                                Rotation3::from_axis_angle(&Vector3::z_axis(), v.to_radians());
                        }
                        _ => {}
                    }
                }
                (rotation, translation)
            })
            .collect()
    }
}

/// The BVH name of a joint of the 22-joint CMU skeleton (CMU's BVH conversion names).
fn cmu_bvh_name(joint: &str) -> String {
    match joint {
        "left_toe" => "LeftToeBase".into(),
        "right_toe" => "RightToeBase".into(),
        other => other
            .split('_')
            .map(|w| w[..1].to_uppercase() + &w[1..])
            .collect(),
    }
}

/// A CMU MoCap BVH as joint positions of the paper's 22-joint skeleton, in metres
/// (`units_per_metre`: how many of the file's length units make a metre), resampled to `fps`
/// by taking the nearest earlier frame.
pub fn cmu_clip(bvh: &Bvh, units_per_metre: f64, fps: f64) -> Result<Vec<Vec<Vector3<f64>>>> {
    let skeleton = Skeleton::cmu_mocap();
    let names: Vec<String> = skeleton.joints.iter().map(|j| cmu_bvh_name(j)).collect();
    if bvh.frame_count() == 0 {
        bail!("the BVH has no frames");
    }
    let first = bvh.positions(0);
    if let Some(missing) = names.iter().find(|n| !first.contains_key(*n)) {
        bail!("the BVH has no joint {missing} of the CMU skeleton");
    }
    let step = ((1.0 / fps) / bvh.frame_time).max(1.0);
    let mut out = Vec::new();
    let mut t = 0.0;
    while (t as usize) < bvh.frame_count() {
        let p = bvh.positions(t as usize);
        out.push(names.iter().map(|n| p[n] / units_per_metre).collect());
        t += step;
    }
    Ok(out)
}

/// BVH text for a HumanAct12 motion (joint positions per frame), in centimetres. Each joint's
/// rotation turns the bone below it, as Blender expects; joints with several children (pelvis,
/// spine3) get one zero-offset `<joint>_to_<child>` pivot per child, since each of those bones
/// turns independently in action2motion's kinematics.
pub fn write(skeleton: &Skeleton, frames: &[Vec<Vector3<f64>>], fps: f64) -> String {
    let lengths = skeleton.bone_lengths(&frames[0]);
    let children = |p: usize| {
        (0..skeleton.len())
            .filter(move |&c| skeleton.parents[c] == Some(p))
            .collect::<Vec<_>>()
    };
    let mut text = String::from("HIERARCHY\n");
    // The order rotation channels appear in, as (child bone whose rotation they carry).
    let mut rotations: Vec<Option<usize>> = Vec::new();
    fn offset(skeleton: &Skeleton, lengths: &[f64], c: usize) -> String {
        let o = skeleton.raw_offsets[c].normalize() * lengths[c] * 100.0;
        format!("OFFSET {:.4} {:.4} {:.4}", o.x, o.y, o.z)
    }
    #[allow(clippy::too_many_arguments)]
    fn emit(
        skeleton: &Skeleton,
        lengths: &[f64],
        children: &dyn Fn(usize) -> Vec<usize>,
        j: usize,
        depth: usize,
        text: &mut String,
        rotations: &mut Vec<Option<usize>>,
    ) {
        let pad = "  ".repeat(depth);
        let kids = children(j);
        match kids.len() {
            0 => {}
            1 => {
                let _ = writeln!(text, "{pad}  CHANNELS 3 Zrotation Xrotation Yrotation");
                rotations.push(Some(kids[0]));
                child(
                    skeleton,
                    lengths,
                    children,
                    kids[0],
                    depth + 1,
                    text,
                    rotations,
                );
            }
            _ => {
                // The joint itself stays unrotated (importers expect channels on every joint).
                let _ = writeln!(text, "{pad}  CHANNELS 3 Zrotation Xrotation Yrotation");
                rotations.push(None);
                for &k in &kids {
                    let _ = writeln!(text, "{pad}  JOINT {}_to_{}\n{pad}  {{\n{pad}    OFFSET 0 0 0\n{pad}    CHANNELS 3 Zrotation Xrotation Yrotation", skeleton.joints[j], skeleton.joints[k]);
                    rotations.push(Some(k));
                    child(skeleton, lengths, children, k, depth + 2, text, rotations);
                    let _ = writeln!(text, "{pad}  }}");
                }
            }
        }
    }
    fn child(
        skeleton: &Skeleton,
        lengths: &[f64],
        children: &dyn Fn(usize) -> Vec<usize>,
        c: usize,
        depth: usize,
        text: &mut String,
        rotations: &mut Vec<Option<usize>>,
    ) {
        let pad = "  ".repeat(depth);
        if children(c).is_empty() {
            let _ = writeln!(
                text,
                "{pad}End Site\n{pad}{{\n{pad}  {}\n{pad}}}",
                offset(skeleton, lengths, c)
            );
        } else {
            let _ = writeln!(
                text,
                "{pad}JOINT {}\n{pad}{{\n{pad}  {}",
                skeleton.joints[c],
                offset(skeleton, lengths, c)
            );
            emit(skeleton, lengths, children, c, depth, text, rotations);
            let _ = writeln!(text, "{pad}}}");
        }
    }
    let root = skeleton.root();
    let _ = writeln!(text, "ROOT {}\n{{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation", skeleton.joints[root]);
    // The root itself turns nothing in action2motion; its children get pivots.
    let kids = children(root);
    for &k in &kids {
        let _ = writeln!(text, "  JOINT {}_to_{}\n  {{\n    OFFSET 0 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation", skeleton.joints[root], skeleton.joints[k]);
        rotations.push(Some(k));
        child(
            skeleton,
            &lengths,
            &children,
            k,
            2,
            &mut text,
            &mut rotations,
        );
        let _ = writeln!(text, "  }}");
    }
    text.push_str("}\n");
    let _ = writeln!(
        text,
        "MOTION\nFrames: {}\nFrame Time: {:.6}",
        frames.len(),
        1.0 / fps
    );
    for frame in frames {
        let local = fk::tree_rotations(skeleton, &fk::inverse(skeleton, frame));
        let r = frame[root] * 100.0;
        let mut line = format!("{:.4} {:.4} {:.4} 0 0 0", r.x, r.y, r.z);
        for c in &rotations {
            let [a, b, cc] = c.map(|c| euler_zxy(&local[c])).unwrap_or([0.0; 3]);
            let _ = write!(
                line,
                " {:.4} {:.4} {:.4}",
                a.to_degrees(),
                b.to_degrees(),
                cc.to_degrees()
            );
        }
        text.push_str(&line);
        text.push('\n');
    }
    text
}

/// Angles (a, b, c) with R = Rz(a) · Rx(b) · Ry(c), BVH's usual channel order.
fn euler_zxy(r: &Rotation3<f64>) -> [f64; 3] {
    let m = r.matrix();
    let b = m[(2, 1)].clamp(-1.0, 1.0).asin();
    if m[(2, 1)].abs() < 1.0 - 1e-12 {
        [
            (-m[(0, 1)]).atan2(m[(1, 1)]),
            b,
            (-m[(2, 0)]).atan2(m[(2, 2)]),
        ]
    } else {
        [m[(1, 0)].atan2(m[(0, 0)]), b, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_bvh_reproduces_the_joint_positions() {
        let skeleton = Skeleton::humanact12();
        let clip = crate::data::synthetic::one(crate::data::synthetic::DEFAULT_SEED, 11, 3);
        let text = write(&skeleton, &clip.frames, 20.0);
        let bvh = Bvh::parse(&text).unwrap();
        assert_eq!(bvh.frame_count(), clip.frames.len());
        for (f, frame) in clip.frames.iter().enumerate().step_by(7) {
            let p = bvh.positions(f);
            for (j, name) in skeleton.joints.iter().enumerate() {
                if let Some(q) = p.get(*name) {
                    assert!((q / 100.0 - frame[j]).norm() < 1e-4, "frame {f} {name}");
                }
            }
        }
    }

    #[test]
    fn files_with_missing_channels_frames_or_values_are_refused_by_name() {
        let skeleton = Skeleton::humanact12();
        let clip = crate::data::synthetic::one(crate::data::synthetic::DEFAULT_SEED, 11, 3);
        let good = write(&skeleton, &clip.frames, 20.0);
        let refusal = |text: &str| format!("{:#}", Bvh::parse(text).unwrap_err());
        // A joint that declares six channels and names two: the next token is no channel.
        let missing = good.replacen("Zposition Zrotation", "", 1);
        let why = refusal(&missing);
        assert!(why.contains("declares 6 channels"), "{why}");
        let zero = good.replacen(&format!("Frames: {}", clip.frames.len()), "Frames: 0", 1);
        let bvh = Bvh::parse(&zero).unwrap();
        let why = format!("{:#}", cmu_clip(&bvh, 100.0, 20.0).unwrap_err());
        assert!(why.contains("no frames"), "{why}");
        let huge = good.replacen(&format!("Frames: {}", clip.frames.len()), "Frames: 1e30", 1);
        assert!(refusal(&huge).contains("need more"), "{}", refusal(&huge));
        let cut = &good[..good[..good.len() - 200].rfind(' ').unwrap()];
        assert!(refusal(cut).contains("need"), "{}", refusal(cut));
        assert!(refusal("").contains("expected HIERARCHY"));
    }

    #[test]
    fn reads_a_cmu_style_file_onto_the_22_joint_skeleton() {
        // CMU's naming, with the segments the 22-joint form drops (LHipJoint, fingers).
        let mut text = String::from("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n");
        let leg = |side: &str, x: f64| {
            format!(
                " JOINT {s}HipJoint\n {{\n  OFFSET {x} -1 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n  JOINT {s2}UpLeg\n  {{\n   OFFSET {x} -1 0\n   CHANNELS 3 Zrotation Yrotation Xrotation\n   JOINT {s2}Leg\n   {{\n    OFFSET 0 -17 0\n    CHANNELS 3 Zrotation Yrotation Xrotation\n    JOINT {s2}Foot\n    {{\n     OFFSET 0 -16 0\n     CHANNELS 3 Zrotation Yrotation Xrotation\n     JOINT {s2}ToeBase\n     {{\n      OFFSET 0 0 4\n      CHANNELS 3 Zrotation Yrotation Xrotation\n      End Site\n      {{\n       OFFSET 0 0 1\n      }}\n     }}\n    }}\n   }}\n  }}\n }}\n",
                s = &side[..1],
                s2 = side
            )
        };
        text += &leg("Left", 1.5);
        text += &leg("Right", -1.5);
        text += " JOINT LowerBack\n {\n  OFFSET 0 2 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n  JOINT Spine\n  {\n   OFFSET 0 2 0\n   CHANNELS 3 Zrotation Yrotation Xrotation\n   JOINT Spine1\n   {\n    OFFSET 0 2 0\n    CHANNELS 3 Zrotation Yrotation Xrotation\n    JOINT Neck\n    {\n     OFFSET 0 3 0\n     CHANNELS 3 Zrotation Yrotation Xrotation\n     JOINT Head\n     {\n      OFFSET 0 3 0\n      CHANNELS 3 Zrotation Yrotation Xrotation\n      End Site\n      {\n       OFFSET 0 3 0\n      }\n     }\n    }\n";
        for (side, x) in [("Left", 1.0), ("Right", -1.0)] {
            text += &format!("    JOINT {side}Shoulder\n    {{\n     OFFSET {} 1 0\n     CHANNELS 3 Zrotation Yrotation Xrotation\n     JOINT {side}Arm\n     {{\n      OFFSET {} 0 0\n      CHANNELS 3 Zrotation Yrotation Xrotation\n      JOINT {side}ForeArm\n      {{\n       OFFSET {} 0 0\n       CHANNELS 3 Zrotation Yrotation Xrotation\n       JOINT {side}Hand\n       {{\n        OFFSET {} 0 0\n        CHANNELS 3 Zrotation Yrotation Xrotation\n        End Site\n        {{\n         OFFSET {} 0 0\n        }}\n       }}\n      }}\n     }}\n    }}\n", 3.0 * x, 5.0 * x, 11.0 * x, 9.0 * x, 2.0 * x);
        }
        text += "   }\n  }\n }\n}\nMOTION\nFrames: 4\nFrame Time: 0.008333\n";
        let channels = 6 + 3 * (2 * 5 + 5 + 2 * 4);
        for f in 0..4 {
            let mut values = vec![0.0; channels];
            values[0] = f as f64 * 10.0; // Xposition
            values[1] = 40.0;
            text += &values
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(" ");
            text.push('\n');
        }
        let bvh = Bvh::parse(&text).unwrap();
        let clip = cmu_clip(&bvh, 100.0, 120.0).unwrap();
        assert_eq!((clip.len(), clip[0].len()), (4, 22));
        let s = Skeleton::cmu_mocap();
        // LeftUpLeg sits at HipJoint + UpLeg offsets from Hips: (3, -2, 0) units, 1 cm each.
        assert!(
            (clip[0][s.index_of("left_up_leg").unwrap()] - Vector3::new(0.03, 0.38, 0.0)).norm()
                < 1e-9
        );
        assert!((clip[3][0].x - 0.3).abs() < 1e-9);
        assert!(Bvh::parse("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Xposition\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1\n").unwrap_err().to_string().contains("need 2"));
        assert!(cmu_clip(&Bvh::parse("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Xposition\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1\n").unwrap(), 1.0, 12.0).unwrap_err().to_string().contains("LeftUpLeg"));
    }
}
