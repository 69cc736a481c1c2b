//! HumanAct12's action labels: 12 coarse actions (class k ↔ code k+1) and 34 fine-grained ones,
//! coded as in the dataset's file names (`A0101` = coarse 1, variant 1).

/// Coarse actions in class order, with the names the node and command line accept.
pub const COARSE: [&str; 12] = [
    "warm_up", "walk", "run", "jump", "drink", "lift_dumbbell", "sit", "eat", "turn_steering_wheel", "phone", "boxing", "throw",
];

/// Fine-grained actions: (code, name). The first two digits of a code are its coarse code.
pub const FINE: [(u32, &str); 34] = [
    (101, "warm_up_wrist_ankle"),
    (102, "warm_up_pectoral"),
    (103, "warm_up_elbow_back"),
    (104, "warm_up_bodylean_right_arm"),
    (105, "warm_up_bodylean_left_arm"),
    (106, "warm_up_bow_right"),
    (107, "warm_up_bow_left"),
    (201, "walk"),
    (301, "run"),
    (401, "jump_hands_up"),
    (402, "jump_vertical"),
    (501, "drink_bottle_right_hand"),
    (502, "drink_bottle_left_hand"),
    (503, "drink_cup_right_hand"),
    (504, "drink_cup_left_hand"),
    (505, "drink_both_hands"),
    (601, "lift_dumbbell_right_hand"),
    (602, "lift_dumbbell_left_hand"),
    (603, "lift_dumbbell_both_hands"),
    (604, "lift_dumbbell_over_head"),
    (605, "lift_dumbbell_both_hands_bend_legs"),
    (701, "sit"),
    (801, "eat_finger_right"),
    (802, "eat_pie_or_hamburger"),
    (803, "eat_left_hand"),
    (901, "turn_steering_wheel"),
    (1001, "phone_call_right_hand"),
    (1002, "phone_call_left_hand"),
    (1101, "boxing_left_right"),
    (1102, "boxing_left_upwards"),
    (1103, "boxing_right_upwards"),
    (1104, "boxing_right_left"),
    (1201, "throw_right_hand"),
    (1202, "throw_both_hands"),
];

/// Coarse class index of a fine class index.
pub fn coarse_of_fine(fine: usize) -> usize {
    (FINE[fine].0 / 100) as usize - 1
}

pub fn fine_index(code: u32) -> Option<usize> {
    FINE.iter().position(|(c, _)| *c == code)
}

/// Which label set a model is conditioned on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LabelSet {
    Coarse,
    Fine,
}

impl LabelSet {
    pub fn names(self) -> Vec<&'static str> {
        match self {
            LabelSet::Coarse => COARSE.to_vec(),
            LabelSet::Fine => FINE.iter().map(|(_, n)| *n).collect(),
        }
    }

    pub fn count(self) -> usize {
        match self {
            LabelSet::Coarse => COARSE.len(),
            LabelSet::Fine => FINE.len(),
        }
    }

    /// The class of a name in this set, or an error listing the valid ones. The coarse set
    /// also takes a fine name and gives its coarse action (`lift_dumbbell_left_hand` →
    /// `lift_dumbbell`).
    pub fn index_of(self, name: &str) -> Result<usize, String> {
        let names = self.names();
        let fine_as_coarse = || (self == LabelSet::Coarse).then(|| FINE.iter().position(|(_, n)| *n == name).map(coarse_of_fine)).flatten();
        names
            .iter()
            .position(|n| *n == name)
            .or_else(fine_as_coarse)
            .ok_or_else(|| format!("unknown action '{name}'; valid actions: {}", names.join(", ")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fine_action_belongs_to_its_coarse_one() {
        for (i, (code, name)) in FINE.iter().enumerate() {
            let coarse = COARSE[coarse_of_fine(i)];
            assert!(name.starts_with(&coarse[..3]), "{code} {name} under {coarse}");
        }
        assert_eq!(LabelSet::Coarse.index_of("sit"), Ok(6));
        assert!(LabelSet::Coarse.index_of("fly").unwrap_err().contains("walk, run"));
        assert_eq!(LabelSet::Coarse.index_of("lift_dumbbell_left_hand"), Ok(5));
    }
}
