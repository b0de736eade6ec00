//! Self-intersection test of a posed body: triangle pairs that cross each other, found with
//! a bounding-volume hierarchy, between body parts that do not touch in a plausible pose.

use bodymark_data::catalog::PARTS17;
use bodymark_mesh::{DVec3, Mesh};

/// Crossing pairs tolerated beyond those of the rest body (LBS creases at deep flexion).
pub const TOLERATED_PAIRS: usize = 40;

/// Part pairs that may press into each other in a natural pose (skin contact, flexion
/// creases): a limb's two segments, the arm and the chest wall, the thighs with each other and
/// with the lower trunk, hands on thighs or the trunk, forearms crossed.
fn contact_allowed(a: &'static str, b: &'static str) -> bool {
    fn split(s: &'static str) -> (&'static str, Option<char>) {
        if let Some(x) = s.strip_suffix("_l") {
            (x, Some('l'))
        } else if let Some(x) = s.strip_suffix("_r") {
            (x, Some('r'))
        } else {
            (s, None)
        }
    }
    let ((sa, ka), (sb, kb)) = (split(a), split(b));
    let same_side = ka.is_some() && ka == kb;
    let pair = |x: &str, y: &str| (sa == x && sb == y) || (sa == y && sb == x);
    let torso = |s: &str| matches!(s, "chest" | "abdomen" | "pelvis");
    let with_torso = |x: &str| (sa == x && torso(sb)) || (sb == x && torso(sa));
    if a == b {
        return true; // within one part
    }
    (same_side
        && (pair("thigh", "shank")
            || pair("upper_arm", "forearm")
            || pair("shank", "foot")
            || pair("forearm", "hand")))
        || pair("thigh", "thigh")
        || (torso(sa) && torso(sb))
        || with_torso("thigh")
        || with_torso("upper_arm")
        || with_torso("neck")
        || with_torso("hand")
        || with_torso("forearm")
        || pair("head", "neck")
        || pair("hand", "thigh")
        || pair("forearm", "forearm")
        || pair("upper_arm", "neck")
}

#[derive(Clone, Copy)]
struct Node {
    min: DVec3,
    max: DVec3,
    /// children (internal) or `[start, end)` into the index array (leaf, `leaf = true`)
    a: u32,
    b: u32,
    leaf: bool,
}

/// A bounding-volume hierarchy over triangle boxes.
struct Bvh {
    nodes: Vec<Node>,
    /// Leaf order: positions into `boxes` / `map`.
    idx: Vec<u32>,
    boxes: Vec<(DVec3, DVec3)>,
    /// Face index of each position.
    map: Vec<u32>,
}

impl Bvh {
    /// A tree over the listed faces; leaves hold face indices of `mesh`.
    fn over(mesh: &Mesh, faces: &[u32]) -> Bvh {
        let boxes: Vec<(DVec3, DVec3)> = faces
            .iter()
            .map(|&f| {
                let [a, b, c] = mesh.triangle(f as usize);
                (a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        let mut idx: Vec<u32> = (0..boxes.len() as u32).collect();
        let mut nodes = Vec::with_capacity(boxes.len() / 2);
        build(&boxes, &mut idx, 0, boxes.len(), &mut nodes);
        Bvh {
            nodes,
            idx,
            boxes,
            map: faces.to_vec(),
        }
    }

    fn query(&self, lo: DVec3, hi: DVec3, out: &mut Vec<u32>) {
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let nd = self.nodes[n];
            if nd.min.cmpgt(hi).any() || nd.max.cmplt(lo).any() {
                continue;
            }
            if nd.leaf {
                for &i in &self.idx[nd.a as usize..nd.b as usize] {
                    let (bl, bh) = self.boxes[i as usize];
                    if !(bl.cmpgt(hi).any() || bh.cmplt(lo).any()) {
                        out.push(self.map[i as usize]);
                    }
                }
            } else {
                stack.push(nd.a as usize);
                stack.push(nd.b as usize);
            }
        }
    }
}

fn build(
    boxes: &[(DVec3, DVec3)],
    idx: &mut [u32],
    start: usize,
    end: usize,
    nodes: &mut Vec<Node>,
) -> usize {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &i in &idx[start..end] {
        lo = lo.min(boxes[i as usize].0);
        hi = hi.max(boxes[i as usize].1);
    }
    let me = nodes.len();
    nodes.push(Node {
        min: lo,
        max: hi,
        a: start as u32,
        b: end as u32,
        leaf: true,
    });
    if end - start <= 8 {
        return me;
    }
    let ext = hi - lo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = (start + end) / 2;
    let key = |i: &u32| {
        let (a, b) = boxes[*i as usize];
        (a + b)[axis]
    };
    idx[start..end].select_nth_unstable_by(mid - start, |x, y| key(x).total_cmp(&key(y)));
    let l = build(boxes, idx, start, mid, nodes);
    let r = build(boxes, idx, mid, end, nodes);
    nodes[me] = Node {
        min: lo,
        max: hi,
        a: l as u32,
        b: r as u32,
        leaf: false,
    };
    me
}

/// Whether segment `p–q` crosses triangle `(a, b, c)` (Möller–Trumbore, `t ∈ (0, 1)`).
fn segment_hits(p: DVec3, q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> bool {
    let d = q - p;
    let e1 = b - a;
    let e2 = c - a;
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-18 {
        return false;
    }
    let inv = 1.0 / det;
    let s = p - a;
    let u = inv * s.dot(h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qq = s.cross(e1);
    let v = inv * d.dot(qq);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = inv * e2.dot(qq);
    t > 0.0 && t < 1.0
}

/// Whether two triangles cross (an edge of one passes through the other).
pub fn triangles_intersect(t: [DVec3; 3], s: [DVec3; 3]) -> bool {
    (0..3).any(|k| segment_hits(t[k], t[(k + 1) % 3], s[0], s[1], s[2]))
        || (0..3).any(|k| segment_hits(s[k], s[(k + 1) % 3], t[0], t[1], t[2]))
}

/// The number of crossing triangle pairs (not sharing a vertex) whose vertices' `parts17`
/// labels (`p17`, per vertex) are not an allowed contact pair.
pub fn self_intersections(mesh: &Mesh, p17: &[i32]) -> usize {
    // allowed[a][b] for parts17 labels (index 17 = unlabelled, always allowed)
    let mut allowed = [[true; 18]; 18];
    for (a, pa) in PARTS17.iter().enumerate() {
        for (b, pb) in PARTS17.iter().enumerate() {
            allowed[a][b] = contact_allowed(pa, pb);
        }
    }
    let part: Vec<usize> = mesh
        .faces
        .iter()
        .map(|f| {
            let l = p17[f[0] as usize];
            if l < 0 {
                17
            } else {
                l as usize
            }
        })
        .collect();
    // one tree per part; only pairs of parts that may not touch and whose boxes overlap are
    // compared, face by face against the other part's tree
    let mut by_part: Vec<Vec<u32>> = vec![Vec::new(); 18];
    for (f, &p) in part.iter().enumerate() {
        by_part[p].push(f as u32);
    }
    let trees: Vec<Option<Bvh>> = by_part
        .iter()
        .map(|fs| (!fs.is_empty()).then(|| Bvh::over(mesh, fs)))
        .collect();
    let mut count = 0;
    let mut cand = Vec::new();
    for a in 0..18 {
        for b in a + 1..18 {
            if allowed[a][b] {
                continue;
            }
            let (Some(ta), Some(tb)) = (&trees[a], &trees[b]) else {
                continue;
            };
            let (alo, ahi) = (ta.nodes[0].min, ta.nodes[0].max);
            let (blo, bhi) = (tb.nodes[0].min, tb.nodes[0].max);
            if alo.cmpgt(bhi).any() || ahi.cmplt(blo).any() {
                continue;
            }
            // query the smaller part's faces against the larger part's tree
            let (small, big) = if by_part[a].len() <= by_part[b].len() {
                (a, tb)
            } else {
                (b, ta)
            };
            for &i in &by_part[small] {
                let [p0, p1, p2] = mesh.triangle(i as usize);
                let (lo, hi) = (p0.min(p1).min(p2), p0.max(p1).max(p2));
                if lo.cmpgt(big.nodes[0].max).any() || hi.cmplt(big.nodes[0].min).any() {
                    continue;
                }
                cand.clear();
                big.query(lo, hi, &mut cand);
                let fi = mesh.faces[i as usize];
                for &j in &cand {
                    let fj = mesh.faces[j as usize];
                    if fi.iter().any(|v| fj.contains(v)) {
                        continue;
                    }
                    if triangles_intersect([p0, p1, p2], mesh.triangle(j as usize)) {
                        count += 1;
                    }
                }
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn crossing_and_separate_triangles() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let s = [
            DVec3::new(0.2, 0.2, -1.0),
            DVec3::new(0.2, 0.2, 1.0),
            DVec3::new(0.3, 0.9, 0.0),
        ];
        assert!(triangles_intersect(t, s));
        let far = s.map(|p| p + DVec3::X * 3.0);
        assert!(!triangles_intersect(t, far));
    }

    #[test]
    fn two_spheres_overlap_only_when_moved_together() {
        let a = shapes::icosphere(1.0, 2);
        let mut b = a.clone();
        b.transform(DMat3::IDENTITY, DVec3::new(2.5, 0.0, 0.0));
        let merge = |a: &Mesh, b: &Mesh| {
            let n = a.vertex_count() as u32;
            let mut m = a.clone();
            m.positions.extend_from_slice(&b.positions);
            m.faces.extend(b.faces.iter().map(|f| f.map(|v| v + n)));
            m
        };
        let labels_for = |m: &Mesh, na: usize| -> Vec<i32> {
            (0..m.vertex_count())
                .map(|v| if v < na { 11 } else { 14 })
                .collect() // thigh_l, shank_r
        };
        let m = merge(&a, &b);
        assert_eq!(self_intersections(&m, &labels_for(&m, a.vertex_count())), 0);
        b.transform(DMat3::IDENTITY, DVec3::new(-1.0, 0.0, 0.0));
        let m = merge(&a, &b);
        assert!(self_intersections(&m, &labels_for(&m, a.vertex_count())) > 10);
        // a closed sphere alone never self-intersects
        assert_eq!(self_intersections(&a, &vec![0; a.vertex_count()]), 0);
    }

    use bodymark_mesh::DMat3;
}
