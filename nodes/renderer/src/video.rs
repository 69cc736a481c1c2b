//! Videos and contact sheets of the rendered views: an animated GIF per view, encoded on a
//! thread of its own as frames arrive (no ffmpeg here), and a PNG grid of every Nth frame ×
//! the views, as the paper's figures show them.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;

use anyhow::{Context as _, Result};
use image::codecs::gif::{GifEncoder, Repeat};
use image::{imageops, Delay, RgbImage, RgbaImage};

use crate::render::Frame;

pub fn to_image(frame: &Frame) -> RgbImage {
    RgbImage::from_raw(frame.width as u32, frame.height as u32, frame.rgb.clone()).expect("a frame holds width × height pixels")
}

/// An animated GIF written while frames come.
pub struct Gif {
    path: PathBuf,
    frames: Option<mpsc::SyncSender<RgbImage>>,
    encoder: Option<JoinHandle<Result<usize>>>,
}

impl Gif {
    pub fn create(path: &Path, fps: f64) -> Result<Self> {
        let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let (send, receive) = mpsc::sync_channel::<RgbImage>(8);
        let delay = Delay::from_numer_denom_ms((1000.0 / fps.clamp(1.0, 100.0)).round() as u32, 1);
        let shown = path.display().to_string();
        let encoder = std::thread::spawn(move || -> Result<usize> {
            // Speed 30: the fastest colour quantisation; the renders are smooth enough.
            let mut gif = GifEncoder::new_with_speed(BufWriter::new(file), 30);
            gif.set_repeat(Repeat::Infinite)?;
            let mut count = 0;
            for image in receive {
                let rgba: RgbaImage = image::DynamicImage::ImageRgb8(image).into_rgba8();
                gif.encode_frame(image::Frame::from_parts(rgba, 0, 0, delay)).with_context(|| format!("cannot write {shown}"))?;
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
        assert_eq!(frames[3].buffer().get_pixel(2, 2)[0], 120);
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
