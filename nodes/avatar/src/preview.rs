//! A quick look at a body: orthographic views from around it (front, side, back, …), flat
//! shaded by a light from the viewer, drawn side by side into one image.

use image::{Rgb, RgbImage};
use nalgebra::Vector3;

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
            (width as f64 / 2.0 + q.dot(&right) * scale, height as f64 / 2.0 - q.z * scale, q.dot(&towards_camera))
        };
        let screen: Vec<(f64, f64, f64)> = positions.iter().map(project).collect();
        let mut depth = vec![f64::NEG_INFINITY; (width * height) as usize];
        for t in triangles {
            let [a, b, c] = t.map(|i| screen[i as usize]);
            let normal = (positions[t[1] as usize] - positions[t[0] as usize]).cross(&(positions[t[2] as usize] - positions[t[0] as usize]));
            let facing = normal.dot(&towards_camera) / normal.norm().max(1e-20);
            if facing <= 0.0 {
                continue; // seen from behind
            }
            let colour: [f32; 3] = std::array::from_fn(|ch| t.iter().map(|&i| colors[i as usize][ch]).sum::<f32>() / 3.0);
            let shade = 0.25 + 0.75 * facing as f32;
            let pixel = Rgb(colour.map(|c| (255.0 * (c * shade).clamp(0.0, 1.0).powf(1.0 / 2.2)) as u8));
            let area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
            if area.abs() < 1e-12 {
                continue;
            }
            let (x0, x1) = (a.0.min(b.0).min(c.0).floor().max(0.0) as u32, (a.0.max(b.0).max(c.0).ceil() as u32).min(width - 1));
            let (y0, y1) = (a.1.min(b.1).min(c.1).floor().max(0.0) as u32, (a.1.max(b.1).max(c.1).ceil() as u32).min(height - 1));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let w0 = ((b.0 - px) * (c.1 - py) - (b.1 - py) * (c.0 - px)) / area;
                    let w1 = ((c.0 - px) * (a.1 - py) - (c.1 - py) * (a.0 - px)) / area;
                    let w2 = 1.0 - w0 - w1;
                    if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                        continue;
                    }
                    let z = w0 * a.2 + w1 * b.2 + w2 * c.2;
                    let slot = &mut depth[(y * width + x) as usize];
                    if z > *slot {
                        *slot = z;
                        image.put_pixel(k as u32 * width + x, y, pixel);
                    }
                }
            }
        }
    }
    image
}
