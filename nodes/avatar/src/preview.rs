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
