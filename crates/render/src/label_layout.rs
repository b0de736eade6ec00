//! Placement of landmark labels in two columns beside the body, with leader lines.
//!
//! Labels of markers on the picture's left half go in a column left of the body, the others
//! in a column on its right; markers near the middle go to the emptier column. Within a
//! column labels keep the vertical order of their markers (so leader lines do not cross) and
//! are spaced at least one line apart with the least total squared displacement from their
//! markers' heights: an isotonic regression solved with the pool-adjacent-violators algorithm
//! (Ayer et al. 1955, "An empirical distribution function for sampling with incomplete
//! information"), then clamped to the column — which for a common box bound is exact.

/// An axis-aligned rectangle `[x0, x1] × [y0, y1]` in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }
    #[cfg(test)]
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    #[cfg(test)]
    pub fn contains(&self, o: &Rect) -> bool {
        o.x0 >= self.x0 - 1e-9
            && o.x1 <= self.x1 + 1e-9
            && o.y0 >= self.y0 - 1e-9
            && o.y1 <= self.y1 + 1e-9
    }
}

/// A label to place: where its marker is and how wide its text is.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Request {
    pub anchor: [f64; 2],
    pub width: f64,
}

/// A placed label: its text box and the point where the leader line meets it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Placed {
    pub rect: Rect,
    pub attach: [f64; 2],
}

/// Non-decreasing least-squares fit to `t` (pool adjacent violators).
fn isotonic(t: &[f64]) -> Vec<f64> {
    // Blocks of (sum, count).
    let mut blocks: Vec<(f64, usize)> = Vec::with_capacity(t.len());
    for &v in t {
        blocks.push((v, 1));
        while blocks.len() >= 2 {
            let (s2, n2) = blocks[blocks.len() - 1];
            let (s1, n1) = blocks[blocks.len() - 2];
            if s1 / n1 as f64 > s2 / n2 as f64 {
                blocks.pop();
                let last = blocks.len() - 1;
                blocks[last] = (s1 + s2, n1 + n2);
            } else {
                break;
            }
        }
    }
    let mut out = Vec::with_capacity(t.len());
    for (s, n) in blocks {
        out.extend(std::iter::repeat_n(s / n as f64, n));
    }
    out
}

/// Tops of `desired.len()` lines of height `line`, in the given order, at least `line` apart,
/// as close as possible (least squares) to `desired`, inside `[lo, hi − line]` when they fit.
pub(crate) fn spread(desired: &[f64], line: f64, lo: f64, hi: f64) -> Vec<f64> {
    let n = desired.len();
    if n == 0 {
        return Vec::new();
    }
    let line = if n as f64 * line > hi - lo {
        ((hi - lo) / n as f64).max(0.0)
    } else {
        line
    };
    let shifted: Vec<f64> = desired
        .iter()
        .enumerate()
        .map(|(i, &d)| d - i as f64 * line)
        .collect();
    let q = isotonic(&shifted);
    let qmax = hi - n as f64 * line;
    q.iter()
        .enumerate()
        .map(|(i, &v)| v.min(qmax).max(lo) + i as f64 * line)
        .collect()
}

/// Place labels of height `line_height` (text `text_height`) in columns beside `body`, all
/// inside `area`. `gap` is the space between the body's box and a column.
pub(crate) fn layout(
    requests: &[Request],
    body: Rect,
    area: Rect,
    line_height: f64,
    text_height: f64,
    gap: f64,
) -> Vec<Placed> {
    let cx = 0.5 * (body.x0 + body.x1);
    let near = 0.03 * body.width().max(1.0);
    // Column choice: 0 = left, 1 = right.
    let mut column = vec![0usize; requests.len()];
    let mut load = [0usize; 2];
    let mut middle = Vec::new();
    for (i, r) in requests.iter().enumerate() {
        let dx = r.anchor[0] - cx;
        if dx.abs() <= near {
            middle.push(i);
        } else {
            column[i] = usize::from(dx > 0.0);
            load[column[i]] += 1;
        }
    }
    // Middle markers, top to bottom, go to the column less crowded near their height.
    middle.sort_by(|&a, &b| {
        requests[a].anchor[1]
            .total_cmp(&requests[b].anchor[1])
            .then(a.cmp(&b))
    });
    let mut assigned: Vec<usize> = (0..requests.len())
        .filter(|i| !middle.contains(i))
        .collect();
    for i in middle {
        let y = requests[i].anchor[1];
        let mut crowd = [0usize; 2];
        for &j in &assigned {
            if (requests[j].anchor[1] - y).abs() < 3.0 * line_height {
                crowd[column[j]] += 1;
            }
        }
        let c = match crowd[0].cmp(&crowd[1]).then(load[0].cmp(&load[1])) {
            std::cmp::Ordering::Less => 0,
            std::cmp::Ordering::Greater => 1,
            std::cmp::Ordering::Equal => usize::from(requests[i].anchor[0] > cx),
        };
        column[i] = c;
        load[c] += 1;
        assigned.push(i);
    }

    // Column x extents first, to see whether the two columns can collide (narrow views).
    let pad = 0.5 * (line_height - text_height);
    let xs: Vec<(f64, f64)> = requests
        .iter()
        .zip(&column)
        .map(|(r, &c)| {
            let w = r.width.min(area.width());
            if c == 0 {
                let x1 = (body.x0 - gap).min(area.x1).max(area.x0 + w);
                (x1 - w, x1)
            } else {
                let x0 = (body.x1 + gap).max(area.x0).min(area.x1 - w);
                (x0, x0 + w)
            }
        })
        .collect();
    let left_reach = (0..requests.len())
        .filter(|&i| column[i] == 0)
        .map(|i| xs[i].1)
        .fold(f64::NEG_INFINITY, f64::max);
    let right_reach = (0..requests.len())
        .filter(|&i| column[i] == 1)
        .map(|i| xs[i].0)
        .fold(f64::INFINITY, f64::min);
    // Colliding columns share one vertical stack, so no two labels share a line.
    let stacks: Vec<Vec<usize>> = if left_reach > right_reach {
        vec![(0..requests.len()).collect()]
    } else {
        (0..2)
            .map(|c| (0..requests.len()).filter(|&i| column[i] == c).collect())
            .collect()
    };

    let mut out = vec![
        Placed {
            rect: Rect {
                x0: 0.0,
                y0: 0.0,
                x1: 0.0,
                y1: 0.0
            },
            attach: [0.0, 0.0],
        };
        requests.len()
    ];
    for mut idx in stacks {
        idx.sort_by(|&a, &b| {
            requests[a].anchor[1]
                .total_cmp(&requests[b].anchor[1])
                .then(a.cmp(&b))
        });
        let desired: Vec<f64> = idx
            .iter()
            .map(|&i| requests[i].anchor[1] - 0.5 * line_height)
            .collect();
        let tops = spread(&desired, line_height, area.y0, area.y1);
        for (k, &i) in idx.iter().enumerate() {
            let (x0, x1) = xs[i];
            let y0 = tops[k] + pad;
            let rect = Rect {
                x0,
                y0,
                x1,
                y1: (y0 + text_height).min(area.y1),
            };
            let ymid = 0.5 * (rect.y0 + rect.y1);
            let attach = if column[i] == 0 {
                [x1 + 0.25 * gap, ymid]
            } else {
                [x0 - 0.25 * gap, ymid]
            };
            out[i] = Placed { rect, attach };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isotonic_matches_brute_force_on_small_cases() {
        assert_eq!(isotonic(&[1.0, 3.0, 2.0, 4.0]), vec![1.0, 2.5, 2.5, 4.0]);
        assert_eq!(isotonic(&[3.0, 2.0, 1.0]), vec![2.0, 2.0, 2.0]);
        assert_eq!(isotonic(&[1.0, 2.0]), vec![1.0, 2.0]);
        // Compare with an exhaustive search over a grid for a random-ish case.
        let t = [0.3, -0.2, 0.9, 0.1, 0.5];
        let fit = isotonic(&t);
        let cost = |q: &[f64]| q.iter().zip(&t).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        let grid: Vec<f64> = (-10..=10).map(|i| i as f64 * 0.1).collect();
        let mut best = f64::INFINITY;
        let mut q = [0.0; 5];
        fn rec(
            k: usize,
            lo: usize,
            grid: &[f64],
            q: &mut [f64; 5],
            best: &mut f64,
            cost: &dyn Fn(&[f64]) -> f64,
        ) {
            if k == 5 {
                *best = best.min(cost(q));
                return;
            }
            for g in lo..grid.len() {
                q[k] = grid[g];
                rec(k + 1, g, grid, q, best, cost);
            }
        }
        rec(0, 0, &grid, &mut q, &mut best, &cost);
        assert!(
            cost(&fit) <= best + 1e-12,
            "PAVA {} vs grid {best}",
            cost(&fit)
        );
        assert!(fit.windows(2).all(|w| w[0] <= w[1] + 1e-12));
    }

    #[test]
    fn spread_keeps_order_spacing_and_bounds() {
        let d = [50.0, 51.0, 52.0, 10.0 + 90.0, 99.0];
        let mut sorted = d.to_vec();
        sorted.sort_by(f64::total_cmp);
        let tops = spread(&sorted, 10.0, 0.0, 100.0);
        for w in tops.windows(2) {
            assert!(w[1] - w[0] >= 10.0 - 1e-9);
        }
        assert!(tops[0] >= 0.0 && *tops.last().unwrap() <= 90.0 + 1e-9);
        // Too many lines for the space: they are squeezed but stay inside.
        let many: Vec<f64> = (0..30).map(|i| i as f64).collect();
        let t = spread(&many, 10.0, 0.0, 100.0);
        assert!(t[0] >= 0.0 && t[29] <= 100.0 + 1e-9);
    }

    #[test]
    fn labels_go_beside_the_body_without_overlap() {
        let body = Rect {
            x0: 300.0,
            y0: 50.0,
            x1: 500.0,
            y1: 750.0,
        };
        let area = Rect {
            x0: 5.0,
            y0: 40.0,
            x1: 795.0,
            y1: 795.0,
        };
        let reqs: Vec<Request> = (0..40)
            .map(|i| Request {
                anchor: [300.0 + (i * 37 % 200) as f64, 60.0 + (i * 53 % 680) as f64],
                width: 60.0 + (i % 7) as f64 * 10.0,
            })
            .collect();
        let placed = layout(&reqs, body, area, 16.0, 13.0, 10.0);
        for (i, p) in placed.iter().enumerate() {
            assert!(
                area.contains(&p.rect),
                "label {i} {:?} leaves the area",
                p.rect
            );
            assert!(
                !p.rect.overlaps(&body) || p.rect.width() > 200.0,
                "label {i} covers the body"
            );
            for (j, q) in placed.iter().enumerate().skip(i + 1) {
                assert!(!p.rect.overlaps(&q.rect), "labels {i} and {j} overlap");
            }
            // Left-half markers are labelled on the left.
            if reqs[i].anchor[0] < 380.0 {
                assert!(
                    p.rect.x1 <= body.x0,
                    "label {i} should be in the left column"
                );
            }
        }
    }
}
