//! Photo → avatar on a photo made by rendering the body with a known shape and pose: the fit's
//! silhouette and recovered shape, the texture front and back, the .glb round trip, and the
//! refusals.

mod common;
#[path = "../../../tests/common/gltf.rs"]
mod gltf_validator;

use a2v_avatar::body::{assets_dir, Body, Resolution, Template};
use a2v_avatar::deform::skin;
use a2v_avatar::formats::gltf;
use a2v_avatar::photo::fit;
use a2v_avatar::photo::keypoints::Keypoints;
use a2v_avatar::photo::pose::POSE_ANGLES;
use a2v_avatar::photo::to_avatar;
use a2v_avatar::photo::Photo;
use a2v_avatar::photo::{synthetic, texture};
use a2v_avatar::shape::Shape;
use image::{Rgb, RgbImage};
use nalgebra::Vector3;

const ANGLES: [f64; 6] = [0.25, 0.15, 0.05, 0.08, 0.1, 0.2];

fn truth() -> Shape {
    Shape(
        [
            ("gender", 0.6),
            ("weight", 0.5),
            ("upperleg_length", 0.4),
            ("shoulder_width", -0.4),
        ]
        .map(|(k, v)| (k.to_owned(), v))
        .into(),
    )
}

/// The truth body, its photo (400×600) and its height.
fn rendered(template: &Template) -> (Body, RgbImage, f64) {
    let body = template.body(&truth()).unwrap();
    let (image, _, height) = synthetic::photo(&body, &ANGLES, 400, 600);
    (body, image, height)
}

fn head(b: &Body, name: &str) -> Vector3<f64> {
    b.bones[b.bone(name).unwrap()].head
}

fn distance(a: [f32; 3], b: [f32; 3]) -> f32 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f32>().sqrt()
}

#[test]
fn an_avatar_from_a_rendered_photo_matches_its_silhouette_shape_and_colours() {
    let template = Template::load(&assets_dir().unwrap(), Resolution::Full).unwrap();
    let (true_body, image, height) = rendered(&template);
    let photo = Photo::from_parts(
        image.clone(),
        image.pixels().map(|p| p.0 != synthetic::BACKDROP).collect(),
    )
    .unwrap();
    let built = to_avatar::build(
        &template,
        &photo,
        &Keypoints::default(),
        Some(height),
        &mut |_, _| {},
    )
    .unwrap();
    let f = &built.fit;

    // Silhouette: measured 0.957 from the shape and pose, 0.989 with the displacement field.
    assert!(
        f.iou_shape >= 0.9 && f.iou >= 0.95,
        "IoU {:.3} / {:.3}",
        f.iou_shape,
        f.iou
    );
    // Shape: what a front silhouette shows. (Gender and weight trade off with the girths, and
    // the knee's height along the leg is invisible, so those are checked as the body they make.)
    let body = &f.body;
    let leg = |b: &Body| (head(b, "thigh_l") - head(b, "foot_l")).norm();
    let shoulders = |b: &Body| (head(b, "upperarm_l") - head(b, "upperarm_r")).norm();
    let hips = |b: &Body| {
        b.positions
            .iter()
            .filter(|p| (p.z - head(b, "thigh_l").z).abs() < 0.02)
            .map(|p| p.y.abs())
            .fold(0.0, f64::max)
    };
    assert!(
        (leg(body) - leg(&true_body)).abs() < 0.02,
        "leg {:.3} m, truth {:.3}",
        leg(body),
        leg(&true_body)
    );
    assert!(
        (shoulders(body) - shoulders(&true_body)).abs() < 0.015,
        "shoulders {:.3} m, truth {:.3}",
        shoulders(body),
        shoulders(&true_body)
    );
    assert!(
        (hips(body) - hips(&true_body)).abs() < 0.015,
        "hip half-width {:.3} m, truth {:.3}",
        hips(body),
        hips(&true_body)
    );
    assert!(
        (f.shape.get("weight") - 0.5).abs() < 0.3,
        "weight {:.2}, truth 0.5",
        f.shape.get("weight")
    );
    for (k, a) in ANGLES.iter().enumerate() {
        assert!(
            (f.angles[k] - a).abs() < 0.12,
            "{} {:.2} rad, truth {a}",
            POSE_ANGLES[k],
            f.angles[k]
        );
    }

    // The front of the texture is the photo: the avatar drawn back through the fitted camera
    // in its texture's colours matches the photo's pixels.
    let colours = texture::vertex_colours(body, &built.texture.texture);
    let again = synthetic::render(
        body,
        &f.posed,
        &texture::linear_body_colours(body, &built.texture.texture),
        &f.camera,
        400,
        600,
    );
    let both: Vec<(Rgb<u8>, Rgb<u8>)> = image
        .pixels()
        .zip(again.pixels())
        .filter(|(a, b)| a.0 != synthetic::BACKDROP && b.0 != synthetic::BACKDROP)
        .map(|(a, b)| (*a, *b))
        .collect();
    let error = both
        .iter()
        .map(|(a, b)| {
            (0..3)
                .map(|k| (a.0[k] as f32 - b.0[k] as f32).abs())
                .sum::<f32>()
                / 3.0
        })
        .sum::<f32>()
        / both.len() as f32;
    // Drawing re-shades the already shaded texture, so only a rough match is expected.
    assert!(
        error < 40.0,
        "mean colour error {error:.1}/255 over {} pixels",
        both.len()
    );

    // The back of the head is hair-coloured like the crown, not the face's skin.
    let normals = skin::normals(&body.positions, &body.triangles);
    let top = body.positions.iter().map(|p| p.z).fold(f64::MIN, f64::max);
    let back: Vec<[f32; 3]> = (0..body.render.uvs.len())
        .filter(|&r| {
            let v = body.render.source[r] as usize;
            texture::part(&body.bones[body.skin[v][0].0 as usize].name) == "head"
                && normals[v].x < -0.6
                && body.positions[v].z > top - 0.15
        })
        .map(|r| colours[r])
        .collect();
    assert!(back.len() > 50, "{} back-of-head vertices", back.len());
    let mean: [f32; 3] =
        std::array::from_fn(|k| back.iter().map(|c| c[k]).sum::<f32>() / back.len() as f32);
    let as_srgb = |c: [f32; 3]| synthetic::srgb(c).map(|v| v as f32 / 255.0);
    assert!(
        distance(mean, as_srgb(synthetic::HAIR)) < 0.5 * distance(mean, as_srgb(synthetic::SKIN)),
        "back of the head {mean:?}: hair {:?}, skin {:?}",
        as_srgb(synthetic::HAIR),
        as_srgb(synthetic::SKIN)
    );

    // The .glb reads back as the same rigged, textured body.
    let again = gltf::read(&gltf::write(&built.avatar).unwrap()).unwrap();
    assert_eq!(again.body.positions.len(), body.positions.len());
    assert_eq!(again.body.triangles, body.triangles);
    assert!(again
        .body
        .positions
        .iter()
        .zip(&body.positions)
        .all(|(a, b)| (a - b).norm() < 1e-6));
    assert!(again
        .body
        .bones
        .iter()
        .zip(&body.bones)
        .all(|(a, b)| a.name == b.name
            && a.parent == b.parent
            && (a.head - b.head).norm() < 1e-6
            && (a.tail - b.tail).norm() < 1e-6));
    assert_eq!(
        again.texture.as_ref().map(|t| t.dimensions()),
        Some((to_avatar::TEXTURE_SIZE, to_avatar::TEXTURE_SIZE))
    );
    assert_eq!(
        again.extras["shape"]["weight"],
        serde_json::json!(f.shape.get("weight"))
    );
}

fn refusal(image: &RgbImage) -> String {
    let dir = std::env::temp_dir().join(format!(
        "a2v-photo-{}-{}",
        std::process::id(),
        image.width() * 7 + image.height()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("photo.png");
    image.save(&path).unwrap();
    let error = Photo::load(&path, None)
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    let _ = std::fs::remove_dir_all(&dir);
    error
}

#[test]
fn photos_it_cannot_use_are_refused_with_the_reason() {
    let blank = RgbImage::from_pixel(400, 600, Rgb(synthetic::BACKDROP));
    assert!(
        refusal(&blank).contains("no person found"),
        "{}",
        refusal(&blank)
    );
    assert!(refusal(&common::sample("fruits.jpg")).contains("no person found"));
    let noise = common::noise(480, 640, 9);
    assert!(refusal(&noise).contains("no person found"));
    // A person the frame cuts off at the chest: the astronaut.
    let why = refusal(&common::sample("astronaut.png"));
    assert!(why.contains("cut off") && why.contains("ankle"), "{why}");
    // And one cut off at the hips, his face and hands on a camera: the cameraman.
    let why = refusal(&common::sample("camera.png"));
    assert!(why.contains("cut off") && why.contains("knee"), "{why}");
    // The man in the room, cropped at the knees (they are at about y = 370).
    let whole = common::sample("basketball1.png");
    let cut = image::imageops::crop_imm(&whole, 0, 0, 640, 330).to_image();
    let why = refusal(&cut);
    assert!(why.contains("cut off") && why.contains("ankle"), "{why}");
    assert!(refusal(&RgbImage::from_pixel(100, 120, Rgb([9, 9, 9]))).contains("too small"));
    let small = image::imageops::resize(&whole, 240, 180, image::imageops::FilterType::Triangle);
    let why = refusal(&small);
    assert!(why.contains("pixels tall"), "{why}");
    let dir = std::env::temp_dir().join(format!("a2v-photo-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("photo.png"), b"not an image at all").unwrap();
    let error = format!(
        "{:#}",
        Photo::load(&dir.join("photo.png"), None).err().unwrap()
    );
    assert!(error.contains("cannot decode"), "{error}");
    let _ = std::fs::remove_dir_all(&dir);
    // Well-formed photos pass, with their person found: a rendered body, the whole man.
    let (_, image, _) =
        rendered(&Template::load(&assets_dir().unwrap(), Resolution::Reduced3).unwrap());
    assert_eq!(refusal(&image), "");
    assert_eq!(refusal(&whole), "");
    // Mid-stride, the back knee hidden by the front leg (MediaPipe rates it unseen): the feet
    // are in the frame, so the knee is too.
    assert_eq!(refusal(&common::sample("bus.jpg")), "");
}

#[test]
fn of_two_people_the_whole_one_is_taken_and_said() {
    let dir = std::env::temp_dir().join(format!("a2v-photo-two-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    common::sample("basketball2.png")
        .save(dir.join("photo.png"))
        .unwrap();
    let photo = Photo::load(&dir.join("photo.png"), None).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(photo.notes.len(), 1, "{:?}", photo.notes);
    assert!(
        photo.notes[0].starts_with("2 people found: took the one with the hips at"),
        "{}",
        photo.notes[0]
    );
    let person = photo.person.as_ref().unwrap();
    assert!(
        person.landmarks[23].x < 200.0,
        "the man on the left is taken"
    );
    // The mask is his alone, and his keypoints reach the fit.
    let (left, _, right, _) = a2v_avatar::photo::bounds(&photo.mask, photo.image.width()).unwrap();
    assert!(left < 60 && right < 220, "the mask spans x {left}..{right}");
    assert_eq!(person.keypoints().0.len(), 13);
}

#[test]
fn openpose_keypoints_are_read_and_checked() {
    let person = |n: usize| {
        format!(
            "{{\"people\": [{{\"pose_keypoints_2d\": [{}]}}]}}",
            (0..n)
                .map(|i| if i % 3 == 2 {
                    "0.9".to_owned()
                } else {
                    format!("{}", 100 + i)
                })
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    let body25 = Keypoints::parse(&person(75)).unwrap();
    assert_eq!(body25.0.len(), 13);
    assert_eq!(body25.0[0], ("neck_01", [103.0, 104.0], 0.9));
    assert_eq!(Keypoints::parse(&person(54)).unwrap().0.len(), 13);
    assert!(format!("{:#}", Keypoints::parse(&person(30)).unwrap_err())
        .contains("expected 75 (BODY_25) or 54 (COCO-18)"));
    assert!(
        format!("{:#}", Keypoints::parse("{\"people\": []}").unwrap_err()).contains("no person")
    );
    assert!(format!(
        "{:#}",
        Keypoints::parse("{\"people\": [{}, {}]}").unwrap_err()
    )
    .contains("2 people"));
}

#[test]
fn the_bundled_avatar_passes_the_khronos_gltf_validator_and_reads_back() {
    let path = std::env::temp_dir().join(format!("a2v-bundled-{}.glb", std::process::id()));
    std::fs::write(&path, a2v_avatar::node::BUNDLED).unwrap();
    let report = gltf_validator::validated(&path);
    let _ = std::fs::remove_file(&path);
    let info = &report["info"];
    assert_eq!(
        (
            info["hasSkins"].as_bool(),
            info["hasTextures"].as_bool(),
            info["maxInfluences"].as_u64()
        ),
        (Some(true), Some(true), Some(4))
    );

    let avatar = gltf::read(a2v_avatar::node::BUNDLED).unwrap();
    assert_eq!(
        info["totalVertexCount"].as_u64(),
        Some(avatar.body.render.source.len() as u64)
    );
    assert_eq!(avatar.body.positions.len(), 13_380);
    assert_eq!(avatar.body.bones.len(), 53);
    assert!(avatar.extras["silhouette_iou"].as_f64().unwrap() >= 0.9);
    let tall = avatar
        .body
        .positions
        .iter()
        .map(|p| p.z)
        .fold(f64::MIN, f64::max);
    assert!((1.5..2.0).contains(&tall), "{tall} m tall");
}

/// `name`, one of the sample photos, fitted as `a2v avatar build` fits it.
fn fitted(name: &str) -> (Photo, fit::Fit) {
    let dir = std::env::temp_dir().join(format!("a2v-photo-pose-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    common::sample(name).save(dir.join("photo.png")).unwrap();
    let photo = Photo::load(&dir.join("photo.png"), None).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let space = a2v_avatar::shape::ShapeSpace::new(
        &Template::load(&assets_dir().unwrap(), Resolution::Full).unwrap(),
    )
    .unwrap();
    let keypoints = photo.person.as_ref().unwrap().keypoints();
    let f = fit::fit(&space, &photo, &keypoints, None, &mut |_, _| {}).unwrap();
    (photo, f)
}

#[test]
fn the_fit_takes_the_pose_from_the_photo() {
    // The man holding a ball up, forearms raised across his chest: the fitted body's wrists
    // and ankles land on MediaPipe's, and its silhouette on his.
    let (photo, f) = fitted("basketball2.png");
    let person = photo.person.as_ref().unwrap();
    let tall = person.landmarks[28].y - person.landmarks[0].y;
    let transforms = skin::bone_transforms(&f.body, &f.pose);
    for (bone, landmark) in [
        ("hand_l", 15),
        ("hand_r", 16),
        ("foot_l", 27),
        ("foot_r", 28),
    ] {
        let b = f.body.bone(bone).unwrap();
        let q = f
            .camera
            .project(&(transforms[b] * nalgebra::Point3::from(f.body.bones[b].head)).coords);
        let gap = (q[0] - person.landmarks[landmark].x).hypot(q[1] - person.landmarks[landmark].y);
        eprintln!("{bone}: {gap:.1} px from MediaPipe's landmark ({tall:.0} px tall)");
        assert!(gap < 0.06 * tall, "{bone}: {gap:.1} px from the photo's");
    }
    assert!(f.iou > 0.8, "basketball2.png: silhouette IoU {:.3}", f.iou);
    // A player leaning into a kick: the lean and both arms are fitted (0.62 with the torso
    // upright).
    let (_, f) = fitted("messi5.jpg");
    assert!(f.iou > 0.7, "messi5.jpg: silhouette IoU {:.3}", f.iou);
    // A man in a long coat walking by a bus, one knee hidden behind the other leg.
    let (_, f) = fitted("bus.jpg");
    assert!(f.iou > 0.8, "bus.jpg: silhouette IoU {:.3}", f.iou);
}

/// A PNG of only its header: a `w`×`h` photo whose pixels would not fit in memory.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = (crc >> 1) ^ (0xedb8_8320 & (crc & 1).wrapping_neg());
            }
        }
        !crc
    }
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    for (kind, data) in [
        (
            &b"IHDR"[..],
            [&w.to_be_bytes()[..], &h.to_be_bytes(), &[8, 2, 0, 0, 0]].concat(),
        ),
        // Enough for a decoder to reach the pixels and stop: they are not there.
        (b"IDAT", vec![]),
        (b"IEND", vec![]),
    ] {
        let body = [kind, &data].concat();
        png.extend((data.len() as u32).to_be_bytes());
        png.extend(&body);
        png.extend(crc32(&body).to_be_bytes());
    }
    png
}

#[test]
fn grey_16_bit_and_transparent_photos_are_taken_and_huge_or_empty_ones_refused_unread() {
    let dir = std::env::temp_dir().join(format!("a2v-photo-formats-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let load = |name: &str| {
        Photo::load(&dir.join(name), None)
            .err()
            .map(|e| format!("{e:#}"))
            .unwrap_or_default()
    };
    let whole = image::DynamicImage::ImageRgb8(common::sample("basketball1.png"));
    whole.to_luma8().save(dir.join("grey.png")).unwrap();
    whole.to_rgb16().save(dir.join("deep.png")).unwrap();
    assert_eq!(load("grey.png"), "");
    assert_eq!(load("deep.png"), "");
    // Transparency is the mask: the person is the opaque part, whatever MediaPipe would say.
    let (_, image, _) =
        rendered(&Template::load(&assets_dir().unwrap(), Resolution::Reduced3).unwrap());
    let mut cutout = image::DynamicImage::ImageRgb8(image.clone()).to_rgba8();
    for p in cutout.pixels_mut() {
        if p.0[..3] == synthetic::BACKDROP {
            p.0[3] = 0;
        }
    }
    cutout.save(dir.join("cutout.png")).unwrap();
    let photo = Photo::load(&dir.join("cutout.png"), None).unwrap();
    let opaque = cutout.pixels().filter(|p| p.0[3] > 127).count();
    let masked = photo.mask.iter().filter(|&&m| m).count();
    assert!(
        masked.abs_diff(opaque) * 20 < opaque,
        "mask {masked} px, opaque {opaque} px"
    );
    // 20000² rgb8 would take 1.2 GB: the header alone refuses it.
    std::fs::write(dir.join("huge.png"), png_header(20_000, 20_000)).unwrap();
    let why = load("huge.png");
    assert!(why.contains("20000×20000: too large"), "{why}");
    std::fs::write(dir.join("empty.png"), png_header(0, 0)).unwrap();
    let why = load("empty.png");
    assert!(
        why.contains("empty.png") && (why.contains("too small") || why.contains("cannot decode")),
        "{why}"
    );
    std::fs::write(dir.join("nothing.png"), b"").unwrap();
    assert!(load("nothing.png").contains("cannot decode"));
    let _ = std::fs::remove_dir_all(&dir);
}
