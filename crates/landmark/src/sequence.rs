//! Left and right across the frames of one capture: the landmarks of a sequence (one person
//! scanned frame after frame in one capture volume) made consistent, so that no limb trades
//! sides from one frame to the next.
//!
//! Each frame is detected on its own, and a frame whose body is hard to read (a dress joining
//! the legs, hands against the hips) can come out with one limb's landmarks on the other
//! limb. Between neighbouring frames a person moves a little, so the labelling that keeps
//! every landmark nearest to where it was is the right one. For each [`GROUPS`] entry (the
//! arms, the legs, the trunk and head pairs) and each frame there are two states, as detected
//! or swapped; the costs are the frame-to-frame displacements of the group's landmarks
//! (about the frame's centroid, so walking does not count; each truncated at
//! [`SequenceOptions::reach`]) plus [`SequenceOptions::swap_cost`]
//! for every swap, and the states of the whole sequence are chosen together by min-sum
//! dynamic programming over the frames (Viterbi 1967). The min-marginals (forward plus
//! backward costs) give each decision its margin: how much dearer the other state is.

use bodymark_mesh::DVec3;
use std::collections::BTreeMap;

/// The groups of symmetric pairs decided together: the landmarks of one limb trade sides
/// together, and so do the trunk's and the head's when a whole frame is read mirrored.
pub const GROUPS: [(&str, &[&str]); 3] = [
    (
        "arms",
        &["elbow", "elbow_inner", "wrist", "knuckle", "fingertip"],
    ),
    ("legs", &["knee", "knee_inner", "ankle", "heel", "toe"]),
    (
        "trunk",
        &[
            "eye",
            "ear",
            "acromion",
            "axilla",
            "nipple",
            "waist",
            "iliocristale",
            "hip",
        ],
    ),
];

/// Options of [`consistent_sides`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SequenceOptions {
    /// Cost of one swap, as a share of the body's size (the median over the frames of the
    /// largest distance between two of its landmarks): a swap is made only where it saves at
    /// least this much displacement, summed over the group's landmarks.
    pub swap_cost: f64,
    /// A landmark's displacement between two frames counts up to this share of the body's
    /// size: a badly detected frame then pulls its neighbours no more than a limb's length
    /// would (a truncated cost, robust to it).
    pub reach: f64,
}

impl Default for SequenceOptions {
    fn default() -> Self {
        SequenceOptions {
            swap_cost: 0.05,
            reach: 0.25,
        }
    }
}

/// One group's decision in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SideDecision {
    /// The group ([`GROUPS`]).
    pub group: &'static str,
    /// Whether the frame's `_l` and `_r` landmarks of the group are to be exchanged.
    pub swap: bool,
    /// How much dearer the other state is for this frame (min-marginal difference), as a
    /// share of the body's size; `None` when the group has no pair in the frame.
    pub margin: Option<f64>,
}

/// What [`consistent_sides`] decided.
#[derive(Debug, Clone, PartialEq)]
pub struct SidePlan {
    /// Per frame, one decision per group (in [`GROUPS`] order).
    pub frames: Vec<Vec<SideDecision>>,
    /// The body's size the costs are shared of (in the landmarks' units).
    pub body_size: f64,
}

impl SidePlan {
    /// The number of (frame, group) swaps.
    pub fn swaps(&self) -> usize {
        self.frames.iter().flatten().filter(|d| d.swap).count()
    }
}

/// The frame's landmark `base_l` or `base_r` (`side` is `'l'` or `'r'`).
fn get<'a>(frame: &'a BTreeMap<String, DVec3>, base: &str, side: char) -> Option<&'a DVec3> {
    frame.get(&format!("{base}_{side}"))
}

/// The mean of a frame's landmarks (`None` for an empty frame).
fn centroid(frame: &BTreeMap<String, DVec3>) -> Option<DVec3> {
    let n = frame.len();
    (n > 0).then(|| frame.values().copied().sum::<DVec3>() / n as f64)
}

/// The largest distance between two landmarks of a frame.
fn extent(frame: &BTreeMap<String, DVec3>) -> f64 {
    let p: Vec<&DVec3> = frame.values().collect();
    let mut best = 0.0f64;
    for (i, a) in p.iter().enumerate() {
        for b in &p[i + 1..] {
            best = best.max((**a - **b).length());
        }
    }
    best
}

/// Decide, for every frame and group, whether its left and right landmarks are exchanged, so
/// that the sequence's labels follow each limb from frame to frame (module docs). `frames`
/// are in capture order, each a map from catalog name to position; positions that are not
/// finite are ignored.
pub fn consistent_sides(frames: &[BTreeMap<String, DVec3>], opts: &SequenceOptions) -> SidePlan {
    let frames: Vec<BTreeMap<String, DVec3>> = frames
        .iter()
        .map(|f| {
            f.iter()
                .filter(|(_, p)| p.is_finite())
                .map(|(n, p)| (n.clone(), *p))
                .collect()
        })
        .collect();
    let mut sizes: Vec<f64> = frames.iter().map(extent).filter(|&s| s > 0.0).collect();
    sizes.sort_by(f64::total_cmp);
    let body_size = sizes.get(sizes.len() / 2).copied().unwrap_or(1.0);
    let centres: Vec<Option<DVec3>> = frames.iter().map(centroid).collect();
    let n = frames.len();
    let mut plan: Vec<Vec<SideDecision>> = vec![Vec::new(); n];
    for (group, bases) in GROUPS {
        // the pairs of the group a frame has, relative to the frame's centroid
        let pairs: Vec<Vec<(usize, DVec3, DVec3)>> = (0..n)
            .map(|t| {
                let Some(c) = centres[t] else {
                    return Vec::new();
                };
                bases
                    .iter()
                    .enumerate()
                    .filter_map(|(k, b)| {
                        let (l, r) = (get(&frames[t], b, 'l')?, get(&frames[t], b, 'r')?);
                        Some((k, *l - c, *r - c))
                    })
                    .collect()
            })
            .collect();
        // displacement from frame s (state a) to frame t (state b), per pair they share
        let step = |s: usize, a: bool, t: usize, b: bool| -> f64 {
            let mut cost = 0.0;
            for &(k, l0, r0) in &pairs[s] {
                if let Some(&(_, l1, r1)) = pairs[t].iter().find(|x| x.0 == k) {
                    let (l0, r0) = if a { (r0, l0) } else { (l0, r0) };
                    let (l1, r1) = if b { (r1, l1) } else { (l1, r1) };
                    let far = opts.reach * body_size;
                    cost += (l1 - l0).length().min(far) + (r1 - r0).length().min(far);
                }
            }
            cost / body_size
        };
        let unary = |t: usize, b: bool| {
            if b && !pairs[t].is_empty() {
                opts.swap_cost
            } else {
                0.0
            }
        };
        // frames with the group, in order: the chain links each to the previous one
        let chain: Vec<usize> = (0..n).filter(|&t| !pairs[t].is_empty()).collect();
        let m = chain.len();
        let mut fwd = vec![[0.0f64; 2]; m];
        let mut back = vec![[false; 2]; m];
        for (i, &t) in chain.iter().enumerate() {
            for b in [false, true] {
                let u = unary(t, b);
                if i == 0 {
                    fwd[i][b as usize] = u;
                    continue;
                }
                let s = chain[i - 1];
                let (c0, c1) = (
                    fwd[i - 1][0] + step(s, false, t, b),
                    fwd[i - 1][1] + step(s, true, t, b),
                );
                back[i][b as usize] = c1 < c0;
                fwd[i][b as usize] = u + c0.min(c1);
            }
        }
        let mut bwd = vec![[0.0f64; 2]; m];
        for i in (0..m.saturating_sub(1)).rev() {
            let (t, nx) = (chain[i], chain[i + 1]);
            for a in [false, true] {
                bwd[i][a as usize] = [false, true]
                    .iter()
                    .map(|&b| step(t, a, nx, b) + unary(nx, b) + bwd[i + 1][b as usize])
                    .fold(f64::INFINITY, f64::min);
            }
        }
        let mut state = vec![false; m];
        if m > 0 {
            state[m - 1] = fwd[m - 1][1] < fwd[m - 1][0];
            for i in (1..m).rev() {
                state[i - 1] = back[i][state[i] as usize];
            }
        }
        let mut on_chain = vec![None; n];
        for (i, &t) in chain.iter().enumerate() {
            on_chain[t] = Some(i);
        }
        for (t, decisions) in plan.iter_mut().enumerate() {
            let d = match on_chain[t] {
                Some(i) => {
                    let total = |b: usize| fwd[i][b] + bwd[i][b];
                    SideDecision {
                        group,
                        swap: state[i],
                        margin: Some((total(1) - total(0)).abs()),
                    }
                }
                None => SideDecision {
                    group,
                    swap: false,
                    margin: None,
                },
            };
            decisions.push(d);
        }
    }
    SidePlan {
        frames: plan,
        body_size,
    }
}

/// The catalog name of `name`'s landmark on the other side, when `name` belongs to a group
/// that `swap_groups` exchanges.
pub fn swapped_name(name: &str, swap_groups: &[&str]) -> Option<String> {
    let (base, side) = name.rsplit_once('_')?;
    let other = match side {
        "l" => "r",
        "r" => "l",
        _ => return None,
    };
    GROUPS
        .iter()
        .filter(|(g, _)| swap_groups.contains(g))
        .any(|(_, bases)| bases.contains(&base))
        .then(|| format!("{base}_{other}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stick figure walking along x, turning slowly about z; `wiggle` moves the arms.
    fn frame(t: usize) -> BTreeMap<String, DVec3> {
        let a = 0.05 * t as f64;
        let (c, s) = (a.cos(), a.sin());
        let at =
            |x: f64, y: f64, z: f64| DVec3::new(c * x - s * y + 0.03 * t as f64, s * x + c * y, z);
        let mut f = BTreeMap::new();
        let swing = 0.05 * ((t as f64) * 0.7).sin();
        for (side, y) in [('l', 1.0), ('r', -1.0)] {
            let sw = if side == 'l' { swing } else { -swing };
            f.insert(format!("acromion_{side}"), at(0.0, 0.2 * y, 1.45));
            f.insert(format!("hip_{side}"), at(0.0, 0.1 * y, 0.9));
            f.insert(format!("elbow_{side}"), at(sw, 0.25 * y, 1.15));
            f.insert(format!("wrist_{side}"), at(2.0 * sw, 0.27 * y, 0.85));
            f.insert(format!("fingertip_{side}"), at(2.5 * sw, 0.28 * y, 0.7));
            f.insert(format!("knee_{side}"), at(-sw, 0.1 * y, 0.5));
            f.insert(format!("ankle_{side}"), at(-2.0 * sw, 0.1 * y, 0.08));
        }
        f.insert("head_top".into(), at(0.0, 0.0, 1.75));
        f.insert("crotch".into(), at(0.0, 0.0, 0.8));
        f
    }

    fn swap(f: &mut BTreeMap<String, DVec3>, group: &str) {
        let names: Vec<String> = f.keys().cloned().collect();
        let old = f.clone();
        for n in names {
            if let Some(o) = swapped_name(&n, &[group]) {
                if let Some(p) = old.get(&o) {
                    f.insert(n, *p);
                }
            }
        }
    }

    #[test]
    fn a_limb_that_trades_sides_in_some_frames_is_given_back() {
        let mut frames: Vec<_> = (0..30).map(frame).collect();
        let truth = frames.clone();
        // the arms trade sides in frames 4, 5 and 17, the legs in 9, the whole body in 22
        for t in [4, 5, 17] {
            swap(&mut frames[t], "arms");
        }
        swap(&mut frames[9], "legs");
        for g in ["arms", "legs", "trunk"] {
            swap(&mut frames[22], g);
        }
        let plan = consistent_sides(&frames, &SequenceOptions::default());
        assert_eq!(plan.frames.len(), 30);
        let swapped = |t: usize, g: &str| {
            plan.frames[t]
                .iter()
                .find(|d| d.group == g)
                .map(|d| d.swap)
                .unwrap()
        };
        for t in 0..30 {
            assert_eq!(swapped(t, "arms"), [4, 5, 17, 22].contains(&t), "arms {t}");
            assert_eq!(swapped(t, "legs"), [9, 22].contains(&t), "legs {t}");
            assert_eq!(swapped(t, "trunk"), t == 22, "trunk {t}");
        }
        assert_eq!(plan.swaps(), 4 + 2 + 1);
        // applying the plan gives the truth back
        for (t, f) in frames.iter_mut().enumerate() {
            let groups: Vec<&str> = plan.frames[t]
                .iter()
                .filter(|d| d.swap)
                .map(|d| d.group)
                .collect();
            let old = f.clone();
            for (n, p) in f.iter_mut() {
                if let Some(o) = swapped_name(n, &groups) {
                    *p = old[&o];
                }
            }
            assert_eq!(*f, truth[t], "frame {t}");
        }
        // every decision is clear-cut here
        assert!(plan
            .frames
            .iter()
            .flatten()
            .all(|d| d.margin.unwrap() > 0.05));
    }

    #[test]
    fn a_consistent_sequence_is_left_alone_and_the_majority_keeps_its_labels() {
        let frames: Vec<_> = (0..12).map(frame).collect();
        let plan = consistent_sides(&frames, &SequenceOptions::default());
        assert_eq!(plan.swaps(), 0);
        // a body-size from the landmarks: head top to ankles, about 1.7
        assert!((1.6..1.9).contains(&plan.body_size), "{}", plan.body_size);
        // the whole sequence mirrored but two frames: the two are the ones swapped
        let mut mirrored = frames.clone();
        for (t, f) in mirrored.iter_mut().enumerate() {
            if t != 3 && t != 8 {
                swap(f, "arms");
            }
        }
        let plan = consistent_sides(&mirrored, &SequenceOptions::default());
        let arms: Vec<bool> = plan.frames.iter().map(|d| d[0].swap).collect();
        assert_eq!(arms, (0..12).map(|t| t == 3 || t == 8).collect::<Vec<_>>());
    }

    #[test]
    fn frames_without_a_group_and_bad_positions_are_skipped() {
        let mut frames: Vec<_> = (0..6).map(frame).collect();
        frames[2].retain(|n, _| {
            !n.starts_with("wrist") && !n.starts_with("elbow") && !n.starts_with("fingertip")
        });
        frames[3].insert("wrist_l".into(), DVec3::NAN);
        swap(&mut frames[4], "arms");
        let plan = consistent_sides(&frames, &SequenceOptions::default());
        assert_eq!(plan.frames[2][0].margin, None);
        assert!(!plan.frames[2][0].swap);
        assert!(
            plan.frames[4][0].swap,
            "linked across the frame without arms"
        );
        assert!(consistent_sides(&[], &SequenceOptions::default())
            .frames
            .is_empty());
        assert_eq!(swapped_name("knee_l", &["legs"]).as_deref(), Some("knee_r"));
        assert_eq!(swapped_name("knee_l", &["arms"]), None);
        assert_eq!(swapped_name("crotch", &["trunk"]), None);
    }
}
