//! One palette for everything a recording (and its PNG) draws, documented in
//! `recordings/README.md` ("Palette"). Each role has its own colour; the
//! markers of an iteration are dark or saturated, the tree's state colours
//! pastel, so that a marker stands out from the tree under it. Rewired edges
//! and the plan are also drawn thicker than tree edges.

use crate::sampling::Strategy;
use crate::sampling::sketch::Role;

/// `x_rand`, the sample: orange.
pub const X_RAND: [u8; 4] = [240, 120, 0, 255];
/// `x_nearest`, the tree node nearest to `x_rand`: black.
pub const NEAREST: [u8; 4] = [10, 10, 10, 255];
/// The steering line from `x_nearest` toward `x_rand`: light orange, see-through.
pub const STEER: [u8; 4] = [250, 180, 120, 170];
/// `x_new`, the steered point, when it differs from `x_rand`: teal.
pub const X_NEW: [u8; 4] = [0, 150, 150, 255];
/// `q_closest`, the node S-2 chose to grow from: brown.
pub const Q_CLOSEST: [u8; 4] = [120, 60, 20, 255];
/// `x^L`, the waypoint and the line to it (S-4, S-5): magenta.
pub const TARGET: [u8; 4] = [255, 60, 200, 255];
/// The sampling areas (the S-6 wedge, the C-2 rectangle): magenta, see-through.
pub const TARGET_AREA: [u8; 4] = [255, 60, 200, 160];
/// A rewired node's old parent edge: dark red.
pub const REWIRED_OLD: [u8; 4] = [120, 0, 0, 255];
/// A rewired node's new parent edge: dark green.
pub const REWIRED_NEW: [u8; 4] = [0, 120, 40, 255];
/// Goal nodes: gold.
pub const GOAL: [u8; 4] = [255, 200, 0, 255];
/// The start: green.
pub const START: [u8; 4] = [0, 200, 110, 255];
/// Obstacles: slate blue.
pub const OBSTACLE: [u8; 4] = [70, 80, 120, 255];
/// The workspace's bounds: grey.
pub const BOUNDS: [u8; 4] = [160, 160, 160, 255];
/// A finished tree, faded behind the growing one: light grey.
pub const FINISHED_TREE: [u8; 4] = [190, 190, 190, 255];
/// The plan's prefix: navy, thick.
pub const PLAN_PREFIX: [u8; 4] = [25, 45, 150, 255];
/// The plan's suffix cycle: crimson, thick.
pub const PLAN_SUFFIX: [u8; 4] = [190, 20, 70, 255];
/// What a guidance heatmap is blended onto (the viewer draws meshes opaque):
/// white, the light theme's background (the views' background follows the
/// viewer's theme).
pub const BACKGROUND: [u8; 4] = [255, 255, 255, 255];
/// The automaton state S-3 chose as the next ones: indigo.
pub const SUCCESSOR: [u8; 4] = [90, 60, 200, 255];

/// Every role with its name, as documented (for tests and the README).
pub const ROLES: [(&str, [u8; 4]); 17] = [
    ("x_rand", X_RAND),
    ("x_nearest", NEAREST),
    ("steering line", STEER),
    ("x_new", X_NEW),
    ("q_closest", Q_CLOSEST),
    ("x^L, waypoint", TARGET),
    ("sampling area", TARGET_AREA),
    ("rewired: old edge", REWIRED_OLD),
    ("rewired: new edge", REWIRED_NEW),
    ("goal", GOAL),
    ("start", START),
    ("obstacle", OBSTACLE),
    ("bounds", BOUNDS),
    ("finished tree", FINISHED_TREE),
    ("plan prefix", PLAN_PREFIX),
    ("plan suffix", PLAN_SUFFIX),
    ("S-3 successor state", SUCCESSOR),
];

/// Every role with its name, and every strategy's colour (`strategy NAME`,
/// from the strategies' table).
pub fn named_colors() -> Vec<(String, [u8; 4])> {
    let roles = ROLES.iter().map(|(n, c)| (n.to_string(), *c));
    let strategies = Strategy::BUILTIN
        .iter()
        .map(|&s| (format!("strategy {s}"), strategy_rgba(s)));
    roles.chain(strategies).collect()
}

/// The colour of a decision's mark ([`Role`]): S-1's goal state magenta like
/// `x^L`, `q_closest` brown, S-3's states indigo, S-6's and C-2's areas a
/// lighter magenta.
pub const fn role_color(role: Role) -> [u8; 4] {
    match role {
        Role::Accepting | Role::Target => TARGET,
        Role::Closest => Q_CLOSEST,
        Role::Successor => SUCCESSOR,
        Role::Area => TARGET_AREA,
    }
}

/// A strategy's colour, the same in compare's plots, the benchmark's plots and
/// view titles: uniform grey, biased blue, NN-guided purple.
pub fn strategy_rgba(s: Strategy) -> [u8; 4] {
    let [r, g, b] = s.color();
    [r, g, b, 255]
}

/// The colour of a strategy by name (an unknown name gets a neutral grey).
pub fn strategy(name: &str) -> [u8; 4] {
    Strategy::parse(name).map_or([120, 120, 120, 255], strategy_rgba)
}

/// The colour of automaton state `q`, the same in the tree, the graph and the
/// PNG: golden-angle hues, so that neighbouring ids get well-separated colours,
/// pastel (the markers are darker).
pub fn state_color(q: usize) -> [u8; 4] {
    let h = (q as f64 * 137.507_764) % 360.0;
    let (r, g, b) = hsv(h, 0.70, 0.92);
    [r, g, b, 255]
}

/// The colour of labeled region `r`.
pub(crate) fn region_color(r: usize) -> [u8; 4] {
    let h = (r as f64 * 137.507_764 + 200.0) % 360.0;
    let (r, g, b) = hsv(h, 0.55, 0.75);
    [r, g, b, 255]
}

fn hsv(h: f64, s: f64, v: f64) -> (u8, u8, u8) {
    let c = v * s;
    let hp = h / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let to = |f: f64| ((f + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    (to(r), to(g), to(b))
}

/// The RGB distance between two colours (alpha ignored).
pub fn distance(a: [u8; 4], b: [u8; 4]) -> f64 {
    (0..3)
        .map(|i| (a[i] as f64 - b[i] as f64).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roles_are_told_apart() {
        let all = named_colors();
        for (i, (a, ca)) in all.iter().enumerate() {
            for (b, cb) in &all[i + 1..] {
                // The target and its area are one hue by design (the area is see-through).
                if [a.as_str(), b.as_str()] == ["x^L, waypoint", "sampling area"] {
                    continue;
                }
                assert!(distance(*ca, *cb) >= 45.0, "{a} and {b} look alike");
            }
        }
    }

    #[test]
    fn markers_stand_out_from_the_tree() {
        // The iteration's markers against the first 12 state colours.
        for (name, c) in [
            ("x_rand", X_RAND),
            ("x_nearest", NEAREST),
            ("x_new", X_NEW),
            ("q_closest", Q_CLOSEST),
            ("rewired old", REWIRED_OLD),
            ("rewired new", REWIRED_NEW),
        ] {
            for q in 0..12 {
                assert!(
                    distance(c, state_color(q)) >= 45.0,
                    "{name} looks like state {q}'s colour {:?}",
                    state_color(q)
                );
            }
        }
    }

    #[test]
    fn strategies_have_their_benchmark_colours() {
        assert_eq!(strategy("biased"), [31, 119, 180, 255]);
        assert_eq!(strategy("nn"), strategy_rgba(Strategy::NN));
    }
}
