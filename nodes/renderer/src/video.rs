//! Videos and contact sheets of the rendered views: a video per view as frames arrive (MP4,
//! H.264, through ffmpeg where it runs; else an animated GIF, encoded on a thread of its own),
//! and a PNG grid of every Nth frame × the views, as the paper's figures show them.

use std::fs::File;
use std::io::BufWriter;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc;
use std::thread::JoinHandle;

use anyhow::{bail, Context as _, Result};
use color_quant::NeuQuant;
use image::{imageops, RgbImage};

use crate::render::Frame;

pub fn to_image(frame: &Frame) -> RgbImage {
    RgbImage::from_raw(frame.width as u32, frame.height as u32, frame.rgb.clone()).expect("a frame holds width × height pixels")
}

/// A view's video, written while frames come.
pub enum Video {
    Mp4(Mp4),
    Gif(Gif),
}

/// Whether `program` runs as ffmpeg does (`-version`).
pub fn ffmpeg_runs(program: &str) -> bool {
    Command::new(program).arg("-version").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok_and(|s| s.success())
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
        Ok(Mp4 { path: path.to_owned(), program: program.to_owned(), fps: fps.clamp(1.0, 240.0), encoder: None, frames: 0 })
    }

    pub fn push(&mut self, image: RgbImage) -> Result<()> {
        let size = image.dimensions();
        if self.encoder.is_none() {
            let mut child = Command::new(&self.program)
                .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", &format!("{}x{}", size.0, size.1), "-framerate", &self.fps.to_string(), "-i", "-"])
                // H.264 in 4:2:0 wants even sizes.
                .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-preset", "veryfast", "-crf", "18", "-pix_fmt", "yuv420p", "-movflags", "+faststart"])
                .arg(&self.path)
                .stdin(Stdio::piped())
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .with_context(|| format!("cannot start {} for {}", self.program, self.path.display()))?;
            let stdin = child.stdin.take().expect("a piped stdin");
            self.encoder = Some((child, stdin, size));
        }
        let (_, stdin, first) = self.encoder.as_mut().expect("started");
        if size != *first {
            bail!("{}: a frame of {}×{} in a video of {}×{}", self.path.display(), size.0, size.1, first.0, first.1);
        }
        stdin.write_all(image.as_raw()).with_context(|| format!("{} stopped taking frames for {}", self.program, self.path.display()))?;
        self.frames += 1;
        Ok(())
    }

    pub fn finish(self) -> Result<usize> {
        let Some((child, stdin, _)) = self.encoder else { return Ok(0) };
        drop(stdin);
        let out = child.wait_with_output().with_context(|| format!("{} for {}", self.program, self.path.display()))?;
        if !out.status.success() {
            bail!("{} could not write {}: {}", self.program, self.path.display(), String::from_utf8_lossy(&out.stderr).trim());
        }
        Ok(self.frames)
    }
}

/// An animated GIF written while frames come.
pub struct Gif {
    path: PathBuf,
    frames: Option<mpsc::SyncSender<RgbImage>>,
    encoder: Option<JoinHandle<Result<usize>>>,
}

/// Palettes are rebuilt when a frame's colours drift from the current one by more than this
/// (root mean square, in 8-bit levels).
const PALETTE_DRIFT: f64 = 8.0;

/// 256 colours quantized from one frame (NeuQuant), and for each cell of a 64³ colour cube
/// (2 levels either way) the nearest of them, so that mapping a pixel is one lookup. Quantizing every frame afresh
/// took more time than rendering it.
struct Palette {
    rgb: Vec<u8>,
    cells: Vec<u8>,
}

impl Palette {
    fn of(image: &RgbImage) -> Self {
        let rgba: Vec<u8> = image.pixels().flat_map(|p| [p[0], p[1], p[2], 255]).collect();
        let quant = NeuQuant::new(10, 256, &rgba);
        let centre = |cell: usize, shift: usize| (((cell >> shift) & 63) * 4 + 2) as u8;
        let cells = (0..64 * 64 * 64).map(|c| quant.index_of(&[centre(c, 12), centre(c, 6), centre(c, 0), 255]) as u8).collect();
        Palette { rgb: quant.color_map_rgb(), cells }
    }

    fn index(&self, p: [u8; 3]) -> u8 {
        self.cells[((p[0] as usize >> 2) << 12) | ((p[1] as usize >> 2) << 6) | (p[2] as usize >> 2)]
    }

    /// Root mean square error of mapping a sample of the image's pixels, in 8-bit levels.
    fn error(&self, image: &RgbImage) -> f64 {
        let sample: Vec<[u8; 3]> = image.pixels().step_by(61).map(|p| p.0).collect();
        let squares: f64 = sample.iter().map(|p| (0..3).map(|k| (p[k] as f64 - self.rgb[3 * self.index(*p) as usize + k] as f64).powi(2)).sum::<f64>()).sum();
        (squares / (3 * sample.len().max(1)) as f64).sqrt()
    }
}

impl Gif {
    pub fn create(path: &Path, fps: f64) -> Result<Self> {
        let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let (send, receive) = mpsc::sync_channel::<RgbImage>(8);
        let centiseconds = (100.0 / fps.clamp(1.0, 100.0)).round() as u16;
        let shown = path.display().to_string();
        let encoder = std::thread::spawn(move || -> Result<usize> {
            let (mut file, mut gif, mut palette) = (Some(BufWriter::new(file)), None, None::<Palette>);
            let mut count = 0;
            for image in receive {
                let (width, height) = (u16::try_from(image.width()), u16::try_from(image.height()));
                let (Ok(width), Ok(height)) = (width, height) else { bail!("{shown}: a GIF holds at most 65535 × 65535 pixels, not {}×{}", image.width(), image.height()) };
                if palette.as_ref().is_none_or(|p| p.error(&image) > PALETTE_DRIFT) {
                    palette = Some(Palette::of(&image));
                }
                let palette = palette.as_ref().expect("a palette");
                let encoder = match &mut gif {
                    Some(encoder) => encoder,
                    None => {
                        let mut encoder = gif::Encoder::new(file.take().expect("one file"), width, height, &[]).with_context(|| format!("cannot write {shown}"))?;
                        encoder.set_repeat(gif::Repeat::Infinite)?;
                        gif.insert(encoder)
                    }
                };
                let indices: Vec<u8> = image.pixels().map(|p| palette.index(p.0)).collect();
                let mut frame = gif::Frame::from_palette_pixels(width, height, indices, palette.rgb.as_slice(), None);
                frame.delay = centiseconds;
                encoder.write_frame(&frame).with_context(|| format!("cannot write {shown}"))?;
                count += 1;
            }
            Ok(count)
        });
        Ok(Gif { path: path.to_owned(), frames: Some(send), encoder: Some(encoder) })
    }

    /// Queues a frame; waits while the encoder is 8 frames behind.
    pub fn push(&self, image: RgbImage) -> Result<()> {
        self.frames.as_ref().and_then(|f| f.send(image).ok()).with_context(|| format!("the encoder of {} stopped", self.path.display()))
    }

    /// Writes the rest and closes the file; returns the number of frames.
    pub fn finish(mut self) -> Result<usize> {
        self.frames = None;
        self.encoder.take().expect("finished once").join().map_err(|_| anyhow::anyhow!("the encoder of {} panicked", self.path.display()))?
    }
}

/// Every `every`th frame of each view, shrunk to `cell` pixels high: rows are views.
pub struct ContactSheet {
    pub every: usize,
    pub cell: u32,
    seen: usize,
    rows: Vec<Vec<RgbImage>>,
}

impl ContactSheet {
    pub fn new(every: usize, cell: u32) -> Self {
        ContactSheet { every: every.max(1), cell: cell.max(8), seen: 0, rows: Vec::new() }
    }

    pub fn add(&mut self, views: &[Frame]) {
        if self.seen.is_multiple_of(self.every) {
            self.rows.resize_with(views.len(), Vec::new);
            for (row, v) in self.rows.iter_mut().zip(views) {
                let width = (self.cell as f64 * v.width as f64 / v.height as f64).round().max(1.0) as u32;
                row.push(imageops::resize(&to_image(v), width, self.cell, imageops::FilterType::Triangle));
            }
        }
        self.seen += 1;
    }

    pub fn is_empty(&self) -> bool {
        self.rows.first().is_none_or(|r| r.is_empty())
    }

    pub fn image(&self) -> RgbImage {
        let width = self.rows.iter().map(|r| r.iter().map(|c| c.width()).sum::<u32>()).max().unwrap_or(1).max(1);
        let mut sheet = RgbImage::from_pixel(width, self.cell * self.rows.len().max(1) as u32, image::Rgb([255, 255, 255]));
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
        Frame { width: 8, height: 4, rgb: vec![shade; 8 * 4 * 3] }
    }

    #[test]
    fn a_gif_holds_every_frame_pushed() {
        let path = std::env::temp_dir().join(format!("a2v-gif-{}.gif", std::process::id()));
        let gif = Gif::create(&path, 20.0).unwrap();
        for k in 0..5 {
            gif.push(to_image(&frame(k * 40))).unwrap();
        }
        assert_eq!(gif.finish().unwrap(), 5);
        let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(File::open(&path).unwrap())).unwrap();
        use image::AnimationDecoder as _;
        let frames = decoder.into_frames().collect_frames().unwrap();
        assert_eq!(frames.len(), 5);
        assert_eq!(frames[0].delay().numer_denom_ms(), (50, 1));
        // Each flat grey within 2 levels (the palette's colour cells), a new palette where the
        // colours change.
        for (k, f) in frames.iter().enumerate() {
            let got = f.buffer().get_pixel(2, 2)[0] as i32;
            assert!((got - 40 * k as i32).abs() <= 2, "frame {k}: {got}");
        }
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn a_gif_keeps_a_smooth_gradient_within_a_few_levels() {
        let path = std::env::temp_dir().join(format!("a2v-gif-gradient-{}.gif", std::process::id()));
        // What a render holds: a sky's gradient above a grey checkerboard.
        let gradient = RgbImage::from_fn(128, 256, |x, y| if y < 128 { image::Rgb([150 + (y / 4) as u8, 170 + (y / 8) as u8, 220 - (y / 3) as u8]) } else { image::Rgb([[170u8; 3], [140u8; 3]][((x / 16 + y / 16) % 2) as usize]) });
        let gif = Gif::create(&path, 20.0).unwrap();
        gif.push(gradient.clone()).unwrap();
        gif.finish().unwrap();
        let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(File::open(&path).unwrap())).unwrap();
        use image::AnimationDecoder as _;
        let frame = decoder.into_frames().next().unwrap().unwrap();
        let errors: Vec<i32> = frame.buffer().pixels().zip(gradient.pixels()).flat_map(|(a, b)| (0..3).map(move |k| (a[k] as i32 - b[k] as i32).abs())).collect();
        let mean = errors.iter().sum::<i32>() as f64 / errors.len() as f64;
        assert!(mean < 1.5 && *errors.iter().max().unwrap() <= 6, "mean error {mean}, largest {}", errors.iter().max().unwrap());
        std::fs::remove_file(path).unwrap();
    }

    /// The ffmpeg that set-up installs for the tests (PyPI's imageio-ffmpeg, a static build).
    fn test_ffmpeg() -> String {
        let python = std::env::var("A2V_PYTHON").expect("A2V_PYTHON is unset: run scripts/setup.sh and source the env file it prints");
        let out = Command::new(python).args(["-c", "import imageio_ffmpeg; print(imageio_ffmpeg.get_ffmpeg_exe())"]).output().unwrap();
        assert!(out.status.success(), "imageio_ffmpeg: {}", String::from_utf8_lossy(&out.stderr));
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
            video.push(RgbImage::from_pixel(width, height, image::Rgb([40 * k, 200 - 30 * k, 90]))).unwrap();
        }
        let path = video.path().to_owned();
        assert_eq!(path.extension().unwrap(), "mp4");
        assert_eq!(video.finish().unwrap(), 6);
        // ffmpeg reads it back: six frames of 34 × 16, each its colour within a few levels.
        let decoded = Command::new(&ffmpeg).args(["-loglevel", "error", "-i"]).arg(&path).args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"]).output().unwrap();
        assert!(decoded.status.success(), "{}", String::from_utf8_lossy(&decoded.stderr));
        let frame = 34 * 16 * 3;
        assert_eq!(decoded.stdout.len(), 6 * frame);
        for k in 0..6 {
            let centre = &decoded.stdout[k * frame + (8 * 34 + 16) * 3..][..3];
            let expected = [40 * k as i32, 200 - 30 * k as i32, 90];
            assert!((0..3).all(|c| (centre[c] as i32 - expected[c]).abs() <= 6), "frame {k}: {centre:?}, not {expected:?}");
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
}
