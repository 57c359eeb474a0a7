//! The static part of a recording: the workspace, the task, the automaton as a
//! graph, the description; colours shared with the PNG renderer.

use std::fmt::Write as _;
use std::sync::atomic::Ordering;

use rerun::RecordingStream;

use super::paths::{self, Entities, Stat};
use super::{RecordingHeader, Shared};
use crate::buchi::{Guard, PlanningAutomaton};
use crate::problem::{PlannerConfig, Problem};
use crate::workspace::{Point, Polygon, Workspace};

/// What the static logging needs of a problem, as plain borrowed data, so that
/// it can be built without a [`Problem`] (tests, replays).
#[derive(Clone, Copy, Debug)]
pub struct SceneRef<'a> {
    /// Scenario name.
    pub name: &'a str,
    /// The task as written.
    pub formula: &'a str,
    /// The workspace.
    pub workspace: &'a Workspace,
    /// The planning automaton.
    pub automaton: &'a PlanningAutomaton,
    /// The planner's parameters.
    pub config: &'a PlannerConfig,
    /// The problem's length scale ([`Problem::length_scale`]).
    pub length_scale: f64,
}

impl<'a> SceneRef<'a> {
    /// The scene of a problem.
    pub fn of(problem: &'a Problem) -> SceneRef<'a> {
        SceneRef {
            name: &problem.name,
            formula: &problem.formula,
            workspace: &problem.workspace,
            automaton: &problem.automaton,
            config: &problem.config,
            length_scale: problem.length_scale(),
        }
    }
}

pub use super::palette::state_color;
use super::palette::{self, region_color};

/// A transition's guard in its shortest exclusive form: the robot is in at
/// most one region, so a guard is the set of letters `letters` (bit 0: no
/// region, bit `i + 1`: region `props[i]`) among the `available` ones, shown
/// as `true`, the letters it takes (`l3`, `l1 | l2`, `∅` for no region), or
/// the ones it refuses (`!l1`, `!(l1 | ∅)`), whichever is shorter.
/// (`!l1 & !l2 & l3` is just `l3` when regions are disjoint.)
pub fn exclusive_guard_text(letters: u64, available: u64, props: &[String]) -> String {
    let letters = letters & available;
    if letters == available {
        return "true".to_string();
    }
    if letters == 0 {
        return "false".to_string();
    }
    let name = |l: usize| {
        if l == 0 {
            "∅".to_string()
        } else {
            props.get(l - 1).cloned().unwrap_or_else(|| format!("p{l}"))
        }
    };
    let list = |mask: u64| -> Vec<String> {
        // Regions first, then the empty letter.
        let mut v: Vec<String> = (1..64).filter(|&l| mask >> l & 1 == 1).map(name).collect();
        if mask & 1 == 1 {
            v.push(name(0));
        }
        v
    };
    let taken = list(letters).join(" | ");
    let refused = list(available & !letters);
    let refused = if refused.len() == 1 {
        format!("!{}", refused[0])
    } else {
        format!("!({})", refused.join(" | "))
    };
    if refused.chars().count() < taken.chars().count() {
        refused
    } else {
        taken
    }
}

/// A guard as text over the proposition names: cubes joined by `|`, literals
/// by `&`, `true` and `false` for the constants.
pub fn guard_text(guard: &Guard, props: &[String]) -> String {
    if guard.cubes.is_empty() {
        return "false".to_string();
    }
    let mut s = String::new();
    for (i, cube) in guard.cubes.iter().enumerate() {
        if i > 0 {
            s.push_str(" | ");
        }
        let mut first = true;
        for (p, name) in props.iter().enumerate() {
            let bit = 1u64 << p;
            let lit = if cube.pos & bit != 0 {
                ""
            } else if cube.neg & bit != 0 {
                "!"
            } else {
                continue;
            };
            if !first {
                s.push_str(" & ");
            }
            first = false;
            s.push_str(lit);
            s.push_str(name);
        }
        if first {
            s.push_str("true");
        }
    }
    s
}

/// Area centroid of a polygon (vertex mean when degenerate).
pub(crate) fn centroid(poly: &Polygon) -> Point {
    let v = &poly.vertices;
    if v.is_empty() {
        return Point::origin();
    }
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..v.len() {
        let (p, q) = (v[i], v[(i + 1) % v.len()]);
        let cross = p.x * q.y - q.x * p.y;
        a += cross;
        cx += (p.x + q.x) * cross;
        cy += (p.y + q.y) * cross;
    }
    if a.abs() < 1e-15 {
        let n = v.len() as f64;
        let (sx, sy) = v.iter().fold((0.0, 0.0), |s, p| (s.0 + p.x, s.1 + p.y));
        return Point::new(sx / n, sy / n);
    }
    Point::new(cx / (3.0 * a), cy / (3.0 * a))
}

pub(crate) fn xy(p: &Point) -> [f32; 2] {
    [p.x as f32, p.y as f32]
}

fn closed(poly: &Polygon) -> Vec<[f32; 2]> {
    let mut s: Vec<[f32; 2]> = poly.vertices.iter().map(xy).collect();
    if let Some(&first) = s.first() {
        s.push(first);
    }
    s
}

/// Horizontal hatch segments filling a polygon (even-odd), `spacing` apart.
pub(crate) fn hatch(poly: &Polygon, spacing: f64) -> Vec<[[f32; 2]; 2]> {
    let v = &poly.vertices;
    let mut out = Vec::new();
    if v.len() < 3 || spacing <= 0.0 {
        return out;
    }
    let (ymin, ymax) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let mut xs = Vec::new();
    let mut y = (ymin / spacing).floor() * spacing + spacing * 0.5;
    while y < ymax {
        xs.clear();
        for i in 0..v.len() {
            let (p, q) = (v[i], v[(i + 1) % v.len()]);
            if (p.y <= y) != (q.y <= y) {
                xs.push(p.x + (y - p.y) / (q.y - p.y) * (q.x - p.x));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            out.push([[pair[0] as f32, y as f32], [pair[1] as f32, y as f32]]);
        }
        y += spacing;
    }
    out
}

/// What a workspace view draws, bottom to top. A workspace view is a 3D view
/// looking straight down on the workspace (see `blueprint`), and each layer
/// is a plane [`LAYER_STEP`] above the one below it: the camera sees the
/// higher one in front.
///
/// Why 3D: the viewer gives every 2D entity of a view its own depth offset,
/// which on WebGL scales what the entity draws about the view's centre, by
/// about 0.06% per entity (rerun-io/rerun#4787); 3D drawings get no depth
/// offset, so they line up whatever the number of entities (the growing
/// tree has one per 64 nodes). `recordings/qa/depth_offsets.py` shows both.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Layer {
    /// The guidance heatmap.
    Heatmap,
    /// The finished trees and their goals, faded.
    Finished,
    /// Bounds, obstacles, regions.
    Workspace,
    /// The growing tree's edges.
    Tree,
    /// The growing tree's goals.
    Goals,
    /// The iteration's lines (sampling area, steering, new and rewired edges).
    IterationLines,
    /// The iteration's markers and every label.
    Markers,
    /// The best plan so far.
    Plan,
    /// The final plan.
    FinalPlan,
    /// The start.
    Start,
}

/// The height between two layers, in the view's units (the workspace's
/// larger side is 1 there, see [`world_transform`]). The camera is about 1.04
/// above the workspace: the top layer (9 steps up) is drawn about 0.1% larger
/// than the bottom one, under half a pixel at the edge of a 1000-pixel view
/// as the recording opens. The viewer draws 3D points and lines as
/// billboards facing the camera, tilted off the view's centre: a marker or a
/// thick line can dip partly under a thin line a layer below it; higher
/// steps would make that rarer and the size difference larger.
pub(crate) const LAYER_STEP: f32 = 1.2e-4;

impl Layer {
    /// The layer's height.
    pub(crate) fn z(self) -> f32 {
        self as u8 as f32 * LAYER_STEP
    }

    /// The `k`-th drawing of a layer that stacks its drawings (the
    /// iteration's markers: a later one on top), just above the layer.
    pub(crate) fn nth(self, k: usize) -> f32 {
        self.z() + LAYER_STEP * 0.5 * (k.min(63) as f32 / 64.0)
    }
}

/// A workspace point on a layer, as the 3D view takes it.
pub(crate) fn lift(p: [f32; 2], z: f32) -> [f32; 3] {
    [p[0], p[1], z]
}

/// The transform of a `world` subtree: workspace coordinates (y up), scaled
/// so that the workspace's larger side is 1 (z, the layers' heights, is not
/// scaled). A unit-square workspace is not changed at all, so the viewer's
/// hover positions are workspace coordinates there.
pub(crate) fn world_transform(ws: &Workspace) -> rerun::Transform3D {
    let s = view_scale(ws.max.x - ws.min.x, ws.max.y - ws.min.y);
    rerun::Transform3D::from_scale([s as f32, s as f32, 1.0])
}

/// The scale of a workspace `w` wide and `h` high in the views: its larger side is 1.
pub(crate) fn view_scale(w: f64, h: f64) -> f64 {
    1.0 / w.max(h).max(f64::MIN_POSITIVE)
}

/// Where a region's label is anchored: near the top of the region, not at
/// its centre (x^L, the centre, and its label have the centre to themselves).
pub(crate) fn region_label_at(r: &crate::workspace::Region) -> [f32; 2] {
    let c = centroid(&r.polygon);
    let top = r
        .polygon
        .vertices
        .iter()
        .map(|p| p.y)
        .fold(f64::MIN, f64::max);
    xy(&Point::new(c.x, top - 0.25 * (top - c.y)))
}

/// Where the start's label is anchored: a little below the start, so that
/// the labels of markers at the start (x_nearest, q_closest in the first
/// iterations) do not cover it.
pub(crate) fn start_label_at(ws: &Workspace) -> [f32; 2] {
    let width = (ws.max.x - ws.min.x).max(ws.max.y - ws.min.y);
    xy(&Point::new(ws.start.x, ws.start.y - 0.035 * width))
}

/// The labels the workspace always shows (the regions', the start's): their
/// anchors and texts, which the iteration's labels keep clear of.
pub(crate) fn static_labels(ws: &Workspace) -> Vec<([f32; 2], String)> {
    let mut v: Vec<([f32; 2], String)> = ws
        .regions
        .iter()
        .map(|r| (region_label_at(r), r.label.clone()))
        .collect();
    v.push((start_label_at(ws), "start".to_string()));
    v
}

fn on(z: f32) -> impl Fn([f32; 2]) -> [f32; 3] {
    move |p| lift(p, z)
}

fn strip_on(z: f32, s: Vec<[f32; 2]>) -> Vec<[f32; 3]> {
    s.into_iter().map(on(z)).collect()
}

/// Logs the scene every strategy shares, once per recording.
pub(crate) fn log_shared_once(
    rec: &RecordingStream,
    shared: &Shared,
    scene: &SceneRef<'_>,
    header: &RecordingHeader,
) {
    if shared.scene_logged.swap(true, Ordering::SeqCst) {
        return;
    }
    if let Err(e) = log_shared(rec, scene, header) {
        shared.report(e);
    }
    let ws = scene.workspace;
    shared.send_blueprint_once(rec, Some(&[[ws.min.x, ws.min.y], [ws.max.x, ws.max.y]]));
}

fn log_shared(
    rec: &RecordingStream,
    scene: &SceneRef<'_>,
    header: &RecordingHeader,
) -> Result<(), rerun::RecordingStreamError> {
    let ws = scene.workspace;
    rec.log_static(paths::WORLD, &world_transform(ws))?;
    let (min, max) = (xy(&ws.min), xy(&ws.max));
    let thin = rerun::Radius::new_ui_points(0.75);
    let z = Layer::Workspace.z();
    rec.log_static(
        paths::WORKSPACE_BOUNDS,
        &rerun::LineStrips3D::new([[min, [max[0], min[1]], max, [min[0], max[1]], min].map(on(z))])
            .with_colors([palette::BOUNDS])
            .with_radii([thin]),
    )?;
    let width = (ws.max.x - ws.min.x).max(ws.max.y - ws.min.y);
    let mut strips: Vec<Vec<[f32; 2]>> = Vec::new();
    let mut labels = Vec::new();
    // With the map drawn under them, the traced polygons are thin outlines
    // (hide them to see the grid alone); without it they are hatched.
    let hatched = header.map.is_none();
    if let Some(map) = &header.map {
        log_map(rec, map)?;
    }
    for (i, o) in ws.obstacles.iter().enumerate() {
        strips.push(closed(o));
        labels.push(format!("obstacle {i}"));
        for seg in hatch(o, width / 150.0).into_iter().filter(|_| hatched) {
            strips.push(seg.to_vec());
            labels.push(format!("obstacle {i}"));
        }
    }
    let line = if hatched { 1.0 } else { 0.5 };
    rec.log_static(
        paths::WORKSPACE_OBSTACLES,
        &rerun::LineStrips3D::new(strips.into_iter().map(|s| strip_on(z, s)))
            .with_colors([palette::OBSTACLE])
            .with_radii([rerun::Radius::new_ui_points(line)])
            .with_labels(labels)
            .with_show_labels(false),
    )?;
    rec.log_static(
        paths::WORKSPACE_REGIONS,
        &rerun::LineStrips3D::new(ws.regions.iter().map(|r| strip_on(z, closed(&r.polygon))))
            .with_colors(ws.regions.iter().enumerate().map(|(i, _)| region_color(i)))
            .with_radii([rerun::Radius::new_ui_points(1.5)])
            .with_labels(ws.regions.iter().map(|r| r.label.clone()))
            .with_show_labels(false),
    )?;
    rec.log_static(
        paths::WORKSPACE_REGION_LABELS,
        &rerun::Points3D::new(
            ws.regions
                .iter()
                .map(|r| lift(region_label_at(r), Layer::Markers.z())),
        )
        .with_colors(ws.regions.iter().enumerate().map(|(i, _)| region_color(i)))
        .with_radii([rerun::Radius::new_ui_points(2.0)])
        .with_labels(ws.regions.iter().map(|r| r.label.clone()))
        .with_show_labels(true),
    )?;
    rec.log_static(
        paths::WORKSPACE_START,
        &rerun::Points3D::new([lift(xy(&ws.start), Layer::Start.z())])
            .with_colors([palette::START])
            .with_radii([rerun::Radius::new_ui_points(6.0)]),
    )?;
    rec.log_static(
        paths::WORKSPACE_START_LABEL,
        &rerun::Points3D::new([lift(start_label_at(ws), Layer::Markers.z())])
            .with_colors([palette::START])
            .with_radii([rerun::Radius::new_ui_points(0.1)])
            .with_labels(["start"])
            .with_show_labels(true),
    )?;
    rec.log_static(
        paths::TASK_FORMULA,
        &rerun::TextDocument::from_markdown(formula_markdown(scene)),
    )?;
    rec.log_static(
        paths::TASK_SCENARIO,
        &rerun::TextDocument::from_markdown(format!(
            "# Scenario `{}`\n\n{}```toml\n{}\n```\n",
            header.scenario_name,
            header
                .scenario_path
                .as_ref()
                .map(|p| format!("Read from `{p}`.\n\n"))
                .unwrap_or_default(),
            header.scenario_source.trim_end()
        )),
    )?;
    rec.log_static(
        paths::TASK_DESCRIPTION,
        &rerun::TextDocument::from_markdown(description_markdown(&header.strategies)),
    )?;
    Ok(())
}

/// The longest side, in texels, of the map's texture: a larger map is drawn
/// at a whole fraction of its cells.
pub(crate) const MAP_TEXELS: usize = 1024;

/// The greys of a map cell as `map_server` saves them and RViz shows them:
/// free near white, occupied black, unknown grey.
pub(crate) fn map_grey(c: crate::workspace::occupancy::Occupancy) -> u8 {
    use crate::workspace::occupancy::Occupancy;
    match c {
        Occupancy::Free => 254,
        Occupancy::Occupied => 0,
        Occupancy::Unknown => 205,
    }
}

/// The map's texture: `(columns, rows, grey per texel)`, row 0 at the top,
/// each texel a block of `k x k` cells (the smallest `k` that keeps both
/// sides within [`MAP_TEXELS`]) showing its darkest class (occupied over
/// unknown over free), so that walls one cell thick stay drawn.
pub(crate) fn map_texture(
    map: &crate::workspace::occupancy::OccupancyMap,
) -> (usize, usize, Vec<u8>) {
    let k = map.width.max(map.height).div_ceil(MAP_TEXELS).max(1);
    let (cols, rows) = (map.width.div_ceil(k), map.height.div_ceil(k));
    let mut grey = vec![255u8; cols * rows];
    for r in 0..map.height {
        for c in 0..map.width {
            let t = (r / k) * cols + c / k;
            grey[t] = grey[t].min(map_grey(map.cells[r * map.width + c]));
        }
    }
    (cols, rows, grey)
}

/// Logs the occupancy grid as a textured rectangle over the map's extent,
/// below the heatmap (meshes are drawn opaque).
fn log_map(
    rec: &RecordingStream,
    map: &crate::workspace::occupancy::OccupancyMap,
) -> Result<(), rerun::RecordingStreamError> {
    let (cols, rows, grey) = map_texture(map);
    let (lo, hi) = map.bounds();
    let (x0, y0, x1, y1) = (lo.x as f32, lo.y as f32, hi.x as f32, hi.y as f32);
    // The texture's last column and row may be partly past the map (blocks
    // of k cells): only the map's share of the texture is drawn.
    let k = map.width.max(map.height).div_ceil(MAP_TEXELS).max(1);
    let u = map.width as f32 / (cols * k) as f32;
    let v = map.height as f32 / (rows * k) as f32;
    let z = Layer::Heatmap.z() - LAYER_STEP;
    let rgb: Vec<u8> = grey.iter().flat_map(|&g| [g, g, g]).collect();
    rec.log_static(
        paths::WORKSPACE_MAP,
        &rerun::Mesh3D::new([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]])
            .with_triangle_indices([[0, 1, 2], [0, 2, 3]])
            // Image row 0 is the map's top (y max).
            .with_vertex_texcoords([[0.0, v], [u, v], [u, 0.0], [0.0, 0.0]])
            .with_albedo_texture(
                rerun::datatypes::ImageFormat::rgb8([cols as u32, rows as u32]),
                rgb,
            ),
    )
}

fn formula_markdown(scene: &SceneRef<'_>) -> String {
    let aut = scene.automaton;
    let b = aut.buchi();
    let names = |qs: &mut dyn Iterator<Item = usize>| -> String {
        qs.map(|q| format!("`{}`", b.names[q]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let enabled: usize = (0..aut.num_states())
        .map(|q| aut.edges_from(q).count())
        .sum();
    let mut s = String::new();
    let _ = write!(
        s,
        "# Task\n\n`{}`\n\nPropositions: {}.\n\nBüchi automaton: {} states, {} transitions \
         ({} usable with exclusive region labels), initial `{}`, accepting {}; feasible \
         accepting (reachable and on a cycle, step S-1): {}.\n\nThe graph \
         `<strategy>/automaton` draws each usable transition as `state → [guard] → state`, \
         the guard in its shortest form over the letters a robot can read (it is in at most \
         one region): `l3`, `l1 | l2`, `!l1` (anything but l1), `∅` (no region), `true`.\n",
        scene.formula,
        b.props
            .iter()
            .map(|p| format!("`{p}`"))
            .collect::<Vec<_>>()
            .join(", "),
        b.num_states(),
        b.num_edges(),
        enabled,
        b.names[b.initial],
        names(&mut (0..b.num_states()).filter(|&q| b.accepting[q])),
        names(&mut aut.feasible_accepting().iter().copied()),
    );
    s
}

fn description_markdown(strategies: &[String]) -> String {
    let mut s = String::from(
        "# NNgTL: TL-RRT* for an LTL task\n\n\
         The planner grows a tree over the product of the workspace and the Büchi automaton \
         of the task: a **prefix** tree from the start to an accepting state, then a **suffix** \
         tree from that goal back to itself (`suffix_k` for the k-th prefix goal tried). Each \
         iteration draws a sample `x_rand`, steers from the nearest node toward it to `x_new`, \
         adds `x_new` once per automaton state reachable from a valid neighbour (cheapest \
         parent each), and rewires neighbours through the new nodes when that is cheaper.\n\n\
         * **uniform**: `x_rand` uniform over the free space.\n\
         * **biased** (steps S-1..S-6 of the paper): pick a feasible accepting state, a tree node \
           `q_closest` near it in the automaton, two successor states that make progress, a \
           region whose label takes the second step, and sample around the heading toward the \
           next vertex of the shortest path to it.\n\
         * **nn**: PathNet's heatmap and StateNet's state probabilities guide the choices.\n\n\
         Scrub the `iteration` timeline: every view shows the run as it was after that iteration.\n\n\
         ## Where to look\n\n\
         * [`world/workspace`](recording://world/workspace): bounds, obstacles (hatched), \
           labeled regions, start.\n\
         * [`task/formula`](recording://task/formula), [`task/scenario`](recording://task/scenario): \
           the task, its automaton and the scenario file.\n",
    );
    for st in strategies {
        let _ = write!(
            s,
            "\n### `{st}`\n\n\
             * [`{st}/world/tree`](recording://{st}/world/tree): the growing tree (its `phase` \
               says which: `prefix`, or `suffix_k` for the k-th prefix goal tried); each edge \
               ends at a node and carries its data, shown on hover: `node` = `{{id, parent, cost, \
               label}}` and the state (class id). Edges are coloured by automaton state, as in \
               [`{st}/automaton`](recording://{st}/automaton).\n\
             * [`{st}/world/finished`](recording://{st}/world/finished): the finished trees, \
               light grey, below the growing one (hide them with their eye icon).\n\
             * [`{st}/world/guidance`](recording://{st}/world/guidance), \
               [`{st}/guidance`](recording://{st}/guidance): the strategy's guidance for the \
               growing tree, when it has any: a heatmap under the tree, state weights (also the \
               automaton's colours).\n\
             * [`{st}/world/iteration`](recording://{st}/world/iteration): this iteration's \
               `x_rand`, nearest node, `x_new`, `q_closest`, target `x^L` and waypoint, the \
               region the sample was drawn from, the new edges and every rewired edge (old: dark \
               red, new: dark green, thick).\n\
             * [`{st}/why`](recording://{st}/why): this iteration step by step; \
               [`{st}/log`](recording://{st}/log): one headline per iteration.\n\
             * [`{st}/stats`](recording://{st}/stats): tree size, best goal cost, time per \
               iteration, plan cost.\n\
             * [`{st}/world/plan`](recording://{st}/world/plan): the best plan so far and the \
               final plan (prefix navy, suffix crimson).\n\
             * [`{st}/phase`](recording://{st}/phase): which tree is growing.\n",
        );
    }
    s
}

/// Node id of automaton state `q` in the graph.
pub(crate) fn state_node_id(q: usize) -> String {
    format!("q{q}")
}

/// Logs a strategy's static entities: its `world` transform, its automaton graph
/// and the styles of its time series.
pub(crate) fn log_strategy_static(
    rec: &RecordingStream,
    prefix: &str,
    scene: &SceneRef<'_>,
) -> Result<(), rerun::RecordingStreamError> {
    let e = Entities::of(prefix);
    rec.log_static(e.world.as_str(), &world_transform(scene.workspace))?;
    // Tree nodes and edges carry their automaton state as a class id: this
    // context gives each state its colour and its name (shown on hover).
    let names = &scene.automaton.buchi().names;
    rec.log_static(
        e.world.as_str(),
        &rerun::AnnotationContext::new(names.iter().enumerate().map(|(q, name)| {
            let c = state_color(q);
            (
                q.min(u16::MAX as usize) as u16,
                name.as_str(),
                rerun::datatypes::Rgba32::from_unmultiplied_rgba(c[0], c[1], c[2], c[3]),
            )
        })),
    )?;
    let aut = scene.automaton;
    let b = aut.buchi();
    let n = aut.num_states();
    // The view fits the graph: a larger circle leaves more room between the
    // guards but shows every label smaller.
    let radius = (70.0 * n as f32 / std::f32::consts::PI).max(130.0);
    let pos: Vec<[f32; 2]> = (0..n)
        .map(|q| {
            let a =
                -std::f32::consts::FRAC_PI_2 + std::f32::consts::TAU * q as f32 / n.max(1) as f32;
            [radius * a.cos(), radius * a.sin()]
        })
        .collect();
    let mut ids: Vec<String> = (0..n).map(state_node_id).collect();
    let mut labels: Vec<String> = (0..n)
        .map(|q| {
            let mut l = format!("{q}: {}", b.names[q]);
            if q == b.initial {
                l.push_str(" (init)");
            }
            if b.accepting[q] {
                l.push_str(" (acc)");
            }
            l
        })
        .collect();
    let mut positions = pos.clone();
    let mut edges: Vec<(String, String)> = Vec::new();
    for q in 0..n {
        for (k, (to, letters, _guard)) in aut.edges_from(q).enumerate() {
            let id = format!("e{q}_{k}");
            let p = if to == q {
                let (x, y) = (pos[q][0], pos[q][1]);
                let len = (x * x + y * y).sqrt().max(1.0);
                if n == 1 {
                    [x, y - 85.0]
                } else {
                    [x + x / len * 85.0, y + y / len * 85.0]
                }
            } else {
                // Nearer the source than the middle, and to one side: the
                // guards of `q -> q'` and `q' -> q`, and of two crossing
                // diagonals, do not land on the same spot.
                let (a, c) = (pos[q], pos[to]);
                let (dx, dy) = (c[0] - a[0], c[1] - a[1]);
                let len = (dx * dx + dy * dy).sqrt().max(1.0);
                [
                    a[0] + 0.4 * dx - dy / len * 30.0,
                    a[1] + 0.4 * dy + dx / len * 30.0,
                ]
            };
            edges.push((state_node_id(q), id.clone()));
            edges.push((id.clone(), state_node_id(to)));
            ids.push(id);
            labels.push(exclusive_guard_text(
                letters,
                aut.available_letters(),
                &b.props,
            ));
            positions.push(p);
        }
    }
    rec.log_static(
        e.automaton.as_str(),
        &[
            &rerun::GraphNodes::new(ids)
                .with_positions(positions)
                .with_labels(labels)
                .with_show_labels(true) as &dyn rerun::AsComponents,
            &rerun::GraphEdges::new(edges).with_directed_edges(),
        ],
    )?;
    // Colours and sizes of the state nodes are temporal (they show the chosen
    // states and the NN's probabilities): the recorder logs them.
    let color = palette::strategy(prefix);
    for stat in Stat::ALL {
        let what = match stat {
            Stat::TreeSize => "tree size",
            Stat::GoalDistance => "steps to the goal",
            Stat::BestCost => "best goal cost of the growing tree",
            Stat::IterationMs => "milliseconds per iteration (mean of 10)",
            Stat::PlanCost => "best plan cost",
        };
        let path = e.stat(stat);
        if stat == Stat::PlanCost {
            // Markers: a single plan (one suffix tree) is one value, which a line would not show.
            rec.log_static(
                path,
                &rerun::SeriesPoints::new()
                    .with_names([format!("{prefix}: {what}")])
                    .with_colors([color])
                    .with_marker_sizes([2.5]),
            )?;
            continue;
        }
        let mut style = rerun::SeriesLines::new()
            .with_names([format!("{prefix}: {what}")])
            .with_colors([color]);
        if stat == Stat::BestCost {
            style = style.with_interpolation_mode(rerun::components::InterpolationMode::StepAfter);
        }
        rec.log_static(path, &style)?;
    }
    Ok(())
}

/// The style of the best-goal-cost series of one tree (`<S>/stats/best_cost/<phase>`).
pub(crate) fn log_best_cost_style(
    rec: &RecordingStream,
    path: &rerun::EntityPath,
    strategy: &str,
    phase: &str,
) -> Result<(), rerun::RecordingStreamError> {
    rec.log_static(
        path.clone(),
        // Markers: a tree that stops at its first goal has one value, which a line would not show.
        &rerun::SeriesPoints::new()
            .with_names([format!("{strategy}: best goal cost, {phase}")])
            .with_colors([palette::strategy(strategy)])
            .with_marker_sizes([2.5]),
    )
}

/// The colours of the automaton graph's state nodes when nothing is highlighted.
pub(crate) fn graph_state_colors(n: usize) -> Vec<[u8; 4]> {
    (0..n).map(state_color).collect()
}

#[cfg(test)]
mod guard_tests {
    use super::exclusive_guard_text;

    #[test]
    fn guards_in_their_shortest_exclusive_form() {
        let props: Vec<String> = ["l1", "l2", "l3"].iter().map(|s| s.to_string()).collect();
        let all = 0b1111; // ∅, l1, l2, l3
        assert_eq!(exclusive_guard_text(all, all, &props), "true");
        assert_eq!(exclusive_guard_text(0b1000, all, &props), "l3");
        assert_eq!(exclusive_guard_text(0b0110, all, &props), "l1 | l2");
        assert_eq!(exclusive_guard_text(0b0001, all, &props), "∅");
        // Everything but l1: shorter as a refusal.
        assert_eq!(exclusive_guard_text(0b1101, all, &props), "!l1");
        assert_eq!(exclusive_guard_text(0b1001, all, &props), "l3 | ∅");
        // With five regions, all but two is shorter as a refusal.
        let five: Vec<String> = (1..=5).map(|i| format!("l{i}")).collect();
        assert_eq!(
            exclusive_guard_text(0b111001, 0b111111, &five),
            "!(l1 | l2)"
        );
        // Letters the workspace cannot produce do not count.
        assert_eq!(exclusive_guard_text(0b1011, 0b0011, &props), "true");
    }
}

#[cfg(test)]
mod map_tests {
    use super::{MAP_TEXELS, map_texture};
    use crate::workspace::occupancy::{MapMeta, Occupancy, OccupancyMap};
    use std::path::Path;

    fn map(width: usize, height: usize, cells: Vec<Occupancy>) -> OccupancyMap {
        let meta = MapMeta::parse(
            "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
            Path::new("m.yaml"),
        )
        .expect("meta");
        OccupancyMap::from_cells(meta, width, height, cells)
    }

    #[test]
    fn a_small_map_is_drawn_cell_for_cell_in_its_greys() {
        use Occupancy::*;
        let m = map(3, 2, vec![Free, Occupied, Unknown, Unknown, Free, Free]);
        assert_eq!(map_texture(&m), (3, 2, vec![254, 0, 205, 205, 254, 254]));
    }

    #[test]
    fn a_large_map_keeps_its_one_cell_walls() {
        // 2,500 x 10 cells: drawn at a third (2,500 / 3 <= 1024), a wall
        // of one cell in a block shows the block as occupied.
        let (w, h) = (2500, 10);
        let mut cells = vec![Occupancy::Free; w * h];
        cells[5 * w + 1000] = Occupancy::Occupied;
        let (cols, rows, grey) = map_texture(&map(w, h, cells));
        assert_eq!((cols, rows), (w.div_ceil(3), h.div_ceil(3)));
        assert!(cols <= MAP_TEXELS);
        assert_eq!(grey[cols + 1000 / 3], 0);
        assert_eq!(grey.iter().filter(|&&g| g == 0).count(), 1);
    }
}
