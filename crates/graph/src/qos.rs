//! The QoS presets the nodes share, named as ROS 2 users know them.

use ros2_client::{
    qos::{Durability, History, Reliability, WhenFull},
    QosProfile,
};

/// Reliable, volatile, keep last 10: rclcpp's default (ros2-client's default keeps 1).
pub fn reliable() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        })
        .history(History::KeepLast { depth: 10 })
}

/// rmw's sensor-data profile: best effort, volatile, keep last 5.
pub fn sensor_data() -> QosProfile {
    QosProfile::subscription_default().history(History::KeepLast { depth: 5 })
}

/// Latched: reliable and transient local, keep last 1, so late joiners get the last value
/// (what /robot_description and /tf_static use).
pub fn latched() -> QosProfile {
    reliable()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// A preset by the name a parameter or command line uses.
pub fn by_name(name: &str) -> Option<QosProfile> {
    match name {
        "reliable" | "default" => Some(reliable()),
        "sensor_data" | "best_effort" => Some(sensor_data()),
        "latched" | "transient_local" => Some(latched()),
        _ => None,
    }
}

/// A profile as rmw_zenoh's token writes it.
pub fn to_zenoh(qos: &QosProfile) -> a2v_zenoh::Qos {
    let (keep_all, depth) = match qos.history {
        History::KeepAll => (true, 0),
        History::KeepLast { depth } => (false, depth.max(1)),
    };
    a2v_zenoh::Qos {
        reliable: !matches!(qos.reliability, Reliability::BestEffort),
        transient_local: qos.durability == Durability::TransientLocal,
        keep_all,
        depth,
    }
}

/// And read back.
pub fn from_zenoh(qos: &a2v_zenoh::Qos) -> QosProfile {
    let profile = if qos.reliable {
        reliable()
    } else {
        sensor_data()
    };
    let durability = if qos.transient_local {
        Durability::TransientLocal
    } else {
        Durability::Volatile
    };
    let history = if qos.keep_all {
        History::KeepAll
    } else {
        History::KeepLast {
            depth: qos.depth.max(1),
        }
    };
    profile.durability(durability).history(history)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_survive_rmw_zenohs_qos_form() {
        let keep_all = reliable().history(History::KeepAll);
        for profile in [reliable(), sensor_data(), latched(), keep_all] {
            let back = from_zenoh(&to_zenoh(&profile));
            assert_eq!(
                (back.reliability, back.durability, back.history),
                (profile.reliability, profile.durability, profile.history)
            );
        }
    }
}
