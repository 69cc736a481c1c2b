//! Triangle rasterization into sample buffers: edge functions over each pixel's samples, a
//! depth test on inverse depth (which is linear in screen space), and near-plane clipping.
//!
//! The colour pass does not run here: the 4× multisampled visibility buffer keeps, per sample,
//! which triangle is nearest, and shading reads it once per pixel and triangle.

/// Sample positions inside a pixel: Direct3D's rotated-grid 4× pattern.
pub const SAMPLES: [[f32; 2]; 4] = [[0.375, 0.125], [0.875, 0.375], [0.125, 0.625], [0.625, 0.875]];

/// No triangle: the sky.
pub const SKY: u32 = u32::MAX;
/// No triangle: the ground plane.
pub const GROUND: u32 = u32::MAX - 1;

/// A triangle in screen space: pixel x, y and inverse depth per corner.
pub type ScreenTriangle = [[f32; 3]; 3];

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Cull {
    None,
    /// Drops triangles whose corners run clockwise as seen (counter-clockwise is the front,
    /// as in glTF and OpenGL).
    Back,
}

/// The edge functions of one triangle, positive inside, and its inverse-depth plane.
struct Setup {
    edges: [[f32; 3]; 3],
    depth: [f32; 3],
    bounds: [usize; 4],
}

impl Setup {
    fn new(t: &ScreenTriangle, cull: Cull, width: usize, height: usize) -> Option<Setup> {
        let [a, b, c] = *t;
        // Screen y points down, so a front face (counter-clockwise as seen) has negative area.
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        if area == 0.0 || !area.is_finite() || (cull == Cull::Back && area > 0.0) {
            return None;
        }
        let (b, c, area) = if area < 0.0 { (c, b, -area) } else { (b, c, area) };
        let edge = |p: [f32; 3], q: [f32; 3]| [-(q[1] - p[1]), q[0] - p[0], (q[1] - p[1]) * p[0] - (q[0] - p[0]) * p[1]];
        // Opposite corners: edge b→c weighs a, c→a weighs b, a→b weighs c.
        let edges = [edge(b, c), edge(c, a), edge(a, b)];
        let mut depth = [0.0; 3];
        for (e, corner) in edges.iter().zip([a, b, c]) {
            for k in 0..3 {
                depth[k] += e[k] * corner[2] / area;
            }
        }
        let xs = [a[0], b[0], c[0]];
        let ys = [a[1], b[1], c[1]];
        let lo = |v: [f32; 3]| v.iter().copied().fold(f32::INFINITY, f32::min).floor().max(0.0) as usize;
        let hi = |v: [f32; 3], n: usize| (v.iter().copied().fold(f32::NEG_INFINITY, f32::max).ceil().max(0.0) as usize).min(n);
        let bounds = [lo(xs), hi(xs, width), lo(ys), hi(ys, height)];
        (bounds[0] < bounds[1] && bounds[2] < bounds[3]).then_some(Setup { edges, depth, bounds })
    }

    #[inline(always)]
    fn at(&self, x: f32, y: f32) -> ([f32; 3], f32) {
        let e = self.edges.map(|e| e[0] * x + e[1] * y + e[2]);
        (e, self.depth[0] * x + self.depth[1] * y + self.depth[2])
    }
}

/// The 4× multisampled visibility buffer: per sample, the nearest inverse depth and triangle.
pub struct Visibility {
    pub width: usize,
    pub height: usize,
    pub inverse_depth: Vec<f32>,
    pub id: Vec<u32>,
}

impl Visibility {
    pub fn new(width: usize, height: usize) -> Self {
        let n = width * height * SAMPLES.len();
        Visibility { width, height, inverse_depth: vec![0.0; n], id: vec![SKY; n] }
    }

    /// Starts a frame: the ground plane where `ground` (its inverse depth as a plane
    /// a·x + b·y + c in screen space) is above `far`, else the sky.
    pub fn clear(&mut self, ground: Option<[f32; 3]>, far: f32) {
        let Some(g) = ground else {
            self.inverse_depth.fill(0.0);
            self.id.fill(SKY);
            return;
        };
        for y in 0..self.height {
            let row = y * self.width * 4;
            for (s, o) in SAMPLES.iter().enumerate() {
                let start = g[1] * (y as f32 + o[1]) + g[2] + g[0] * o[0];
                for x in 0..self.width {
                    let i = row + x * 4 + s;
                    let v = start + g[0] * x as f32;
                    (self.inverse_depth[i], self.id[i]) = if v > far { (v, GROUND) } else { (0.0, SKY) };
                }
            }
        }
    }

    pub fn triangle(&mut self, t: &ScreenTriangle, id: u32, cull: Cull) {
        let Some(s) = Setup::new(t, cull, self.width, self.height) else { return };
        let [x0, x1, y0, y1] = s.bounds;
        for y in y0..y1 {
            for x in x0..x1 {
                let base = (y * self.width + x) * 4;
                for (k, o) in SAMPLES.iter().enumerate() {
                    let (e, iz) = s.at(x as f32 + o[0], y as f32 + o[1]);
                    if e[0] >= 0.0 && e[1] >= 0.0 && e[2] >= 0.0 && iz > self.inverse_depth[base + k] {
                        self.inverse_depth[base + k] = iz;
                        self.id[base + k] = id;
                    }
                }
            }
        }
    }
}

/// A single-sampled depth map (a shadow map): per texel the largest "nearness", a value linear
/// in screen space that grows towards the viewer (inverse depth, or minus depth for an
/// orthographic view), and the texel rectangle anything was drawn in.
pub struct DepthMap {
    pub size: usize,
    pub nearness: Vec<f32>,
    pub drawn: [usize; 4],
}

impl DepthMap {
    pub fn new(size: usize) -> Self {
        DepthMap { size, nearness: vec![f32::NEG_INFINITY; size * size], drawn: [size, 0, size, 0] }
    }

    pub fn clear(&mut self) {
        self.nearness.fill(f32::NEG_INFINITY);
        self.drawn = [self.size, 0, self.size, 0];
    }

    pub fn triangle(&mut self, t: &ScreenTriangle) {
        let Some(s) = Setup::new(t, Cull::None, self.size, self.size) else { return };
        let [x0, x1, y0, y1] = s.bounds;
        let d = &mut self.drawn;
        (d[0], d[1], d[2], d[3]) = (d[0].min(x0), d[1].max(x1), d[2].min(y0), d[3].max(y1));
        for y in y0..y1 {
            for x in x0..x1 {
                let (e, near) = s.at(x as f32 + 0.5, y as f32 + 0.5);
                let i = y * self.size + x;
                if e[0] >= 0.0 && e[1] >= 0.0 && e[2] >= 0.0 && near > self.nearness[i] {
                    self.nearness[i] = near;
                }
            }
        }
    }
}

/// Clips a triangle in camera space (z forward) against the plane z = `near`: none, one or
/// two triangles, as corner lists.
pub fn clip_near(corners: [[f64; 3]; 3], near: f64) -> Vec<[[f64; 3]; 3]> {
    let inside = corners.map(|c| c[2] >= near);
    if inside.iter().all(|&i| i) {
        return vec![corners];
    }
    let mut polygon = Vec::with_capacity(4);
    for i in 0..3 {
        let (p, q) = (corners[i], corners[(i + 1) % 3]);
        if inside[i] {
            polygon.push(p);
        }
        if inside[i] != inside[(i + 1) % 3] {
            let t = (near - p[2]) / (q[2] - p[2]);
            polygon.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]), near]);
        }
    }
    (1..polygon.len().saturating_sub(1)).map(|i| [polygon[0], polygon[i], polygon[i + 1]]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn covered(v: &Visibility, id: u32) -> usize {
        v.id.iter().filter(|&&i| i == id).count()
    }

    #[test]
    fn a_triangle_covers_its_area_in_samples_whichever_way_it_winds() {
        let mut v = Visibility::new(64, 64);
        v.clear(None, 0.0);
        // Counter-clockwise as seen (screen y down): the front.
        let front = [[4.0, 60.0, 1.0], [60.0, 60.0, 1.0], [4.0, 4.0, 1.0]];
        v.triangle(&front, 7, Cull::Back);
        let area = 56.0 * 56.0 / 2.0;
        assert!((covered(&v, 7) as f64 / 4.0 - area).abs() < 56.0, "{} samples", covered(&v, 7));
        let mut back = Visibility::new(64, 64);
        back.clear(None, 0.0);
        back.triangle(&[front[0], front[2], front[1]], 7, Cull::Back);
        assert_eq!(covered(&back, 7), 0, "the back face is culled");
        back.triangle(&[front[0], front[2], front[1]], 7, Cull::None);
        assert_eq!(covered(&back, 7), covered(&v, 7));
    }

    #[test]
    fn the_nearer_triangle_wins_and_shared_edges_leave_no_gap() {
        let mut v = Visibility::new(32, 32);
        v.clear(None, 0.0);
        let far = [[0.0, 32.0, 0.5], [32.0, 32.0, 0.5], [32.0, 0.0, 0.5]];
        let far2 = [[0.0, 32.0, 0.5], [32.0, 0.0, 0.5], [0.0, 0.0, 0.5]];
        v.triangle(&far, 1, Cull::None);
        v.triangle(&far2, 2, Cull::None);
        assert_eq!(covered(&v, SKY), 0, "two triangles tiling the square cover every sample");
        let near = [[8.0, 24.0, 1.0], [24.0, 24.0, 1.0], [8.0, 8.0, 1.0]];
        v.triangle(&near, 3, Cull::None);
        let before = covered(&v, 3);
        assert!(before > 0);
        v.triangle(&far, 1, Cull::None);
        assert_eq!(covered(&v, 3), before, "a farther triangle drawn later stays hidden");
    }

    #[test]
    fn the_ground_plane_fills_below_its_horizon() {
        let mut v = Visibility::new(16, 16);
        // Inverse depth falling to zero at row 8.
        v.clear(Some([0.0, 0.1, -0.8]), 0.0);
        assert!(v.id[..16 * 8 * 4].iter().all(|&i| i == SKY));
        assert!(v.id[16 * 9 * 4..].iter().all(|&i| i == GROUND));
    }

    #[test]
    fn near_clipping_keeps_the_part_in_front() {
        let t = [[0.0, 0.0, 2.0], [1.0, 0.0, -1.0], [0.0, 1.0, -1.0]];
        let parts = clip_near(t, 0.5);
        assert_eq!(parts.len(), 1);
        assert!(parts[0].iter().all(|c| c[2] >= 0.5 - 1e-12));
        let two = clip_near([[0.0, 0.0, 2.0], [1.0, 0.0, 2.0], [0.0, 1.0, -1.0]], 0.5);
        assert_eq!(two.len(), 2);
        assert!(clip_near([[0.0, 0.0, -2.0], [1.0, 0.0, -2.0], [0.0, 1.0, -1.0]], 0.5).is_empty());
    }

    #[test]
    fn a_depth_map_keeps_the_nearest_and_where_it_drew() {
        let mut m = DepthMap::new(16);
        m.triangle(&[[0.0, 0.0, -2.0], [16.0, 0.0, -2.0], [0.0, 16.0, -2.0]]);
        m.triangle(&[[0.0, 0.0, -1.0], [8.0, 0.0, -1.0], [0.0, 8.0, -1.0]]);
        assert_eq!(m.nearness[16 + 1], -1.0);
        assert_eq!(m.nearness[12 * 16 + 1], -2.0);
        assert_eq!(m.nearness[15 * 16 + 15], f32::NEG_INFINITY);
        assert_eq!(m.drawn, [0, 16, 0, 16]);
    }
}
