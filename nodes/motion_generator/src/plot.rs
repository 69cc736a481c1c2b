//! A PNG plot of the training loss curves from `losses.csv`: reconstruction, KL and alignment,
//! each on its own panel, log scale.

use std::path::Path;

use anyhow::Result;
use image::{Rgb, RgbImage};

const W: u32 = 900;
const H: u32 = 240;

pub fn loss_curves(csv: &Path, png: &Path) -> Result<()> {
    let text = std::fs::read_to_string(csv)?;
    let rows: Vec<Vec<f64>> = text.lines().skip(1).filter_map(|l| l.split(',').map(|v| v.parse().ok()).collect()).collect();
    let columns = [(2, "reconstruction", Rgb([31, 119, 180])), (3, "kl", Rgb([214, 39, 40])), (4, "align", Rgb([44, 160, 44]))];
    let mut img = RgbImage::from_pixel(W, H * columns.len() as u32, Rgb([255, 255, 255]));
    for (panel, (col, _name, colour)) in columns.iter().enumerate() {
        let values: Vec<f64> = rows.iter().map(|r| r[*col].max(1e-9).log10()).collect();
        if values.len() < 2 {
            continue;
        }
        // A running mean over 1 % of the run smooths the per-batch noise.
        let window = (values.len() / 100).max(1);
        let smoothed: Vec<f64> = (0..values.len()).map(|i| values[i.saturating_sub(window)..=i].iter().sum::<f64>() / (i - i.saturating_sub(window) + 1) as f64).collect();
        let (lo, hi) = smoothed.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
        let top = panel as u32 * H;
        for x in 40..W - 10 {
            img.put_pixel(x, top + H - 30, Rgb([180, 180, 180]));
        }
        for y in top + 10..top + H - 30 {
            img.put_pixel(40, y, Rgb([180, 180, 180]));
        }
        // Decade grid lines.
        for decade in (lo.floor() as i64)..=(hi.ceil() as i64) {
            let y = top as f64 + 10.0 + (hi - decade as f64) / (hi - lo).max(1e-9) * (H as f64 - 40.0);
            if (top as f64 + 10.0..(top + H - 30) as f64).contains(&y) {
                for x in (40..W - 10).step_by(4) {
                    img.put_pixel(x, y as u32, Rgb([225, 225, 225]));
                }
            }
        }
        let mut last: Option<(u32, u32)> = None;
        for (i, v) in smoothed.iter().enumerate() {
            let x = 40 + (i as f64 / (smoothed.len() - 1) as f64 * (W - 50) as f64) as u32;
            let y = top + 10 + ((hi - v) / (hi - lo).max(1e-9) * (H as f64 - 40.0)) as u32;
            if let Some((px, py)) = last {
                let steps = px.abs_diff(x).max(py.abs_diff(y)).max(1);
                for s in 0..=steps {
                    let ix = px as f64 + (x as f64 - px as f64) * s as f64 / steps as f64;
                    let iy = py as f64 + (y as f64 - py as f64) * s as f64 / steps as f64;
                    img.put_pixel(ix as u32, iy as u32, *colour);
                }
            }
            last = Some((x, y));
        }
    }
    img.save(png)?;
    Ok(())
}
