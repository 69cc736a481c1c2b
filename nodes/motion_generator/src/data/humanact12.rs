//! The HumanAct12 loader (fine labels): one `.npy` of shape (T, 24, 3) joint positions per clip, the label in
//! the file name (`P01G01R01F0001T0064A0101.npy`: the 4 digits after `A`, coarse = first 2),
//! positions made relative to the root at frame 0, as the release's loader does.

use std::path::Path;

use anyhow::{bail, Context as _, Result};
use nalgebra::Vector3;

use super::labels::{fine_index, COARSE};
use super::npy;
use super::{Clip, Motion};

/// The (coarse, fine) classes a HumanAct12 file name encodes.
pub fn labels_from_name(name: &str) -> Result<(usize, usize)> {
    let stem = name.strip_suffix(".npy").unwrap_or(name);
    let code_text = stem
        .rsplit_once('A')
        .map(|(_, c)| c)
        .filter(|c| c.len() == 4)
        .with_context(|| format!("{name}: no 4-digit label after 'A'"))?;
    let code: u32 = code_text
        .parse()
        .with_context(|| format!("{name}: label {code_text:?} is not a number"))?;
    let coarse = (code / 100) as usize;
    if !(1..=COARSE.len()).contains(&coarse) {
        bail!("{name}: coarse label {coarse} is outside 1..=12");
    }
    let fine = fine_index(code)
        .with_context(|| format!("{name}: {code} is not a HumanAct12 fine label"))?;
    Ok((coarse - 1, fine))
}

/// Loads every clip of a HumanAct12 folder, sorted by file name.
pub fn load_dir(dir: &Path) -> Result<Vec<Clip>> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read the HumanAct12 folder {}", dir.display()))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".npy"))
        .collect();
    names.sort();
    if names.is_empty() {
        bail!("{} holds no .npy clips", dir.display());
    }
    names.iter().map(|n| load_file(&dir.join(n))).collect()
}

pub fn load_file(path: &Path) -> Result<Clip> {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default()
        .to_owned();
    let (_, fine) = labels_from_name(&name)?;
    Ok(Clip {
        name,
        label: fine,
        frames: read_frames(path)?,
    })
}

/// The frames of a (T, 24, 3) .npy motion, whatever its name, relative to the first root (as
/// HumanAct12's loader makes them).
pub fn read_frames(path: &Path) -> Result<Motion> {
    let array = npy::read(path)?;
    if array.shape.len() != 3 || array.shape[1] != 24 || array.shape[2] != 3 || array.shape[0] == 0
    {
        bail!(
            "{}: shape {:?}, expected (T, 24, 3)",
            path.display(),
            array.shape
        );
    }
    if let Some(i) = array.data.iter().position(|v| !v.is_finite()) {
        bail!(
            "{}: frame {} joint {} is {}, not a position",
            path.display(),
            i / 72,
            i % 72 / 3,
            array.data[i]
        );
    }
    let origin = Vector3::new(array.data[0], array.data[1], array.data[2]);
    Ok(array
        .data
        .chunks_exact(24 * 3)
        .map(|f| {
            f.chunks_exact(3)
                .map(|p| Vector3::new(p[0], p[1], p[2]) - origin)
                .collect()
        })
        .collect())
}

/// Writes a clip in HumanAct12's layout, float32 (T, 24, 3).
pub fn write_file(path: &Path, frames: &[Vec<Vector3<f64>>]) -> Result<()> {
    let data: Vec<f32> = frames
        .iter()
        .flatten()
        .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
        .collect();
    npy::write_f32(path, &[frames.len(), 24, 3], &data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_come_from_the_file_name() {
        assert_eq!(
            labels_from_name("P01G01R01F0001T0064A0101.npy").unwrap(),
            (0, 0)
        );
        assert_eq!(
            labels_from_name("P12G02R03F0450T0520A1202.npy").unwrap(),
            (11, 33)
        );
        assert!(labels_from_name("P01A1305.npy")
            .unwrap_err()
            .to_string()
            .contains("outside"));
        assert!(labels_from_name("P01A0109.npy")
            .unwrap_err()
            .to_string()
            .contains("not a HumanAct12 fine label"));
        assert!(labels_from_name("clip.npy").is_err());
    }

    #[test]
    fn loads_a_folder_relative_to_the_first_root() {
        let dir = std::env::temp_dir().join(format!("a2v-ha12-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let frames: Vec<Vec<Vector3<f64>>> = (0..5)
            .map(|t| {
                (0..24)
                    .map(|j| Vector3::new(1.0 + t as f64, j as f64 * 0.1, 2.0))
                    .collect()
            })
            .collect();
        write_file(&dir.join("P01G01R01F0001T0005A0601.npy"), &frames).unwrap();
        write_file(&dir.join("P01G01R01F0001T0005A0201.npy"), &frames[..3]).unwrap();
        std::fs::write(dir.join("notes.txt"), "ignored").unwrap();
        let clips = load_dir(&dir).unwrap();
        assert_eq!(clips.len(), 2);
        assert_eq!((clips[0].label, clips[0].frames.len()), (7, 3));
        assert_eq!(clips[1].label, 16);
        assert!((clips[1].frames[0][0]).norm() < 1e-6);
        assert!((clips[1].frames[4][3] - Vector3::new(4.0, 0.3, 0.0)).norm() < 1e-6);
        npy::write_f32(
            &dir.join("P01G01R01F0001T0005A0301.npy"),
            &[2, 3],
            &[0.0; 6],
        )
        .unwrap();
        assert!(load_dir(&dir)
            .unwrap_err()
            .to_string()
            .contains("expected (T, 24, 3)"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
