//! The two guides of the biased steps side by side on one scenario: their
//! set-up, the grid guide's trees toward the regions, the cost of a
//! waypoint query, and how far the grid's heading from a free point differs
//! from the exact graph's (3,000 random free points, toward the regions in
//! turn; seeded, so the same numbers for the same build).
//!
//!   cargo run --example guide_compare -- SCENARIO.toml
use nngtl::problem::Scenario;
use nngtl::workspace::{Guide, GuideMode, Point};
use rand::{Rng, SeedableRng};
use std::time::Instant;
fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: guide_compare SCENARIO.toml");
        std::process::exit(2);
    };
    let sc = match Scenario::load(std::path::Path::new(&path)) {
        Ok(sc) => sc,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    if sc.workspace.regions.is_empty() {
        eprintln!("{path}: no regions to aim at");
        std::process::exit(1);
    }
    let ws = &sc.workspace;
    let t = Instant::now();
    let graph = Guide::new(ws, GuideMode::Graph);
    println!("graph set-up {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    let t = Instant::now();
    let grid = Guide::new(ws, GuideMode::Grid);
    println!("grid set-up {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    if let Guide::Grid(g) = &grid {
        println!(
            "grid raster of {:.3} cells blocks {:.1}% of the free area (at the default resolution {:.1}%)",
            g.cell_side(),
            100.0 * g.lost_share(),
            100.0 * nngtl::workspace::guide::GridGuide::new(ws).lost_share()
        );
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let targets: Vec<Point> = ws.regions.iter().map(|r| r.polygon.centroid()).collect();
    let geo = nngtl::workspace::Geometry::new(ws, Vec::new());
    for to in &targets {
        let t = Instant::now();
        let _ = grid.next_waypoint(&ws.start, to);
        println!(
            "grid first query (field) {:.1} ms",
            t.elapsed().as_secs_f64() * 1e3
        );
    }
    let (mut n, mut none_g, mut none_r, mut big, mut angles) = (0, 0, 0, 0, Vec::new());
    let (mut tg, mut tr) = (0.0, 0.0);
    while n < 3000 {
        let p = Point::new(
            rng.random_range(ws.min.x..ws.max.x),
            rng.random_range(ws.min.y..ws.max.y),
        );
        if !geo.is_free(&p) {
            continue;
        }
        let to = targets[n % targets.len()];
        n += 1;
        let t = Instant::now();
        let a = graph.next_waypoint(&p, &to);
        tg += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let b = grid.next_waypoint(&p, &to);
        tr += t.elapsed().as_secs_f64();
        match (a, b) {
            (Some(a), Some(b)) => {
                let (da, db) = (a - p, b - p);
                let ang = (da.y.atan2(da.x) - db.y.atan2(db.x)).abs();
                let ang = ang.min(2.0 * std::f64::consts::PI - ang).to_degrees();
                if ang > 10.0 {
                    big += 1;
                }
                angles.push(ang);
            }
            (None, Some(_)) => none_g += 1,
            (Some(_), None) => none_r += 1,
            _ => {}
        }
    }
    angles.sort_by(f64::total_cmp);
    let q = |f: f64| angles[((angles.len() - 1) as f64 * f) as usize];
    println!(
        "{n} queries: graph {:.1} us, grid {:.1} us each; heading difference median {:.2} deg, p90 {:.2}, p99 {:.2}; >10 deg {big}; none only graph {none_g}, only grid {none_r}",
        tg / n as f64 * 1e6,
        tr / n as f64 * 1e6,
        q(0.5),
        q(0.9),
        q(0.99)
    );
}
