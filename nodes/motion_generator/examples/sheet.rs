//! Writes a stick-figure strip of one synthetic clip per fine action: `cargo run --example sheet -- OUT_DIR`.
fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out/sheets".into()));
    std::fs::create_dir_all(&out).unwrap();
    let skeleton = a2v_kinematics::Skeleton::humanact12();
    let clips = a2v_motion_generator::data::synthetic::generate(a2v_motion_generator::data::synthetic::DEFAULT_SEED);
    for c in clips.iter().step_by(a2v_motion_generator::data::synthetic::CLIPS_PER_ACTION) {
        a2v_motion_generator::render::write_strip(&out.join(format!("{}.png", c.name)), &skeleton, &c.frames, 6).unwrap();
    }
}
