//! `a2v bag info`: what `ros2 bag info` prints, read from the files themselves (so it also works
//! on a cut-off bag whose metadata.yaml is stale): from each file's summary where it has one,
//! without reading the data, so a bag of any size answers at once.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use crate::metadata::BagMetadata;
use crate::reader::{bag_files, contents, missing_files};

pub fn info(bag: &Path) -> Result<String> {
    let files = bag_files(bag)?;
    let mut size = 0;
    let mut topics: Vec<(String, String, u64)> = Vec::new();
    let (mut start, mut end, mut count) = (u64::MAX, 0u64, 0u64);
    let mut warnings = Vec::new();
    for path in &files {
        size += std::fs::metadata(path)?.len();
        let file = contents(path)?;
        if let Some(why) = file.truncated {
            warnings.push(format!(
                "{} is cut off ({why}); `a2v bag reindex` repairs it",
                path.display()
            ));
        } else if !file.has_summary {
            warnings.push(format!(
                "{} has no summary; `a2v bag reindex` adds one",
                path.display()
            ));
        }
        if file.message_count > 0 {
            start = start.min(file.start);
            end = end.max(file.end);
            count += file.message_count;
        }
        for t in file.topics {
            let n = file.counts.get(&t.name).copied().unwrap_or(0);
            match topics.iter_mut().find(|(name, ..)| *name == t.name) {
                Some(known) => known.2 += n,
                None => topics.push((t.name, t.type_name, n)),
            }
        }
    }
    if count == 0 {
        start = 0;
    }
    for path in missing_files(bag) {
        warnings.push(format!(
            "{} is listed in metadata.yaml but missing: its messages are not here",
            path.display()
        ));
    }
    if let Ok(meta) = BagMetadata::read(bag) {
        if meta.message_count != count {
            warnings.push(format!(
                "metadata.yaml says {} messages but the files hold {count}; `a2v bag reindex` \
                 rewrites it",
                meta.message_count
            ));
        }
    }
    topics.sort();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let mut out = String::new();
    writeln!(out, "Files:             {}", names.join(", "))?;
    writeln!(
        out,
        "Bag size:          {:.1} MiB",
        size as f64 / (1 << 20) as f64
    )?;
    writeln!(out, "Storage id:        mcap")?;
    let secs = |ns: u64| format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000);
    writeln!(out, "Duration:          {}s", secs(end - start))?;
    writeln!(
        out,
        "Start:             {} (s since the epoch)",
        secs(start)
    )?;
    writeln!(out, "End:               {}", secs(end))?;
    writeln!(out, "Messages:          {count}")?;
    write!(out, "Topic information: ")?;
    for (i, (name, ty, n)) in topics.iter().enumerate() {
        let pad = if i == 0 { "" } else { "                   " };
        writeln!(
            out,
            "{pad}Topic: {name} | Type: {ty} | Count: {n} | Serialization Format: cdr"
        )?;
    }
    if topics.is_empty() {
        writeln!(out)?;
    }
    for w in warnings {
        writeln!(out, "warning: {w}")?;
    }
    Ok(out)
}
