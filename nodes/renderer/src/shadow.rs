//! Shadow maps for the two lights, drawn once per frame for all the views: an orthographic map
//! along the directional light and a perspective map from the spot light, each looked up with
//! a 3-texel box filter (percentage-closer filtering) for soft edges.

use nalgebra::{Point3, Rotation3, Vector3};

use crate::raster::DepthMap;
use crate::scene::{Pose, Surface};

#[derive(Clone, Copy, Debug)]
enum Projection {
    /// Texels per metre across the light's view, and the depth origin.
    Orthographic { scale: f64 },
    /// Focal length in texels.
    Perspective { focal: f64 },
}

/// A light's view of the body and the depth map drawn from it.
pub struct ShadowMap {
    rotation: Rotation3<f64>,
    origin: Point3<f64>,
    projection: Projection,
    /// Metres of depth the lookup forgives, against acne on lit surfaces.
    bias: f64,
    pub map: DepthMap,
}

impl ShadowMap {
    pub fn new(size: usize) -> Self {
        ShadowMap { rotation: Rotation3::identity(), origin: Point3::origin(), projection: Projection::Orthographic { scale: 1.0 }, bias: 0.0, map: DepthMap::new(size) }
    }

    fn look(&mut self, origin: Point3<f64>, forward: Vector3<f64>) {
        let side = if forward.z.abs() > 0.99 { Vector3::x() } else { Vector3::z() };
        let right = forward.cross(&side).normalize();
        let down = forward.cross(&right);
        self.rotation = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_rows(&[right.transpose(), down.transpose(), forward.transpose()]));
        self.origin = origin;
    }

    /// Texel x, y and nearness (see [`DepthMap`]) of a world point, and its depth.
    #[inline]
    fn to_map(&self, p: &Point3<f64>) -> ([f64; 3], f64) {
        let c = self.rotation * (p - self.origin);
        let half = self.map.size as f64 / 2.0;
        match self.projection {
            Projection::Orthographic { scale } => ([half + scale * c.x, half + scale * c.y, -c.z], c.z),
            Projection::Perspective { focal } => ([half + focal * c.x / c.z, half + focal * c.y / c.z, 1.0 / c.z], c.z),
        }
    }

    /// The nearness (see [`DepthMap`]) of a point at `depth`: a texel shadows a point iff its
    /// nearness is above the point's, so the lookup compares nearness and converts once.
    fn nearness_at(&self, depth: f64) -> f32 {
        match self.projection {
            Projection::Orthographic { .. } => -depth as f32,
            Projection::Perspective { .. } => (1.0 / depth) as f32,
        }
    }

    /// Aims an orthographic map along `direction` at the body within `radius` of `centre`.
    pub fn directional(&mut self, direction: Vector3<f64>, centre: Point3<f64>, radius: f64) {
        self.look(centre - direction * (radius + 1.0), direction);
        let scale = self.map.size as f64 / (2.0 * radius);
        self.projection = Projection::Orthographic { scale };
        self.bias = 2.0 / scale;
    }

    /// Aims a perspective map from `eye` at the body within `radius` of `centre`.
    pub fn spot(&mut self, eye: Point3<f64>, centre: Point3<f64>, radius: f64) {
        let axis = centre - eye;
        let distance = axis.norm();
        self.look(eye, axis / distance);
        let half_angle = (radius / distance).clamp(0.01, 0.99).asin();
        let focal = self.map.size as f64 / 2.0 / half_angle.tan();
        self.projection = Projection::Perspective { focal };
        self.bias = 2.0 * distance / focal;
    }

    pub fn draw(&mut self, surface: &Surface, pose: &Pose) {
        self.map.clear();
        let projected: Vec<[f32; 3]> = pose.positions.iter().map(|p| self.to_map(&p.cast()).0.map(|v| v as f32)).collect();
        for t in &surface.triangles {
            self.map.triangle(&t.map(|i| projected[i as usize]));
        }
    }

    /// How much of the light reaches `p` (0 in shadow, 1 lit), filtered over 3 × 3 texels.
    /// `normal` moves the lookup off the surface, so that a surface does not shadow itself.
    pub fn light_at(&self, p: &Point3<f64>, normal: &Vector3<f64>) -> f32 {
        let m = &self.map;
        let ([x, y, _], depth) = self.to_map(&(p + normal * self.bias));
        if depth - self.bias <= 0.0 {
            return 1.0;
        }
        // The 4 × 4 texels from floor(x − 1.5), floor(y − 1.5) miss everything drawn: most
        // lookups end here, so before rounding.
        let (u, v) = (x - 1.5, y - 1.5);
        let [x0, x1, y0, y1] = m.drawn.map(|v| v as f64);
        if u < x0 - 3.0 || u >= x1 || v < y0 - 3.0 || v >= y1 {
            return 1.0;
        }
        // Down to the integer below (f64::floor is a libm call on baseline x86-64).
        let floor = |v: f64| {
            let i = v as i64 as f64;
            i - (i > v) as i64 as f64
        };
        let (bx, by) = (floor(u), floor(v));
        let (fx, fy) = ((u - bx) as f32, (v - by) as f32);
        let weights = |f: f32| [1.0 - f, 1.0, 1.0, f];
        let (wx, wy) = (weights(fx), weights(fy));
        // Nearer than the point (less the bias) shadows it; empty texels hold -∞.
        let blocking = self.nearness_at(depth - self.bias);
        let (bx, by) = (bx as i64, by as i64);
        let size = m.size as i64;
        let mut lit = 0.0;
        for (j, wy) in wy.iter().enumerate() {
            let ty = by + j as i64;
            for (i, wx) in wx.iter().enumerate() {
                let tx = bx + i as i64;
                let outside = tx < 0 || ty < 0 || tx >= size || ty >= size;
                if outside || m.nearness[(ty * size + tx) as usize] <= blocking {
                    lit += wx * wy;
                }
            }
        }
        (lit / 9.0).min(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(z: f32, half: f32) -> (Surface, Pose) {
        let positions = vec![Point3::new(-half, -half, z), Point3::new(half, -half, z), Point3::new(half, half, z), Point3::new(-half, half, z)];
        let surface = Surface { triangles: vec![[0, 1, 2], [0, 2, 3]], vertex_count: 4, colours: vec![[1.0; 3]; 4], uvs: vec![[0.0; 2]; 4], texture: None, specular: 0.0 };
        (surface, Pose { normals: vec![Vector3::z(); 4], positions })
    }

    #[test]
    fn a_plate_shadows_the_floor_below_it_and_not_beside_it_nor_itself() {
        let (surface, pose) = square(1.0, 0.25);
        let up = Vector3::z();
        for from_spot in [false, true] {
            let mut s = ShadowMap::new(256);
            if from_spot {
                s.spot(Point3::new(0.0, 0.0, 3.0), Point3::new(0.0, 0.0, 0.5), 1.0);
            } else {
                s.directional(-Vector3::z(), Point3::new(0.0, 0.0, 0.5), 1.0);
            }
            s.draw(&surface, &pose);
            let light = |x: f64, z: f64| s.light_at(&Point3::new(x, 0.1, z), &up);
            assert!(light(0.0, 0.0) < 1e-6, "under the plate (spot: {from_spot})");
            assert!(light(0.6, 0.0) > 1.0 - 1e-6, "beside it");
            assert!(light(0.1, 1.0) > 1.0 - 1e-6, "its own lit face");
            // The edge of a directional light's shadow is straight below the plate's edge, and
            // soft: half lit there.
            if !from_spot {
                let edge = light(0.25, 0.0);
                assert!((0.2..0.8).contains(&edge), "{edge} at the edge");
            }
        }
    }

    #[test]
    fn a_slanted_light_moves_the_shadow_along_its_direction() {
        let (surface, pose) = square(1.0, 0.2);
        let direction = Vector3::new(1.0, 0.0, -1.0).normalize();
        let mut s = ShadowMap::new(256);
        s.directional(direction, Point3::new(0.0, 0.0, 0.5), 1.5);
        s.draw(&surface, &pose);
        let up = Vector3::z();
        // At 45° the shadow of a plate 1 m up lands 1 m further along x.
        assert!(s.light_at(&Point3::new(1.0, 0.0, 0.0), &up) < 1e-6);
        assert!(s.light_at(&Point3::new(0.0, 0.0, 0.0), &up) > 1.0 - 1e-6);
    }
}
