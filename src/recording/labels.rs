//! Where the iteration's labels go, so that they do not pile up: the viewer
//! draws a point's label centred below it, and two markers a little apart
//! (`x_nearest` next to `x_rand`) would print one label over the other.
//! Markers at about the same place already share one label
//! (`x_nearest = q_closest`); for the others, a [`Placer`] tries below,
//! above, right and left of the marker, then further below, and takes the
//! first place whose box is free of the labels placed so far, of the
//! workspace's own labels (regions, start) and of the markers' discs.
//!
//! Boxes are estimated in pixels of the view as the recording opens (the
//! viewer's label font, about 7 px a character and 18 px high), converted to
//! workspace units with the view's scale: when zoomed in, labels have more
//! room than they need.

/// The viewer's label box: `CHAR_PX` a character plus `PAD_PX`, `HEIGHT_PX`
/// high, its top `GAP_PX` below the anchor (rerun 0.36's `ui.rs`: the text
/// is anchored centre-top, 5 px below the point).
const CHAR_PX: f32 = 7.0;
const PAD_PX: f32 = 8.0;
const HEIGHT_PX: f32 = 18.0;
const GAP_PX: f32 = 5.0;

/// An axis-aligned box in workspace units (y up).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rect {
    x0: f32,
    x1: f32,
    y0: f32,
    y1: f32,
}

impl Rect {
    /// The area the two boxes share.
    fn overlap(&self, o: &Rect) -> f32 {
        let w = self.x1.min(o.x1) - self.x0.max(o.x0);
        let h = self.y1.min(o.y1) - self.y0.max(o.y0);
        if w > 0.0 && h > 0.0 { w * h } else { 0.0 }
    }
}

/// Places labels one after the other, each clear of those before it.
#[derive(Debug)]
pub(crate) struct Placer {
    /// Workspace units per pixel.
    px: f32,
    taken: Vec<Rect>,
}

impl Placer {
    /// A placer for a view showing `px` workspace units per pixel, with the
    /// workspace's own labels (`fixed`: anchor, text) and the markers' discs
    /// (`discs`: centre, radius in pixels) already there.
    pub(crate) fn new(px: f32, fixed: &[([f32; 2], String)], discs: &[([f32; 2], f32)]) -> Placer {
        let mut p = Placer {
            px,
            taken: Vec::new(),
        };
        for (a, text) in fixed {
            let b = p.label_box(*a, text);
            p.taken.push(b);
        }
        for &(c, r) in discs {
            let r = (r + 1.0) * px;
            p.taken.push(Rect {
                x0: c[0] - r,
                x1: c[0] + r,
                y0: c[1] - r,
                y1: c[1] + r,
            });
        }
        p
    }

    /// The box of `text` anchored at `a`.
    fn label_box(&self, a: [f32; 2], text: &str) -> Rect {
        let w = (CHAR_PX * text.chars().count() as f32 + PAD_PX) * self.px;
        let top = a[1] - GAP_PX * self.px;
        Rect {
            x0: a[0] - 0.5 * w,
            x1: a[0] + 0.5 * w,
            y0: top - HEIGHT_PX * self.px,
            y1: top,
        }
    }

    /// The anchor of the label `text` of a marker at `p` of radius `r`
    /// pixels: `p` itself (the viewer's place, below the marker) when that
    /// box is free, else the first free of above, right, left, further
    /// below; when none is, the one that covers the least. The box is then
    /// taken.
    pub(crate) fn place(&mut self, p: [f32; 2], r: f32, text: &str) -> [f32; 2] {
        let px = self.px;
        let w = CHAR_PX * text.chars().count() as f32 + PAD_PX;
        // Offsets in pixels, y up.
        let side_dy = GAP_PX + 0.5 * HEIGHT_PX;
        let candidates = [
            (0.0, 0.0),
            (0.0, r + 2.0 + GAP_PX + HEIGHT_PX),
            (r + 4.0 + 0.5 * w, side_dy),
            (-(r + 4.0 + 0.5 * w), side_dy),
            (0.0, -(HEIGHT_PX + 2.0)),
            (0.0, -2.0 * (HEIGHT_PX + 2.0)),
        ];
        // The marker's own disc is not in the way of its label.
        let own = Rect {
            x0: p[0] - (r + 1.0) * px,
            x1: p[0] + (r + 1.0) * px,
            y0: p[1] - (r + 1.0) * px,
            y1: p[1] + (r + 1.0) * px,
        };
        let covered = |b: &Rect, taken: &[Rect]| -> f32 {
            taken
                .iter()
                .filter(|t| **t != own)
                .map(|t| t.overlap(b))
                .sum()
        };
        let mut chosen = (p, f32::INFINITY);
        for (dx, dy) in candidates {
            let a = [p[0] + dx * px, p[1] + dy * px];
            let c = covered(&self.label_box(a, text), &self.taken);
            if c < chosen.1 {
                chosen = (a, c);
            }
            if c == 0.0 {
                break;
            }
        }
        let chosen = chosen.0;
        let b = self.label_box(chosen, text);
        self.taken.push(b);
        chosen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_free_label_stays_below_its_marker() {
        let mut p = Placer::new(0.001, &[], &[([0.5, 0.5], 5.0)]);
        assert_eq!(p.place([0.5, 0.5], 5.0, "x_rand"), [0.5, 0.5]);
    }

    #[test]
    fn labels_of_nearby_markers_do_not_overlap() {
        // Two markers 10 px apart, whose labels below them would overlap:
        // the labels' boxes overlap neither each other nor the other disc.
        let px = 0.001;
        let (a, b) = ([0.5, 0.5], [0.51, 0.5]);
        let mut p = Placer::new(px, &[], &[(a, 5.0), (b, 5.0)]);
        let la = p.place(a, 5.0, "x_rand = x_new");
        let lb = p.place(b, 5.0, "x_nearest");
        let (ba, bb) = (
            p.label_box(la, "x_rand = x_new"),
            p.label_box(lb, "x_nearest"),
        );
        assert_eq!(ba.overlap(&bb), 0.0, "{ba:?} {bb:?}");
        let disc = |c: [f32; 2]| Rect {
            x0: c[0] - 6.0 * px,
            x1: c[0] + 6.0 * px,
            y0: c[1] - 6.0 * px,
            y1: c[1] + 6.0 * px,
        };
        assert_eq!(
            ba.overlap(&disc(b)) + bb.overlap(&disc(a)),
            0.0,
            "{ba:?} {bb:?}"
        );
        // Without the other marker, both would have stayed below.
        let mut alone = Placer::new(px, &[], &[(a, 5.0)]);
        assert_eq!(alone.place(a, 5.0, "x_rand = x_new"), a);
    }

    #[test]
    fn labels_keep_clear_of_the_workspace_labels() {
        let px = 0.001;
        let fixed = vec![([0.5, 0.5], "l2".to_string())];
        let mut p = Placer::new(px, &fixed, &[]);
        let l = p.place([0.5, 0.5], 5.0, "waypoint");
        assert_ne!(l, [0.5, 0.5]);
        let mine = p.label_box(l, "waypoint");
        assert_eq!(mine.overlap(&p.label_box([0.5, 0.5], "l2")), 0.0);
    }

    #[test]
    fn a_crowded_label_goes_where_it_covers_the_least() {
        // Labels below, above, right and left of the marker: no place is
        // free, and the label goes where it covers the least, not below.
        let px = 0.001;
        let m = [0.5, 0.5];
        let fixed: Vec<([f32; 2], String)> = [
            [0.5, 0.5],
            [0.5, 0.531],
            [0.56, 0.514],
            [0.44, 0.514],
            [0.5, 0.48],
            [0.5, 0.46],
        ]
        .iter()
        .map(|&a| (a, "a label of some length".to_string()))
        .collect();
        let before = Placer::new(px, &fixed, &[]);
        let cover = |a: [f32; 2]| -> f32 {
            let b = before.label_box(a, "x_rand");
            before.taken.iter().map(|t| t.overlap(&b)).sum()
        };
        let mut p = Placer::new(px, &fixed, &[]);
        let at = p.place(m, 5.0, "x_rand");
        assert!(cover(m) > 0.0);
        assert!(
            cover(at) < cover(m),
            "{at:?}: {} vs {}",
            cover(at),
            cover(m)
        );
    }
}
