//! NumPy `.npy` files (format 1.0–3.0) of little-endian float (and int16) arrays in C order:
//! what HumanAct12 ships one clip per file, what `a2v generate` writes, and the body of a
//! converted dataset (int16 millimetres).

use std::io::Write;
use std::path::Path;

use anyhow::{bail, Context as _, Result};

/// A float array and its shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    pub shape: Vec<usize>,
    pub data: Vec<f64>,
}

pub fn read(path: &Path) -> Result<Array> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    parse(&bytes).with_context(|| format!("{} is not a float .npy array", path.display()))
}

pub fn parse(bytes: &[u8]) -> Result<Array> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        bail!("missing the .npy magic");
    }
    let (header_len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => {
            if bytes.len() < 12 {
                bail!("truncated header");
            }
            (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            )
        }
        v => bail!("unsupported .npy version {v}"),
    };
    let header = std::str::from_utf8(
        bytes
            .get(start..start + header_len)
            .context("truncated header")?,
    )?;
    let descr = field(header, "descr").context("no descr")?;
    let descr = descr.trim_matches(|c| c == '\'' || c == '"');
    let width = match descr {
        "<i2" => 2,
        "<f4" => 4,
        "<f8" => 8,
        other => bail!("dtype {other} is not little-endian int16, float32 or float64"),
    };
    if field(header, "fortran_order").is_some_and(|v| v.starts_with("True")) {
        bail!("Fortran-ordered arrays are not supported");
    }
    let shape_text = field(header, "shape").context("no shape")?;
    let shape: Vec<usize> = shape_text
        .trim_matches(|c| c == '(' || c == ')')
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().with_context(|| format!("bad dimension {s:?}")))
        .collect::<Result<_>>()?;
    let body = &bytes[start + header_len..];
    let count = shape.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    let Some(count) = count.filter(|n| n.checked_mul(width).is_some_and(|b| b <= body.len()))
    else {
        bail!(
            "holds {} bytes of data, too few for shape {shape:?} of {descr}",
            body.len()
        );
    };
    let data = match width {
        2 => body
            .chunks_exact(2)
            .take(count)
            .map(|c| i16::from_le_bytes([c[0], c[1]]) as f64)
            .collect(),
        4 => body
            .chunks_exact(4)
            .take(count)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
            .collect(),
        _ => body
            .chunks_exact(8)
            .take(count)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect(),
    };
    Ok(Array { shape, data })
}

/// The text after `'key':` in a header dict, up to the next top-level comma.
fn field<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let at = header.find(&format!("'{key}'"))? + key.len() + 2;
    let rest = header[at..].trim_start().strip_prefix(':')?.trim_start();
    let end = if rest.starts_with('(') {
        rest.find(')')? + 1
    } else {
        rest.find([',', '}']).unwrap_or(rest.len())
    };
    Some(&rest[..end])
}

/// Writes a float32 array (format 1.0), as HumanAct12's files are.
pub fn write_f32(path: &Path, shape: &[usize], data: &[f32]) -> Result<()> {
    let body: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
    let bytes = encode(shape, "<f4", data.len(), &body);
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(&bytes))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// An int16 array as .npy bytes (format 1.0).
pub fn encode_i16(shape: &[usize], data: &[i16]) -> Vec<u8> {
    let body: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
    encode(shape, "<i2", data.len(), &body)
}

fn encode(shape: &[usize], descr: &str, count: usize, body: &[u8]) -> Vec<u8> {
    assert_eq!(
        shape.iter().product::<usize>(),
        count,
        "shape and data disagree"
    );
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_text}, }}");
    // Pad so the data starts on a 64-byte boundary, ending the header with a newline.
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + body.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(body);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_reads_back() {
        let path = std::env::temp_dir().join(format!("a2v-npy-{}.npy", std::process::id()));
        let data: Vec<f32> = (0..24).map(|i| i as f32 * 0.5 - 3.0).collect();
        write_f32(&path, &[2, 4, 3], &data).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(
            (10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize) % 64,
            0
        );
        let back = read(&path).unwrap();
        assert_eq!(back.shape, [2, 4, 3]);
        assert_eq!(
            back.data,
            data.iter().map(|&v| v as f64).collect::<Vec<_>>()
        );
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn reads_float64_version_2_and_refuses_other_dtypes() {
        let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }\n";
        let mut bytes = b"\x93NUMPY\x02\x00".to_vec();
        bytes.extend_from_slice(&(header.len() as u32).to_le_bytes());
        bytes.extend_from_slice(header.as_bytes());
        for v in [1.5f64, -2.0, 1e-9] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(
            parse(&bytes).unwrap(),
            Array {
                shape: vec![3],
                data: vec![1.5, -2.0, 1e-9]
            }
        );
        let at = bytes.windows(3).position(|w| w == b"<f8").unwrap();
        let mut bad = bytes.clone();
        bad[at + 1] = b'i';
        assert!(parse(&bad).unwrap_err().to_string().contains("<i8"));
        let ints = parse(&encode_i16(&[2, 2], &[-32768, 0, 7, 32767])).unwrap();
        assert_eq!(
            ints,
            Array {
                shape: vec![2, 2],
                data: vec![-32768.0, 0.0, 7.0, 32767.0]
            }
        );
        assert!(parse(&bytes[..bytes.len() - 8])
            .unwrap_err()
            .to_string()
            .contains("too few for shape"));
    }
}
