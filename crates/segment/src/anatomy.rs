//! The body's part structure in `parts8` terms: which parts touch, how many of each a body
//! has, and the `parts8` → `parts14` split.

use bodymark_data::catalog::PARTS8;

/// `parts8` index of the head.
pub const HEAD: usize = 0;
/// `parts8` index of the torso.
pub const TORSO: usize = 1;
/// `parts8` index of the upper arm.
pub const UPPER_ARM: usize = 2;
/// `parts8` index of the forearm.
pub const FOREARM: usize = 3;
/// `parts8` index of the hand.
pub const HAND: usize = 4;
/// `parts8` index of the thigh.
pub const THIGH: usize = 5;
/// `parts8` index of the shank.
pub const SHANK: usize = 6;
/// `parts8` index of the foot.
pub const FOOT: usize = 7;

/// Number of `parts8` labels.
pub const LABELS: usize = PARTS8.len();

/// The part a `parts8` part hangs from (towards the torso); `None` for the torso.
pub fn parent(p: usize) -> Option<usize> {
    match p {
        HEAD | UPPER_ARM | THIGH => Some(TORSO),
        FOREARM => Some(UPPER_ARM),
        HAND => Some(FOREARM),
        SHANK => Some(THIGH),
        FOOT => Some(SHANK),
        _ => None,
    }
}

/// The part that hangs from a limb part (away from the torso); `None` for leaves and the
/// torso (which has several).
pub fn child(p: usize) -> Option<usize> {
    match p {
        UPPER_ARM => Some(FOREARM),
        FOREARM => Some(HAND),
        THIGH => Some(SHANK),
        SHANK => Some(FOOT),
        _ => None,
    }
}

/// `true` when the two parts touch on a body.
pub fn adjacent(a: usize, b: usize) -> bool {
    parent(a) == Some(b) || parent(b) == Some(a)
}

/// How many segments of each part a body has.
pub fn expected_count(p: usize) -> usize {
    if p == HEAD || p == TORSO {
        1
    } else {
        2
    }
}

/// `true` for the arm parts.
pub fn is_arm(p: usize) -> bool {
    matches!(p, UPPER_ARM | FOREARM | HAND)
}

/// `true` for the leg parts.
pub fn is_leg(p: usize) -> bool {
    matches!(p, THIGH | SHANK | FOOT)
}

/// The `parts14` label of a `parts8` label on the subject's left (`left = true`) or right.
pub fn to_parts14(p8: usize, left: bool) -> usize {
    match p8 {
        HEAD => 0,
        TORSO => 1,
        p => 2 + 2 * (p - 2) + usize::from(!left),
    }
}

/// The label cost of the MRF: 0 on the diagonal, 1 between parts that touch, 2 otherwise
/// (a metric).
pub fn label_cost() -> Vec<f64> {
    let mut c = vec![0.0; LABELS * LABELS];
    for a in 0..LABELS {
        for b in 0..LABELS {
            if a != b {
                c[a * LABELS + b] = if adjacent(a, b) { 1.0 } else { 2.0 };
            }
        }
    }
    c
}

/// `parts8` name.
pub fn name(p: usize) -> &'static str {
    PARTS8[p]
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_data::catalog::{parts14_mirror, parts14_to_parts8, PARTS14};

    #[test]
    fn split_agrees_with_the_catalog() {
        for p in 0..LABELS {
            for left in [true, false] {
                let q = to_parts14(p, left);
                assert_eq!(parts14_to_parts8(q), p);
                if p >= 2 {
                    assert!(PARTS14[q].ends_with(if left { "_l" } else { "_r" }));
                    assert_eq!(parts14_mirror(q), to_parts14(p, !left));
                }
            }
        }
        // The label cost is a metric.
        let c = label_cost();
        for a in 0..LABELS {
            for b in 0..LABELS {
                assert_eq!(c[a * LABELS + b], c[b * LABELS + a]);
                for k in 0..LABELS {
                    assert!(c[a * LABELS + b] <= c[a * LABELS + k] + c[k * LABELS + b]);
                }
            }
        }
        assert!(adjacent(HAND, FOREARM) && !adjacent(HAND, TORSO));
        assert_eq!(child(THIGH), Some(SHANK));
    }
}
