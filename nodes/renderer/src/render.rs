//! Renders a posed body from a set of cameras: the shadow maps once per frame, then each view
//! on its own thread: visibility at 4 samples a pixel, shading once per pixel and triangle,
//! averaged in linear light and written as sRGB.

use nalgebra::{Point3, Vector3};

use crate::camera::{Camera, Subject};
use crate::raster::{clip_near, Cull, ScreenTriangle, Visibility, GROUND, SAMPLES, SKY};
use crate::scene::{linear_to_srgb, Lights, Pose, Stage, Surface};
use crate::shadow::ShadowMap;

/// Nearest distance drawn in front of a camera, in metres.
const NEAR: f64 = 0.05;
/// The ground ends this far away (in inverse depth: 1/80 m).
const GROUND_FAR: f32 = 1.0 / 80.0;
const BODY_SHININESS: i32 = 24;

pub struct Renderer {
    pub lights: Lights,
    pub stage: Stage,
    pub threads: usize,
    sun: ShadowMap,
    spot: ShadowMap,
    views: Vec<Visibility>,
    to_srgb8: Vec<u8>,
}

/// One rendered view: 8-bit sRGB, row after row.
pub struct Frame {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
}

const LUT_SIZE: usize = 4096;

impl Renderer {
    pub fn new(lights: Lights, stage: Stage, shadow_map_size: usize, threads: usize) -> Self {
        let to_srgb8 = (0..LUT_SIZE).map(|i| (linear_to_srgb(i as f32 / (LUT_SIZE - 1) as f32) * 255.0).round() as u8).collect();
        Renderer { lights, stage, threads: threads.max(1), sun: ShadowMap::new(shadow_map_size), spot: ShadowMap::new(shadow_map_size), views: Vec::new(), to_srgb8 }
    }

    /// Where the spot light hangs: above the subject.
    fn spot_eye(&self, subject: &Subject) -> Point3<f64> {
        Point3::new(subject.centre[0], subject.centre[1], subject.ground + self.lights.spot_height)
    }

    /// The last frame's depth along each camera's axis, in metres per pixel (the nearest of
    /// its samples; infinite where only sky is seen).
    pub fn depth(&self, view: usize) -> Vec<f32> {
        self.views[view].inverse_depth.chunks_exact(SAMPLES.len()).map(|s| 1.0 / s.iter().copied().fold(0.0, f32::max)).collect()
    }

    pub fn render(&mut self, surface: &Surface, pose: &Pose, cameras: &[Camera], subject: &Subject) -> Vec<Frame> {
        let middle = Point3::new(subject.centre[0], subject.centre[1], subject.ground + subject.height / 2.0);
        let radius = (subject.height / 2.0).hypot(subject.reach) * 1.1;
        if self.lights.shadows {
            self.sun.directional(self.lights.sun_direction, middle, radius);
            let spot_eye = self.spot_eye(subject);
            self.spot.spot(spot_eye, middle, radius);
            let (sun, spot) = (&mut self.sun, &mut self.spot);
            std::thread::scope(|s| {
                if self.threads > 1 {
                    s.spawn(|| sun.draw(surface, pose));
                } else {
                    sun.draw(surface, pose);
                }
                spot.draw(surface, pose);
            });
        }
        self.views.resize_with(cameras.len(), || Visibility::new(0, 0));
        for (v, c) in self.views.iter_mut().zip(cameras) {
            if (v.width, v.height) != (c.intrinsics.width, c.intrinsics.height) {
                *v = Visibility::new(c.intrinsics.width, c.intrinsics.height);
            }
        }
        let mut views = std::mem::take(&mut self.views);
        let l = &self.lights;
        let cones = (l.spot_outer_degrees.to_radians().cos() as f32, l.spot_inner_degrees.to_radians().cos() as f32);
        let shared = Shared { renderer: &*self, surface, pose, subject, cones };
        let mut frames: Vec<Option<Frame>> = (0..cameras.len()).map(|_| None).collect();
        let per_thread = cameras.len().div_ceil(self.threads.min(cameras.len().max(1)));
        std::thread::scope(|s| {
            for ((views, cameras), frames) in views.chunks_mut(per_thread).zip(cameras.chunks(per_thread)).zip(frames.chunks_mut(per_thread)) {
                let shared = &shared;
                s.spawn(move || {
                    for ((v, c), f) in views.iter_mut().zip(cameras).zip(frames) {
                        *f = Some(shared.view(v, c));
                    }
                });
            }
        });
        self.views = views;
        frames.into_iter().map(|f| f.expect("every view rendered")).collect()
    }
}

/// 0 outside the cone (cosine below `outer`), 1 inside `inner`, smooth between.
fn smoothstep((outer, inner): (f32, f32), cos: f32) -> f32 {
    let t = ((cos - outer) / (inner - outer)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

struct GroundLight {
    ambient: [f32; 3],
    sun: [f32; 3],
    spot_eye: Point3<f64>,
}

struct Shared<'a> {
    renderer: &'a Renderer,
    surface: &'a Surface,
    pose: &'a Pose,
    subject: &'a Subject,
    /// Cosines of the spot's outer and inner cone.
    cones: (f32, f32),
}

/// What a point of the scene looks like: where it is and how it reflects.
struct Material {
    position: Point3<f64>,
    normal: Vector3<f64>,
    albedo: [f32; 3],
    specular: f32,
}

impl Shared<'_> {
    fn view(&self, vis: &mut Visibility, camera: &Camera) -> Frame {
        let k = &camera.intrinsics;
        let r = camera.world_to_camera.rotation.to_rotation_matrix();
        let rows = r.matrix();
        let eye = camera.eye();
        let ground = self.renderer.stage.ground_height;
        // The ground's inverse depth is linear in screen space (see Visibility::clear).
        let ground_plane = (eye.z > ground).then(|| {
            let h = (ground - eye.z) as f32;
            let (rz, dz, fz) = (rows[(0, 2)] as f32, rows[(1, 2)] as f32, rows[(2, 2)] as f32);
            let (fx, fy, cx, cy) = (k.fx as f32, k.fy as f32, k.cx as f32, k.cy as f32);
            [rz / fx / h, dz / fy / h, (fz - rz * cx / fx - dz * cy / fy) / h]
        });
        vis.clear(ground_plane, GROUND_FAR);

        let in_camera: Vec<[f64; 3]> = self.pose.positions.iter().map(|p| (camera.world_to_camera * p.cast::<f64>()).coords.into()).collect();
        let screen = |c: [f64; 3]| [(k.fx * c[0] / c[2] + k.cx) as f32, (k.fy * c[1] / c[2] + k.cy) as f32, (1.0 / c[2]) as f32];
        let projected: Vec<[f32; 3]> = in_camera.iter().map(|&c| if c[2] >= NEAR { screen(c) } else { [f32::NAN; 3] }).collect();
        for (id, t) in self.surface.triangles.iter().enumerate() {
            let corners = t.map(|i| projected[i as usize]);
            if corners.iter().all(|c| !c[2].is_nan()) {
                vis.triangle(&corners, id as u32, Cull::Back);
            } else {
                for part in clip_near(t.map(|i| in_camera[i as usize]), NEAR) {
                    let part: ScreenTriangle = part.map(screen);
                    vis.triangle(&part, id as u32, Cull::Back);
                }
            }
        }

        let lut = &self.renderer.to_srgb8;
        let mut rgb = vec![0u8; k.width * k.height * 3];
        // A pixel's ray, in camera and in world coordinates, is affine in its coordinates.
        let (ifx, ify) = (1.0 / k.fx, 1.0 / k.fy);
        let ray_in_camera = |x: f32, y: f32| Vector3::new((x as f64 - k.cx) * ifx, (y as f64 - k.cy) * ify, 1.0);
        let to_world = r.transpose();
        let (along_x, along_y) = (to_world.matrix().column(0) * ifx, to_world.matrix().column(1) * ify);
        let origin = to_world.matrix().column(2) - along_x * k.cx - along_y * k.cy;
        let world_ray = |x: f32, y: f32| origin + along_x * x as f64 + along_y * y as f64;
        let ground_light = self.ground_light();
        for y in 0..k.height {
            // The sky by the elevation at the row's centre: a gradient needs no more.
            let centre = world_ray(k.cx as f32, y as f32 + 0.5);
            let sky = self.renderer.stage.sky((centre.z / centre.norm()) as f32);
            for x in 0..k.width {
                let base = (y * k.width + x) * 4;
                let ids = &vis.id[base..base + 4];
                let mut colour = [0.0f32; 3];
                let mut done = [false; 4];
                for s in 0..4 {
                    if done[s] {
                        continue;
                    }
                    let id = ids[s];
                    let mut count = 0;
                    for t in s..4 {
                        if ids[t] == id {
                            done[t] = true;
                            count += 1;
                        }
                    }
                    let (px, py) = if count == 4 { (x as f32 + 0.5, y as f32 + 0.5) } else { (x as f32 + SAMPLES[s][0], y as f32 + SAMPLES[s][1]) };
                    let c = match id {
                        SKY => sky,
                        GROUND => {
                            let dir = world_ray(px, py);
                            self.ground_colour(&ground_light, eye + dir * ((ground - eye.z) / dir.z))
                        }
                        id => match self.surface_point(id as usize, &in_camera, &ray_in_camera(px, py)) {
                            Some(m) => self.shade(&m, &eye),
                            None => [0.0; 3],
                        },
                    };
                    let w = count as f32 / 4.0;
                    for (sum, c) in colour.iter_mut().zip(c) {
                        *sum += w * c;
                    }
                }
                let out = (y * k.width + x) * 3;
                for (o, c) in rgb[out..out + 3].iter_mut().zip(colour) {
                    *o = lut[(c.clamp(0.0, 1.0) * (LUT_SIZE - 1) as f32) as usize];
                }
            }
        }
        Frame { width: k.width, height: k.height, rgb }
    }

    /// The ground's light that is the same everywhere on it: the ambient from the sky above
    /// and the sun's Lambert term on a horizontal plane.
    fn ground_light(&self) -> GroundLight {
        let l = &self.renderer.lights;
        let sun = (-l.sun_direction.z).max(0.0) as f32;
        GroundLight { ambient: l.sky_ambient, sun: l.sun_colour.map(|c| c * sun), spot_eye: self.renderer.spot_eye(self.subject) }
    }

    /// [`Self::shade`] for the ground: no highlight, a vertical normal.
    fn ground_colour(&self, g: &GroundLight, position: Point3<f64>) -> [f32; 3] {
        let r = self.renderer;
        let albedo = r.stage.ground_albedo(position.x, position.y);
        let up = Vector3::z();
        let mut light = g.ambient;
        if g.sun[0] + g.sun[1] + g.sun[2] > 0.0 {
            let lit = if r.lights.shadows { r.sun.light_at(&position, &up) } else { 1.0 };
            (0..3).for_each(|k| light[k] += g.sun[k] * lit);
        }
        let to_spot = g.spot_eye - position;
        let cos = (to_spot.z / to_spot.norm()) as f32;
        let cone = smoothstep(self.cones, cos);
        if cone > 0.0 {
            let lit = cone * cos * if r.lights.shadows { r.spot.light_at(&position, &up) } else { 1.0 };
            (0..3).for_each(|k| light[k] += r.lights.spot_colour[k] * lit);
        }
        std::array::from_fn(|k| albedo[k] * light[k])
    }

    /// The body where a camera ray meets triangle `id`, its attributes interpolated with
    /// perspective-correct barycentric weights (from the ray's intersection with the plane).
    fn surface_point(&self, id: usize, in_camera: &[[f64; 3]], ray: &Vector3<f64>) -> Option<Material> {
        let t = self.surface.triangles[id];
        let [a, b, c] = t.map(|i| Vector3::from(in_camera[i as usize]));
        let (e1, e2) = (b - a, c - a);
        let p = ray.cross(&e2);
        let det = e1.dot(&p);
        if det.abs() < 1e-18 {
            return None;
        }
        let s = -a;
        let u = (s.dot(&p) / det).clamp(0.0, 1.0);
        let v = (ray.dot(&s.cross(&e1)) / det).clamp(0.0, 1.0 - u);
        let w = [1.0 - u - v, u, v];
        let [i, j, k] = t.map(|i| i as usize);
        let pose = self.pose;
        let mix3 = |p: [Point3<f32>; 3]| Point3::from(p[0].coords.cast::<f64>() * w[0] + p[1].coords.cast::<f64>() * w[1] + p[2].coords.cast::<f64>() * w[2]);
        let position = mix3([pose.positions[i], pose.positions[j], pose.positions[k]]);
        let normal = pose.normals[i].cast::<f64>() * w[0] + pose.normals[j].cast::<f64>() * w[1] + pose.normals[k].cast::<f64>() * w[2];
        let surface = self.surface;
        let wf = w.map(|w| w as f32);
        let albedo = match &surface.texture {
            Some(texture) => {
                let uv = [surface.uvs[i], surface.uvs[j], surface.uvs[k]];
                texture.sample([uv[0][0] * wf[0] + uv[1][0] * wf[1] + uv[2][0] * wf[2], uv[0][1] * wf[0] + uv[1][1] * wf[1] + uv[2][1] * wf[2]])
            }
            None => std::array::from_fn(|c| surface.colours[i][c] * wf[0] + surface.colours[j][c] * wf[1] + surface.colours[k][c] * wf[2]),
        };
        Some(Material { position, normal: normal.try_normalize(1e-12).unwrap_or(Vector3::z()), albedo, specular: surface.specular })
    }

    /// Lambert and Blinn-Phong under the sun and the spot, each with its shadow, and a
    /// hemisphere ambient; linear light.
    fn shade(&self, m: &Material, eye: &Point3<f64>) -> [f32; 3] {
        let lights = &self.renderer.lights;
        let view = (eye - m.position).normalize();
        // Interpolated normals can turn away at silhouettes; light the side that is seen.
        let n = if m.normal.dot(&view) < 0.0 { m.normal - view * (2.0 * m.normal.dot(&view)) } else { m.normal };
        let up = (0.5 + 0.5 * n.z) as f32;
        let mut diffuse: [f32; 3] = std::array::from_fn(|k| lights.ground_ambient[k] * (1.0 - up) + lights.sky_ambient[k] * up);
        let mut specular = [0.0f32; 3];
        let mut add = |to_light: Vector3<f64>, colour: [f32; 3], strength: f32, shadow: Option<&ShadowMap>| {
            let lambert = n.dot(&to_light) as f32;
            if lambert <= 0.0 || strength <= 0.0 {
                return;
            }
            let lit = strength * shadow.filter(|_| lights.shadows).map_or(1.0, |s| s.light_at(&m.position, &n));
            if lit <= 0.0 {
                return;
            }
            let highlight = if m.specular > 0.0 { m.specular * ((to_light + view).normalize().dot(&n).max(0.0) as f32).powi(BODY_SHININESS) } else { 0.0 };
            for k in 0..3 {
                diffuse[k] += colour[k] * lambert * lit;
                specular[k] += colour[k] * highlight * lit;
            }
        };
        add(-lights.sun_direction, lights.sun_colour, 1.0, Some(&self.renderer.sun));
        let to_spot = (self.renderer.spot_eye(self.subject) - m.position).normalize();
        // The spot points straight down.
        add(to_spot, lights.spot_colour, smoothstep(self.cones, to_spot.z as f32), Some(&self.renderer.spot));
        std::array::from_fn(|k| m.albedo[k] * diffuse[k] + specular[k])
    }
}
