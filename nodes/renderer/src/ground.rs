//! The ground plane as one view sees it: where a pixel's ray meets it, its checkerboard, and
//! its light. A row of pixels is shaded in branch-free f32 loops that the compiler turns into
//! vector code; only the pixels inside a shadow map's footprint look the map up.

use nalgebra::{Point3, Vector3};

use crate::camera::Camera;
use crate::scene::SpotCone;
use crate::shading::Lighting;
use crate::shadow::ShadowMap;

/// The ground ends this far away (in inverse depth: 1/80 m).
const FAR: f32 = 1.0 / 80.0;

pub struct GroundView<'a> {
    scene: &'a Lighting<'a>,
    /// A pixel's ray in the world, unnormalized: origin + along_x · x + along_y · y.
    origin: Vector3<f32>,
    along_x: Vector3<f32>,
    along_y: Vector3<f32>,
    eye: Point3<f32>,
    /// The ground's height less the eye's (negative).
    drop: f32,
    /// The ground's inverse depth, a·x + b·y + c in pixels.
    plane: [f32; 3],
    light: Light,
    /// Where each map may shadow the ground (x from, x to, y from, y to); empty without shadows.
    footprints: [[f32; 4]; 2],
}

/// The ground's tiles and light, copied out of the scene so that loops over a row read them
/// from registers (through references they might alias the row being written).
#[derive(Clone, Copy)]
struct Light {
    tiles: [[f32; 3]; 2],
    per_tile: f32,
    ambient: [f32; 3],
    /// The sun's Lambert term on the ground, times its colour.
    sun: [f32; 3],
    spot: [f32; 3],
    /// The spot's position relative to the ground below it.
    spot_above: [f32; 3],
    cone: SpotCone,
}

impl Light {
    /// The colour at a ground point, its two lights reaching it by these fractions: branch-free,
    /// for vector loops.
    #[inline(always)]
    fn colour(&self, x: f32, y: f32, sun: f32, spot: f32) -> [f32; 3] {
        let [dark, light] = self.tiles;
        let odd = odd_sum(floor_small(x * self.per_tile), floor_small(y * self.per_tile));
        let [sx, sy, up] = self.spot_above;
        let (to_x, to_y) = (sx - x, sy - y);
        let cos = up / (to_x * to_x + to_y * to_y + up * up).sqrt();
        let spot = spot * self.cone.strength(cos) * cos.max(0.0);
        std::array::from_fn(|k| (dark[k] + (light[k] - dark[k]) * odd) * (self.ambient[k] + self.sun[k] * sun + self.spot[k] * spot))
    }
}

/// Adding this to a float under 2^22 in size rounds it to an integer: its last mantissa bit
/// is then the integer's lowest bit. Unlike `as i32`, which saturates, it vectorizes.
const ROUND: f32 = 12_582_912.0;

/// Down to an integer, for values under 2^22 in size (tiles within 2,000 km).
#[inline(always)]
fn floor_small(v: f32) -> f32 {
    let nearest = (v + ROUND) - ROUND;
    nearest - if nearest > v { 1.0 } else { 0.0 }
}

/// 1 where the sum of two integers (as floats) is odd, else 0.
#[inline(always)]
fn odd_sum(a: f32, b: f32) -> f32 {
    ((a + b + ROUND).to_bits() & 1) as f32
}

/// One row's ground points and colours at the pixel centres, side by side per quantity.
#[derive(Default)]
pub struct GroundRow {
    x: Vec<f32>,
    y: Vec<f32>,
    /// How much of the sun's and the spot's light reaches each point.
    sun: Vec<f32>,
    spot: Vec<f32>,
    pub colour: [Vec<f32>; 3],
}

/// Whether a ground point lies in a box (x from, x to, y from, y to).
#[inline(always)]
fn inside(b: &[f32; 4], x: f32, y: f32) -> bool {
    x >= b[0] && x <= b[1] && y >= b[2] && y <= b[3]
}

/// How much of a map's light reaches a ground point (with `footprint`, that map's).
#[inline(always)]
fn lit(map: &ShadowMap, footprint: &[f32; 4], p: &Point3<f32>) -> f32 {
    if inside(footprint, p.x, p.y) {
        map.light_at(p, &Vector3::z())
    } else {
        1.0
    }
}

const NOWHERE: [f32; 4] = [f32::INFINITY, f32::NEG_INFINITY, f32::INFINITY, f32::NEG_INFINITY];
const EVERYWHERE: [f32; 4] = [f32::NEG_INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::INFINITY];

impl<'a> GroundView<'a> {
    /// None when the camera is not above the ground.
    pub fn new(scene: &'a Lighting<'a>, camera: &Camera) -> Option<Self> {
        let k = &camera.intrinsics;
        let eye = camera.eye();
        let ground = scene.stage.ground_height;
        if eye.z <= ground {
            return None;
        }
        let to_world = camera.world_to_camera.rotation.to_rotation_matrix().inverse();
        let m = to_world.matrix();
        let (along_x, along_y) = (m.column(0) / k.fx, m.column(1) / k.fy);
        let origin = m.column(2) - along_x * k.cx - along_y * k.cy;
        // Inverse depth is the ray's camera z (1) over its length to the plane.
        let h = ground - eye.z;
        let plane = [along_x.z / h, along_y.z / h, origin.z / h].map(|v| v as f32);
        let l = scene.lights;
        let light = Light {
            tiles: scene.stage.tiles,
            per_tile: (1.0 / scene.stage.tile_size) as f32,
            ambient: l.sky_ambient,
            sun: l.sun_colour.map(|c| c * (-l.sun_direction.z).max(0.0) as f32),
            spot: l.spot_colour,
            spot_above: [scene.spot_eye.x, scene.spot_eye.y, scene.spot_eye.z - ground as f32],
            cone: scene.cone,
        };
        let footprint = |map: &ShadowMap| map.footprint(ground as f32).unwrap_or(EVERYWHERE);
        let footprints = if l.shadows { [footprint(scene.sun), footprint(scene.spot)] } else { [NOWHERE; 2] };
        Some(GroundView {
            scene,
            origin: origin.cast(),
            along_x: along_x.cast(),
            along_y: along_y.cast(),
            eye: eye.cast(),
            drop: h as f32,
            plane,
            light,
            footprints,
        })
    }

    /// Whether the ground is seen at a point of the screen, and is nearer than `inverse_depth`.
    #[inline(always)]
    pub fn covers(&self, x: f32, y: f32, inverse_depth: f32) -> bool {
        let [a, b, c] = self.plane;
        let g = a * x + b * y + c;
        g > FAR && g >= inverse_depth
    }

    /// Per pixel of row `y`, which of its samples see the ground (bit s for sample s), were
    /// there no body; whether any pixel sees it with some samples only (the horizon).
    #[inline(always)]
    pub fn coverage(&self, y: usize, samples: &[[f32; 2]; 4], bits: &mut [u8]) -> bool {
        let [a, b, c] = self.plane;
        let rows = samples.map(|o| a * o[0] + b * (y as f32 + o[1]) + c);
        // The inverse depth is linear along the row: where each sample sees the same at both
        // ends, it does all along (every row but the horizon's, for a level camera).
        let across = a * (bits.len() as f32 - 1.0);
        let ends = rows.map(|r| (r > FAR, r + across > FAR));
        if ends.iter().all(|(first, last)| first == last) {
            let same: u8 = ends.iter().enumerate().map(|(s, e)| (e.0 as u8) << s).sum();
            bits.fill(same);
            return same != 0 && same != 0b1111;
        }
        let mut horizon = false;
        for (x, bits) in bits.iter_mut().enumerate() {
            let g = a * x as f32;
            *bits = (g + rows[0] > FAR) as u8 | ((g + rows[1] > FAR) as u8) << 1 | ((g + rows[2] > FAR) as u8) << 2 | ((g + rows[3] > FAR) as u8) << 3;
            horizon |= (*bits != 0) & (*bits != 0b1111);
        }
        horizon
    }

    /// Where the ray through a point of the screen meets the ground.
    #[inline(always)]
    fn meet(&self, x: f32, y: f32) -> (f32, f32) {
        let d = self.origin + self.along_x * x + self.along_y * y;
        let t = self.drop / d.z;
        (self.eye.x + d.x * t, self.eye.y + d.y * t)
    }

    /// The colour at a ground point, shadows included.
    #[inline(always)]
    fn shaded(&self, x: f32, y: f32) -> [f32; 3] {
        let p = Point3::new(x, y, self.scene.stage.ground_height as f32);
        self.light.colour(x, y, lit(self.scene.sun, &self.footprints[0], &p), lit(self.scene.spot, &self.footprints[1], &p))
    }

    /// The ground's colour at one point of the screen.
    #[inline(always)]
    pub fn at(&self, x: f32, y: f32) -> [f32; 3] {
        let (gx, gy) = self.meet(x, y);
        self.shaded(gx, gy)
    }

    /// Shades a row of pixel centres; false, and nothing shaded, when the row sees no ground.
    #[inline(always)]
    pub fn row(&self, y: usize, width: usize, row: &mut GroundRow) -> bool {
        let y = y as f32 + 0.5;
        if !(self.covers(0.5, y, 0.0) || self.covers(width as f32 - 0.5, y, 0.0)) {
            return false;
        }
        for v in [&mut row.x, &mut row.y, &mut row.sun, &mut row.spot].into_iter().chain(&mut row.colour) {
            v.resize(width, 0.0);
        }
        let (xs, ys) = (&mut row.x[..width], &mut row.y[..width]);
        for i in 0..width {
            (xs[i], ys[i]) = self.meet(i as f32 + 0.5, y);
        }
        // How much of each light reaches the points: looked up only inside the maps' footprints.
        let height = self.scene.stage.ground_height as f32;
        for (reaching, (map, footprint)) in [&mut row.sun, &mut row.spot].into_iter().zip([self.scene.sun, self.scene.spot].into_iter().zip(&self.footprints)) {
            for i in 0..width {
                reaching[i] = lit(map, footprint, &Point3::new(xs[i], ys[i], height));
            }
        }
        let [r, g, b] = &mut row.colour;
        let (r, g, b) = (&mut r[..width], &mut g[..width], &mut b[..width]);
        let (sun, spot) = (&row.sun[..width], &row.spot[..width]);
        let light = self.light;
        for i in 0..width {
            [r[i], g[i], b[i]] = light.colour(xs[i], ys[i], sun[i], spot[i]);
        }
        true
    }
}
