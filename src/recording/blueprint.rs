//! The viewer layout shipped with every recording, built with the rerun
//! crate's blueprint API: one strategy (`nngtl plan`) or several side by side
//! (`nngtl compare`), with shared time series.
//!
//! A workspace view is a 3D view whose camera looks straight down on the
//! workspace (x right, y up), so that what it draws lines up in every viewer
//! backend whatever the number of entities (`scene::Layer` says why). Every
//! workspace view is framed on the workspace (its bounds plus a margin,
//! [`VIEW_MARGIN`], in a view at least as wide as it is tall): the views of
//! a comparison share one zoom, and the per-iteration overlay (the biased
//! strategy's sampling wedge, a far `x_rand`) never zooms the workspace out.
//! Double-clicking a view goes back to that camera. The rerun crate's
//! `Spatial3DView` has no setters for its properties (the camera, the grid,
//! the background), so [`send`] adds them to the blueprint's own store, next
//! to the views, before sending it.

use rerun::blueprint::components::{
    BackgroundKind, Corner2D, Eye3DKind, LinkAxis, PanelState, PlayState,
};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, GraphView, Horizontal,
    SelectionPanel, Spatial3DView, StateTimelineView, Tabs, TextDocumentView, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_log_types::StoreKind;
use rerun::external::re_sdk_types::blueprint::archetypes::{
    Background, EyeControls3D, LineGrid3D, PlotLegend, TimeAxis,
};
use rerun::log::LogMsg;
use rerun::{EntityPath, RecordingStream, RecordingStreamResult};

use super::paths::{self, Entities, Stat};

/// The margin around the workspace in its views, as a fraction of its larger side.
pub(crate) const VIEW_MARGIN: f64 = 0.04;

/// The workspace's extent, `[min, max]` in workspace coordinates (y up).
pub(crate) type Extent = [[f64; 2]; 2];

/// The vertical field of view of the viewer's 3D camera (rerun 0.36's
/// `Eye::DEFAULT_FOV_Y`).
const FOV_Y_DEGREES: f64 = 55.0;

/// The camera of a workspace view: above the workspace's centre (the views
/// show the `world` transform's space, where the workspace's larger side is
/// 1 long), looking down, y up, high enough to show the workspace and the
/// margin in a view at least as wide as it is tall. Returns (position, look
/// target).
pub(crate) fn camera(extent: &Extent) -> ([f32; 3], [f32; 3]) {
    let [min, max] = *extent;
    let (w, h) = (max[0] - min[0], max[1] - min[1]);
    let s = super::scene::view_scale(w, h);
    // Half the width and height to show, in the views' units.
    let half = (0.5 * w * s).max(0.5 * h * s) + VIEW_MARGIN;
    let height = half / (0.5 * FOV_Y_DEGREES.to_radians()).tan();
    let (cx, cy) = (
        (0.5 * (min[0] + max[0]) * s) as f32,
        (0.5 * (min[1] + max[1]) * s) as f32,
    );
    ([cx, cy, height as f32], [cx, cy, 0.0])
}

/// A strategy's workspace view, and its blueprint path (for its properties).
fn workspace_view(strategy: &str) -> (ContainerLike, EntityPath) {
    let view: ContainerLike = Spatial3DView::new(format!("{strategy}: workspace and tree"))
        .with_origin("/")
        .with_contents([
            format!("+ /{}/**", paths::WORLD),
            format!("+ /{}/**", Entities::of(strategy).world),
        ])
        // The tree's rows carry no radii nor label switches (bytes): these
        // defaults size them. Points are flat discs, as on paper.
        .with_defaults(
            &rerun::Points3D::update_fields()
                .with_radii([rerun::Radius::new_ui_points(1.5)])
                .with_show_labels(false)
                .with_point_shading(rerun::components::PointShading::Flat),
        )
        .with_defaults(
            &rerun::LineStrips3D::update_fields()
                .with_radii([rerun::Radius::new_ui_points(0.6)])
                .with_show_labels(false),
        )
        .into();
    let path = match &view {
        ContainerLike::View(v) => v.blueprint_path(),
        _ => EntityPath::root(),
    };
    (view, path)
}

/// The views of a blueprint whose properties [`send`] sets: the workspace
/// views (framed on the workspace) and the time series (linked x axes, the
/// legend in a corner where the series are not).
#[derive(Default)]
struct Properties {
    workspaces: Vec<EntityPath>,
    series: Vec<(EntityPath, Corner2D)>,
}

/// A time series view of `stat` for every strategy.
fn series(props: &mut Properties, name: &str, strategies: &[&str], stat: Stat) -> ContainerLike {
    series_of(props, name, strategies, &[stat])
}

/// Where a plot's legend goes: away from its series. Sizes and times grow
/// (the upper left is empty), steps and costs fall (the upper right is).
fn legend_corner(stat: Stat) -> Corner2D {
    match stat {
        Stat::TreeSize | Stat::IterationMs => Corner2D::LeftTop,
        _ => Corner2D::RightTop,
    }
}

/// A time series view of several `stats` for every strategy.
fn series_of(
    props: &mut Properties,
    name: &str,
    strategies: &[&str],
    stats: &[Stat],
) -> ContainerLike {
    // `best_cost` has one series per tree below it.
    let view: ContainerLike = TimeSeriesView::new(name)
        .with_origin("/")
        .with_contents(strategies.iter().flat_map(|s| {
            let e = Entities::of(s);
            stats.iter().flat_map(move |&stat| {
                let path = e.stat(stat);
                [format!("+ /{path}"), format!("+ /{path}/**")]
            })
        }))
        .into();
    if let ContainerLike::View(v) = &view {
        props
            .series
            .push((v.blueprint_path(), legend_corner(stats[0])));
    }
    view
}

/// The per-iteration explanation of a strategy (`<S>/why`).
fn this_iteration(s: &str) -> ContainerLike {
    TextDocumentView::new(format!("{s}: this iteration"))
        .with_origin(format!("/{}", Entities::of(s).why))
        .into()
}

fn automaton(s: &str) -> ContainerLike {
    GraphView::new(format!("{s}: automaton"))
        .with_origin(format!("/{}", Entities::of(s).automaton))
        .into()
}

fn documents() -> Vec<ContainerLike> {
    vec![
        TextDocumentView::new("description")
            .with_origin(format!("/{}", paths::TASK_DESCRIPTION))
            .into(),
        TextDocumentView::new("task")
            .with_origin(format!("/{}", paths::TASK_FORMULA))
            .into(),
        TextDocumentView::new("scenario")
            .with_origin(format!("/{}", paths::TASK_SCENARIO))
            .into(),
    ]
}

/// The blueprint of a recording holding `strategies`, and the views whose
/// properties [`send`] sets.
fn build(strategies: &[&str]) -> (Blueprint, Properties) {
    let mut props = Properties::default();
    let blueprint = match strategies {
        [] => return (Blueprint::auto(), props),
        [s] => {
            let plots = [
                series(&mut props, "tree size", strategies, Stat::TreeSize),
                series(
                    &mut props,
                    "steps to the goal",
                    strategies,
                    Stat::GoalDistance,
                ),
                series(&mut props, "best goal cost", strategies, Stat::BestCost),
                series(&mut props, "plan cost", strategies, Stat::PlanCost),
                series(
                    &mut props,
                    "ms per iteration",
                    strategies,
                    Stat::IterationMs,
                ),
            ];
            let side = Vertical::new([
                automaton(s),
                this_iteration(s),
                Tabs::new(
                    std::iter::once(
                        TextLogView::new(format!("{s}: why each sample"))
                            .with_origin(format!("/{}", Entities::of(s).log))
                            .into(),
                    )
                    .chain(plots)
                    .chain(documents()),
                )
                .into(),
            ])
            .with_row_shares([2.4, 2.6, 1.6]);
            let (ws, path) = workspace_view(s);
            props.workspaces.push(path);
            Blueprint::new(Horizontal::new([ws, side.into()]).with_column_shares([3.0, 2.0]))
        }
        _ => {
            // One column per strategy: its workspace, then what this
            // iteration did (shown), its log and its automaton in tabs.
            let columns: Vec<ContainerLike> = strategies
                .iter()
                .map(|s| {
                    let (ws, path) = workspace_view(s);
                    props.workspaces.push(path);
                    let below = Tabs::new([
                        this_iteration(s),
                        TextLogView::new(format!("{s}: log"))
                            .with_origin(format!("/{}", Entities::of(s).log))
                            .into(),
                        automaton(s),
                    ]);
                    Vertical::new([ws, below.into()])
                        .with_row_shares([3.0, 1.5])
                        .into()
                })
                .collect();
            let top = Horizontal::new(columns);
            // The time series every strategy shares, their x axes linked.
            let bottom = Horizontal::new([
                series(&mut props, "tree size", strategies, Stat::TreeSize),
                series(
                    &mut props,
                    "steps to the goal (growing tree)",
                    strategies,
                    Stat::GoalDistance,
                ),
                series_of(
                    &mut props,
                    "cost: best goal (growing tree), best plan",
                    strategies,
                    &[Stat::BestCost, Stat::PlanCost],
                ),
                Tabs::new(
                    std::iter::once(
                        StateTimelineView::new("phase")
                            .with_origin("/")
                            .with_contents(
                                strategies
                                    .iter()
                                    .map(|s| format!("+ /{}", Entities::of(s).phase)),
                            )
                            .into(),
                    )
                    .chain(documents()),
                )
                .into(),
            ]);
            Blueprint::new(Vertical::new([top.into(), bottom.into()]).with_row_shares([3.3, 1.0]))
        }
    };
    // Opens paused on the `iteration` timeline, with the side panels and
    // the time panel collapsed so that the views get the room (a collapsed
    // time panel keeps its play controls and scrubber on one line).
    let blueprint = blueprint
        .with_auto_views(false)
        .with_auto_layout(false)
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline(super::TIMELINE)
                .with_play_state(PlayState::Paused),
        )
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed));
    (blueprint, props)
}

/// The blueprint of a recording holding `strategies`: for one strategy, the
/// workspace and tree beside the automaton, the time series, the per-iteration
/// explanations and the documents; for several, one column per strategy (its
/// workspace and tree above its log, its automaton in a tab) above the time
/// series of tree size, best goal cost and plan cost shared by all strategies,
/// the phases and the documents. Its workspace views fit their content; the
/// recording's own blueprint (`send`) frames them on the workspace.
pub fn blueprint(strategies: &[&str]) -> Blueprint {
    build(strategies).0
}

/// Sends the blueprint of `strategies` to `rec` (active and default); with the
/// workspace's `extent`, every workspace view shows the workspace plus
/// [`VIEW_MARGIN`], whatever is drawn outside it. With `follow` (a debugging
/// session's live viewer) the time panel follows the newest iteration
/// instead of opening paused.
pub(crate) fn send(
    rec: &RecordingStream,
    strategies: &[&str],
    extent: Option<&Extent>,
    follow: bool,
) -> RecordingStreamResult<()> {
    let activation = BlueprintActivation {
        make_active: true,
        make_default: true,
    };
    let (bp, props) = build(strategies);
    let bp = if follow {
        bp.with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline(super::TIMELINE)
                .with_play_state(PlayState::Following),
        )
    } else {
        bp
    };
    if props.workspaces.is_empty() && props.series.is_empty() {
        return bp.send(rec, activation);
    }
    // The blueprint's messages, as the rerun crate writes them, caught in memory.
    let (mem, storage) = rerun::RecordingStreamBuilder::new(super::APPLICATION_ID)
        .enabled(true)
        .memory()?;
    bp.send(&mem, activation)?;
    let caught = storage.take();
    let mut msgs = Vec::new();
    let mut activate = None;
    for msg in caught {
        match msg {
            LogMsg::BlueprintActivationCommand(cmd) => activate = Some(cmd),
            m if m.store_id().kind() == StoreKind::Blueprint => msgs.push(m),
            _ => {}
        }
    }
    let Some(activate) = activate else {
        return bp.send(rec, activation);
    };
    // The views' bounds, logged into the same blueprint store.
    let id = activate.blueprint_id.clone();
    let (extra, extra_storage) = rerun::RecordingStreamBuilder::new(id.application_id().clone())
        .recording_id(id.recording_id().clone())
        .blueprint()
        .enabled(true)
        .memory()?;
    extra.set_time_sequence("blueprint", 0);
    // The workspace views: the camera above the workspace, no grid, a plain
    // background in the theme's colour (as a 2D view's).
    for view in &props.workspaces {
        if let Some(extent) = extent {
            let (position, target) = camera(extent);
            extra.log(
                view.join(&EntityPath::from("EyeControls3D")),
                &EyeControls3D::new()
                    .with_kind(Eye3DKind::Orbital)
                    .with_position(position)
                    .with_look_target(target)
                    .with_eye_up([0.0, 1.0, 0.0]),
            )?;
        }
        extra.log(
            view.join(&EntityPath::from("LineGrid3D")),
            &LineGrid3D::new().with_visible(false),
        )?;
        extra.log(
            view.join(&EntityPath::from("Background")),
            &Background::new(BackgroundKind::SolidColor),
        )?;
    }
    // The plots' x axes are linked (zooming or panning one moves all: one
    // iteration is one place on every plot); each legend sits where its
    // series are not.
    for (view, corner) in &props.series {
        extra.log(
            view.join(&EntityPath::from("TimeAxis")),
            &TimeAxis::new().with_link(LinkAxis::LinkToGlobal),
        )?;
        extra.log(
            view.join(&EntityPath::from("PlotLegend")),
            &PlotLegend::new().with_corner(*corner),
        )?;
    }
    msgs.extend(
        extra_storage
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..)) && *m.store_id() == id),
    );
    rec.send_blueprint(msgs, activate);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_camera_frames_the_workspace_and_its_margin() {
        let tan = (0.5 * FOV_Y_DEGREES.to_radians()).tan();
        // The unit square: above its centre, half of it plus the margin at 55 degrees.
        let (eye, target) = camera(&[[0.0, 0.0], [1.0, 1.0]]);
        assert_eq!(target, [0.5, 0.5, 0.0]);
        assert_eq!((eye[0], eye[1]), (0.5, 0.5));
        assert!((eye[2] as f64 * tan - 0.54).abs() < 1e-6, "{eye:?}");
        // Any size and place: the views' units make the larger side 1.
        let (wide, target) = camera(&[[-40.0, 10.0], [160.0, 60.0]]);
        assert!((wide[2] - eye[2]).abs() < 1e-6, "{wide:?}");
        assert!((target[0] - 0.3).abs() < 1e-6 && (target[1] - 0.175).abs() < 1e-6);
        let (tall, _) = camera(&[[0.0, 0.0], [0.5, 2.0]]);
        assert!((tall[2] - eye[2]).abs() < 1e-6, "{tall:?}");
    }
}
