//! The benchmark's plots as plain SVG (no plotting dependency): box plots of
//! a distribution per strategy and class, and line plots of the anytime curve.
//! Colours are [`Strategy::color`], the palette the recordings use.

use std::fmt::Write as _;

use crate::sampling::Strategy;

/// One box of a box plot.
#[derive(Clone, Debug)]
pub struct BoxRow {
    /// Text left of the box.
    pub label: String,
    /// Whose colour.
    pub strategy: Strategy,
    /// The sample (non-finite values are left out).
    pub values: Vec<f64>,
}

/// One line of a line plot.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Whose colour.
    pub strategy: Strategy,
    /// `(x, y)` points, x ascending.
    pub points: Vec<(f64, f64)>,
}

const WIDTH: f64 = 760.0;
const LEFT: f64 = 170.0;
const RIGHT: f64 = 30.0;
const TOP: f64 = 46.0;
const BOTTOM: f64 = 52.0;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn rgb(s: Strategy) -> String {
    let [r, g, b] = s.color();
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// An axis from `lo` to `hi`, linear or log10.
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Axis {
    fn new(values: impl Iterator<Item = f64>, log: bool, include: Option<f64>) -> Axis {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if let Some(x) = include {
            lo = lo.min(x);
            hi = hi.max(x);
        }
        if !lo.is_finite() {
            (lo, hi) = (1.0, 10.0);
        }
        if log {
            lo = 10f64.powf(lo.log10().floor());
            hi = 10f64.powf(hi.log10().ceil());
            if hi <= lo {
                hi = lo * 10.0;
            }
        } else {
            if hi <= lo {
                hi = lo + 1.0;
            }
            let step = nice_step((hi - lo) / 5.0);
            lo = (lo / step).floor() * step;
            hi = (hi / step).ceil() * step;
        }
        Axis { lo, hi, log }
    }

    /// Position of `v` in 0..=1.
    fn frac(&self, v: f64) -> f64 {
        let f = if self.log {
            (v.max(self.lo).log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        f.clamp(0.0, 1.0)
    }

    fn ticks(&self) -> Vec<f64> {
        if self.log {
            let mut t = Vec::new();
            let mut x = self.lo;
            while x <= self.hi * 1.0001 {
                t.push(x);
                x *= 10.0;
            }
            t
        } else {
            let step = nice_step((self.hi - self.lo) / 5.0);
            let n = ((self.hi - self.lo) / step).round() as usize;
            (0..=n).map(|k| self.lo + k as f64 * step).collect()
        }
    }
}

fn nice_step(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    p * if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    }
}

fn tick_label(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:.0e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

fn header(svg: &mut String, height: f64, title: &str) {
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" viewBox="0 0 {WIDTH} {height}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        svg,
        r##"<rect width="100%" height="100%" fill="#ffffff"/><text x="{}" y="24" font-size="15" font-weight="bold">{}</text>"##,
        LEFT - 150.0,
        esc(title)
    );
}

fn x_axis(svg: &mut String, axis: &Axis, y0: f64, y1: f64, label: &str) {
    let w = WIDTH - LEFT - RIGHT;
    for t in axis.ticks() {
        let x = LEFT + axis.frac(t) * w;
        let _ = writeln!(
            svg,
            r##"<line x1="{x:.1}" y1="{y0:.1}" x2="{x:.1}" y2="{y1:.1}" stroke="#e0e0e0"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            y1 + 16.0,
            tick_label(t)
        );
    }
    let _ = writeln!(
        svg,
        r##"<line x1="{LEFT}" y1="{y1:.1}" x2="{:.1}" y2="{y1:.1}" stroke="#444"/><text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
        WIDTH - RIGHT,
        LEFT + w / 2.0,
        y1 + 36.0,
        esc(label)
    );
}

/// A horizontal box plot, one row per [`BoxRow`]: box from the 25th to the
/// 75th percentile, whiskers from the 5th to the 95th, a bar at the median,
/// a dot at the mean, the count at the right.
pub fn box_plot(title: &str, x_label: &str, log: bool, rows: &[BoxRow]) -> String {
    let row_h = 34.0;
    let height = TOP + row_h * rows.len().max(1) as f64 + BOTTOM;
    let axis = Axis::new(
        rows.iter().flat_map(|r| r.values.iter().copied()),
        log,
        None,
    );
    let w = WIDTH - LEFT - RIGHT;
    let mut svg = String::new();
    header(&mut svg, height, title);
    x_axis(&mut svg, &axis, TOP, height - BOTTOM, x_label);
    let x = |v: f64| LEFT + axis.frac(v) * w;
    for (k, r) in rows.iter().enumerate() {
        let yc = TOP + row_h * (k as f64 + 0.5);
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"#,
            LEFT - 8.0,
            yc + 4.0,
            esc(&r.label)
        );
        let mut v: Vec<f64> = r
            .values
            .iter()
            .copied()
            .filter(|v| v.is_finite() && (!log || *v > 0.0))
            .collect();
        if v.is_empty() {
            let _ = writeln!(
                svg,
                r##"<text x="{:.1}" y="{:.1}" fill="#888">no runs with a plan</text>"##,
                LEFT + 6.0,
                yc + 4.0
            );
            continue;
        }
        v.sort_by(f64::total_cmp);
        let c = rgb(r.strategy);
        let (p5, p25, p50, p75, p95) = (
            quantile(&v, 0.05),
            quantile(&v, 0.25),
            quantile(&v, 0.5),
            quantile(&v, 0.75),
            quantile(&v, 0.95),
        );
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let h = row_h * 0.55;
        let _ = writeln!(
            svg,
            r#"<line x1="{:.1}" y1="{yc:.1}" x2="{:.1}" y2="{yc:.1}" stroke="{c}" stroke-width="1.5"/>"#,
            x(p5),
            x(p95)
        );
        let _ = writeln!(
            svg,
            r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{h:.1}" fill="{c}" fill-opacity="0.35" stroke="{c}" stroke-width="1.5"/>"#,
            x(p25),
            yc - h / 2.0,
            (x(p75) - x(p25)).max(1.0)
        );
        let _ = writeln!(
            svg,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{c}" stroke-width="3"/>"#,
            x(p50),
            yc - h / 2.0,
            x(p50),
            yc + h / 2.0
        );
        let _ = writeln!(
            svg,
            r##"<circle cx="{:.1}" cy="{yc:.1}" r="3.5" fill="#ffffff" stroke="{c}" stroke-width="1.5"/>"##,
            x(mean)
        );
        // Near the right edge the note goes left of the median bar.
        let (tx, anchor) = if axis.frac(p50) > 0.7 {
            (x(p50) - 4.0, "end")
        } else {
            (x(p50) + 4.0, "start")
        };
        let _ = writeln!(
            svg,
            r##"<text x="{tx:.1}" y="{:.1}" text-anchor="{anchor}" fill="#555" font-size="10">median {} · n={}</text>"##,
            yc - h / 2.0 - 2.0,
            tick_label(p50),
            v.len()
        );
    }
    svg.push_str("</svg>\n");
    svg
}

/// A line plot with step lines (a best cost holds until it improves), a
/// dashed reference line at `reference`, and the legend below the plot area.
pub fn line_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    log_x: bool,
    reference: Option<f64>,
    series: &[Series],
) -> String {
    let plot_h = 300.0;
    let legend_h = 22.0 * series.len() as f64;
    let height = TOP + plot_h + BOTTOM + legend_h;
    let xa = Axis::new(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.0)),
        log_x,
        None,
    );
    let ya = Axis::new(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.1)),
        false,
        reference,
    );
    let w = WIDTH - LEFT - RIGHT;
    let (y0, y1) = (TOP, TOP + plot_h);
    let x = |v: f64| LEFT + xa.frac(v) * w;
    let y = |v: f64| y1 - ya.frac(v) * plot_h;
    let mut svg = String::new();
    header(&mut svg, height, title);
    x_axis(&mut svg, &xa, y0, y1, x_label);
    for t in ya.ticks() {
        let _ = writeln!(
            svg,
            r##"<line x1="{LEFT}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#e0e0e0"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            y(t),
            WIDTH - RIGHT,
            y(t),
            LEFT - 6.0,
            y(t) + 4.0,
            tick_label(t)
        );
    }
    let _ = writeln!(
        svg,
        r##"<text transform="translate({:.1},{:.1}) rotate(-90)" text-anchor="middle">{}</text>"##,
        LEFT - 60.0,
        (y0 + y1) / 2.0,
        esc(y_label)
    );
    if let Some(r) = reference {
        let _ = writeln!(
            svg,
            r##"<line x1="{LEFT}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#222" stroke-dasharray="5,4"/><text x="{:.1}" y="{:.1}" text-anchor="end" fill="#222">optimum</text>"##,
            y(r),
            WIDTH - RIGHT,
            y(r),
            WIDTH - RIGHT - 4.0,
            y(r) - 4.0
        );
    }
    for (k, s) in series.iter().enumerate() {
        let c = rgb(s.strategy);
        let mut d = String::new();
        let mut prev: Option<(f64, f64)> = None;
        for &(px, py) in &s.points {
            match prev {
                None => {
                    let _ = write!(d, "M{:.1},{:.1}", x(px), y(py));
                }
                Some((_, qy)) => {
                    let _ = write!(d, " L{:.1},{:.1} L{:.1},{:.1}", x(px), y(qy), x(px), y(py));
                }
            }
            prev = Some((px, py));
        }
        if !d.is_empty() {
            let _ = writeln!(
                svg,
                r#"<path d="{d}" fill="none" stroke="{c}" stroke-width="2"/>"#
            );
        }
        let ly = y1 + BOTTOM + 14.0 + 22.0 * k as f64;
        let _ = writeln!(
            svg,
            r#"<line x1="{LEFT}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{c}" stroke-width="3"/><text x="{:.1}" y="{:.1}">{}</text>"#,
            ly - 4.0,
            LEFT + 26.0,
            ly - 4.0,
            LEFT + 32.0,
            ly,
            esc(&s.label)
        );
    }
    svg.push_str("</svg>\n");
    svg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_axis_covers_the_data_in_decades() {
        let a = Axis::new([3.0, 250.0].into_iter(), true, None);
        assert_eq!((a.lo, a.hi), (1.0, 1000.0));
        assert_eq!(a.ticks(), vec![1.0, 10.0, 100.0, 1000.0]);
        assert!((a.frac(10.0) - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn box_plot_draws_one_box_per_row_with_data() {
        let rows = vec![
            BoxRow {
                label: "biased".into(),
                strategy: Strategy::BIASED,
                values: vec![1.0, 2.0, 3.0, 4.0],
            },
            BoxRow {
                label: "uniform".into(),
                strategy: Strategy::UNIFORM,
                values: vec![],
            },
        ];
        let svg = box_plot("n", "iterations", true, &rows);
        assert_eq!(svg.matches("<rect x=").count(), 1);
        assert!(svg.contains("no runs with a plan"));
        assert!(svg.contains(&rgb(Strategy::BIASED)));
    }
}
