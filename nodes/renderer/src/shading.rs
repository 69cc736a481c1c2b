//! The light the body reflects: Lambert and Blinn-Phong under the sun and the spot, each with
//! its shadow, and a hemisphere ambient, in linear light.
//!
//! Where the body's triangles are small on screen, a view lights each vertex it sees once and
//! their pixels interpolate that ([`VertexLight`]); larger triangles (a close-up) are lit per
//! pixel.

use nalgebra::{Point3, Vector3};

use crate::raster::{Visibility, EMPTY};
use crate::scene::{Lights, Pose, SpotCone, Stage, Surface};
use crate::shadow::ShadowMap;

const BODY_SHININESS: i32 = 24;

/// The lights as this frame sets them, with their shadow maps: what every view shades by.
pub struct Lighting<'a> {
    pub lights: &'a Lights,
    pub stage: &'a Stage,
    pub sun: &'a ShadowMap,
    pub spot: &'a ShadowMap,
    pub spot_eye: Point3<f32>,
    pub cone: SpotCone,
}

/// The light a point sends to the eye, before its colour: what the albedo is multiplied by,
/// and the highlight added to that.
#[derive(Clone, Copy, Default)]
pub struct Reflected {
    diffuse: [f32; 3],
    specular: [f32; 3],
}

impl Reflected {
    pub fn colour(&self, albedo: [f32; 3]) -> [f32; 3] {
        std::array::from_fn(|k| albedo[k] * self.diffuse[k] + self.specular[k])
    }

    /// Weighed by barycentric weights.
    pub fn mix(corners: [&Reflected; 3], w: [f32; 3]) -> Reflected {
        let mix = |f: fn(&Reflected) -> [f32; 3]| std::array::from_fn(|k| f(corners[0])[k] * w[0] + f(corners[1])[k] * w[1] + f(corners[2])[k] * w[2]);
        Reflected { diffuse: mix(|r| r.diffuse), specular: mix(|r| r.specular) }
    }
}

impl Lighting<'_> {
    /// What a point of the body with unit `normal` reflects towards `eye`; `shininess` scales
    /// its highlights.
    pub fn reflect(&self, position: &Point3<f32>, normal: &Vector3<f32>, eye: &Point3<f32>, shininess: f32) -> Reflected {
        let lights = self.lights;
        let view = (eye - position).normalize();
        // Interpolated normals can turn away at silhouettes; light the side that is seen.
        let n = if normal.dot(&view) < 0.0 { normal - view * (2.0 * normal.dot(&view)) } else { *normal };
        let up = 0.5 + 0.5 * n.z;
        let mut r = Reflected { diffuse: std::array::from_fn(|k| lights.ground_ambient[k] * (1.0 - up) + lights.sky_ambient[k] * up), specular: [0.0; 3] };
        let mut add = |to_light: Vector3<f32>, colour: [f32; 3], strength: f32, shadow: &ShadowMap| {
            let lambert = n.dot(&to_light);
            if lambert <= 0.0 || strength <= 0.0 {
                return;
            }
            let lit = strength * if lights.shadows { shadow.light_at(position, &n) } else { 1.0 };
            if lit <= 0.0 {
                return;
            }
            let highlight = if shininess > 0.0 { shininess * (to_light + view).normalize().dot(&n).max(0.0).powi(BODY_SHININESS) } else { 0.0 };
            for ((d, s), c) in r.diffuse.iter_mut().zip(&mut r.specular).zip(colour) {
                *d += c * lambert * lit;
                *s += c * highlight * lit;
            }
        };
        add(-lights.sun_direction.cast(), lights.sun_colour, 1.0, self.sun);
        let to_spot = (self.spot_eye - position).normalize();
        // The spot points straight down.
        add(to_spot, lights.spot_colour, self.cone.strength(to_spot.z), self.spot);
        r
    }
}

/// Per vertex, what it reflects towards one view's camera: kept for the vertices of the
/// triangles the view sees.
#[derive(Default)]
pub struct VertexLight {
    pub reflected: Vec<Reflected>,
    needed: Vec<bool>,
}

impl VertexLight {
    /// Lights the corners of every triangle `vis` holds.
    pub fn update(&mut self, vis: &Visibility, surface: &Surface, pose: &Pose, lighting: &Lighting, eye: &Point3<f32>) {
        let n = pose.positions.len();
        self.reflected.resize(n, Reflected::default());
        self.needed.resize(n, false);
        let [x0, x1, y0, y1] = vis.drawn;
        let mut last = EMPTY;
        for y in y0..y1 {
            for &id in &vis.id[(y * vis.width + x0) * 4..(y * vis.width + x1) * 4] {
                if id != EMPTY && id != last {
                    for v in surface.triangles[id as usize] {
                        self.needed[v as usize] = true;
                    }
                    last = id;
                }
            }
        }
        for (v, needed) in self.needed.iter_mut().enumerate() {
            if std::mem::take(needed) {
                let normal = pose.normals[v].try_normalize(1e-12).unwrap_or(Vector3::z());
                self.reflected[v] = lighting.reflect(&pose.positions[v], &normal, eye, surface.specular);
            }
        }
    }
}
