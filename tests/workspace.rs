//! Tests of the workspace module: scenario rules, geometry edge cases, the
//! transition rule against the independent trace, the generator, the raster
//! and the visibility graph.

use nngtl::problem::{PlannerConfig, Scenario, ScenarioError};
use nngtl::workspace::generate::random_workspace;
use nngtl::workspace::raster::rasterize;
use nngtl::workspace::trace::{
    point_free, point_label, relevant_trace, segment_hits_obstacle, segment_labels,
};
use nngtl::workspace::*;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn p(x: f64, y: f64) -> Point {
    Point::new(x, y)
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
    Polygon::rectangle(p(x0, y0), p(x1, y1))
}

fn region(label: &str, poly: Polygon) -> Region {
    Region {
        label: label.to_string(),
        polygon: poly,
    }
}

// ---------------------------------------------------------------- scenarios

const GOOD: &str = r#"name = "case-study"
formula = "[]<> l1 && (!l1 U l2) && <> l3"

[workspace]
bounds = [[0.0, 0.0], [1.0, 1.0]]
start = [0.1, 0.1]

[[workspace.obstacles]]
polygon = [[0.4, 0.0], [0.6, 0.0], [0.6, 0.6], [0.4, 0.6]]

[[workspace.obstacles]]
polygon = [[0.1, 0.7], [0.3, 0.7], [0.3, 0.9], [0.1, 0.9]]

[[workspace.regions]]
label = "l1"
polygon = [[0.8, 0.1], [0.9, 0.1], [0.9, 0.2], [0.8, 0.2]]

[[workspace.regions]]
label = "l2"
polygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]

[[workspace.regions]]
label = "l3"
polygon = [[0.1, 0.4], [0.2, 0.4], [0.2, 0.5], [0.1, 0.5]]

[planner]
lambda = 0.3
"#;

/// Loads `GOOD` with `from` replaced by `to` (which must occur).
fn edited(from: &str, to: &str) -> Result<Scenario, ScenarioError> {
    assert!(GOOD.contains(from), "test bug: {from:?} not in GOOD");
    Scenario::from_toml_str(&GOOD.replacen(from, to, 1), "scenarios/x.toml")
}

/// Asserts that the edit is refused for `rule`, and that the message names
/// the file and each of `names`.
fn refused(from: &str, to: &str, rule: Rule, names: &[&str]) -> String {
    let err = edited(from, to).expect_err("scenario should be refused");
    let msg = err.to_string();
    assert_eq!(err.rule(), Some(rule), "wrong rule in: {msg}");
    assert!(msg.starts_with("scenarios/x.toml"), "no file in: {msg}");
    assert!(msg.contains(rule.describe()), "rule not named in: {msg}");
    for n in names {
        assert!(msg.contains(n), "{n:?} not named in: {msg}");
    }
    msg
}

#[test]
fn good_scenario_loads() {
    let s = Scenario::from_toml_str(GOOD, "scenarios/x.toml").unwrap();
    assert_eq!(s.name, "case-study");
    assert_eq!(s.workspace.obstacles.len(), 2);
    assert_eq!(s.workspace.regions[2].label, "l3");
    assert_eq!(s.planner.lambda, 0.3);
    assert_eq!(
        s.planner.max_iterations,
        PlannerConfig::default().max_iterations
    );
    assert_eq!(s.source, GOOD);
    assert_eq!(s.origin, "scenarios/x.toml");
}

#[test]
fn name_defaults_to_file_stem_and_load_reads_files() {
    let dir = std::env::temp_dir().join(format!("nngtl-ws-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("my-case.toml");
    let text = GOOD.replacen("name = \"case-study\"\n", "", 1);
    std::fs::write(&path, &text).unwrap();
    let s = Scenario::load(&path).unwrap();
    assert_eq!(s.name, "my-case");
    assert_eq!(s.source, text);
    assert_eq!(s.origin, path.display().to_string());
    let missing = dir.join("nope.toml");
    let err = Scenario::load(&missing).unwrap_err();
    assert!(matches!(err, ScenarioError::Io { .. }));
    assert!(err.to_string().contains("nope.toml"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
    let s = Scenario::from_toml_str(&text, "<string>").unwrap();
    assert_eq!(s.name, "unnamed");
}

#[test]
fn integer_coordinates_are_accepted() {
    let s = edited(
        "bounds = [[0.0, 0.0], [1.0, 1.0]]",
        "bounds = [[0, 0], [1, 1]]",
    )
    .unwrap();
    assert_eq!(s.workspace.max, p(1.0, 1.0));
}

#[test]
fn toml_syntax_error_has_line_and_column() {
    let err = edited("start = [0.1, 0.1]", "start = [0.1 0.1]").unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(
            err,
            ScenarioError::Toml {
                line_column: Some((6, _)),
                ..
            }
        ),
        "{msg}"
    );
    assert!(msg.starts_with("scenarios/x.toml:6:"), "{msg}");
}

#[test]
fn unknown_and_missing_keys_are_refused_with_position() {
    let err = edited("label = \"l2\"", "label = \"l2\"\ncolour = \"red\"").unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("colour") && msg.starts_with("scenarios/x.toml:"),
        "{msg}"
    );
    let err = edited("lambda = 0.3", "lambda = 0.3\nlamda = 0.1").unwrap_err();
    assert!(err.to_string().contains("lamda"), "{err}");
    let err = edited("formula = \"[]<> l1 && (!l1 U l2) && <> l3\"\n", "").unwrap_err();
    assert!(err.to_string().contains("formula"), "{err}");
    let err = edited("start = [0.1, 0.1]\n", "").unwrap_err();
    assert!(err.to_string().contains("start"), "{err}");
}

#[test]
fn rule_formula_present() {
    refused(
        "formula = \"[]<> l1 && (!l1 U l2) && <> l3\"",
        "formula = \"  \"",
        Rule::FormulaPresent,
        &["formula"],
    );
}

#[test]
fn rule_finite_coordinates() {
    refused(
        "start = [0.1, 0.1]",
        "start = [nan, 0.1]",
        Rule::FiniteCoordinates,
        &["start"],
    );
    refused(
        "[0.9, 0.8], [0.9, 0.9]",
        "[inf, 0.8], [0.9, 0.9]",
        Rule::FiniteCoordinates,
        &["region 1 (l2)", "vertex 1"],
    );
}

#[test]
fn rule_bounds_well_formed() {
    refused(
        "bounds = [[0.0, 0.0], [1.0, 1.0]]",
        "bounds = [[1.0, 0.0], [1.0, 1.0]]",
        Rule::BoundsWellFormed,
        &["bounds"],
    );
    refused(
        "bounds = [[0.0, 0.0], [1.0, 1.0]]",
        "bounds = [[0.0, 1.0], [1.0, 0.0]]",
        Rule::BoundsWellFormed,
        &["bounds"],
    );
}

#[test]
fn rule_enough_vertices() {
    refused(
        "polygon = [[0.1, 0.7], [0.3, 0.7], [0.3, 0.9], [0.1, 0.9]]",
        "polygon = [[0.1, 0.7], [0.3, 0.7]]",
        Rule::EnoughVertices,
        &["obstacle 1", "line 11"],
    );
}

#[test]
fn rule_simple_polygon_crossing_edges() {
    let msg = refused(
        "polygon = [[0.1, 0.7], [0.3, 0.7], [0.3, 0.9], [0.1, 0.9]]",
        "polygon = [[0.1, 0.7], [0.3, 0.9], [0.3, 0.7], [0.1, 0.9]]",
        Rule::SimplePolygon,
        &["obstacle 1", "edges 0 and 2"],
    );
    assert!(
        msg.contains("scenarios/x.toml: obstacle 1 (line 11): polygon is not simple"),
        "{msg}"
    );
}

#[test]
fn rule_simple_polygon_degenerate() {
    // Zero area.
    refused(
        "polygon = [[0.1, 0.7], [0.3, 0.7], [0.3, 0.9], [0.1, 0.9]]",
        "polygon = [[0.1, 0.7], [0.2, 0.7], [0.3, 0.7]]",
        Rule::SimplePolygon,
        &["obstacle 1", "zero area"],
    );
    // A repeated vertex.
    refused(
        "polygon = [[0.8, 0.1], [0.9, 0.1], [0.9, 0.2], [0.8, 0.2]]",
        "polygon = [[0.8, 0.1], [0.9, 0.1], [0.9, 0.1], [0.9, 0.2], [0.8, 0.2]]",
        Rule::SimplePolygon,
        &["region 0 (l1)", "vertex 2 repeats vertex 1"],
    );
    // A spike: adjacent edges folding back over each other.
    refused(
        "polygon = [[0.8, 0.1], [0.9, 0.1], [0.9, 0.2], [0.8, 0.2]]",
        "polygon = [[0.8, 0.1], [0.9, 0.1], [0.85, 0.1], [0.9, 0.2], [0.8, 0.2]]",
        Rule::SimplePolygon,
        &["region 0 (l1)", "edges 0 and 1 overlap"],
    );
    // A vertex touching a non-adjacent edge.
    refused(
        "polygon = [[0.1, 0.7], [0.3, 0.7], [0.3, 0.9], [0.1, 0.9]]",
        "polygon = [[0.1, 0.7], [0.3, 0.7], [0.3, 0.9], [0.2, 0.7], [0.1, 0.9]]",
        Rule::SimplePolygon,
        &["obstacle 1", "intersect"],
    );
}

#[test]
fn rule_polygon_in_bounds() {
    refused(
        "polygon = [[0.8, 0.1], [0.9, 0.1], [0.9, 0.2], [0.8, 0.2]]",
        "polygon = [[0.8, 0.1], [1.1, 0.1], [0.9, 0.2], [0.8, 0.2]]",
        Rule::PolygonInBounds,
        &["region 0 (l1)", "vertex 1", "(1.1, 0.1)"],
    );
    refused(
        "[0.4, 0.0], [0.6, 0.0]",
        "[0.4, -0.1], [0.6, 0.0]",
        Rule::PolygonInBounds,
        &["obstacle 0", "line 8"],
    );
}

#[test]
fn rule_label_is_identifier() {
    refused(
        "label = \"l3\"",
        "label = \"3l\"",
        Rule::LabelIsIdentifier,
        &["region 2", "\"3l\""],
    );
    refused(
        "label = \"l3\"",
        "label = \"l 3\"",
        Rule::LabelIsIdentifier,
        &["region 2"],
    );
    refused(
        "label = \"l3\"",
        "label = \"true\"",
        Rule::LabelIsIdentifier,
        &["region 2"],
    );
    refused(
        "label = \"l3\"",
        "label = \"\"",
        Rule::LabelIsIdentifier,
        &["region 2"],
    );
    assert!(edited("label = \"l3\"", "label = \"_room_3\"").is_ok());
}

#[test]
fn rule_unique_labels() {
    refused(
        "label = \"l3\"",
        "label = \"l1\"",
        Rule::UniqueLabels,
        &["region 2 (l1)", "region 0", "line 22"],
    );
}

#[test]
fn rule_regions_disjoint() {
    // Overlapping.
    refused(
        "polygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]",
        "polygon = [[0.85, 0.15], [0.95, 0.15], [0.95, 0.25], [0.85, 0.25]]",
        Rule::RegionsDisjoint,
        &["region 0 (l1)", "region 1 (l2)"],
    );
    // Sharing an edge.
    refused(
        "polygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]",
        "polygon = [[0.8, 0.2], [0.9, 0.2], [0.9, 0.3], [0.8, 0.3]]",
        Rule::RegionsDisjoint,
        &["region 0 (l1)", "region 1 (l2)"],
    );
    // Touching at one corner.
    refused(
        "polygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]",
        "polygon = [[0.9, 0.2], [1.0, 0.2], [1.0, 0.3], [0.9, 0.3]]",
        Rule::RegionsDisjoint,
        &["region 0 (l1)", "region 1 (l2)"],
    );
    // One inside the other.
    refused(
        "polygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]",
        "polygon = [[0.82, 0.12], [0.88, 0.12], [0.88, 0.18], [0.82, 0.18]]",
        Rule::RegionsDisjoint,
        &["region 0 (l1)", "region 1 (l2)"],
    );
}

#[test]
fn rule_regions_clear_of_obstacles() {
    // Crossing into the obstacle.
    refused(
        "polygon = [[0.1, 0.4], [0.2, 0.4], [0.2, 0.5], [0.1, 0.5]]",
        "polygon = [[0.35, 0.4], [0.45, 0.4], [0.45, 0.5], [0.35, 0.5]]",
        Rule::RegionsClearOfObstacles,
        &["region 2 (l3)", "obstacle 0"],
    );
    // Wholly inside the obstacle.
    refused(
        "polygon = [[0.1, 0.4], [0.2, 0.4], [0.2, 0.5], [0.1, 0.5]]",
        "polygon = [[0.45, 0.4], [0.55, 0.4], [0.55, 0.5], [0.45, 0.5]]",
        Rule::RegionsClearOfObstacles,
        &["region 2 (l3)", "obstacle 0"],
    );
    // Equal to the obstacle.
    refused(
        "polygon = [[0.1, 0.4], [0.2, 0.4], [0.2, 0.5], [0.1, 0.5]]",
        "polygon = [[0.1, 0.7], [0.3, 0.7], [0.3, 0.9], [0.1, 0.9]]",
        Rule::RegionsClearOfObstacles,
        &["region 2 (l3)", "obstacle 1"],
    );
    // Containing the obstacle.
    refused(
        "polygon = [[0.1, 0.4], [0.2, 0.4], [0.2, 0.5], [0.1, 0.5]]",
        "polygon = [[0.05, 0.65], [0.35, 0.65], [0.35, 0.95], [0.05, 0.95]]",
        Rule::RegionsClearOfObstacles,
        &["region 2 (l3)", "obstacle 1"],
    );
    // Touching the obstacle's boundary (edge, corner) is fine.
    assert!(
        edited(
            "polygon = [[0.1, 0.4], [0.2, 0.4], [0.2, 0.5], [0.1, 0.5]]",
            "polygon = [[0.3, 0.4], [0.4, 0.4], [0.4, 0.5], [0.3, 0.5]]",
        )
        .is_ok()
    );
    assert!(
        edited(
            "polygon = [[0.1, 0.4], [0.2, 0.4], [0.2, 0.5], [0.1, 0.5]]",
            "polygon = [[0.3, 0.6], [0.4, 0.6], [0.4, 0.7], [0.3, 0.7]]",
        )
        .is_ok()
    );
}

#[test]
fn rule_start_in_bounds() {
    refused(
        "start = [0.1, 0.1]",
        "start = [1.5, 0.1]",
        Rule::StartInBounds,
        &["start", "(1.5, 0.1)"],
    );
}

#[test]
fn rule_start_free() {
    refused(
        "start = [0.1, 0.1]",
        "start = [0.5, 0.3]",
        Rule::StartFree,
        &["start", "obstacle 0"],
    );
    // On an obstacle's boundary, or in a region, is fine.
    assert!(edited("start = [0.1, 0.1]", "start = [0.4, 0.3]").is_ok());
    assert!(edited("start = [0.1, 0.1]", "start = [0.85, 0.15]").is_ok());
}

#[test]
fn propositions_must_be_backed_unless_allowed() {
    let s = Scenario::from_toml_str(GOOD, "scenarios/x.toml").unwrap();
    let props: Vec<String> = ["l1", "l2"].iter().map(|x| x.to_string()).collect();
    // l3 unused by the formula is fine.
    s.check_propositions(&props).unwrap();
    let props: Vec<String> = ["l1", "l8", "l9", "l8"]
        .iter()
        .map(|x| x.to_string())
        .collect();
    let err = s.check_propositions(&props).unwrap_err();
    let msg = err.to_string();
    assert_eq!(err.rule(), Some(Rule::PropositionsBacked));
    assert!(
        msg.contains("`l8`") && msg.contains("`l9`") && msg.contains("scenarios/x.toml"),
        "{msg}"
    );
    assert!(s.check_propositions_with(&props, true).is_ok());
    assert_eq!(s.unbacked_propositions(&props), vec!["l8", "l9"]);
    assert_eq!(s.workspace.relevant(&props), vec![true, false, false]);
}

#[test]
fn toml_round_trip() {
    let s = Scenario::from_toml_str(GOOD, "scenarios/x.toml").unwrap();
    let text = s.to_toml();
    let back = Scenario::from_toml_str(&text, "scenarios/x.toml").unwrap();
    assert_eq!(back.name, s.name);
    assert_eq!(back.formula, s.formula);
    assert_eq!(back.workspace, s.workspace);
    assert_eq!(back.planner, s.planner);
    assert_eq!(back.to_toml(), text);
    // Generated workspaces (coordinates k/200) round-trip bit for bit.
    for seed in 0..20 {
        let ws = random_workspace(&mut ChaCha8Rng::seed_from_u64(seed));
        let s = Scenario::new("gen", "F l1", ws.clone(), PlannerConfig::default());
        s.validate().unwrap();
        let back = Scenario::from_toml_str(&s.source, "<string>").unwrap();
        assert_eq!(back.workspace, ws);
        assert_eq!(back.name, "gen");
    }
}

// ---------------------------------------------------------------- geometry

/// Obstacle O = [0.25, 0.5]^2 (plus O2 = [0.5, 0.75] x [0.25, 0.375]
/// sharing O's right edge partly); regions A = [0.625, 0.75] x [0.5, 0.625],
/// B = [0.625, 0.75] x [0.75, 0.875], C irrelevant = [0.0625, 0.125] x
/// [0.75, 0.875], L (nonconvex L shape) in the lower left.
fn edge_ws() -> Workspace {
    Workspace {
        min: p(0.0, 0.0),
        max: p(1.0, 1.0),
        start: p(0.6875, 0.5625),
        obstacles: vec![rect(0.25, 0.25, 0.5, 0.5), rect(0.5, 0.25, 0.75, 0.375)],
        regions: vec![
            region("a", rect(0.625, 0.5, 0.75, 0.625)),
            region("b", rect(0.625, 0.75, 0.75, 0.875)),
            region("c", rect(0.0625, 0.75, 0.125, 0.875)),
            // L: (0,0)-(0.125,0)-(0.125,0.0625)-(0.0625,0.0625)-(0.0625,0.125)-(0,0.125)
            region(
                "l",
                Polygon::from_coords(&[
                    [0.0, 0.0],
                    [0.125, 0.0],
                    [0.125, 0.0625],
                    [0.0625, 0.0625],
                    [0.0625, 0.125],
                    [0.0, 0.125],
                ]),
            ),
        ],
    }
}

fn geo() -> (Workspace, Geometry) {
    let ws = edge_ws();
    ws.validate().unwrap();
    let g = Geometry::new(&ws, vec![true, true, false, true]);
    (ws, g)
}

/// segment_ok, checked against the independent trace as well.
fn ok(ws: &Workspace, g: &Geometry, a: (f64, f64), b: (f64, f64)) -> bool {
    let (a, b) = (p(a.0, a.1), p(b.0, b.1));
    let r = g.segment_ok(&a, &b);
    let r2 = g.segment_ok(&b, &a);
    assert_eq!(r, r2, "segment_ok not symmetric for {a} {b}");
    assert_eq!(
        r,
        independent_ok(ws, g.relevant(), &a, &b),
        "trace disagrees for {a} -> {b}"
    );
    r
}

fn independent_ok(ws: &Workspace, relevant: &[bool], a: &Point, b: &Point) -> bool {
    let inb = |q: &Point| ws.in_bounds(q);
    inb(a)
        && inb(b)
        && !segment_hits_obstacle(ws, a, b)
        && relevant_trace(&segment_labels(ws, a, b), relevant).len() <= 2
}

#[test]
fn region_at_and_is_free_boundaries() {
    let (ws, g) = geo();
    assert_eq!(ws.region_at(&p(0.7, 0.55)), Some(0));
    assert_eq!(ws.region_at(&p(0.625, 0.55)), Some(0)); // edge
    assert_eq!(ws.region_at(&p(0.75, 0.625)), Some(0)); // corner
    assert_eq!(ws.region_at(&p(0.76, 0.55)), None);
    assert_eq!(ws.region_at(&p(0.09375, 0.09375)), None); // in the L's notch
    assert_eq!(ws.region_at(&p(0.0625, 0.09375)), Some(3)); // on the notch edge
    assert_eq!(g.region_at(&p(0.0625, 0.09375)), Some(3));
    assert_eq!(g.relevant_region_at(&p(0.1, 0.8)), None); // c is irrelevant
    assert_eq!(g.region_at(&p(0.1, 0.8)), Some(2));
    assert!(ws.is_free(&p(0.25, 0.3))); // obstacle edge
    assert!(ws.is_free(&p(0.25, 0.25))); // obstacle corner
    assert!(!ws.is_free(&p(0.3, 0.3)));
    assert!(ws.is_free(&p(0.5, 0.3))); // shared edge of the two obstacles
    assert!(!ws.is_free(&p(1.1, 0.3)));
    assert!(ws.is_free(&p(1.0, 1.0)));
    assert_eq!(g.is_free(&p(0.3, 0.3)), ws.is_free(&p(0.3, 0.3)));
    assert_eq!(ws.width(), 1.0);
}

#[test]
fn transitions_between_labels() {
    let (ws, g) = geo();
    // free -> free passing through region a: two changes.
    assert!(!ok(&ws, &g, (0.6, 0.5625), (0.8, 0.5625)));
    // free -> a, a -> free, inside a.
    assert!(ok(&ws, &g, (0.6, 0.5625), (0.6875, 0.5625)));
    assert!(ok(&ws, &g, (0.6875, 0.5625), (0.9, 0.5625)));
    assert!(ok(&ws, &g, (0.65, 0.55), (0.7, 0.6)));
    // a -> b directly: a, none, b.
    assert!(!ok(&ws, &g, (0.6875, 0.5625), (0.6875, 0.8125)));
    // Through the irrelevant region c: fine.
    assert!(ok(&ws, &g, (0.0, 0.8), (0.2, 0.8)));
    // Start inside a region, leaving it.
    assert!(ok(&ws, &g, (ws.start.x, ws.start.y), (0.9, 0.9)));
    assert_eq!(g.relevant_region_at(&ws.start), Some(0));
}

#[test]
fn transitions_along_region_edges_and_corners() {
    let (ws, g) = geo();
    // Sliding along a's bottom edge from free to free: enters and leaves.
    assert!(!ok(&ws, &g, (0.5625, 0.5), (0.875, 0.5)));
    // Along the edge from free, ending on it: free -> a.
    assert!(ok(&ws, &g, (0.875, 0.5), (0.6875, 0.5)));
    // Starting on the edge, sliding off it: a -> free.
    assert!(ok(&ws, &g, (0.6875, 0.5), (0.875, 0.5)));
    // Whole segment on the edge: stays in a.
    assert!(ok(&ws, &g, (0.6875, 0.5), (0.75, 0.5)));
    // Touching a's corner (0.75, 0.625) at one point, diagonally: enters a.
    assert!(!ok(&ws, &g, (0.6875, 0.6875), (0.8125, 0.5625)));
    // Ending exactly on that corner: free -> a.
    assert!(ok(&ws, &g, (0.875, 0.75), (0.75, 0.625)));
    // From outside through the corner into a's interior: none, a.
    assert!(ok(&ws, &g, (0.8125, 0.6875), (0.6875, 0.5625)));
    // ... and on through the opposite corner: none, a, none.
    assert!(!ok(&ws, &g, (0.8125, 0.6875), (0.5, 0.375)));
    // From the corner across a and out through the opposite corner: a, none.
    assert!(ok(&ws, &g, (0.75, 0.625), (0.5, 0.375)));
    // Endpoint on the boundary, going outward or inward.
    assert!(ok(&ws, &g, (0.625, 0.5625), (0.5625, 0.5625)));
    assert!(ok(&ws, &g, (0.625, 0.5625), (0.7, 0.5625)));
    // From a's edge straight across a and out: a, none.
    assert!(ok(&ws, &g, (0.625, 0.5625), (0.9, 0.5625)));
}

#[test]
fn transitions_in_nonconvex_region() {
    let (ws, g) = geo();
    // Both ends in the L's arms, segment across the notch (outside): L, none, L.
    assert!(!ok(&ws, &g, (0.109375, 0.03125), (0.03125, 0.109375)));
    // The same through the reflex corner exactly: stays in the closed L.
    assert!(ok(&ws, &g, (0.09375, 0.03125), (0.03125, 0.09375)));
    // ... but a segment hugging the reflex corner stays in the closed L.
    assert!(ok(&ws, &g, (0.125, 0.0625), (0.0625, 0.0625)));
    assert!(ok(&ws, &g, (0.09375, 0.03125), (0.0625, 0.0625)));
    assert!(ok(&ws, &g, (0.125, 0.0), (0.0, 0.125)));
    assert!(!ok(&ws, &g, (0.09375, 0.03125), (0.03125, 0.125)));
    // Through the reflex corner from one arm out via the notch: L, none.
    assert!(ok(&ws, &g, (0.03125, 0.03125), (0.09375, 0.09375)));
    // From the notch (free) through the reflex corner into the L: none, L.
    assert!(ok(&ws, &g, (0.09375, 0.09375), (0.03125, 0.03125)));
    // From outside, into the notch edge, through the L's body: none, L... and back out.
    assert!(!ok(&ws, &g, (0.09375, 0.09375), (0.03125, 0.15625)));
    // From one arm, out across the notch, ending on the other arm's edge.
    assert!(!ok(&ws, &g, (0.09375, 0.03125), (0.0625, 0.09375)));
}

#[test]
fn transitions_at_obstacles() {
    let (ws, g) = geo();
    // Touching a corner of O from outside (diagonal through (0.25, 0.5)).
    assert!(ok(&ws, &g, (0.125, 0.375), (0.375, 0.625)));
    // Sliding along O's left edge beyond both corners.
    assert!(ok(&ws, &g, (0.25, 0.125), (0.25, 0.5625)));
    // Along the top edge of O and O2 ... and along their shared edge (each
    // obstacle is its own open set, the shared edge is free).
    assert!(ok(&ws, &g, (0.125, 0.5), (0.5, 0.5)));
    assert!(ok(&ws, &g, (0.5, 0.25), (0.5, 0.375)));
    // Through a corner into the interior.
    assert!(!ok(&ws, &g, (0.125, 0.125), (0.3125, 0.3125)));
    // Diagonal of O, corner to corner.
    assert!(!ok(&ws, &g, (0.25, 0.25), (0.5, 0.5)));
    // Crossing O.
    assert!(!ok(&ws, &g, (0.125, 0.375), (0.625, 0.4375)));
    // Ending on O's boundary from outside; starting at a corner going out.
    assert!(ok(&ws, &g, (0.125, 0.375), (0.25, 0.375)));
    assert!(ok(&ws, &g, (0.25, 0.25), (0.125, 0.125)));
    // Endpoint inside an obstacle.
    assert!(!ok(&ws, &g, (0.125, 0.375), (0.3, 0.375)));
    // Leaving the bounds.
    assert!(!g.segment_ok(&p(0.9, 0.9), &p(1.1, 0.9)));
    // Zero-length moves.
    assert!(ok(&ws, &g, (0.9, 0.9), (0.9, 0.9)));
    assert!(!ok(&ws, &g, (0.3, 0.3), (0.3, 0.3)));
}

#[test]
fn trace_sequences() {
    let ws = edge_ws();
    let l = |a: (f64, f64), b: (f64, f64)| segment_labels(&ws, &p(a.0, a.1), &p(b.0, b.1));
    assert_eq!(l((0.6, 0.5625), (0.8, 0.5625)), vec![None, Some(0), None]);
    assert_eq!(
        l((0.6875, 0.5625), (0.6875, 0.8125)),
        vec![Some(0), None, Some(1)]
    );
    assert_eq!(l((0.5625, 0.5), (0.875, 0.5)), vec![None, Some(0), None]);
    assert_eq!(
        l((0.6875, 0.6875), (0.8125, 0.5625)),
        vec![None, Some(0), None]
    );
    assert_eq!(l((0.65, 0.55), (0.7, 0.6)), vec![Some(0)]);
    assert_eq!(
        l((0.0, 0.8), (1.0, 0.8)),
        vec![None, Some(2), None, Some(1), None]
    );
    assert_eq!(
        l((0.109375, 0.03125), (0.03125, 0.109375)),
        vec![Some(3), None, Some(3)]
    );
    assert_eq!(l((0.09375, 0.03125), (0.03125, 0.09375)), vec![Some(3)]);
    assert_eq!(l((0.2, 0.2), (0.2, 0.2)), vec![None]);
    assert!(segment_hits_obstacle(
        &ws,
        &p(0.125, 0.125),
        &p(0.3125, 0.3125)
    ));
    assert!(!segment_hits_obstacle(
        &ws,
        &p(0.125, 0.375),
        &p(0.375, 0.625)
    ));
    assert!(!segment_hits_obstacle(&ws, &p(0.5, 0.25), &p(0.5, 0.375)));
    assert!(segment_hits_obstacle(&ws, &p(0.3, 0.3), &p(0.3, 0.3)));
    for q in [
        p(0.25, 0.3),
        p(0.25, 0.25),
        p(0.3, 0.3),
        p(0.5, 0.3),
        p(1.1, 0.3),
        p(1.0, 1.0),
    ] {
        assert_eq!(point_free(&ws, &q), ws.is_free(&q), "{q}");
    }
    for q in [
        p(0.7, 0.55),
        p(0.625, 0.55),
        p(0.75, 0.625),
        p(0.09375, 0.09375),
        p(0.0625, 0.09375),
    ] {
        assert_eq!(point_label(&ws, &q), ws.region_at(&q), "{q}");
    }
}

// ------------------------------------------- transition rule vs the trace

/// A workspace on the 1/16 lattice (so the trace's plain arithmetic is
/// exact): random rectangles and triangles as obstacles, one region per
/// quadrant (rectangle, L shape or triangle), many exact contacts.
fn lattice_ws(rng: &mut ChaCha8Rng) -> Workspace {
    let q = |k: i32| k as f64 / 16.0;
    let mut obstacles = Vec::new();
    for _ in 0..rng.random_range(0..=3) {
        if rng.random_bool(0.5) {
            let (x0, y0) = (rng.random_range(0..15), rng.random_range(0..15));
            let (x1, y1) = (rng.random_range(x0 + 1..=16), rng.random_range(y0 + 1..=16));
            obstacles.push(rect(q(x0), q(y0), q(x1), q(y1)));
        } else {
            loop {
                let v: Vec<[f64; 2]> = (0..3)
                    .map(|_| [q(rng.random_range(0..=16)), q(rng.random_range(0..=16))])
                    .collect();
                let poly = Polygon::from_coords(&v);
                if validate::check_simple(&poly).is_ok() {
                    obstacles.push(poly);
                    break;
                }
            }
        }
    }
    let mut regions = Vec::new();
    for (k, (ox, oy)) in [(0, 0), (8, 0), (0, 8), (8, 8)].into_iter().enumerate() {
        // Each region stays within [o+1, o+7] of its quadrant: disjoint.
        let (x0, y0) = (ox + rng.random_range(1..4), oy + rng.random_range(1..4));
        let (x1, y1) = (
            x0 + rng.random_range(2..=7 - (x0 - ox)),
            y0 + rng.random_range(2..=7 - (y0 - oy)),
        );
        let poly = match rng.random_range(0..3) {
            0 => rect(q(x0), q(y0), q(x1), q(y1)),
            1 => {
                let (mx, my) = (rng.random_range(x0 + 1..x1), rng.random_range(y0 + 1..y1));
                Polygon::from_coords(&[
                    [q(x0), q(y0)],
                    [q(x1), q(y0)],
                    [q(x1), q(my)],
                    [q(mx), q(my)],
                    [q(mx), q(y1)],
                    [q(x0), q(y1)],
                ])
            }
            _ => Polygon::from_coords(&[[q(x0), q(y0)], [q(x1), q(y0)], [q(x0), q(y1)]]),
        };
        regions.push(region(&format!("r{k}"), poly));
    }
    Workspace {
        min: p(0.0, 0.0),
        max: p(1.0, 1.0),
        start: p(0.0, 0.0),
        obstacles,
        regions,
    }
}

fn lattice_point(rng: &mut ChaCha8Rng) -> Point {
    // 1/32 lattice: hits vertices, edges and edge midpoints.
    p(
        rng.random_range(0..=32) as f64 / 32.0,
        rng.random_range(0..=32) as f64 / 32.0,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    /// On lattice workspaces (exact arithmetic, many touching and collinear
    /// configurations), segment_ok == no obstacle hit && at most one change
    /// of the relevant label, on every segment tried.
    #[test]
    fn transition_rule_agrees_with_trace_on_lattice(seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let ws = lattice_ws(&mut rng);
        let relevant: Vec<bool> = (0..ws.regions.len()).map(|_| rng.random_bool(0.75)).collect();
        let g = Geometry::new(&ws, relevant.clone());
        for _ in 0..200 {
            let a = lattice_point(&mut rng);
            let b = if rng.random_bool(0.2) {
                // Along a lattice line through a.
                if rng.random_bool(0.5) { p(a.x, lattice_point(&mut rng).y) } else { p(lattice_point(&mut rng).x, a.y) }
            } else {
                lattice_point(&mut rng)
            };
            let expect = independent_ok(&ws, &relevant, &a, &b);
            prop_assert_eq!(g.segment_ok(&a, &b), expect, "segment {} -> {} in {:?}", a, b, ws);
            prop_assert_eq!(g.segment_free(&a, &b), !segment_hits_obstacle(&ws, &a, &b));
            prop_assert_eq!(ws.is_free(&a), point_free(&ws, &a));
            prop_assert_eq!(ws.region_at(&a), point_label(&ws, &a));
            prop_assert_eq!(g.region_at(&a), ws.region_at(&a));
        }
    }

    /// On generated workspaces with random (and edge-aligned) segments.
    #[test]
    fn transition_rule_agrees_with_trace_on_generated(seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let ws = random_workspace(&mut rng);
        let relevant: Vec<bool> = (0..ws.regions.len()).map(|_| rng.random_bool(0.6)).collect();
        let g = Geometry::new(&ws, relevant.clone());
        // Lines of the generated shapes, to make edge-aligned segments.
        let xs: Vec<f64> = ws.regions.iter().flat_map(|r| r.polygon.vertices.iter().map(|v| v.x))
            .chain(ws.obstacles.iter().flat_map(|o| o.vertices.iter().map(|v| v.x))).collect();
        let ys: Vec<f64> = ws.regions.iter().flat_map(|r| r.polygon.vertices.iter().map(|v| v.y))
            .chain(ws.obstacles.iter().flat_map(|o| o.vertices.iter().map(|v| v.y))).collect();
        for k in 0..200 {
            let a = p(rng.random(), rng.random());
            let b = match k % 4 {
                0 => p(a.x, rng.random()),
                1 => {
                    let y = ys[rng.random_range(0..ys.len())];
                    let a2 = p(a.x, y);
                    let b = p(rng.random(), y);
                    prop_assert_eq!(g.segment_ok(&a2, &b), independent_ok(&ws, &relevant, &a2, &b));
                    b
                }
                2 => {
                    let x = xs[rng.random_range(0..xs.len())];
                    p(x, rng.random())
                }
                _ => {
                    // Short segments near a region, like the planner's.
                    let c = ws.regions[rng.random_range(0..ws.regions.len())].polygon.centroid();
                    p((c.x + rng.random_range(-0.03..0.03)).clamp(0.0, 1.0), (c.y + rng.random_range(-0.03..0.03)).clamp(0.0, 1.0))
                }
            };
            let expect = independent_ok(&ws, &relevant, &a, &b);
            prop_assert_eq!(g.segment_ok(&a, &b), expect, "segment {} -> {}", a, b);
        }
    }
}

// ---------------------------------------------------------------- generator

#[test]
fn generator_is_deterministic() {
    for seed in [0u64, 1, 42, 12345] {
        let a = random_workspace(&mut ChaCha8Rng::seed_from_u64(seed));
        let b = random_workspace(&mut ChaCha8Rng::seed_from_u64(seed));
        assert_eq!(a, b);
    }
    let a = random_workspace(&mut ChaCha8Rng::seed_from_u64(1));
    let b = random_workspace(&mut ChaCha8Rng::seed_from_u64(2));
    assert_ne!(a, b);
}

#[test]
fn generated_workspaces_are_valid_on_1000_seeds() {
    for seed in 0..1000u64 {
        let ws = random_workspace(&mut ChaCha8Rng::seed_from_u64(seed));
        if let Err(v) = ws.validate() {
            panic!("seed {seed}: {v}");
        }
        assert_eq!(ws.obstacles.len(), 2);
        assert_eq!(ws.regions.len(), 7);
        for (i, r) in ws.regions.iter().enumerate() {
            assert_eq!(r.label, format!("l{}", i + 1));
            let bb = r.polygon.aabb();
            assert!(((bb.max.x - bb.min.x) * 200.0 - 3.0).abs() < 1e-9);
            assert!(((bb.max.y - bb.min.y) * 200.0 - 3.0).abs() < 1e-9);
        }
        let cells = |o: &Polygon| {
            let bb = o.aabb();
            (
                ((bb.max.x - bb.min.x) * 200.0).round() as i64,
                ((bb.max.y - bb.min.y) * 200.0).round() as i64,
            )
        };
        let (w0, h0) = cells(&ws.obstacles[0]);
        let (w1, h1) = cells(&ws.obstacles[1]);
        assert!(
            (60..=80).contains(&w0) && (20..=40).contains(&h0),
            "{w0}x{h0}"
        );
        assert!(
            (20..=40).contains(&w1) && (60..=80).contains(&h1),
            "{w1}x{h1}"
        );
        assert!(ws.is_free(&ws.start));
    }
}

#[test]
fn sample_free_is_free_and_deterministic() {
    let ws = random_workspace(&mut ChaCha8Rng::seed_from_u64(3));
    let mut r1 = ChaCha8Rng::seed_from_u64(9);
    let mut r2 = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..1000 {
        let a = ws.sample_free(&mut r1);
        assert!(ws.is_free(&a));
        assert_eq!(a, ws.sample_free(&mut r2));
    }
}

// ---------------------------------------------------------------- raster

#[test]
fn raster_convention_row_zero_is_top() {
    let ws = Workspace {
        min: p(0.0, 0.0),
        max: p(1.0, 1.0),
        start: p(0.9, 0.1),
        // Obstacle in the top-left quarter, region in the bottom-right.
        obstacles: vec![rect(0.0, 0.5, 0.5, 1.0)],
        regions: vec![region("l1", rect(0.75, 0.0, 1.0, 0.25))],
    };
    let r = rasterize(&ws, 4);
    assert_eq!(r.get(0, 0), Some(Cell::Obstacle));
    assert_eq!(r.get(1, 1), Some(Cell::Obstacle));
    assert_eq!(r.get(2, 0), Some(Cell::Free));
    assert_eq!(r.get(3, 3), Some(Cell::Region(0)));
    assert_eq!(r.get(0, 3), Some(Cell::Free));
    assert_eq!(r.get(4, 0), None);
    assert_eq!(r.counts(), (11, 4, 1));
    assert_eq!(r.cell_of(&p(0.1, 0.9)), Some((0, 0)));
    assert_eq!(r.cell_of(&p(1.0, 0.0)), Some((3, 3)));
    assert_eq!(r.cell_of(&p(1.1, 0.0)), None);
    assert_eq!(r.center(0, 0), p(0.125, 0.875));
    for row in 0..4 {
        for col in 0..4 {
            assert_eq!(r.cell_of(&r.center(row, col)), Some((row, col)));
        }
    }
}

#[test]
fn raster_reproduces_generator_grid() {
    for seed in 0..10u64 {
        let ws = random_workspace(&mut ChaCha8Rng::seed_from_u64(seed));
        let r = rasterize(&ws, 200);
        let (_, obstacle, labeled) = r.counts();
        assert_eq!(labeled, 7 * 9, "seed {seed}");
        let area = |o: &Polygon| (o.signed_area().abs() * 40000.0).round() as usize;
        let a0 = ws.obstacles[0].aabb();
        let a1 = ws.obstacles[1].aabb();
        let ix = (a0.max.x.min(a1.max.x) - a0.min.x.max(a1.min.x)).max(0.0);
        let iy = (a0.max.y.min(a1.max.y) - a0.min.y.max(a1.min.y)).max(0.0);
        let inter = (ix * iy * 40000.0).round() as usize;
        assert_eq!(
            obstacle,
            area(&ws.obstacles[0]) + area(&ws.obstacles[1]) - inter,
            "seed {seed}"
        );
    }
}

// ---------------------------------------------------------------- visibility

#[test]
fn visibility_trivial_and_around_a_square() {
    let mut ws = Workspace {
        min: p(0.0, 0.0),
        max: p(1.0, 1.0),
        start: p(0.0, 0.0),
        obstacles: vec![],
        regions: vec![],
    };
    let vg = VisibilityGraph::new(&ws);
    assert_eq!(
        vg.shortest_path(&p(0.1, 0.1), &p(0.9, 0.9)),
        Some(vec![p(0.1, 0.1), p(0.9, 0.9)])
    );
    ws.obstacles.push(rect(0.25, 0.25, 0.75, 0.75));
    let vg = VisibilityGraph::new(&ws);
    assert_eq!(vg.graph().node_count(), 4);
    assert_eq!(vg.graph().edge_count(), 4); // the sides; diagonals cross
    let (a, b) = (p(0.5, 0.125), p(0.5, 0.875));
    let path = vg.shortest_path(&a, &b).unwrap();
    assert_eq!(path.len(), 4, "{path:?}");
    let expect = 2.0 * (0.25f64 * 0.25 + 0.125 * 0.125).sqrt() + 0.5;
    assert!((VisibilityGraph::path_length(&path) - expect).abs() < 1e-12);
    assert_eq!(vg.next_waypoint(&a, &b), Some(path[1]));
    // Touching a corner is allowed: from below-left to above-right along the
    // diagonal line through two corners is blocked, but around works.
    assert_eq!(
        vg.next_waypoint(&p(0.1, 0.1), &p(0.2, 0.9)),
        Some(p(0.2, 0.9))
    );
    // Not free: None.
    assert_eq!(vg.next_waypoint(&p(0.5, 0.5), &b), None);
}

#[test]
fn visibility_unreachable_target() {
    // Four overlapping bars enclose the centre.
    let ws = Workspace {
        min: p(0.0, 0.0),
        max: p(1.0, 1.0),
        start: p(0.0, 0.0),
        obstacles: vec![
            rect(0.2, 0.2, 0.8, 0.3),
            rect(0.2, 0.7, 0.8, 0.8),
            rect(0.2, 0.2, 0.3, 0.8),
            rect(0.7, 0.2, 0.8, 0.8),
        ],
        regions: vec![],
    };
    let vg = VisibilityGraph::new(&ws);
    assert_eq!(vg.shortest_path(&p(0.1, 0.1), &p(0.5, 0.5)), None);
    assert_eq!(vg.next_waypoint(&p(0.1, 0.1), &p(0.5, 0.5)), None);
    assert!(vg.shortest_path(&p(0.1, 0.1), &p(0.9, 0.9)).is_some());
}

/// 8-connected grid over the 1/32 lattice, edges checked with the trace's
/// obstacle test: an upper bound on the shortest path length.
fn grid_length(ws: &Workspace, a: (usize, usize), b: (usize, usize)) -> Option<f64> {
    let n = 33;
    let pt = |i: usize, j: usize| p(i as f64 / 32.0, j as f64 / 32.0);
    let mut dist = vec![f64::INFINITY; n * n];
    let mut done = vec![false; n * n];
    dist[a.1 * n + a.0] = 0.0;
    loop {
        let mut best = None;
        for k in 0..n * n {
            if !done[k] && dist[k].is_finite() && best.is_none_or(|b: usize| dist[k] < dist[b]) {
                best = Some(k);
            }
        }
        let k = best?;
        if k == b.1 * n + b.0 {
            return Some(dist[k]);
        }
        done[k] = true;
        let (i, j) = (k % n, k / n);
        for (di, dj) in [
            (-1i64, -1i64),
            (-1, 0),
            (-1, 1),
            (0, -1),
            (0, 1),
            (1, -1),
            (1, 0),
            (1, 1),
        ] {
            let (ni, nj) = (i as i64 + di, j as i64 + dj);
            if ni < 0 || nj < 0 || ni >= n as i64 || nj >= n as i64 {
                continue;
            }
            let (ni, nj) = (ni as usize, nj as usize);
            let (u, v) = (pt(i, j), pt(ni, nj));
            if segment_hits_obstacle(ws, &u, &v) {
                continue;
            }
            let d = dist[k] + (v - u).norm();
            if d < dist[nj * n + ni] {
                dist[nj * n + ni] = d;
            }
        }
    }
}

#[test]
fn visibility_shortest_paths_vs_grid() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let mut checked = 0;
    while checked < 30 {
        let ws = lattice_ws(&mut rng);
        let vg = VisibilityGraph::new(&ws);
        for _ in 0..3 {
            let a = (rng.random_range(0..33usize), rng.random_range(0..33usize));
            let b = (rng.random_range(0..33usize), rng.random_range(0..33usize));
            let (pa, pb) = (
                p(a.0 as f64 / 32.0, a.1 as f64 / 32.0),
                p(b.0 as f64 / 32.0, b.1 as f64 / 32.0),
            );
            if !ws.is_free(&pa) || !ws.is_free(&pb) {
                continue;
            }
            let grid = grid_length(&ws, a, b);
            let path = vg.shortest_path(&pa, &pb);
            if let Some(g) = grid {
                let path = path.expect("grid finds a path, the visibility graph must too");
                assert_eq!(path.first(), Some(&pa));
                assert_eq!(path.last(), Some(&pb));
                for w in path.windows(2) {
                    assert!(
                        !segment_hits_obstacle(&ws, &w[0], &w[1]),
                        "leg {} -> {} hits",
                        w[0],
                        w[1]
                    );
                }
                let len = VisibilityGraph::path_length(&path);
                assert!(len <= g + 1e-9, "visibility {len} > grid {g}");
                assert!(len >= (pb - pa).norm() - 1e-12);
                // 8-connected grid paths are at most ~8.3% longer than the
                // straightest path through the same corridor.
                assert!(
                    len >= g / 1.09 - 0.1,
                    "visibility {len} suspiciously short vs grid {g}"
                );
                assert_eq!(
                    vg.next_waypoint(&pa, &pb),
                    path.get(1).copied().or(Some(pb))
                );
                checked += 1;
            }
        }
    }
}

#[test]
fn next_waypoint_to_region_centroids_uses_trees() {
    for seed in 0..20u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let ws = random_workspace(&mut rng);
        let vg = VisibilityGraph::new(&ws);
        let other = VisibilityGraph::with_targets(&ws, &[]);
        for _ in 0..20 {
            let from = ws.sample_free(&mut rng);
            let r = &ws.regions[rng.random_range(0..ws.regions.len())];
            let to = r.polygon.centroid();
            let w = vg.next_waypoint(&from, &to);
            // Same answer as a tree computed on the fly.
            assert_eq!(w, other.next_waypoint(&from, &to));
            let path = vg.shortest_path(&from, &to).unwrap();
            assert_eq!(w, Some(path[1]));
        }
        // A target that is not a centroid (a suffix root): cached trees give
        // the same answers as an explicitly added one.
        let root = ws.sample_free(&mut rng);
        let mut fresh = VisibilityGraph::with_targets(&ws, &[]);
        fresh.add_target(&root);
        for _ in 0..20 {
            let from = ws.sample_free(&mut rng);
            let w = vg.next_waypoint(&from, &root);
            assert_eq!(w, fresh.next_waypoint(&from, &root));
            assert_eq!(w, vg.clone().next_waypoint(&from, &root));
            let path = fresh.shortest_path(&from, &root).unwrap();
            assert_eq!(w, Some(path[1]));
        }
    }
}
