//! The avatar as a skinned, textured glTF 2.0 binary (.glb): the seam-split render mesh with
//! normals, UVs, four joints and weights per vertex, the rig as a node tree with its inverse
//! bind matrices, the texture as an embedded PNG, and the fit's facts under `extras`. glTF is
//! Y up with the model facing +Z, so (X, Y, Z) = (y, z, x) of ROS's (x forward, y left, z up).
//! [`read`] loads what [`write`] wrote (the custom `_SOURCE` attribute names each render
//! vertex's body vertex, so the deforming mesh is rebuilt without its UV seams).

use anyhow::{bail, ensure, Context as _, Result};
use image::RgbImage;
use nalgebra::Vector3;
use serde_json::{json, Value};

use crate::body::{Body, Bone, RenderMesh};
use crate::deform::skin;

pub struct Avatar {
    pub body: Body,
    pub texture: Option<RgbImage>,
    /// Anything else to keep (shape parameters, fit quality), stored as the scene's extras.
    pub extras: Value,
}

fn to_gltf(p: &Vector3<f64>) -> [f32; 3] {
    [p.y as f32, p.z as f32, p.x as f32]
}

fn from_gltf(p: [f32; 3]) -> Vector3<f64> {
    Vector3::new(p[2] as f64, p[0] as f64, p[1] as f64)
}

const FLOAT: u32 = 5126;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;

#[derive(Default)]
struct Buffer {
    bytes: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Buffer {
    fn view(&mut self, data: &[u8], target: Option<u32>) -> usize {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        let mut view =
            json!({"buffer": 0, "byteOffset": self.bytes.len(), "byteLength": data.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.bytes.extend_from_slice(data);
        self.views.push(view);
        self.views.len() - 1
    }

    fn accessor(
        &mut self,
        data: &[u8],
        component: u32,
        kind: &str,
        count: usize,
        target: Option<u32>,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> usize {
        let view = self.view(data, target);
        let mut a =
            json!({"bufferView": view, "componentType": component, "count": count, "type": kind});
        if let Some((lo, hi)) = bounds {
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }
}

fn bytes<T: Copy, const N: usize>(v: &[[T; N]], each: impl Fn(T) -> [u8; 4]) -> Vec<u8> {
    v.iter().flatten().flat_map(|&x| each(x)).collect()
}

/// The .glb bytes of `avatar`.
pub fn write(avatar: &Avatar) -> Result<Vec<u8>> {
    let body = &avatar.body;
    let r = &body.render;
    let normals = skin::normals(&body.positions, &body.triangles);
    let mut buf = Buffer::default();
    let positions: Vec<[f32; 3]> = r
        .source
        .iter()
        .map(|&s| to_gltf(&body.positions[s as usize]))
        .collect();
    let lo = positions.iter().fold([f32::MAX; 3], |a, p| {
        std::array::from_fn(|k| a[k].min(p[k]))
    });
    let hi = positions.iter().fold([f32::MIN; 3], |a, p| {
        std::array::from_fn(|k| a[k].max(p[k]))
    });
    let n = positions.len();
    let position = buf.accessor(
        &bytes(&positions, f32::to_le_bytes),
        FLOAT,
        "VEC3",
        n,
        Some(34962),
        Some((lo, hi)),
    );
    let normal_data: Vec<[f32; 3]> = r
        .source
        .iter()
        .map(|&s| to_gltf(&normals[s as usize]))
        .collect();
    let normal = buf.accessor(
        &bytes(&normal_data, f32::to_le_bytes),
        FLOAT,
        "VEC3",
        n,
        Some(34962),
        None,
    );
    let uvs: Vec<[f32; 2]> = r.uvs.iter().map(|uv| [uv[0], 1.0 - uv[1]]).collect();
    let uv = buf.accessor(
        &bytes(&uvs, f32::to_le_bytes),
        FLOAT,
        "VEC2",
        n,
        Some(34962),
        None,
    );
    let influence = |s: u32, k: usize| body.skin[s as usize].get(k).copied().unwrap_or((0, 0.0));
    let joints: Vec<u8> = r
        .source
        .iter()
        .flat_map(|&s| (0..4).flat_map(move |k| influence(s, k).0.to_le_bytes()))
        .collect();
    let joint = buf.accessor(&joints, UNSIGNED_SHORT, "VEC4", n, Some(34962), None);
    let weights: Vec<[f32; 4]> = r
        .source
        .iter()
        .map(|&s| std::array::from_fn(|k| influence(s, k).1))
        .collect();
    let weight = buf.accessor(
        &bytes(&weights, f32::to_le_bytes),
        FLOAT,
        "VEC4",
        n,
        Some(34962),
        None,
    );
    // glTF allows vertex attributes of floats, bytes and shorts only; floats hold every index
    // below 2²⁴ exactly.
    let source = buf.accessor(
        &r.source
            .iter()
            .flat_map(|&s| (s as f32).to_le_bytes())
            .collect::<Vec<u8>>(),
        FLOAT,
        "SCALAR",
        n,
        Some(34962),
        None,
    );
    let indices = buf.accessor(
        &bytes(&r.triangles, u32::to_le_bytes),
        UNSIGNED_INT,
        "SCALAR",
        r.triangles.len() * 3,
        Some(34963),
        None,
    );
    let inverse_bind: Vec<u8> = body
        .bones
        .iter()
        .flat_map(|b| {
            let h = to_gltf(&b.head);
            [
                1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -h[0], -h[1], -h[2],
                1.0f32,
            ]
        })
        .flat_map(f32::to_le_bytes)
        .collect();
    let inverse_bind = buf.accessor(&inverse_bind, FLOAT, "MAT4", body.bones.len(), None, None);

    // Node 0 is the mesh; nodes 1.. the bones, translated from their parent's head.
    let mut nodes = vec![json!({"name": "avatar", "mesh": 0, "skin": 0})];
    for (b, bone) in body.bones.iter().enumerate() {
        let offset = bone.head
            - bone
                .parent
                .map(|p| body.bones[p].head)
                .unwrap_or_else(Vector3::zeros);
        let children: Vec<usize> = (0..body.bones.len())
            .filter(|&c| body.bones[c].parent == Some(b))
            .map(|c| c + 1)
            .collect();
        let mut node = json!({"name": bone.name, "translation": to_gltf(&offset)});
        if !children.is_empty() {
            node["children"] = json!(children);
        }
        nodes.push(node);
    }
    let roots: Vec<usize> = (0..body.bones.len())
        .filter(|&b| body.bones[b].parent.is_none())
        .map(|b| b + 1)
        .collect();
    let scene_nodes: Vec<usize> = std::iter::once(0).chain(roots.iter().copied()).collect();
    let mut primitive = json!({"attributes": {"POSITION": position, "NORMAL": normal, "TEXCOORD_0": uv, "JOINTS_0": joint, "WEIGHTS_0": weight, "_SOURCE": source}, "indices": indices, "mode": 4});
    let mut document = json!({
        "asset": {"version": "2.0", "generator": concat!("action2video-ros a2v-avatar ", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"name": "avatar", "nodes": scene_nodes, "extras": {"a2v": avatar.extras.clone(), "bone_tails": body.bones.iter().map(|b| to_gltf(&b.tail)).collect::<Vec<_>>()}}],
        "nodes": nodes,
        "meshes": [{"name": "body", "primitives": []}],
        "skins": [{"joints": (1..=body.bones.len()).collect::<Vec<_>>(), "inverseBindMatrices": inverse_bind, "skeleton": roots.first().copied().unwrap_or(1)}],
    });
    if let Some(texture) = &avatar.texture {
        let mut png = Vec::new();
        texture.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
        let view = buf.view(&png, None);
        document["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
        document["samplers"] =
            json!([{"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071}]);
        document["textures"] = json!([{"source": 0, "sampler": 0}]);
        document["materials"] = json!([{"name": "skin", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0, "roughnessFactor": 0.9}}]);
        primitive["material"] = json!(0);
    }
    document["meshes"][0]["primitives"] = json!([primitive]);
    while buf.bytes.len() % 4 != 0 {
        buf.bytes.push(0);
    }
    document["buffers"] = json!([{"byteLength": buf.bytes.len()}]);
    document["bufferViews"] = json!(buf.views);
    document["accessors"] = json!(buf.accessors);
    let mut text = serde_json::to_vec(&document)?;
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let mut out = Vec::with_capacity(28 + text.len() + buf.bytes.len());
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((12 + 8 + text.len() + 8 + buf.bytes.len()) as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&(buf.bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&buf.bytes);
    Ok(out)
}

/// An avatar [`write`] wrote.
pub fn read(glb: &[u8]) -> Result<Avatar> {
    ensure!(
        glb.len() >= 20 && &glb[..4] == b"glTF",
        "not a glTF binary (.glb): no glTF header"
    );
    let word = |at: usize| -> Result<usize> {
        Ok(u32::from_le_bytes(
            glb.get(at..at + 4)
                .context("the .glb is cut short")?
                .try_into()?,
        ) as usize)
    };
    ensure!(word(4)? == 2, "glTF version {} (only 2 is read)", word(4)?);
    let json_len = word(12)?;
    ensure!(
        &glb[16..20] == b"JSON",
        "the .glb's first chunk is not JSON"
    );
    let doc: Value = serde_json::from_slice(
        glb.get(20..20 + json_len)
            .context("the .glb is cut short")?,
    )
    .context("the .glb's JSON chunk")?;
    let bin_at = 20 + json_len;
    let bin_len = word(bin_at)?;
    let bin = glb
        .get(bin_at + 8..bin_at + 8 + bin_len)
        .context("the .glb's binary chunk is cut short")?;
    let view = |index: &Value| -> Result<&[u8]> {
        let v = &doc["bufferViews"][index.as_u64().context("no bufferView")? as usize];
        let (start, len) = (
            v["byteOffset"].as_u64().unwrap_or(0) as usize,
            v["byteLength"]
                .as_u64()
                .context("bufferView without byteLength")? as usize,
        );
        ensure!(
            v.get("byteStride").is_none(),
            "interleaved buffer views are not read"
        );
        start
            .checked_add(len)
            .and_then(|end| bin.get(start..end))
            .context("a bufferView runs past the binary chunk")
    };
    let accessor = |index: &Value, component: u32, width: usize| -> Result<Vec<u32>> {
        let a = &doc["accessors"][index.as_u64().context("no accessor")? as usize];
        ensure!(
            a["componentType"] == component,
            "accessor {index}: component type {} where {component} was expected",
            a["componentType"]
        );
        let count = a["count"].as_u64().context("accessor without count")? as usize;
        let data = view(&a["bufferView"])?;
        let size = if component == UNSIGNED_SHORT { 2 } else { 4 };
        let count = count
            .checked_mul(width)
            .filter(|c| c.checked_mul(size).is_some_and(|bytes| bytes <= data.len()))
            .with_context(|| format!("accessor {index} runs past its buffer view"))?;
        Ok((0..count)
            .map(|k| {
                if size == 2 {
                    u16::from_le_bytes([data[2 * k], data[2 * k + 1]]) as u32
                } else {
                    u32::from_le_bytes(data[4 * k..4 * k + 4].try_into().unwrap())
                }
            })
            .collect())
    };
    let floats = |index: &Value, width: usize| -> Result<Vec<f32>> {
        Ok(accessor(index, FLOAT, width)?
            .into_iter()
            .map(f32::from_bits)
            .collect())
    };
    let primitive = &doc["meshes"][0]["primitives"][0];
    let attributes = &primitive["attributes"];
    let positions = floats(&attributes["POSITION"], 3)?;
    let uvs = floats(&attributes["TEXCOORD_0"], 2)?;
    let joints = accessor(&attributes["JOINTS_0"], UNSIGNED_SHORT, 4)?;
    let weights = floats(&attributes["WEIGHTS_0"], 4)?;
    let source: Vec<u32> = floats(
        attributes
            .get("_SOURCE")
            .context("this .glb has no _SOURCE attribute: only avatars a2v wrote are read")?,
        1,
    )?
    .into_iter()
    .map(|s| s as u32)
    .collect();
    let indices = accessor(&primitive["indices"], UNSIGNED_INT, 1)?;
    let n = source.len();
    ensure!(
        positions.len() == 3 * n
            && uvs.len() == 2 * n
            && joints.len() == 4 * n
            && weights.len() == 4 * n,
        "the mesh's attributes disagree on the vertex count"
    );
    // Seams split a body vertex into several rendered ones, never the other way round.
    let vertices = source.iter().map(|&s| s as usize + 1).max().unwrap_or(0);
    ensure!(
        vertices <= n,
        "_SOURCE names body vertex {} of a mesh of {n} vertices",
        vertices - 1
    );
    ensure!(
        indices.len() % 3 == 0 && indices.iter().all(|&i| (i as usize) < n),
        "triangle indices beyond the {n} vertices"
    );
    let mut body_positions = vec![Vector3::zeros(); vertices];
    let mut skin_weights = vec![Vec::new(); vertices];
    for r in 0..n {
        let s = source[r] as usize;
        body_positions[s] =
            from_gltf([positions[3 * r], positions[3 * r + 1], positions[3 * r + 2]]);
        skin_weights[s] = (0..4)
            .filter(|&k| weights[4 * r + k] > 0.0)
            .map(|k| (joints[4 * r + k] as u16, weights[4 * r + k]))
            .collect();
    }
    let render_tris: Vec<[u32; 3]> = indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect();
    let skin_joints: Vec<usize> = doc["skins"][0]["joints"]
        .as_array()
        .context("no skin")?
        .iter()
        .map(|j| j.as_u64().unwrap_or(0) as usize)
        .collect();
    let tails = doc["scenes"][0]["extras"]["bone_tails"]
        .as_array()
        .context("no bone_tails in the scene's extras")?;
    ensure!(
        tails.len() == skin_joints.len(),
        "{} bone tails for {} joints",
        tails.len(),
        skin_joints.len()
    );
    let node = |i: usize| &doc["nodes"][i];
    let parent_of = |i: usize| {
        skin_joints.iter().position(|&p| {
            node(p)["children"]
                .as_array()
                .is_some_and(|c| c.iter().any(|c| c.as_u64() == Some(i as u64)))
        })
    };
    let vec3 = |v: &Value| -> Result<[f32; 3]> {
        let a = v.as_array().context("expected [x, y, z]")?;
        ensure!(a.len() == 3, "expected [x, y, z]");
        Ok(std::array::from_fn(|k| a[k].as_f64().unwrap_or(0.0) as f32))
    };
    let mut bones: Vec<Bone> = Vec::new();
    for (b, &j) in skin_joints.iter().enumerate() {
        let parent = parent_of(j);
        if parent.is_some_and(|p| p >= b) {
            bail!("joint {b} comes before its parent");
        }
        let offset = from_gltf(vec3(&node(j)["translation"])?);
        let head = parent.map(|p| bones[p].head).unwrap_or_else(Vector3::zeros) + offset;
        bones.push(Bone {
            name: node(j)["name"].as_str().unwrap_or_default().to_owned(),
            parent,
            head,
            tail: from_gltf(vec3(&tails[b])?),
        });
    }
    let texture = match doc["images"][0].get("bufferView") {
        Some(v) => Some(
            image::load_from_memory_with_format(view(v)?, image::ImageFormat::Png)
                .context("the embedded texture")?
                .to_rgb8(),
        ),
        None => None,
    };
    Ok(Avatar {
        body: Body {
            positions: body_positions,
            triangles: render_tris
                .iter()
                .map(|t| t.map(|i| source[i as usize]))
                .collect(),
            render: RenderMesh {
                source,
                uvs: uvs.chunks(2).map(|uv| [uv[0], 1.0 - uv[1]]).collect(),
                triangles: render_tris,
            },
            bones,
            skin: skin_weights,
        },
        texture,
        extras: doc["scenes"][0]["extras"]["a2v"].clone(),
    })
}
