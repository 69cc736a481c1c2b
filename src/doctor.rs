//! `a2v doctor`: what this build links and how it discovers peers.

use anyhow::Result;

pub fn run() -> Result<()> {
    let d = a2v_graph::Discovery::from_env()?;
    let rmw = std::env::var("RMW_IMPLEMENTATION").unwrap_or_default();
    println!(
        "RMW:               {}",
        if rmw.is_empty() {
            "DDS (RMW_IMPLEMENTATION unset)"
        } else {
            &rmw
        }
    );
    println!("ROS domain:        {}", d.domain_id);
    println!("discovery range:   {:?}", d.range);
    println!(
        "static peers:      {}",
        if d.static_peers.is_empty() {
            "none".into()
        } else {
            d.static_peers.join(";")
        }
    );
    let s = &d.security;
    println!(
        "DDS Security:      {}",
        match (&s.keystore, s.enable) {
            (_, false) => "off (ROS_SECURITY_ENABLE is not true)".to_owned(),
            (None, true) => "on, but ROS_SECURITY_KEYSTORE is not set".to_owned(),
            (Some(k), true) => format!(
                "on ({}), keystore {}, enclave {}",
                if s.enforce { "Enforce" } else { "Permissive" },
                k.display(),
                s.enclave
            ),
        }
    );
    let t = tch::Tensor::from_slice(&[1.0f32, 2.0, 3.0]);
    println!(
        "libtorch:          linked, {} threads, cuda {}",
        tch::get_num_threads(),
        tch::Cuda::is_available()
    );
    println!(
        "libtorch check:    sum([1,2,3]) = {}",
        t.sum(tch::Kind::Float).double_value(&[])
    );
    Ok(())
}
