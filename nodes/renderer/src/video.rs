//! Videos and contact sheets of the rendered views: a video per view as frames arrive (MP4,
//! H.264, through ffmpeg where it runs; else an animated GIF, encoded on a thread of its own),
//! and a PNG grid of every Nth frame × the views, as the paper's figures show them.

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use anyhow::{bail, Context as _, Result};
use image::{imageops, RgbImage};

use crate::render::Frame;

mod gif;
pub mod lzw;

pub use gif::Gif;

/// The frame's pixels as an image, moved (no copy).
pub fn into_image(frame: Frame) -> RgbImage {
    RgbImage::from_raw(frame.width as u32, frame.height as u32, frame.rgb)
        .expect("a frame holds width × height pixels")
}

/// A view's video, written while frames come.
pub enum Video {
    Mp4(Mp4),
    Gif(Gif),
}

/// Whether `program` runs as ffmpeg does (`-version`).
pub fn ffmpeg_runs(program: &str) -> bool {
    Command::new(program)
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

impl Video {
    /// `stem`.mp4 through `ffmpeg` when given, else `stem`.gif.
    pub fn create(stem: &Path, fps: f64, ffmpeg: Option<&str>) -> Result<Self> {
        Ok(match ffmpeg {
            Some(program) => Video::Mp4(Mp4::create(&stem.with_extension("mp4"), fps, program)?),
            None => Video::Gif(Gif::create(&stem.with_extension("gif"), fps)?),
        })
    }

    pub fn path(&self) -> &Path {
        match self {
            Video::Mp4(v) => &v.path,
            Video::Gif(v) => &v.path,
        }
    }

    pub fn push(&mut self, image: RgbImage) -> Result<()> {
        match self {
            Video::Mp4(v) => v.push(image),
            Video::Gif(v) => v.push(image),
        }
    }

    /// Writes the rest and closes the file; returns the number of frames.
    pub fn finish(self) -> Result<usize> {
        match self {
            Video::Mp4(v) => v.finish(),
            Video::Gif(v) => v.finish(),
        }
    }
}

/// An MP4 (H.264, yuv420p, which every player takes) that ffmpeg encodes from raw frames piped
/// to it; ffmpeg starts with the first frame, which sets the size.
pub struct Mp4 {
    path: PathBuf,
    program: String,
    fps: f64,
    encoder: Option<(Child, ChildStdin, (u32, u32))>,
    frames: usize,
}

impl Mp4 {
    pub fn create(path: &Path, fps: f64, program: &str) -> Result<Self> {
        // Fail now, not at the first frame, where the folder cannot be written.
        File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        Ok(Mp4 {
            path: path.to_owned(),
            program: program.to_owned(),
            fps: fps.clamp(1.0, 240.0),
            encoder: None,
            frames: 0,
        })
    }

    pub fn push(&mut self, image: RgbImage) -> Result<()> {
        let size = image.dimensions();
        if self.encoder.is_none() {
            let mut child = Command::new(&self.program)
                .args([
                    "-hide_banner",
                    "-loglevel",
                    "error",
                    "-y",
                    "-f",
                    "rawvideo",
                    "-pix_fmt",
                    "rgb24",
                    "-s",
                    &format!("{}x{}", size.0, size.1),
                    "-framerate",
                    &self.fps.to_string(),
                    "-i",
                    "-",
                ])
                // H.264 in 4:2:0 wants even sizes.
                .args([
                    "-vf",
                    "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                    "-c:v",
                    "libx264",
                    "-preset",
                    "veryfast",
                    "-crf",
                    "18",
                    "-pix_fmt",
                    "yuv420p",
                    "-movflags",
                    "+faststart",
                ])
                .arg(&self.path)
                .stdin(Stdio::piped())
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .with_context(|| {
                    format!("cannot start {} for {}", self.program, self.path.display())
                })?;
            a2v_graph::background::lower_process(child.id());
            let stdin = child.stdin.take().expect("a piped stdin");
            self.encoder = Some((child, stdin, size));
        }
        let (_, stdin, first) = self.encoder.as_mut().expect("started");
        if size != *first {
            bail!(
                "{}: a frame of {}×{} in a video of {}×{}",
                self.path.display(),
                size.0,
                size.1,
                first.0,
                first.1
            );
        }
        stdin.write_all(image.as_raw()).with_context(|| {
            format!(
                "{} stopped taking frames for {}",
                self.program,
                self.path.display()
            )
        })?;
        self.frames += 1;
        Ok(())
    }

    pub fn finish(self) -> Result<usize> {
        let Some((child, stdin, _)) = self.encoder else {
            return Ok(0);
        };
        drop(stdin);
        let out = child
            .wait_with_output()
            .with_context(|| format!("{} for {}", self.program, self.path.display()))?;
        if !out.status.success() {
            bail!(
                "{} could not write {}: {}",
                self.program,
                self.path.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            );
        }
        Ok(self.frames)
    }
}

/// Every `every`th frame of each view, shrunk to `cell` pixels high: rows are views.
/// Most frames a contact sheet shows across: a longer stream keeps every other one and takes
/// half as many from then on, so that hours of it make a sheet (and a memory) of this size.
const MOST_COLUMNS: usize = 64;

pub struct ContactSheet {
    pub every: usize,
    pub cell: u32,
    seen: usize,
    rows: Vec<Vec<RgbImage>>,
}

/// `frame` at `width` × `height`, each pixel the mean of those of the frame it covers (the
/// nearest where it covers less than one): a thumbnail at a fraction of a triangle filter's cost,
/// which on every 6th frame had stalled the renderer's loop by milliseconds.
fn shrink(frame: &Frame, width: u32, height: u32) -> RgbImage {
    // The frame's pixels [start, end) under each of `to` cells along an axis of `from` pixels.
    let spans = |from: usize, to: usize| -> Vec<(usize, usize)> {
        (0..to)
            .map(|i| (i * from / to, ((i + 1) * from / to).max(i * from / to + 1)))
            .collect()
    };
    let (columns, rows) = (
        spans(frame.width, width as usize),
        spans(frame.height, height as usize),
    );
    let mut out = Vec::with_capacity(width as usize * height as usize * 3);
    let mut sums = vec![0u32; width as usize * 3];
    for &(y0, y1) in &rows {
        sums.fill(0);
        for line in frame.rgb.chunks_exact(frame.width * 3).take(y1).skip(y0) {
            for (sum, &(x0, x1)) in sums.chunks_exact_mut(3).zip(&columns) {
                for p in line[x0 * 3..x1 * 3].chunks_exact(3) {
                    (0..3).for_each(|c| sum[c] += p[c] as u32);
                }
            }
        }
        for (sum, &(x0, x1)) in sums.chunks_exact(3).zip(&columns) {
            let n = ((x1 - x0) * (y1 - y0)) as u32;
            out.extend(sum.iter().map(|s| ((s + n / 2) / n) as u8));
        }
    }
    RgbImage::from_raw(width, height, out).expect("width × height pixels")
}

impl ContactSheet {
    pub fn new(every: usize, cell: u32) -> Self {
        ContactSheet {
            every: every.max(1),
            cell: cell.max(8),
            seen: 0,
            rows: Vec::new(),
        }
    }

    pub fn add(&mut self, views: &[Frame]) {
        if self.seen.is_multiple_of(self.every) {
            self.rows.resize_with(views.len(), Vec::new);
            for (row, v) in self.rows.iter_mut().zip(views) {
                let width = (self.cell as f64 * v.width as f64 / v.height as f64)
                    .round()
                    .max(1.0) as u32;
                row.push(shrink(v, width, self.cell));
            }
            if self.rows[0].len() > MOST_COLUMNS {
                // MOST_COLUMNS is even: the frame just added, seen = MOST_COLUMNS × every, stays.
                for row in &mut self.rows {
                    let mut keep = false;
                    row.retain(|_| {
                        keep = !keep;
                        keep
                    });
                }
                self.every *= 2;
            }
        }
        self.seen += 1;
    }

    pub fn is_empty(&self) -> bool {
        self.rows.first().is_none_or(|r| r.is_empty())
    }

    pub fn image(&self) -> RgbImage {
        let width = self
            .rows
            .iter()
            .map(|r| r.iter().map(|c| c.width()).sum::<u32>())
            .max()
            .unwrap_or(1)
            .max(1);
        let mut sheet = RgbImage::from_pixel(
            width,
            self.cell * self.rows.len().max(1) as u32,
            image::Rgb([255, 255, 255]),
        );
        for (j, row) in self.rows.iter().enumerate() {
            let mut x = 0;
            for cell in row {
                imageops::replace(&mut sheet, cell, x as i64, (j as u32 * self.cell) as i64);
                x += cell.width();
            }
        }
        sheet
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(shade: u8) -> Frame {
        Frame {
            width: 8,
            height: 4,
            rgb: vec![shade; 8 * 4 * 3],
        }
    }

    /// The ffmpeg that set-up installs for the tests (PyPI's imageio-ffmpeg, a static build).
    fn test_ffmpeg() -> String {
        let python = std::env::var("A2V_PYTHON")
            .expect("A2V_PYTHON is unset: run scripts/setup.sh and source the env file it prints");
        let out = Command::new(python)
            .args([
                "-c",
                "import imageio_ffmpeg; print(imageio_ffmpeg.get_ffmpeg_exe())",
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "imageio_ffmpeg: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap().trim().to_owned()
    }

    #[test]
    fn an_mp4_through_ffmpeg_decodes_to_every_frame_pushed() {
        let ffmpeg = test_ffmpeg();
        assert!(ffmpeg_runs(&ffmpeg));
        assert!(!ffmpeg_runs("/nonexistent/ffmpeg"));
        let stem = std::env::temp_dir().join(format!("a2v-mp4-{}", std::process::id()));
        let mut video = Video::create(&stem, 20.0, Some(&ffmpeg)).unwrap();
        // An odd width: padded to even for H.264.
        let (width, height) = (33u32, 16u32);
        for k in 0..6u8 {
            video
                .push(RgbImage::from_pixel(
                    width,
                    height,
                    image::Rgb([40 * k, 200 - 30 * k, 90]),
                ))
                .unwrap();
        }
        let path = video.path().to_owned();
        assert_eq!(path.extension().unwrap(), "mp4");
        assert_eq!(video.finish().unwrap(), 6);
        // ffmpeg reads it back: six frames of 34 × 16, each its colour within a few levels.
        let decoded = Command::new(&ffmpeg)
            .args(["-loglevel", "error", "-i"])
            .arg(&path)
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
            .output()
            .unwrap();
        assert!(
            decoded.status.success(),
            "{}",
            String::from_utf8_lossy(&decoded.stderr)
        );
        let frame = 34 * 16 * 3;
        assert_eq!(decoded.stdout.len(), 6 * frame);
        for k in 0..6 {
            let centre = &decoded.stdout[k * frame + (8 * 34 + 16) * 3..][..3];
            let expected = [40 * k as i32, 200 - 30 * k as i32, 90];
            assert!(
                (0..3).all(|c| (centre[c] as i32 - expected[c]).abs() <= 6),
                "frame {k}: {centre:?}, not {expected:?}"
            );
        }
        // A frame of another size is refused, naming both.
        let mut video = Video::create(&stem, 20.0, Some(&ffmpeg)).unwrap();
        video.push(RgbImage::new(16, 16)).unwrap();
        let err = video.push(RgbImage::new(8, 8)).unwrap_err().to_string();
        assert!(err.contains("8×8") && err.contains("16×16"), "{err}");
        video.finish().unwrap();
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn a_thumbnail_pixel_is_the_mean_of_those_it_covers() {
        // 6 × 3, each pixel's red its column times 10 plus its row; green 255, blue 0.
        let rgb = (0..3)
            .flat_map(|y| (0..6).flat_map(move |x| [x * 10 + y, 255, 0]))
            .collect();
        let thumbnail = shrink(
            &Frame {
                width: 6,
                height: 3,
                rgb,
            },
            3,
            1,
        );
        // Columns 0–1, 2–3, 4–5 over rows 0–2: red 5 + 1, 25 + 1, 45 + 1.
        assert_eq!(thumbnail.as_raw(), &[6, 255, 0, 26, 255, 0, 46, 255, 0]);
        // Enlarged, each pixel is its nearest.
        let rgb = vec![10, 20, 30, 40, 50, 60];
        assert_eq!(
            shrink(
                &Frame {
                    width: 2,
                    height: 1,
                    rgb
                },
                4,
                2
            )
            .as_raw()[..12],
            [10, 20, 30, 10, 20, 30, 40, 50, 60, 40, 50, 60]
        );
    }

    #[test]
    fn a_contact_sheet_keeps_every_nth_frame_of_each_view() {
        let mut sheet = ContactSheet::new(3, 8);
        for k in 0..7 {
            sheet.add(&[frame(k * 30), frame(255)]);
        }
        let image = sheet.image();
        // Frames 0, 3 and 6, each 16 wide at 8 high; two views, two rows.
        assert_eq!(image.dimensions(), (48, 16));
        assert_eq!(image.get_pixel(20, 2)[0], 90);
        assert_eq!(image.get_pixel(40, 12)[0], 255);
    }

    #[test]
    fn a_long_streams_sheet_keeps_every_other_frame_once_full_and_stays_that_wide() {
        let mut sheet = ContactSheet::new(1, 8);
        let shade = |k: usize| (k % 251) as u8;
        for k in 0..=MOST_COLUMNS * 3 {
            sheet.add(&[frame(shade(k))]);
        }
        // Frames 0, 4, 8 … 192: halved twice, at 65 and at 129 frames, every fourth since.
        assert_eq!(sheet.every, 4);
        let image = sheet.image();
        assert_eq!(image.width(), 16 * 49);
        for (column, k) in (0..=MOST_COLUMNS * 3).step_by(4).enumerate() {
            assert_eq!(
                image.get_pixel(16 * column as u32, 0)[0],
                shade(k),
                "column {column}"
            );
        }
    }
}
