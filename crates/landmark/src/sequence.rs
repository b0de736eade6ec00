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
//!
//! The frames must stand in one capture volume (most of their up axes, head top over the
//! feet, within 30°): the person may walk and turn, gradually. Frames scanned in different
//! orientations are left as detected ([`SidePlan::one_volume`]).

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
    // the pairs whose side phds decides by the mid-sagittal plane
    ("trunk", &crate::phds::rules::TRUNK_PAIRS),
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
    /// Whether the frames stand in one capture volume (most of their up axes, head top over
    /// the feet, within 30° of each other). When they do not, nothing is decided: every
    /// decision keeps the frame as detected, with no margin.
    pub one_volume: bool,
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

/// The points of a frame that a left/right exchange leaves as they are: the mid-line
/// landmarks, and the middle of every pair it has both sides of.
fn invariant_points(frame: &BTreeMap<String, DVec3>) -> BTreeMap<String, DVec3> {
    let mut out = BTreeMap::new();
    for (n, p) in frame {
        match n.rsplit_once('_') {
            Some((base, "l")) => {
                if let Some(r) = get(frame, base, 'r') {
                    out.insert(base.to_string(), (*p + *r) / 2.0);
                }
            }
            Some((_, "r")) => {}
            _ => {
                out.insert(n.clone(), *p);
            }
        }
    }
    out
}

/// Each frame's centre: the mean of the invariant points ([`invariant_points`]) that every
/// frame has, so that a landmark missing from one frame does not move its centre; the mean of
/// all its landmarks when the frames share none (`None` for an empty frame).
fn centres(frames: &[BTreeMap<String, DVec3>]) -> Vec<Option<DVec3>> {
    let inv: Vec<BTreeMap<String, DVec3>> = frames.iter().map(invariant_points).collect();
    let common: Vec<&String> = match inv.first() {
        Some(f) => f
            .keys()
            .filter(|k| inv.iter().all(|g| g.contains_key(*k)))
            .collect(),
        None => Vec::new(),
    };
    frames
        .iter()
        .zip(&inv)
        .map(|(f, g)| {
            let pts: Vec<DVec3> = if common.is_empty() {
                f.values().copied().collect()
            } else {
                common.iter().map(|k| g[*k]).collect()
            };
            (!pts.is_empty()).then(|| pts.iter().copied().sum::<DVec3>() / pts.len() as f64)
        })
        .collect()
}

/// Frames stand in one capture volume when at least [`ONE_VOLUME_SHARE`] of their own up
/// axes lie within 30° of their mean.
const ONE_VOLUME_COS: f64 = 0.866;
/// See [`ONE_VOLUME_COS`].
const ONE_VOLUME_SHARE: f64 = 0.7;

/// The body's up in a frame, from what a left/right exchange leaves as it is: from the middle
/// of the ankles (or heels) to the head top. `None` when the frame lacks them.
fn own_up(frame: &BTreeMap<String, DVec3>) -> Option<DVec3> {
    let mid = |b: &str| Some((*get(frame, b, 'l')? + *get(frame, b, 'r')?) / 2.0);
    let feet = mid("ankle").or_else(|| mid("heel"))?;
    (*frame.get("head_top")? - feet).try_normalize()
}

/// Whether the frames stand in one capture volume ([`ONE_VOLUME_COS`]); `true` when fewer
/// than two frames show their up.
fn one_volume(frames: &[BTreeMap<String, DVec3>]) -> bool {
    let ups: Vec<DVec3> = frames.iter().filter_map(own_up).collect();
    if ups.len() < 2 {
        return true;
    }
    let mean = ups.iter().copied().sum::<DVec3>().normalize_or_zero();
    let agree = ups.iter().filter(|u| u.dot(mean) >= ONE_VOLUME_COS).count();
    agree as f64 >= ONE_VOLUME_SHARE * ups.len() as f64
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
/// finite are ignored. Only pairs with both sides in a frame count (a landmark without its
/// other side was measured to mislead: the detector drops the unsure ones); a frame with no
/// complete pair of a group is left out of that group's chain, which links the frames on
/// either side of it, and keeps its labels.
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
    let n = frames.len();
    let centres = centres(&frames);
    // frames scanned in different orientations have no continuity to follow in the
    // capture's axes, and their own axes come from the very landmarks in doubt: left as they are
    let one_volume = one_volume(&frames);
    let mut plan: Vec<Vec<SideDecision>> = vec![Vec::new(); n];
    for (group, bases) in GROUPS {
        // the group's complete pairs a frame has, about the frame's centre
        type Sides = (usize, Option<DVec3>, Option<DVec3>);
        let pairs: Vec<Vec<Sides>> = (0..n)
            .map(|t| {
                let Some(c) = centres[t] else {
                    return Vec::new();
                };
                bases
                    .iter()
                    .enumerate()
                    .filter_map(|(k, b)| {
                        let at = |side| get(&frames[t], b, side).map(|p| *p - c);
                        let (l, r) = (at('l'), at('r'));
                        // a landmark without its other side is no evidence: the detector
                        // drops the unsure ones, and what is left of a pair misleads
                        (l.is_some() && r.is_some()).then_some((k, l, r))
                    })
                    .collect()
            })
            .collect();
        // displacement from frame s (state a) to frame t (state b) of every landmark both
        // frames label the same way
        let far = opts.reach * body_size;
        let step = |s: usize, a: bool, t: usize, b: bool| -> f64 {
            let mut cost = 0.0;
            for &(k, l0, r0) in &pairs[s] {
                if let Some(&(_, l1, r1)) = pairs[t].iter().find(|x| x.0 == k) {
                    let (l0, r0) = if a { (r0, l0) } else { (l0, r0) };
                    let (l1, r1) = if b { (r1, l1) } else { (l1, r1) };
                    for (p, q) in [(l0, l1), (r0, r1)] {
                        if let (Some(p), Some(q)) = (p, q) {
                            cost += (q - p).length().min(far);
                        }
                    }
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
        let chain: Vec<usize> = (0..n)
            .filter(|&t| one_volume && !pairs[t].is_empty())
            .collect();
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
        one_volume,
    }
}

/// The catalog name of `name`'s landmark on the other side, when `name` belongs to a group
/// that `swap_groups` exchanges. A caller applying a plan takes the other side's record for
/// `name`, or, when the frame has no other side, gives `name`'s record the other side's name.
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
        f.insert("nose_tip".into(), at(0.1, 0.0, 1.6));
        f.insert("neck_back".into(), at(-0.05, 0.0, 1.5));
        f
    }

    /// `f` turned by `r` about the origin.
    fn turned(f: &BTreeMap<String, DVec3>, r: bodymark_mesh::DMat3) -> BTreeMap<String, DVec3> {
        f.iter().map(|(n, p)| (n.clone(), r * *p)).collect()
    }

    /// Apply a plan's exchanges to `f` (the other side's position, or the other side's name
    /// when the frame lacks it).
    fn apply(f: &mut BTreeMap<String, DVec3>, groups: &[&str]) {
        let old = f.clone();
        let mut out = BTreeMap::new();
        for (n, p) in &old {
            match swapped_name(n, groups) {
                Some(o) if old.contains_key(&o) => {
                    out.insert(n.clone(), old[&o]);
                }
                Some(o) => {
                    out.insert(o, *p);
                }
                None => {
                    out.insert(n.clone(), *p);
                }
            }
        }
        *f = out;
    }

    fn swap(f: &mut BTreeMap<String, DVec3>, group: &str) {
        apply(f, &[group]);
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
            apply(f, &groups);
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
    fn frames_scanned_in_other_orientations_are_left_as_detected() {
        use bodymark_mesh::DMat3;
        // every frame in its own orientation: no continuity to follow, nothing is exchanged
        let mut frames: Vec<_> = (0..16)
            .map(|t| {
                let r = DMat3::from_rotation_x(0.7 * t as f64)
                    * DMat3::from_rotation_y(1.3 * t as f64)
                    * DMat3::from_rotation_z(-0.4 * t as f64);
                turned(&frame(t), r)
            })
            .collect();
        swap(&mut frames[6], "arms");
        let plan = consistent_sides(&frames, &SequenceOptions::default());
        assert!(!plan.one_volume);
        assert_eq!(plan.swaps(), 0);
        assert!(plan.frames.iter().flatten().all(|d| d.margin.is_none()));
        // upright ones are in one volume, even with a few frames' up read wrong
        let mut upright: Vec<_> = (0..10).map(frame).collect();
        upright[3].insert("head_top".into(), DVec3::new(0.0, 0.0, -1.0));
        assert!(consistent_sides(&upright, &SequenceOptions::default()).one_volume);
        // in one capture volume a sudden turn about between two frames reads as a mirror (a
        // limit: the frames must follow the turn), a slow turn does not
        let sudden: Vec<_> = (0..10)
            .map(|t| {
                let yaw = if t < 5 { 0.0 } else { std::f64::consts::PI };
                turned(&frame(t), DMat3::from_rotation_z(yaw))
            })
            .collect();
        assert!(consistent_sides(&sudden, &SequenceOptions::default()).swaps() > 0);
        let slow: Vec<_> = (0..40)
            .map(|t| turned(&frame(t), DMat3::from_rotation_z(0.08 * t as f64)))
            .collect();
        assert_eq!(
            consistent_sides(&slow, &SequenceOptions::default()).swaps(),
            0
        );
    }

    #[test]
    fn a_limb_with_one_side_missing_is_decided_by_its_other_pairs_and_renamed() {
        let mut frames: Vec<_> = (0..8).map(frame).collect();
        // frame 4: the arms are exchanged and the right wrist is missing, so its left wrist
        // is the right one
        swap(&mut frames[4], "arms");
        frames[4].remove("wrist_r");
        frames[4].remove("fingertip_r");
        let plan = consistent_sides(&frames, &SequenceOptions::default());
        assert!(plan.frames[4][0].swap && plan.swaps() == 1);
        apply(&mut frames[4], &["arms"]);
        let want = frame(4);
        assert_eq!(frames[4]["wrist_r"], want["wrist_r"]);
        assert!(!frames[4].contains_key("wrist_l"));
        assert_eq!(frames[4]["elbow_l"], want["elbow_l"]);
        // a frame with its arms on one side only is not decided for the arms
        let mut frames: Vec<_> = (0..8).map(frame).collect();
        swap(&mut frames[3], "arms");
        for b in ["elbow", "wrist", "fingertip"] {
            frames[3].remove(&format!("{b}_r"));
        }
        let plan = consistent_sides(&frames, &SequenceOptions::default());
        assert!(!plan.frames[3][0].swap && plan.frames[3][0].margin.is_none());
        assert_eq!(plan.swaps(), 0);
    }

    #[test]
    fn the_groups_hold_every_pair_of_the_catalog_once() {
        let mut seen = std::collections::BTreeSet::new();
        for l in bodymark_data::catalog::LANDMARKS.iter() {
            if let Some(base) = l.name.strip_suffix("_l") {
                let n = GROUPS.iter().filter(|(_, b)| b.contains(&base)).count();
                assert_eq!(n, 1, "{base}");
                seen.insert(base);
            }
        }
        let listed: usize = GROUPS.iter().map(|(_, b)| b.len()).sum();
        assert_eq!(listed, seen.len());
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
