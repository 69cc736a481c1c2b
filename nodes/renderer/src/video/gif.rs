//! Animated GIFs of rendered views, encoded on a thread of their own. A frame after the first
//! holds only the rectangle that changed, with the pixels that stayed transparent, so what stays
//! (the sky above the body, a still background) is not encoded again; palettes are kept while
//! the colours stay close.

use std::borrow::Cow;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;

use anyhow::{bail, Context as _, Result};
use color_quant::NeuQuant;
use image::RgbImage;

use super::lzw::Lzw;

/// Palettes are rebuilt when a frame's colours drift from the current one by more than this
/// (root mean square, in 8-bit levels).
const PALETTE_DRIFT: f64 = 8.0;

/// The palette index of "as the frame before": the palettes' 256th colour.
const UNCHANGED: u8 = 255;

/// 255 colours quantized from one frame (NeuQuant) and, for each cell of a 64³ colour cube
/// (2 levels either way) that a frame has used, the nearest of them, so that mapping a pixel is
/// one lookup. Quantizing every frame afresh took more time than rendering it.
struct Palette {
    quant: NeuQuant,
    /// 256 colours, the last unused (it marks unchanged pixels).
    rgb: Vec<u8>,
    /// A palette index, or NOT_YET before a pixel of the cell has been seen: a byte each, so
    /// that the table (256 KiB) stays in the L2 cache.
    cells: Vec<u8>,
}

/// No colour of the palette is UNCHANGED's.
const NOT_YET: u8 = UNCHANGED;

impl Palette {
    fn of(image: &RgbImage) -> Self {
        let rgba: Vec<u8> = image
            .pixels()
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let quant = NeuQuant::new(10, UNCHANGED as usize, &rgba);
        let mut rgb = quant.color_map_rgb();
        rgb.resize(256 * 3, 0);
        Palette {
            quant,
            rgb,
            cells: vec![NOT_YET; 64 * 64 * 64],
        }
    }

    fn index(&mut self, p: [u8; 3]) -> u8 {
        let cell =
            ((p[0] as usize >> 2) << 12) | ((p[1] as usize >> 2) << 6) | (p[2] as usize >> 2);
        if self.cells[cell] == NOT_YET {
            let centre = p.map(|c| (c & !3) + 2);
            self.cells[cell] = self.quant.index_of(&[centre[0], centre[1], centre[2], 255]) as u8;
        }
        self.cells[cell]
    }

    /// Root mean square error of mapping a sample of the image's pixels, in 8-bit levels.
    fn error(&mut self, image: &RgbImage) -> f64 {
        let (mut squares, mut count) = (0.0, 0);
        for p in image.pixels().step_by(61) {
            let i = self.index(p.0) as usize;
            squares += (0..3)
                .map(|k| (p[k] as f64 - self.rgb[3 * i + k] as f64).powi(2))
                .sum::<f64>();
            count += 3;
        }
        (squares / count.max(1) as f64).sqrt()
    }
}

/// The encoder's state between frames.
struct Encoder {
    gif: ::gif::Encoder<BufWriter<File>>,
    size: (u16, u16),
    fps: f64,
    /// Frames written so far: a frame's delay runs to the next frame's time in whole
    /// centiseconds, so that the GIF plays at `fps` on average (30 fps: 3, 4, 3 cs, ...).
    written: u64,
    palette: Option<Palette>,
    lzw: Lzw,
    /// The indices of the frame on screen, of this one, and of the rectangle written.
    shown: Vec<u8>,
    indices: Vec<u8>,
    changed: Vec<u8>,
    lzw_data: Vec<u8>,
}

impl Encoder {
    /// The GIF's size is its first frame's.
    fn new(file: BufWriter<File>, first: &RgbImage, fps: f64) -> Result<Self> {
        let (Ok(width), Ok(height)) = (u16::try_from(first.width()), u16::try_from(first.height()))
        else {
            bail!(
                "a GIF holds at most 65535 × 65535 pixels, not {}×{}",
                first.width(),
                first.height()
            )
        };
        let mut gif = ::gif::Encoder::new(file, width, height, &[])?;
        gif.set_repeat(::gif::Repeat::Infinite)?;
        let buffer = || Vec::with_capacity(width as usize * height as usize);
        Ok(Encoder {
            gif,
            size: (width, height),
            fps,
            written: 0,
            palette: None,
            lzw: Lzw::default(),
            shown: buffer(),
            indices: buffer(),
            changed: buffer(),
            lzw_data: buffer(),
        })
    }

    fn write(&mut self, image: &RgbImage) -> Result<()> {
        if image.dimensions() != (self.size.0 as u32, self.size.1 as u32) {
            bail!(
                "a frame of {}×{} in a GIF of {}×{}",
                image.width(),
                image.height(),
                self.size.0,
                self.size.1
            );
        }
        let (width, height) = (image.width() as usize, image.height() as usize);
        let fresh = self
            .palette
            .as_mut()
            .is_none_or(|p| p.error(image) > PALETTE_DRIFT);
        if fresh {
            self.palette = Some(Palette::of(image));
        }
        let palette = self.palette.as_mut().expect("a palette");
        // Into a buffer of the right length: extending one from the image's pixel iterator
        // (of unknown length) checked its capacity at every pixel. Runs of one colour (the
        // sky's rows, flat ground) skip the table, whose reads missed the cache.
        self.indices.resize(width * height, 0);
        let mut last = (u32::MAX, 0);
        for (index, p) in self.indices.iter_mut().zip(image.as_raw().chunks_exact(3)) {
            let colour = u32::from_le_bytes([p[0], p[1], p[2], 0]);
            if colour != last.0 {
                last = (colour, palette.index([p[0], p[1], p[2]]));
            }
            *index = last.1;
        }

        let whole = [0, width, 0, height];
        let [x0, x1, y0, y1] = if fresh {
            whole
        } else {
            changed_box(&self.shown, &self.indices, width)
        };
        self.changed.clear();
        for y in y0..y1 {
            let row = y * width + x0..y * width + x1;
            if fresh {
                self.changed.extend_from_slice(&self.indices[row]);
            } else {
                let now_and_before = self.indices[row.clone()].iter().zip(&self.shown[row]);
                self.changed.extend(now_and_before.map(|(&now, &before)| {
                    if now == before {
                        UNCHANGED
                    } else {
                        now
                    }
                }));
            }
        }
        self.lzw_data.clear();
        self.lzw.encode(&self.changed, &mut self.lzw_data);
        let delay = self.delay();
        let palette = self.palette.as_ref().expect("a palette");
        let frame = ::gif::Frame {
            delay,
            // Kept, so that the next frame's transparent pixels show this one.
            dispose: ::gif::DisposalMethod::Keep,
            transparent: (!fresh).then_some(UNCHANGED),
            left: x0 as u16,
            top: y0 as u16,
            width: (x1 - x0) as u16,
            height: (y1 - y0) as u16,
            palette: Some(palette.rgb.clone()),
            buffer: Cow::Borrowed(&self.lzw_data),
            ..Default::default()
        };
        self.gif.write_lzw_pre_encoded_frame(&frame)?;
        self.written += 1;
        std::mem::swap(&mut self.shown, &mut self.indices);
        Ok(())
    }

    /// The next frame's delay, in centiseconds: from its time to the one after it, each
    /// rounded to the centisecond.
    fn delay(&self) -> u16 {
        let at = |frame: u64| (frame as f64 * 100.0 / self.fps).round();
        (at(self.written + 1) - at(self.written)) as u16
    }
}

/// The box [x from, x to, y from, y to) holding every pixel where `now` differs from `before`;
/// one pixel where none does (a GIF frame is never empty).
fn changed_box(before: &[u8], now: &[u8], width: usize) -> [usize; 4] {
    let mut b = [width, 0, usize::MAX, 0];
    for (y, (row, old)) in now
        .chunks_exact(width)
        .zip(before.chunks_exact(width))
        .enumerate()
    {
        if row == old {
            continue;
        }
        let first = row
            .iter()
            .zip(old)
            .position(|(a, b)| a != b)
            .expect("rows differ");
        let last = row
            .iter()
            .zip(old)
            .rposition(|(a, b)| a != b)
            .expect("rows differ");
        b = [b[0].min(first), b[1].max(last + 1), b[2].min(y), y + 1];
    }
    if b[2] == usize::MAX {
        return [0, 1, 0, 1];
    }
    b
}

/// An animated GIF written while frames come.
pub struct Gif {
    pub(super) path: PathBuf,
    frames: Option<mpsc::SyncSender<RgbImage>>,
    encoder: Option<JoinHandle<Result<usize>>>,
}

impl Gif {
    pub fn create(path: &Path, fps: f64) -> Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let (send, receive) = mpsc::sync_channel::<RgbImage>(8);
        let fps = fps.clamp(1.0, 100.0);
        let shown = path.display().to_string();
        let name = format!(
            "gif {}",
            path.file_stem()
                .map(|s| s.to_string_lossy())
                .unwrap_or_default()
        );
        // (A GIF that falls 8 frames behind holds the renderer back: its queue is bounded.)
        let encoder = a2v_graph::background::spawn(&name, move || -> Result<usize> {
            let (mut file, mut encoder, mut count) =
                (Some(BufWriter::new(file)), None::<Encoder>, 0);
            for image in receive {
                let encoder = match &mut encoder {
                    Some(encoder) => encoder,
                    None => encoder.insert(
                        Encoder::new(file.take().expect("one file"), &image, fps)
                            .with_context(|| format!("cannot write {shown}"))?,
                    ),
                };
                encoder
                    .write(&image)
                    .with_context(|| format!("cannot write {shown}"))?;
                count += 1;
            }
            Ok(count)
        })
        .with_context(|| format!("cannot start the encoder of {}", path.display()))?;
        Ok(Gif {
            path: path.to_owned(),
            frames: Some(send),
            encoder: Some(encoder),
        })
    }

    /// Queues a frame; waits while the encoder is 8 frames behind. Where the encoder has
    /// stopped, its error (a full disk, say) is the answer.
    pub fn push(&mut self, image: RgbImage) -> Result<()> {
        if self.frames.as_ref().is_some_and(|f| f.send(image).is_ok()) {
            return Ok(());
        }
        let stopped = format!("the encoder of {} stopped", self.path.display());
        match self.encoder.take().map(JoinHandle::join) {
            Some(Ok(Err(e))) => Err(e.context(stopped)),
            _ => bail!(stopped),
        }
    }

    /// Writes the rest and closes the file; returns the number of frames.
    pub fn finish(mut self) -> Result<usize> {
        self.frames = None;
        let encoder = self.encoder.take();
        let encoder =
            encoder.with_context(|| format!("the encoder of {} stopped", self.path.display()))?;
        encoder
            .join()
            .map_err(|_| anyhow::anyhow!("the encoder of {} panicked", self.path.display()))?
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::AnimationDecoder as _;

    /// The frames as a viewer shows them: image's decoder, which lays each over the last.
    fn decode(path: &Path) -> Vec<image::Frame> {
        let decoder =
            image::codecs::gif::GifDecoder::new(std::io::BufReader::new(File::open(path).unwrap()))
                .unwrap();
        decoder.into_frames().collect_frames().unwrap()
    }

    fn write(name: &str, images: &[RgbImage]) -> PathBuf {
        write_at(name, images, 20.0)
    }

    fn write_at(name: &str, images: &[RgbImage], fps: f64) -> PathBuf {
        let path = std::env::temp_dir().join(format!("a2v-{name}-{}.gif", std::process::id()));
        let mut gif = Gif::create(&path, fps).unwrap();
        for image in images {
            gif.push(image.clone()).unwrap();
        }
        assert_eq!(gif.finish().unwrap(), images.len());
        path
    }

    #[test]
    fn a_full_disk_is_named_when_a_frame_is_pushed() {
        let mut gif = Gif::create(Path::new("/dev/full"), 20.0).unwrap();
        let noise = |k: u32| RgbImage::from_fn(64, 64, |x, y| image::Rgb([(x * y + k) as u8; 3]));
        let error = (0..200)
            .find_map(|k| gif.push(noise(k)).err())
            .expect("/dev/full takes no frames");
        let said = format!("{error:#}");
        assert!(
            said.contains("/dev/full") && said.contains("No space left on device"),
            "{said}"
        );
    }

    #[test]
    fn a_gif_plays_at_its_frame_rate_where_centiseconds_do_not_divide_it() {
        let images: Vec<RgbImage> = (0..60)
            .map(|k| RgbImage::from_pixel(8, 4, image::Rgb([k * 4; 3])))
            .collect();
        let path = write_at("gif-30fps", &images, 30.0);
        let delays: Vec<u32> = decode(&path)
            .iter()
            .map(|f| f.delay().numer_denom_ms())
            .map(|(n, d)| n / d)
            .collect();
        std::fs::remove_file(path).unwrap();
        assert!(delays.iter().all(|&ms| ms == 30 || ms == 40), "{delays:?}");
        // 60 frames at 30 fps: two seconds, where 3 cs each would play them in 1.8.
        assert_eq!(delays.iter().sum::<u32>(), 2000);
    }

    #[test]
    fn a_gif_holds_every_frame_pushed() {
        let images: Vec<RgbImage> = (0..5)
            .map(|k| RgbImage::from_pixel(8, 4, image::Rgb([k * 40; 3])))
            .collect();
        let path = write("gif", &images);
        let frames = decode(&path);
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

    /// What a render holds: a sky's gradient above a grey checkerboard, here shifted by `shift`.
    fn scene(shift: u32) -> RgbImage {
        RgbImage::from_fn(128, 256, |x, y| {
            if y < 128 {
                image::Rgb([
                    150 + (y / 4) as u8,
                    170 + (y / 8) as u8,
                    220 - (y / 3) as u8,
                ])
            } else {
                image::Rgb([[170u8; 3], [140u8; 3]][(((x + shift) / 16 + y / 16) % 2) as usize])
            }
        })
    }

    fn errors(a: &image::RgbaImage, b: &RgbImage) -> (f64, i32) {
        let errors: Vec<i32> = a
            .pixels()
            .zip(b.pixels())
            .flat_map(|(a, b)| (0..3).map(move |k| (a[k] as i32 - b[k] as i32).abs()))
            .collect();
        (
            errors.iter().sum::<i32>() as f64 / errors.len() as f64,
            *errors.iter().max().unwrap(),
        )
    }

    #[test]
    fn a_gif_keeps_a_smooth_gradient_within_a_few_levels() {
        let path = write("gif-gradient", &[scene(0)]);
        let (mean, largest) = errors(decode(&path)[0].buffer(), &scene(0));
        assert!(
            mean < 1.5 && largest <= 6,
            "mean error {mean}, largest {largest}"
        );
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn frames_after_the_first_hold_only_what_changed_and_show_the_whole_picture() {
        // The ground moves under a still sky; a red square crosses it; the last frame repeats.
        let mut images: Vec<RgbImage> = (0..6).map(|k| scene(3 * k)).collect();
        for (k, image) in images.iter_mut().enumerate() {
            for (x, y) in (0..12).flat_map(|x| (0..12).map(move |y| (x, y))) {
                image.put_pixel(20 + 9 * k as u32 + x, 150 + y, image::Rgb([200, 30, 30]));
            }
        }
        images.push(images[5].clone());
        let path = write("gif-delta", &images);
        // As shown: each frame within a few levels of its image.
        let frames = decode(&path);
        assert_eq!(frames.len(), images.len());
        for (k, (frame, image)) in frames.iter().zip(&images).enumerate() {
            let (mean, largest) = errors(frame.buffer(), image);
            assert!(
                mean < 1.5 && largest <= 8,
                "frame {k}: mean error {mean}, largest {largest}"
            );
        }
        // As stored: the first whole, the next the ground's rows only, the repeat one pixel.
        let mut options = ::gif::DecodeOptions::new();
        options.set_color_output(::gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(File::open(&path).unwrap()).unwrap();
        let mut boxes = Vec::new();
        while let Some(f) = decoder.read_next_frame().unwrap() {
            boxes.push((f.top, f.height, f.width, f.transparent));
        }
        assert_eq!(boxes[0], (0, 256, 128, None));
        assert!(
            boxes[1].0 >= 128 && boxes[1].1 <= 128 && boxes[1].3 == Some(UNCHANGED),
            "{:?}",
            boxes[1]
        );
        assert_eq!(boxes[6], (0, 1, 1, Some(UNCHANGED)));
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn a_frame_of_another_size_is_refused_naming_both() {
        let path = std::env::temp_dir().join(format!("a2v-gif-size-{}.gif", std::process::id()));
        let mut gif = Gif::create(&path, 20.0).unwrap();
        gif.push(RgbImage::new(16, 16)).unwrap();
        gif.push(RgbImage::new(8, 8)).unwrap();
        let err = format!("{:#}", gif.finish().unwrap_err());
        assert!(err.contains("8×8") && err.contains("16×16"), "{err}");
        std::fs::remove_file(path).unwrap();
    }
}
