//! Fitting the body to one photo, the analogue of the paper's Eq. fit_smpl with MakeHuman's β
//! in place of SMPL's: shape β, the arms' and legs' spread and a weak-perspective camera, so
//! that the body's silhouette and landmarks match the photo's — a surface term (a symmetric,
//! distance-weighted silhouette difference), a joint term under a Geman-McClure penalty (the
//! photo's OpenPose keypoints against the rig's joints when given, and always landmarks read off
//! both silhouettes by the same rules), and priors on pose and shape. Then a displacement field
//! (the paper's d_{i→j}) moves the body's outline onto the photo's.

use anyhow::{Context as _, Result};
use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::body::Body;
use crate::deform::skin::{self, Pose};
use crate::deform::sparse::{minimum_degree, Cholesky, Symmetric};
use crate::photo::keypoints::Keypoints;
use crate::photo::pose::{frontal_pose, Camera, PhotoPose};
use crate::photo::{self, Landmarks, Photo};
use crate::raster::Raster;
use crate::shape::{self, Shape, ShapeSpace};

/// What the fit found.
pub struct Fit {
    pub shape: Shape,
    pub angles: [f64; 6],
    /// In the photo's pixels.
    pub camera: Camera,
    /// The fitted rest body, displacements included.
    pub body: Body,
    /// The fitted body in the photo's pose.
    pub posed: Vec<Vector3<f64>>,
    pub pose: Pose,
    /// Silhouette IoU with the photo's mask, before and after the displacement field.
    pub iou_shape: f64,
    pub iou: f64,
    pub evaluations: usize,
}

/// The person's height in pixels the fit works at.
const WORKING_HEIGHT: f64 = 256.0;

/// The photo's mask, cropped and scaled to the working resolution.
struct Target {
    w: u32,
    h: u32,
    mask: Vec<bool>,
    outside: Vec<f64>,
    landmarks: Landmarks,
    keypoints: Keypoints,
    photo_pose: PhotoPose,
    /// working = (photo − origin) · zoom
    origin: [f64; 2],
    zoom: f64,
}

impl Target {
    fn new(photo: &Photo, keypoints: &Keypoints, body: &Body) -> Result<Self> {
        let (pw, ph) = photo.image.dimensions();
        let (l, t, r, b) = photo::bounds(&photo.mask, pw).context("empty mask")?;
        let zoom = WORKING_HEIGHT / (b - t + 1) as f64;
        let margin = 0.12 * (b - t) as f64;
        let origin = [l as f64 - margin, t as f64 - margin];
        let (w, h) = (
            ((r - l) as f64 + 2.0 * margin) * zoom,
            ((b - t) as f64 + 2.0 * margin) * zoom,
        );
        let (w, h) = (w.ceil() as u32, h.ceil() as u32);
        // Each working pixel takes the majority of the photo pixels it covers (a box filter).
        let mut mask = vec![false; (w * h) as usize];
        for y in 0..h {
            for x in 0..w {
                let (x0, y0) = (origin[0] + x as f64 / zoom, origin[1] + y as f64 / zoom);
                let (mut inside, mut total) = (0, 0);
                for sy in 0..3 {
                    for sx in 0..3 {
                        let (px, py) = (
                            (x0 + (sx as f64 + 0.5) / (3.0 * zoom)) as i64,
                            (y0 + (sy as f64 + 0.5) / (3.0 * zoom)) as i64,
                        );
                        total += 1;
                        if px >= 0
                            && py >= 0
                            && px < pw as i64
                            && py < ph as i64
                            && photo.mask[(py as u32 * pw + px as u32) as usize]
                        {
                            inside += 1;
                        }
                    }
                }
                mask[(y * w + x) as usize] = inside * 2 > total;
            }
        }
        let landmarks = Landmarks::of(&mask, w, h).context("could not read landmarks off the person's silhouette: is it a person standing, facing the camera?")?;
        let keypoints = Keypoints(
            keypoints
                .0
                .iter()
                .map(|&(b, p, c)| (b, [(p[0] - origin[0]) * zoom, (p[1] - origin[1]) * zoom], c))
                .collect(),
        );
        let photo_pose = photo
            .person
            .as_ref()
            .map(|p| PhotoPose::new(body, p))
            .unwrap_or_default();
        Ok(Target {
            w,
            h,
            outside: distance_to(&mask, w, h),
            mask,
            landmarks,
            keypoints,
            photo_pose,
            origin,
            zoom,
        })
    }
}

/// Euclidean distance from each pixel to the nearest true one (Felzenszwalb & Huttenlocher's
/// separable squared transform).
pub fn distance_to(mask: &[bool], w: u32, h: u32) -> Vec<f64> {
    let (w, h) = (w as usize, h as usize);
    let big = ((w * w + h * h) * 4) as f64;
    let mut d: Vec<f64> = mask.iter().map(|&m| if m { 0.0 } else { big }).collect();
    let line = |f: &[f64]| -> Vec<f64> {
        let n = f.len();
        let (mut v, mut z) = (vec![0usize; n], vec![0f64; n + 1]);
        let mut k = 0;
        z[0] = f64::NEG_INFINITY;
        z[1] = f64::INFINITY;
        for q in 1..n {
            loop {
                let p = v[k];
                let s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64))
                    / (2.0 * (q as f64 - p as f64));
                if s <= z[k] && k > 0 {
                    k -= 1;
                    continue;
                }
                if s <= z[k] {
                    v[0] = q;
                    z[1] = f64::INFINITY;
                    break;
                }
                k += 1;
                v[k] = q;
                z[k] = s;
                z[k + 1] = f64::INFINITY;
                break;
            }
        }
        let mut out = vec![0.0; n];
        k = 0;
        for (q, o) in out.iter_mut().enumerate() {
            while z[k + 1] < q as f64 {
                k += 1;
            }
            *o = (q as f64 - v[k] as f64).powi(2) + f[v[k]];
        }
        out
    };
    for x in 0..w {
        let col: Vec<f64> = (0..h).map(|y| d[y * w + x]).collect();
        for (y, v) in line(&col).into_iter().enumerate() {
            d[y * w + x] = v;
        }
    }
    for y in 0..h {
        let row = line(&d[y * w..(y + 1) * w]);
        d[y * w..(y + 1) * w].copy_from_slice(&row);
    }
    d.iter().map(|v| v.sqrt()).collect()
}

fn iou(a: &[bool], b: &[bool]) -> f64 {
    let inter = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let union = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    inter as f64 / union.max(1) as f64
}

/// Geman-McClure: r²/(r² + σ²), quadratic near 0 and bounded for outliers.
fn geman_mcclure(r2: f64, sigma: f64) -> f64 {
    r2 / (r2 + sigma * sigma)
}

struct Problem<'a> {
    space: &'a ShapeSpace,
    target: &'a Target,
    scratch: Body,
    posed: Vec<Vector3<f64>>,
    evaluations: usize,
}

/// Parameters: β, then [`POSE_ANGLES`], then the camera (log scale, cx, cy).
const BETAS: usize = 13;
const PARAMETERS: usize = BETAS + 6 + 3;

impl Problem<'_> {
    /// The camera's height parameter is where the body's lowest point meets the image, so
    /// that changing the legs' length does not also lift the body off the photo's feet.
    fn camera(&self, p: &[f64]) -> Camera {
        let lowest = self.posed.iter().map(|q| q.z).fold(f64::INFINITY, f64::min);
        let scale = p[BETAS + 6].exp();
        Camera {
            scale,
            cx: p[BETAS + 7],
            cy: p[BETAS + 8] + scale * lowest,
        }
    }

    /// Poses the body for `p` into `self.posed`, returning the pose and its bone transforms.
    fn pose(&mut self, p: &[f64]) -> (Pose, Vec<Isometry3<f64>>) {
        self.space.apply(&p[..BETAS], &mut self.scratch);
        let pose = frontal_pose(&self.scratch, &self.target.photo_pose, &p[BETAS..BETAS + 6]);
        let transforms = skin::bone_transforms(&self.scratch, &pose);
        skin::blend(&self.scratch, &transforms, &mut self.posed);
        (pose, transforms)
    }

    fn render(&self, camera: &Camera) -> Raster {
        let screen: Vec<[f64; 3]> = self.posed.iter().map(|q| camera.project(q)).collect();
        Raster::new(
            &screen,
            &self.scratch.triangles,
            self.target.w,
            self.target.h,
            true,
        )
    }

    fn cost(&mut self, p: &[f64]) -> f64 {
        self.evaluations += 1;
        let (_, transforms) = self.pose(p);
        let camera = self.camera(p);
        let model = self.render(&camera).mask();
        let t = self.target;
        let model_outside = distance_to(&model, t.w, t.h);
        let area = t.mask.iter().filter(|&&m| m).count() as f64;
        let surface: f64 = (0..model.len())
            .map(|k| {
                if model[k] && !t.mask[k] {
                    t.outside[k]
                } else if t.mask[k] && !model[k] {
                    model_outside[k]
                } else {
                    0.0
                }
            })
            .sum::<f64>()
            / area;
        let sigma = 0.03 * WORKING_HEIGHT;
        let landmarks = match Landmarks::of(&model, t.w, t.h) {
            Some(l) => l
                .points()
                .iter()
                .zip(t.landmarks.points())
                .map(|(a, b)| geman_mcclure((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2), sigma))
                .sum::<f64>(),
            None => 7.0,
        };
        let joints: f64 = t
            .keypoints
            .0
            .iter()
            .filter_map(|&(bone, k, c)| {
                let b = self.scratch.bone(bone)?;
                let q = camera.project(
                    &(transforms[b] * nalgebra::Point3::from(self.scratch.bones[b].head)).coords,
                );
                Some(c * geman_mcclure((q[0] - k[0]).powi(2) + (q[1] - k[1]).powi(2), sigma))
            })
            .sum();
        let pose_prior: f64 = p[BETAS..BETAS + 6].iter().map(|a| (a / 0.5).powi(2)).sum();
        let shape_prior: f64 = p[..BETAS].iter().map(|b| b * b).sum();
        surface + 0.5 * (landmarks + joints) + 0.02 * pose_prior + 0.005 * shape_prior
    }
}

/// Hooke & Jeeves' pattern search: the silhouette terms are piecewise constant at the pixel
/// scale, so it probes each parameter by steps that halve when no probe improves, and after a
/// sweep that improved, tries the whole sweep's move again (the pattern move), which follows
/// the valleys where parameters trade off (leg length against the camera's height).
fn pattern_search(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x: &mut [f64],
    steps: &mut [f64],
    bounds: &[(f64, f64)],
    max_evaluations: usize,
    progress: &mut dyn FnMut(usize, f64),
) -> f64 {
    let clamp = |x: &mut [f64]| {
        x.iter_mut()
            .zip(bounds)
            .for_each(|(v, b)| *v = v.clamp(b.0, b.1));
    };
    let mut best = f(x);
    let mut evaluations = 1;
    let initial: Vec<f64> = steps.to_vec();
    let live = |steps: &[f64], k: usize| steps[k] > initial[k] / 32.0;
    while evaluations < max_evaluations && (0..x.len()).any(|k| live(steps, k)) {
        let start = x.to_vec();
        for k in (0..x.len()).filter(|&k| live(steps, k)) {
            for sign in [1.0, -1.0] {
                let old = x[k];
                x[k] = (old + sign * steps[k]).clamp(bounds[k].0, bounds[k].1);
                if x[k] == old {
                    continue;
                }
                let value = f(x);
                evaluations += 1;
                if value < best {
                    best = value;
                    break;
                }
                x[k] = old;
            }
        }
        if x == start.as_slice() {
            steps.iter_mut().for_each(|s| *s *= 0.5);
        } else {
            // Keep going the way the sweep went while that pays.
            loop {
                let mut next: Vec<f64> = x.iter().zip(&start).map(|(a, b)| a + (a - b)).collect();
                clamp(&mut next);
                let value = f(&next);
                evaluations += 1;
                if value >= best {
                    break;
                }
                best = value;
                let moved: Vec<f64> = next.iter().zip(x.iter()).map(|(a, b)| a - b).collect();
                x.copy_from_slice(&next);
                if moved.iter().all(|m| m.abs() < 1e-12) {
                    break;
                }
            }
        }
        progress(evaluations, best);
    }
    best
}

/// Fits the body to the photo. One photo fixes the body's proportions but not its size: with
/// the person's `height` (metres) the camera's scale follows from it and β takes the rest;
/// without, the scale is fitted too. `progress` hears (evaluations so far, cost).
pub fn fit(
    space: &ShapeSpace,
    photo: &Photo,
    keypoints: &Keypoints,
    height: Option<f64>,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<Fit> {
    let target = Target::new(photo, keypoints, &space.neutral)?;
    let body = &space.neutral;
    if let Some(h) = height {
        anyhow::ensure!(
            (0.5..=2.5).contains(&h),
            "a height of {h} m is not a person's"
        );
    }
    let (_, top, _, bottom) = photo::bounds(&target.mask, target.w).context("empty mask")?;
    let scale = (bottom - top + 1) as f64
        / height.unwrap_or_else(|| body.positions.iter().map(|p| p.z).fold(f64::MIN, f64::max));
    let centre_x = target.landmarks.crotch[0];
    let mut p = vec![0.0; PARAMETERS];
    p[BETAS + 6] = scale.ln();
    p[BETAS + 7] = centre_x;
    p[BETAS + 8] = bottom as f64 + 1.0;
    let mut bounds = vec![(-1.0, 1.0); BETAS];
    bounds.extend([
        (-0.6, 1.4),
        (-0.6, 1.4),
        (-0.3, 0.8),
        (-0.3, 0.8),
        (-0.3, 1.2),
        (-0.3, 1.2),
    ]);
    let free_scale = if height.is_some() { 0.0 } else { 0.3 };
    bounds.extend([
        (p[BETAS + 6] - free_scale, p[BETAS + 6] + free_scale),
        (0.0, target.w as f64),
        (p[BETAS + 8] - 3.0, p[BETAS + 8] + 3.0),
    ]);
    let mut problem = Problem {
        space,
        target: &target,
        scratch: body.clone(),
        posed: Vec::new(),
        evaluations: 0,
    };
    // First the pose and camera with the neutral shape, then everything.
    let mut steps = vec![0.0; PARAMETERS];
    steps[BETAS..BETAS + 6].fill(0.15);
    steps[BETAS + 6] = 0.02;
    steps[BETAS + 7] = 2.0;
    steps[BETAS + 8] = 2.0;
    pattern_search(
        &mut |x| problem.cost(x),
        &mut p,
        &mut steps,
        &bounds,
        600,
        progress,
    );
    let mut steps: Vec<f64> = (0..PARAMETERS)
        .map(|k| {
            if k < BETAS {
                0.25
            } else if k < BETAS + 6 {
                0.05
            } else if k == BETAS + 6 {
                0.01
            } else {
                1.0
            }
        })
        .collect();
    pattern_search(
        &mut |x| problem.cost(x),
        &mut p,
        &mut steps,
        &bounds,
        3000,
        progress,
    );

    let (pose, transforms) = problem.pose(&p);
    let camera = problem.camera(&p);
    let raster = problem.render(&camera);
    let iou_shape = iou(&raster.mask(), &target.mask);
    let mut fitted = problem.scratch.clone();
    let displacement = outline_displacement(&fitted, &problem.posed, &camera, &raster, &target)?;
    // Back to the rest pose through each vertex's blended skinning rotation.
    for (v, d) in displacement.iter().enumerate() {
        let a: Matrix3<f64> = fitted.skin[v]
            .iter()
            .map(|&(b, w)| {
                transforms[b as usize]
                    .rotation
                    .to_rotation_matrix()
                    .into_inner()
                    * w as f64
            })
            .sum();
        fitted.positions[v] += a.try_inverse().unwrap_or_else(Matrix3::identity) * d;
    }
    let mut posed = Vec::new();
    skin::blend(&fitted, &transforms, &mut posed);
    let screen: Vec<[f64; 3]> = posed.iter().map(|q| camera.project(q)).collect();
    let iou_final = iou(
        &Raster::new(&screen, &fitted.triangles, target.w, target.h, true).mask(),
        &target.mask,
    );
    let names: Vec<&str> = shape::names().collect();
    let photo_camera = Camera {
        scale: camera.scale / target.zoom,
        cx: camera.cx / target.zoom + target.origin[0],
        cy: camera.cy / target.zoom + target.origin[1],
    };
    Ok(Fit {
        shape: Shape(
            names
                .iter()
                .zip(&p[..BETAS])
                .map(|(n, &v)| (n.to_string(), v))
                .collect(),
        ),
        angles: std::array::from_fn(|k| p[BETAS + k]),
        camera: photo_camera,
        body: fitted,
        posed,
        pose,
        iou_shape,
        iou: iou_final,
        evaluations: problem.evaluations,
    })
}

/// The largest outline correction, metres: beyond it a mismatch is the fit's, not detail.
const MAX_DISPLACEMENT: f64 = 0.03;

/// The paper's displacement map d_{i→j}: each outline vertex of the posed body moves in the
/// image plane to where the photo's outline is along its normal; a smooth field (a membrane,
/// (L + εI) d = pins) carries the moves to the rest of the surface.
fn outline_displacement(
    body: &Body,
    posed: &[Vector3<f64>],
    camera: &Camera,
    raster: &Raster,
    target: &Target,
) -> Result<Vec<Vector3<f64>>> {
    let normals = skin::normals(posed, &body.triangles);
    let (w, h) = (target.w as i64, target.h as i64);
    let inside = |x: f64, y: f64| -> bool {
        x >= 0.0
            && y >= 0.0
            && (x as i64) < w
            && (y as i64) < h
            && target.mask[(y as i64 * w + x as i64) as usize]
    };
    let model = raster.mask();
    let mut pins = vec![None; posed.len()];
    for (v, (q, n)) in posed.iter().zip(&normals).enumerate() {
        let s = camera.project(q);
        let (px, py) = (s[0] as i64, s[1] as i64);
        if n.x.abs() > 0.3 || px < 1 || py < 1 || px >= w - 1 || py >= h - 1 {
            continue;
        }
        let k = (py * w + px) as usize;
        let on_outline = [k - 1, k + 1, k - w as usize, k + w as usize]
            .iter()
            .any(|&j| !model[j]);
        if !on_outline || raster.depth[k] > s[2] + 0.03 * camera.scale {
            continue; // inside the silhouette, or hidden behind another part
        }
        let dir = nalgebra::Vector2::new(n.y, -n.z);
        let Some(dir) = dir.try_normalize(1e-9) else {
            continue;
        };
        // The nearest outline crossing of the photo along the normal, within ±8 px.
        let crossing = (0..=32)
            .flat_map(|i| [i as f64 * 0.25, -(i as f64) * 0.25])
            .find(|&t| {
                inside(s[0] + t * dir.x, s[1] + t * dir.y)
                    && !inside(s[0] + (t + 0.25) * dir.x, s[1] + (t + 0.25) * dir.y)
            });
        if let Some(t) = crossing {
            let world = Vector3::new(0.0, dir.x, -dir.y) * (t / camera.scale);
            if world.norm() <= MAX_DISPLACEMENT {
                pins[v] = Some(world);
            }
        }
    }
    let mut off: Vec<Vec<(usize, f64)>> = vec![Vec::new(); posed.len()];
    for (i, j) in body.edges() {
        off[i as usize].push((j as usize, -1.0));
        off[j as usize].push((i as usize, -1.0));
    }
    let matrix = Symmetric {
        diagonal: (0..posed.len())
            .map(|i| off[i].len() as f64 + 1e-3 + if pins[i].is_some() { 1.0 } else { 0.0 })
            .collect(),
        off_diagonal: off,
    };
    let factor = Cholesky::factor(&matrix, minimum_degree(&matrix.off_diagonal))?;
    let rhs: Vec<Vector3<f64>> = pins
        .iter()
        .map(|p| p.unwrap_or_else(Vector3::zeros))
        .collect();
    let mut d = vec![Vector3::zeros(); posed.len()];
    factor.solve(&rhs, &mut d, &mut Vec::new());
    Ok(d)
}
