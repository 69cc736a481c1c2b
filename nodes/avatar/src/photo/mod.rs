//! One photo of one person: decoding, the person found by MediaPipe's models (the one taken
//! when there are several), the person's mask (a mask file, the alpha channel, or MediaPipe's),
//! the refusals, and landmarks read off a silhouette.

pub mod fit;
pub mod keypoints;
pub mod person;
pub mod pose;
pub mod synthetic;
pub mod texture;
pub mod to_avatar;

use std::path::Path;

use anyhow::{bail, Context as _, Result};
use image::RgbImage;

use crate::photo::person::{Models, Person};

/// Photos smaller than this on their longer side, or with a person fewer pixels tall, are
/// refused: the fit needs the limbs several pixels wide.
pub const MIN_PERSON_PIXELS: u32 = 160;
/// Larger photos are refused rather than fitted slowly.
pub const MAX_SIDE: u32 = 8192;
/// A landmark the landmark model rates less likely seen than this is not in the photo.
const SEEN: f64 = 0.5;

pub struct Photo {
    pub image: RgbImage,
    /// Row-major, true on the person.
    pub mask: Vec<bool>,
    /// The person MediaPipe's models found, whose landmarks guide the fit (None when a mask
    /// was given and they found nobody).
    pub person: Option<Person>,
    /// What was decided on the way, for the user: which of several people was taken.
    pub notes: Vec<String>,
}

/// A photo's pixels from its file's bytes, in any format the image crate reads; its size is
/// checked from the header first, so a photo too large is refused before its pixels take
/// memory.
pub fn decode(bytes: &[u8]) -> Result<image::DynamicImage> {
    let reader = || image::ImageReader::new(std::io::Cursor::new(bytes)).with_guessed_format();
    let undecodable = "cannot decode it as an image";
    let (w, h) = reader()?.into_dimensions().context(undecodable)?;
    if w.max(h) > MAX_SIDE {
        bail!("it is {w}×{h}: too large (at most {MAX_SIDE} pixels a side); scale it down");
    }
    if w.max(h) < MIN_PERSON_PIXELS {
        bail!("it is {w}×{h}: too small (the person must be at least {MIN_PERSON_PIXELS} pixels tall)");
    }
    reader()?.decode().context(undecodable)
}

impl Photo {
    /// Decodes `path` and finds its person; the mask comes from `mask` (white = person), else
    /// the alpha channel when it has any transparency, else MediaPipe's.
    pub fn load(path: &Path, mask: Option<&Path>) -> Result<Self> {
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot open {}", path.display()))?;
        let decoded = decode(&bytes).with_context(|| path.display().to_string())?;
        let (w, h) = (decoded.width(), decoded.height());
        let rgba = decoded.to_rgba8();
        let image = decoded.to_rgb8();
        let given: Option<Vec<bool>> = match mask {
            Some(m) => {
                let m = image::open(m)
                    .with_context(|| format!("cannot decode the mask {}", m.display()))?
                    .to_luma8();
                if m.dimensions() != (w, h) {
                    bail!(
                        "the mask is {}×{} but the photo is {w}×{h}",
                        m.width(),
                        m.height()
                    );
                }
                Some(m.pixels().map(|p| p.0[0] > 127).collect())
            }
            None if rgba.pixels().any(|p| p.0[3] < 255) => {
                Some(rgba.pixels().map(|p| p.0[3] > 127).collect())
            }
            None => None,
        };
        let (found, notes) = choose(Models::from_setup()?.people(&image)?, w, h, given.is_some())?;
        let mask = match given {
            Some(mask) => mask,
            None => found
                .as_ref()
                .expect("choose refuses a photo without a person")
                .mask
                .iter()
                .map(|&m| m > 0.5)
                .collect(),
        };
        Ok(Photo {
            mask: person(&mask, w, h, found.is_none())?,
            image,
            person: found,
            notes,
        })
    }

    /// A photo whose person is already segmented (no landmarks).
    pub fn from_parts(image: RgbImage, mask: Vec<bool>) -> Result<Self> {
        let mask = person(&mask, image.width(), image.height(), true)?;
        Ok(Photo {
            image,
            mask,
            person: None,
            notes: vec![],
        })
    }
}

/// What keeps `p` from being a whole person in a `w`×`h` photo, if anything: the head or a
/// foot (its ankle or heel) not seen in the frame. The frame is convex, so with the head and
/// both feet in it the knees are too, seen or hidden behind the other leg mid-stride; an
/// unseen knee is only named beside its unseen foot.
fn cut_off(p: &Person, w: u32, h: u32) -> Option<String> {
    let seen = |k: usize| {
        let l = &p.landmarks[k];
        l.visibility >= SEEN && l.x >= 0.0 && l.y >= 0.0 && l.x < w as f64 && l.y < h as f64
    };
    let mut missing: Vec<String> = if seen(0) { vec![] } else { vec!["head".into()] };
    // BlazePose's ankle, heel and knee on each side.
    for (side, ankle, heel, knee) in [("left", 27, 29, 25), ("right", 28, 30, 26)] {
        if !seen(ankle) && !seen(heel) {
            missing.push(format!("{side} ankle and heel"));
            if !seen(knee) {
                missing.push(format!("{side} knee"));
            }
        }
    }
    (!missing.is_empty()).then(|| {
        format!(
            "the {} not in the photo",
            if missing.len() == 1 {
                format!("{} is", missing[0])
            } else {
                format!("{} are", missing.join(", "))
            }
        )
    })
}

/// The person to fit among those found, most confident first: the most confident whole one,
/// with a note when there were others. Refused: nobody (unless a mask was given), or nobody
/// whole.
fn choose(
    mut people: Vec<Person>,
    w: u32,
    h: u32,
    masked: bool,
) -> Result<(Option<Person>, Vec<String>)> {
    if people.is_empty() {
        if masked {
            return Ok((
                None,
                vec!["MediaPipe's models found no person; the fit goes by the mask alone".into()],
            ));
        }
        bail!("no person found: MediaPipe's pose detector finds nobody in the photo");
    }
    let Some(k) = people.iter().position(|p| cut_off(p, w, h).is_none()) else {
        let why = cut_off(&people[0], w, h).unwrap_or_default();
        bail!(
            "the person is cut off ({why}): the whole person, head to feet, must be in the frame"
        );
    };
    let mut notes = Vec::new();
    if people.len() > 1 {
        let hips = |p: &Person| {
            [
                (p.landmarks[23].x + p.landmarks[24].x) / 2.0,
                (p.landmarks[23].y + p.landmarks[24].y) / 2.0,
            ]
        };
        let others: Vec<String> = people
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, p)| {
                format!(
                    "hips at ({:.0}, {:.0}){}",
                    hips(p)[0],
                    hips(p)[1],
                    cut_off(p, w, h)
                        .map(|c| format!(", {c}"))
                        .unwrap_or_default()
                )
            })
            .collect();
        let [x, y] = hips(&people[k]);
        notes.push(format!("{} people found: took the one with the hips at ({x:.0}, {y:.0}) px, detector score {:.2}; left out: {}", people.len(), people[k].score, others.join("; ")));
    }
    Ok((Some(people.swap_remove(k)), notes))
}

/// The one person in a foreground mask: the largest 4-connected region, its holes filled;
/// refusals when there is none, several, or (`edges`) it touches the photo's edge. Where
/// MediaPipe's landmarks already put the head, knees, ankles and heels in the photo, a shoe
/// touching its edge is no cut.
fn person(mask: &[bool], w: u32, h: u32, edges: bool) -> Result<Vec<bool>> {
    let (labels, sizes) = components(mask, w, h);
    let mut order: Vec<usize> = (0..sizes.len()).collect();
    order.sort_by_key(|&c| std::cmp::Reverse(sizes[c]));
    let total = (w * h) as usize;
    let Some(&largest) = order.first().filter(|&&c| sizes[c] * 200 >= total) else {
        bail!("no person found: the mask is empty, or holds only specks");
    };
    let others = order[1..]
        .iter()
        .filter(|&&c| sizes[c] * 4 >= sizes[largest])
        .count();
    if others > 0 {
        bail!(
            "several people found ({} figures of similar size): the photo must show one person",
            others + 1
        );
    }
    let mut out: Vec<bool> = labels.iter().map(|&l| l == largest as u32).collect();
    let (mut top, mut bottom, mut left, mut right) = (false, false, false, false);
    for y in 0..h {
        for x in 0..w {
            if out[(y * w + x) as usize] {
                top |= y == 0;
                bottom |= y == h - 1;
                left |= x == 0;
                right |= x == w - 1;
            }
        }
    }
    let cut: Vec<&str> = [
        (top, "top"),
        (bottom, "bottom"),
        (left, "left"),
        (right, "right"),
    ]
    .iter()
    .filter(|e| e.0 && edges)
    .map(|e| e.1)
    .collect();
    if !cut.is_empty() {
        bail!("the body is cut off at the {} edge of the photo: the whole person must be in the frame", cut.join(" and "));
    }
    let bounds = bounds(&out, w).expect("a non-empty person");
    if bounds.3 - bounds.1 + 1 < MIN_PERSON_PIXELS {
        bail!(
            "the person is only {} pixels tall: too small (at least {MIN_PERSON_PIXELS})",
            bounds.3 - bounds.1 + 1
        );
    }
    // Holes: background regions that do not reach the edge.
    let background: Vec<bool> = out.iter().map(|&m| !m).collect();
    let (labels, _) = components(&background, w, h);
    let mut open = vec![false; labels.len()];
    for y in 0..h {
        for x in 0..w {
            if (x == 0 || y == 0 || x == w - 1 || y == h - 1) && background[(y * w + x) as usize] {
                open[labels[(y * w + x) as usize] as usize] = true;
            }
        }
    }
    for (m, &l) in out.iter_mut().zip(&labels) {
        if l != u32::MAX && !open[l as usize] {
            *m = true;
        }
    }
    Ok(out)
}

/// 4-connected regions of the true pixels: a label per pixel (u32::MAX where false) and sizes.
fn components(mask: &[bool], w: u32, h: u32) -> (Vec<u32>, Vec<usize>) {
    let mut labels = vec![u32::MAX; mask.len()];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mask.len() {
        if !mask[start] || labels[start] != u32::MAX {
            continue;
        }
        let label = sizes.len() as u32;
        let mut size = 0;
        labels[start] = label;
        stack.push(start);
        while let Some(k) = stack.pop() {
            size += 1;
            let (x, y) = ((k as u32 % w) as i64, (k as u32 / w) as i64);
            for (nx, ny) in [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)] {
                if nx >= 0 && ny >= 0 && nx < w as i64 && ny < h as i64 {
                    let n = (ny as u32 * w + nx as u32) as usize;
                    if mask[n] && labels[n] == u32::MAX {
                        labels[n] = label;
                        stack.push(n);
                    }
                }
            }
        }
        sizes.push(size);
    }
    (labels, sizes)
}

/// (left, top, right, bottom), inclusive, of the true pixels.
pub fn bounds(mask: &[bool], w: u32) -> Option<(u32, u32, u32, u32)> {
    mask.iter()
        .enumerate()
        .filter(|e| *e.1)
        .map(|(k, _)| (k as u32 % w, k as u32 / w))
        .fold(None, |b, (x, y)| {
            Some(match b {
                None => (x, y, x, y),
                Some((l, t, r, bt)) => (l.min(x), t.min(y), r.max(x), bt.max(y)),
            })
        })
}

/// Points read off a front-facing standing silhouette, in pixels: the same rules applied to the
/// photo and to the fitted body's rendering make the fit's landmark term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landmarks {
    pub head_top: [f64; 2],
    /// The narrowest row between the head top and the shoulders, at the body's middle.
    pub neck: [f64; 2],
    /// Where the gap between the legs closes, on the body's middle column.
    pub crotch: [f64; 2],
    /// The outermost points left and right of the image (the person's left hand is on the
    /// image's right) in the band between the neck and the knees.
    pub hands: [[f64; 2]; 2],
    /// The lowest point left and right of the middle.
    pub feet: [[f64; 2]; 2],
}

impl Landmarks {
    pub fn points(&self) -> [[f64; 2]; 7] {
        [
            self.head_top,
            self.neck,
            self.crotch,
            self.hands[0],
            self.hands[1],
            self.feet[0],
            self.feet[1],
        ]
    }

    pub fn of(mask: &[bool], w: u32, h: u32) -> Option<Self> {
        let (_, top, _, bottom) = bounds(mask, w)?;
        let at = |x: u32, y: u32| mask[(y * w + x) as usize];
        let row: Vec<Vec<u32>> = (0..h)
            .map(|y| (0..w).filter(|&x| at(x, y)).collect())
            .collect();
        let mean = |xs: &[u32]| xs.iter().map(|&x| x as f64).sum::<f64>() / xs.len().max(1) as f64;
        let height = (bottom - top) as f64;
        let band =
            |a: f64, b: f64| (top + (a * height) as u32)..=(top + (b * height) as u32).min(bottom);
        // The body's middle: the mean column of the torso band.
        let torso: Vec<u32> = band(0.3, 0.45)
            .flat_map(|y| row[y as usize].clone())
            .collect();
        let middle = mean(&torso).round() as u32;
        let head_top = [mean(&row[top as usize]) + 0.5, top as f64];
        // The run of the row that holds the middle column: the neck, not the arms beside it.
        let run_width = |y: u32| -> u32 {
            if !at(middle, y) {
                return 0;
            }
            let (mut l, mut r) = (middle, middle);
            while l > 0 && at(l - 1, y) {
                l -= 1;
            }
            while r + 1 < w && at(r + 1, y) {
                r += 1;
            }
            r - l + 1
        };
        let neck_y = band(0.08, 0.22)
            .filter(|&y| run_width(y) > 0)
            .min_by_key(|&y| run_width(y))?;
        let crotch_y = (top..=bottom).rev().find(|&y| at(middle, y))?;
        let hand_band: Vec<u32> = band(0.2, 0.7).collect();
        let extreme = |pick: &dyn Fn(&[u32]) -> Option<u32>,
                       better: &dyn Fn(u32, u32) -> bool|
         -> Option<[f64; 2]> {
            let mut best: Option<(u32, u32)> = None;
            for &y in &hand_band {
                if let Some(x) = pick(&row[y as usize]) {
                    if best.is_none_or(|(bx, _)| better(x, bx)) {
                        best = Some((x, y));
                    }
                }
            }
            best.map(|(x, y)| [x as f64 + 0.5, y as f64 + 0.5])
        };
        let left = extreme(&|r| r.first().copied(), &|x, b| x < b)?;
        let right = extreme(&|r| r.last().copied(), &|x, b| x > b)?;
        let foot = |side: &dyn Fn(u32) -> bool| -> Option<[f64; 2]> {
            let y = (top..=bottom)
                .rev()
                .find(|&y| row[y as usize].iter().any(|&x| side(x)))?;
            let xs: Vec<u32> = row[y as usize]
                .iter()
                .copied()
                .filter(|&x| side(x))
                .collect();
            Some([mean(&xs) + 0.5, y as f64 + 1.0])
        };
        Some(Landmarks {
            head_top,
            neck: [middle as f64 + 0.5, neck_y as f64 + 0.5],
            crotch: [middle as f64 + 0.5, crotch_y as f64 + 1.0],
            hands: [left, right],
            feet: [foot(&|x| x < middle)?, foot(&|x| x > middle)?],
        })
    }
}
