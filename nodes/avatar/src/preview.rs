//! A quick look at a body: orthographic views from around it (front, side, back, …), flat
//! shaded by a light from the viewer, drawn side by side into one image.

use image::{Rgb, RgbImage};
use nalgebra::Vector3;

use crate::raster::{Raster, NONE};

/// Views named by where the camera stands, as azimuths about the vertical from the body's
/// front (+x): front, left side, back.
pub const FRONT_SIDE_BACK: [f64; 3] = [0.0, std::f64::consts::FRAC_PI_2, std::f64::consts::PI];
pub const FRONT_SIDE: [f64; 2] = [0.0, std::f64::consts::FRAC_PI_2];

/// One `height`-pixel-high panel per azimuth; `colors` per vertex (linear 0–1 RGB).
pub fn views(positions: &[Vector3<f64>], triangles: &[[u32; 3]], colors: &[[f32; 3]], azimuths: &[f64], height: u32) -> RgbImage {
    let width = height / 2;
    let mut image = RgbImage::from_pixel(width * azimuths.len() as u32, height, Rgb([235, 235, 240]));
    let (lo, hi) = positions.iter().fold((Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN)), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    let centre = (lo + hi) / 2.0;
    let scale = 0.9 * height as f64 / (hi - lo).max().max(1e-9);
    for (k, &a) in azimuths.iter().enumerate() {
        let towards_camera = Vector3::new(a.cos(), a.sin(), 0.0);
        let right = Vector3::new(-a.sin(), a.cos(), 0.0);
        let project = |p: &Vector3<f64>| {
            let q = p - centre;
            [width as f64 / 2.0 + q.dot(&right) * scale, height as f64 / 2.0 - q.z * scale, q.dot(&towards_camera)]
        };
        let screen: Vec<[f64; 3]> = positions.iter().map(project).collect();
        let raster = Raster::new(&screen, triangles, width, height, true);
        for (k_pixel, &t) in raster.triangle.iter().enumerate() {
            if t == NONE {
                continue;
            }
            let t = triangles[t as usize].map(|i| i as usize);
            let normal = (positions[t[1]] - positions[t[0]]).cross(&(positions[t[2]] - positions[t[0]]));
            let shade = 0.25 + 0.75 * (normal.dot(&towards_camera) / normal.norm().max(1e-20)).max(0.0) as f32;
            let colour: [f32; 3] = std::array::from_fn(|ch| t.iter().map(|&i| colors[i][ch]).sum::<f32>() / 3.0);
            let (x, y) = (k_pixel as u32 % width, k_pixel as u32 / width);
            image.put_pixel(k as u32 * width + x, y, Rgb(colour.map(|c| (255.0 * (c * shade).clamp(0.0, 1.0).powf(1.0 / 2.2)) as u8)));
        }
    }
    image
}

/// BlazePose's bones between its 33 landmarks: face, arms, torso, legs and feet.
const BLAZEPOSE_BONES: [(usize, usize); 27] = [
    (0, 2), (0, 5), (2, 7), (5, 8), (11, 12), (11, 13), (13, 15), (12, 14), (14, 16), (15, 17), (16, 18), (11, 23), (12, 24), (23, 24),
    (23, 25), (25, 27), (27, 29), (29, 31), (27, 31), (24, 26), (26, 28), (28, 30), (30, 32), (28, 32), (15, 19), (16, 20), (9, 10),
];

/// The photo as the fit saw it: the person's mask tinted, MediaPipe's landmarks and bones in
/// yellow, and the outline of the fitted body (`fit`, its triangles `triangles`) in green.
pub fn on_photo(photo: &crate::photo::Photo, fit: &crate::fit::Fit, triangles: &[[u32; 3]]) -> RgbImage {
    let (w, h) = photo.image.dimensions();
    let mut out = photo.image.clone();
    for (p, &m) in out.pixels_mut().zip(&photo.mask) {
        if m {
            p.0 = std::array::from_fn(|c| (p.0[c] as f32 * 0.6 + [255.0, 90.0, 60.0][c] * 0.4) as u8);
        }
    }
    let screen: Vec<[f64; 3]> = fit.posed.iter().map(|v| fit.camera.project(v)).collect();
    let body = Raster::new(&screen, triangles, w, h, false).mask();
    let inside = |x: i64, y: i64| x >= 0 && y >= 0 && x < w as i64 && y < h as i64 && body[(y as u32 * w + x as u32) as usize];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            if inside(x, y) && [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)].iter().any(|&(a, b)| !inside(a, b)) {
                out.put_pixel(x as u32, y as u32, Rgb([40, 220, 90]));
            }
        }
    }
    if let Some(person) = &photo.person {
        let mut dot = |x: f64, y: f64, r: i64| {
            for (dx, dy) in (-r..=r).flat_map(|dx| (-r..=r).map(move |dy| (dx, dy))) {
                let (px, py) = (x as i64 + dx, y as i64 + dy);
                if px >= 0 && py >= 0 && px < w as i64 && py < h as i64 {
                    out.put_pixel(px as u32, py as u32, Rgb([255, 230, 0]));
                }
            }
        };
        for &(a, b) in &BLAZEPOSE_BONES {
            let (p, q) = (&person.landmarks[a], &person.landmarks[b]);
            let steps = (p.x - q.x).hypot(p.y - q.y).ceil().max(1.0) as usize;
            for s in 0..=steps {
                let t = s as f64 / steps as f64;
                dot(p.x + (q.x - p.x) * t, p.y + (q.y - p.y) * t, 0);
            }
        }
        for l in &person.landmarks {
            dot(l.x, l.y, 2);
        }
    }
    out
}
