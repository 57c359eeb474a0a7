//! A strategy's guidance for a tree ([`Guidance`]), drawn whatever the
//! strategy: its heatmap as a textured rectangle on the workspace, below
//! everything, and its state weights as a bar chart (the automaton graph
//! shows them as its states' colours, see `overlay::GraphStyle`).

use rerun::EntityPath;

use super::palette;
use super::scene::Layer;
use super::writer::Writer;
use crate::sampling::Guidance;

/// The cells of a `cols x rows` heatmap over `frame` that overlap the
/// workspace `min`..`max`: `(col range, row range)`, row 0 at the top. A
/// heatmap over the bounds keeps every cell; one over the networks' square
/// frame of a non-square map loses the pad's rows or columns.
fn cells_over(
    cols: usize,
    rows: usize,
    frame: ([f64; 2], [f64; 2]),
    min: [f64; 2],
    max: [f64; 2],
) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
    let (f0, f1) = frame;
    let range = |n: usize, lo: f64, hi: f64, a: f64, b: f64, flip: bool| {
        let d = (hi - lo) / n as f64;
        if d.is_nan() || d <= 0.0 {
            return 0..n;
        }
        let (a, b) = if flip {
            (hi - b, hi - a)
        } else {
            (a - lo, b - lo)
        };
        let first = ((a / d).floor().max(0.0) as usize).min(n);
        let last = ((b / d).ceil().max(0.0) as usize).min(n);
        if first < last { first..last } else { 0..n }
    };
    (
        range(cols, f0[0], f1[0], min[0], max[0], false),
        range(rows, f0[1], f1[1], min[1], max[1], true),
    )
}

/// Logs `g`'s heatmap to `heatmap` over the cells of its frame that overlap
/// the workspace `min`..`max`, and its state weights to `weights`. Returns
/// the weights' colours (for the automaton graph) when it has weights. A
/// heatmap whose values do not fill its grid is reported, not drawn.
pub(crate) fn log(
    w: &Writer,
    heatmap_path: &EntityPath,
    weights_path: &EntityPath,
    g: &Guidance,
    min: [f64; 2],
    max: [f64; 2],
) -> Option<Vec<[u8; 4]>> {
    let (cols, rows, heatmap) = g
        .heatmap
        .as_ref()
        .map_or((0, 0, &[][..]), |h| (h.width, h.height, &h.values[..]));
    let frame = g.heatmap.as_ref().map_or((min, max), |h| {
        ([h.frame.0.x, h.frame.0.y], [h.frame.1.x, h.frame.1.y])
    });
    let weights = g.state_weights.as_deref().unwrap_or(&[]);
    if cols > 0 && rows > 0 && heatmap.len() == cols * rows {
        // Scaled to the heatmap's maximum and see-through where it is
        // cold, so the tree stays visible and the predicted path stands out.
        let top = heatmap
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0f32, f32::max)
            .max(1e-6);
        let bg = palette::BACKGROUND;
        let (cr, rr) = cells_over(cols, rows, frame, min, max);
        let mut rgb = Vec::with_capacity(cr.len() * rr.len() * 3);
        for r in rr.clone() {
            for &v in &heatmap[r * cols + cr.start..r * cols + cr.end] {
                let t = (v / top).clamp(0.0, 1.0);
                let a = (40.0 + 200.0 * t) / 255.0;
                let c = heat_color(t);
                rgb.extend(
                    (0..3).map(|i| (bg[i] as f32 * (1.0 - a) + c[i] as f32 * a).round() as u8),
                );
            }
        }
        // A textured rectangle on the workspace, below everything. The
        // viewer draws meshes opaque: the colours are blended onto the
        // view's background here, as a see-through image would show them.
        let (dx, dy) = (
            (frame.1[0] - frame.0[0]) / cols as f64,
            (frame.1[1] - frame.0[1]) / rows as f64,
        );
        let (x0, x1) = (
            (frame.0[0] + cr.start as f64 * dx) as f32,
            (frame.0[0] + cr.end as f64 * dx) as f32,
        );
        let (y0, y1) = (
            (frame.1[1] - rr.end as f64 * dy) as f32,
            (frame.1[1] - rr.start as f64 * dy) as f32,
        );
        let (cols, rows) = (cr.len(), rr.len());
        let z = Layer::Heatmap.z();
        w.log(
            heatmap_path,
            &rerun::Mesh3D::new([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]])
                .with_triangle_indices([[0, 1, 2], [0, 2, 3]])
                // Row 0 of the heatmap is the workspace's top (y max).
                .with_vertex_texcoords([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
                .with_albedo_texture(
                    rerun::datatypes::ImageFormat::rgb8([cols as u32, rows as u32]),
                    rgb,
                ),
        );
    } else if !heatmap.is_empty() {
        w.report(format!(
            "the heatmap of {} values is not {cols} x {rows}",
            heatmap.len()
        ));
    }
    if weights.is_empty() {
        return None;
    }
    w.log(weights_path, &rerun::BarChart::new(weights));
    Some(
        weights
            .iter()
            .map(|&p| {
                let c = heat_color(p);
                [c[0], c[1], c[2], 255]
            })
            .collect(),
    )
}

/// A perceptual-ish colour map for `v` in `[0, 1]` (dark blue, teal, yellow).
pub(crate) fn heat_color(v: f32) -> [u8; 3] {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    const STOPS: [[f32; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = v * 4.0;
    let i = (x as usize).min(3);
    let f = x - i as f32;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [
        (a[0] + (b[0] - a[0]) * f) as u8,
        (a[1] + (b[1] - a[1]) * f) as u8,
        (a[2] + (b[2] - a[2]) * f) as u8,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_frame_is_cropped_to_the_bounds() {
        // Over the bounds: every cell.
        let all = cells_over(200, 200, ([0.0, 0.0], [1.0, 1.0]), [0.0, 0.0], [1.0, 1.0]);
        assert_eq!(all, (0..200, 0..200));
        // An 8 x 2 map in its 8 x 8 frame: rows 75..125 (y from 0 to 2).
        let long = cells_over(200, 200, ([0.0, -3.0], [8.0, 5.0]), [0.0, 0.0], [8.0, 2.0]);
        assert_eq!(long, (0..200, 75..125));
        // A 1 x 3 map: columns from x = 0 to 1 in a frame from -1 to 2.
        let tall = cells_over(200, 200, ([-1.0, 0.0], [2.0, 3.0]), [0.0, 0.0], [1.0, 3.0]);
        assert_eq!(tall.1, 0..200);
        assert!(tall.0.start == 66 && tall.0.end == 134, "{:?}", tall.0);
    }

    #[test]
    fn heat_colors_span_the_map() {
        assert_eq!(heat_color(0.0), [68, 1, 84]);
        assert_eq!(heat_color(1.0), [253, 231, 37]);
        assert_eq!(heat_color(f32::NAN), [68, 1, 84]);
    }
}
