//! The legend strip under the views: marker sides and styles, part colours, colour bar.

use crate::color::{heat_color, ink_of};
use crate::draw::{line, rect};
use crate::font::{draw_text, text_width};
use crate::markers::{draw_marker, MarkerStyle};
use crate::Image;

/// One entry of a legend group.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Item {
    /// A colour square and a name (parts).
    Swatch([u8; 3], String),
    /// A marker symbol and a name.
    Marker(MarkerStyle, [u8; 3], bool, String),
    /// A short line and a name (error lines).
    Line([u8; 3], String),
    /// Grey explanatory text.
    Note(String),
    /// A heat-map colour bar with its range (the group's title names it).
    ColorBar { min: f64, max: f64 },
}

/// A titled row (or rows) of legend entries.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Group {
    pub title: String,
    pub items: Vec<Item>,
}

/// Format a number for a colour bar: up to four significant digits, no trailing zeros.
pub(crate) fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.3e}");
    }
    let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

const TITLE_INK: [u8; 3] = [70, 70, 78];
const TEXT_INK: [u8; 3] = [30, 30, 34];
const NOTE_INK: [u8; 3] = [105, 105, 112];

struct Cursor {
    x: f64,
    y: f64,
}

/// Draw the legend `groups` as a strip `width` pixels wide; `None` when there is nothing to show.
pub(crate) fn legend(
    groups: &[Group],
    width: u32,
    size: f64,
    background: [u8; 3],
) -> Option<Image> {
    let groups: Vec<&Group> = groups.iter().filter(|g| !g.items.is_empty()).collect();
    if groups.is_empty() || width < 40 {
        return None;
    }
    let pad = (0.9 * size).round();
    let row = (1.9 * size).round();
    let sym = 1.15 * size;
    let gap = 0.45 * size;
    let spacing = 1.3 * size;
    let w = f64::from(width);
    // Two passes: measure (dry run), then draw into a picture of the measured height.
    let mut img: Option<Image> = None;
    for pass in 0..2 {
        let mut cur = Cursor { x: pad, y: pad };
        for (gi, g) in groups.iter().enumerate() {
            if gi > 0 {
                cur.x = pad;
                cur.y += row;
            }
            let indent = if g.title.is_empty() {
                pad
            } else {
                let title = format!("{}:", g.title);
                if let Some(im) = img.as_mut() {
                    draw_text(
                        im,
                        cur.x,
                        cur.y + 0.5 * (row - size),
                        &title,
                        size,
                        TITLE_INK,
                        None,
                    );
                }
                pad + text_width(&title, size) + spacing * 0.6
            };
            cur.x = indent;
            for it in &g.items {
                let iw = match it {
                    Item::Swatch(_, t) | Item::Marker(_, _, _, t) | Item::Line(_, t) => {
                        sym + gap + text_width(t, size)
                    }
                    Item::Note(t) => text_width(t, size),
                    Item::ColorBar { min, max } => {
                        3.0 * gap
                            + text_width(&format_value(*min), size)
                            + text_width(&format_value(*max), size)
                            + bar_width(w)
                    }
                };
                if cur.x + iw > w - pad && cur.x > indent {
                    cur.x = indent;
                    cur.y += row;
                }
                if let Some(im) = img.as_mut() {
                    draw_item(im, it, cur.x, cur.y, row, size, sym, gap, w);
                }
                cur.x += iw + spacing;
            }
        }
        if pass == 0 {
            let height = cur.y + row + pad;
            img = Some(Image::new(width, height.ceil() as u32, background));
        }
    }
    img
}

fn bar_width(total: f64) -> f64 {
    (0.35 * total).clamp(80.0, 420.0)
}

#[allow(clippy::too_many_arguments)]
fn draw_item(
    im: &mut Image,
    it: &Item,
    x: f64,
    y: f64,
    row: f64,
    size: f64,
    sym: f64,
    gap: f64,
    total: f64,
) {
    let ty = y + 0.5 * (row - size);
    let cy = y + 0.5 * row;
    match it {
        Item::Swatch(c, t) => {
            let s = 0.5 * sym;
            rect(im, [x, cy - s, x + sym, cy + s], [60, 60, 66], 1.0);
            rect(
                im,
                [x + 1.0, cy - s + 1.0, x + sym - 1.0, cy + s - 1.0],
                *c,
                1.0,
            );
            draw_text(im, x + sym + gap, ty, t, size, TEXT_INK, None);
        }
        Item::Marker(style, c, hollow, t) => {
            draw_marker(im, [x + 0.5 * sym, cy], 0.42 * sym, *style, *c, *hollow);
            draw_text(im, x + sym + gap, ty, t, size, ink_of(*c), None);
        }
        Item::Line(c, t) => {
            line(im, [x, cy], [x + sym, cy], 0.16 * size, *c, 0.9);
            draw_text(im, x + sym + gap, ty, t, size, TEXT_INK, None);
        }
        Item::Note(t) => {
            draw_text(im, x, ty, t, size, NOTE_INK, None);
        }
        Item::ColorBar { min, max } => {
            let mut cx = x;
            let lo = format_value(*min);
            cx += draw_text(im, cx, ty, &lo, size, TEXT_INK, None) + 1.5 * gap;
            let bw = bar_width(total);
            let (y0, y1) = (cy - 0.45 * size, cy + 0.45 * size);
            rect(
                im,
                [cx - 1.0, y0 - 1.0, cx + bw + 1.0, y1 + 1.0],
                [60, 60, 66],
                1.0,
            );
            let steps = bw.ceil() as usize;
            for k in 0..steps {
                let t = (k as f64 + 0.5) / steps as f64;
                let x0 = cx + k as f64;
                rect(
                    im,
                    [x0, y0, (x0 + 1.0).min(cx + bw), y1],
                    heat_color(t),
                    1.0,
                );
            }
            cx += bw + 1.5 * gap;
            draw_text(im, cx, ty, &format_value(*max), size, TEXT_INK, None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_formatted_compactly() {
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(1.0), "1");
        assert_eq!(format_value(0.12345), "0.1235");
        assert_eq!(format_value(-12.5), "-12.5");
        assert_eq!(format_value(1234.5678), "1235");
        assert_eq!(format_value(1.5e-6), "1.500e-6");
    }

    #[test]
    fn legend_wraps_and_grows() {
        let items: Vec<Item> = (0..30)
            .map(|i| Item::Swatch([200, (10 * i % 256) as u8, 0], format!("part_{i}")))
            .collect();
        let g = vec![Group {
            title: "parts".into(),
            items,
        }];
        let narrow = legend(&g, 300, 12.0, [255; 3]).unwrap();
        let wide = legend(&g, 3000, 12.0, [255; 3]).unwrap();
        assert!(narrow.height > wide.height);
        assert_eq!(wide.width, 3000);
        assert!(legend(&[], 300, 12.0, [255; 3]).is_none());
    }
}
