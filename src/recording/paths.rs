//! Every entity path of a recording, defined once: the writer (recorder,
//! scene, metadata), the reader, the blueprint and the tests all take their
//! paths from here (the module documentation's entity table says what each
//! holds).
//!
//! A strategy's entities live in one subtree named after it ([`Entities`]);
//! the scene every strategy shares and the metadata are at fixed paths (the
//! constants). Trees are named by [`phase_name`], the one spelling of a
//! [`Phase`] in paths and in text (`prefix`, `suffix_0`, ...).

use crate::tree::Phase;

/// The shared `world` entity (its transform scales the workspace).
pub const WORLD: &str = "world";
/// The workspace's bounds.
pub const WORKSPACE_BOUNDS: &str = "world/workspace/bounds";
/// The occupancy grid an imported scenario was traced from (a textured
/// rectangle under everything), when the scenario names its map.
pub const WORKSPACE_MAP: &str = "world/workspace/map";
/// The workspace's obstacles (hatched).
pub const WORKSPACE_OBSTACLES: &str = "world/workspace/obstacles";
/// The workspace's regions.
pub const WORKSPACE_REGIONS: &str = "world/workspace/regions";
/// The regions' labels.
pub const WORKSPACE_REGION_LABELS: &str = "world/workspace/region_labels";
/// The start.
pub const WORKSPACE_START: &str = "world/workspace/start";
/// The start's label.
pub const WORKSPACE_START_LABEL: &str = "world/workspace/start/label";
/// The task's description (Markdown, with links to entities).
pub const TASK_DESCRIPTION: &str = "task/description";
/// The formula and its automaton (Markdown).
pub const TASK_FORMULA: &str = "task/formula";
/// The scenario file (Markdown).
pub const TASK_SCENARIO: &str = "task/scenario";
/// The recording's header (scenario text, JSON).
pub const META_RECORDING: &str = "meta/recording";
/// The parent of every run's metadata (`meta/runs/<S>`).
pub const META_RUNS: &str = "meta/runs";

/// The one spelling of a tree in entity paths and in text: `prefix`,
/// `suffix_0`, `suffix_1`, ... (`Phase`'s `Display`).
pub fn phase_name(phase: Phase) -> String {
    phase.to_string()
}

/// A time series of a strategy (`<S>/stats/<name>`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stat {
    /// The growing tree's size.
    TreeSize,
    /// The growing tree's fewest automaton steps to its goal.
    GoalDistance,
    /// The growing tree's best goal cost (one series per tree below it).
    BestCost,
    /// Mean milliseconds per iteration.
    IterationMs,
    /// The best plan's cost.
    PlanCost,
}

impl Stat {
    /// Every series, in the order the plots show them.
    pub const ALL: [Stat; 5] = [
        Stat::TreeSize,
        Stat::GoalDistance,
        Stat::BestCost,
        Stat::IterationMs,
        Stat::PlanCost,
    ];

    /// The series' name in its path.
    pub fn name(self) -> &'static str {
        match self {
            Stat::TreeSize => "tree_size",
            Stat::GoalDistance => "goal_distance",
            Stat::BestCost => "best_cost",
            Stat::IterationMs => "iteration_ms",
            Stat::PlanCost => "plan_cost",
        }
    }
}

/// The entity paths of one strategy's run (`<S>` is the strategy's name).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entities {
    /// `<S>`: the run's subtree.
    pub strategy: String,
    /// `<S>/world`: the strategy's transform and annotation context.
    pub world: String,
    /// `<S>/world/tree`: the growing tree's entities (and its `phase`).
    pub tree: String,
    /// `<S>/world/tree/open`: the sub-buckets of the open bucket (recordings
    /// made before the cells).
    pub tree_open: String,
    /// `<S>/world/goals`: the growing tree's goal buckets.
    pub goals: String,
    /// `<S>/world/finished`: the finished trees.
    pub finished: String,
    /// `<S>/world/finished/tree`: the finished trees' edges and nodes (below
    /// it, one entity per tree).
    pub finished_tree: String,
    /// `<S>/world/finished/goals`: every finished tree's goals.
    pub finished_goals: String,
    /// `<S>/world/iteration/points`: the iteration's markers.
    pub points: String,
    /// `<S>/world/iteration/lines`: the iteration's lines.
    pub lines: String,
    /// `<S>/world/plan/best`: the best plan so far.
    pub plan_best: String,
    /// `<S>/world/plan/final`: the final plan.
    pub plan_final: String,
    /// `<S>/world/guidance/heatmap`: the strategy's guidance heatmap.
    pub heatmap: String,
    /// `<S>/guidance/state_weights`: the strategy's guidance state weights.
    pub state_weights: String,
    /// `<S>/automaton`: the automaton graph.
    pub automaton: String,
    /// `<S>/log`: the headlines and events.
    pub log: String,
    /// `<S>/why`: the iteration step by step.
    pub why: String,
    /// `<S>/phase`: which tree grows.
    pub phase: String,
    /// `meta/runs/<S>`: how the run was started.
    pub run: String,
    /// `meta/runs/<S>/result`: how it ended.
    pub result: String,
    /// `meta/runs/<S>/checkpoint`: up to where the file is whole.
    pub checkpoint: String,
}

impl Entities {
    /// The paths of strategy `strategy`'s run.
    pub fn of(strategy: &str) -> Entities {
        let p = |s: &str| format!("{strategy}/{s}");
        Entities {
            strategy: strategy.to_string(),
            world: p("world"),
            tree: p("world/tree"),
            tree_open: p("world/tree/open"),
            goals: p("world/goals"),
            finished: p("world/finished"),
            finished_tree: p("world/finished/tree"),
            finished_goals: p("world/finished/goals"),
            points: p("world/iteration/points"),
            lines: p("world/iteration/lines"),
            plan_best: p("world/plan/best"),
            plan_final: p("world/plan/final"),
            heatmap: p("world/guidance/heatmap"),
            state_weights: p("guidance/state_weights"),
            automaton: p("automaton"),
            log: p("log"),
            why: p("why"),
            phase: p("phase"),
            run: format!("{META_RUNS}/{strategy}"),
            result: format!("{META_RUNS}/{strategy}/result"),
            checkpoint: format!("{META_RUNS}/{strategy}/checkpoint"),
        }
    }

    /// `<S>/log/debug`: the lines of a debugging session (`nngtl debug`):
    /// where and why it paused; shown in the log views with the rest of
    /// `<S>/log`.
    pub fn debug_log(&self) -> String {
        format!("{}/debug", self.log)
    }

    /// `<S>/world/tree/<k>`: the growing tree's `k`-th cell entity (in
    /// recordings made before the cells, its `k`-th bucket of 64 ids).
    pub fn tree_cell(&self, k: usize) -> String {
        format!("{}/{k}", self.tree)
    }

    /// `<S>/world/tree/open/<j>`: sub-bucket `j` of the open bucket (the
    /// layout of recordings made before the cells).
    pub fn tree_tail(&self, j: usize) -> String {
        format!("{}/{j}", self.tree_open)
    }

    /// `<S>/world/goals/<b>`: goal bucket `b` of the growing tree.
    pub fn goal_bucket(&self, b: usize) -> String {
        format!("{}/{b}", self.goals)
    }

    /// `<S>/world/finished/tree/<k>`: the `k`-th tree the run finished (in
    /// recordings made before, every finished tree was in `finished_tree`).
    pub fn finished_tree_of(&self, k: usize) -> String {
        format!("{}/{k}", self.finished_tree)
    }

    /// Whether `entity` holds finished trees: `finished_tree` (older
    /// recordings) or one of its `finished_tree_of` children.
    pub fn is_finished_tree_entity(&self, entity: &str) -> bool {
        entity
            .strip_prefix(self.finished_tree.as_str())
            .is_some_and(|rest| rest.is_empty() || rest.starts_with('/'))
    }

    /// `<S>/stats/<name>`: a time series.
    pub fn stat(&self, stat: Stat) -> String {
        format!("{}/stats/{}", self.strategy, stat.name())
    }

    /// `<S>/stats/best_cost/<phase>`: one tree's best goal cost.
    pub fn best_cost(&self, phase: Phase) -> String {
        format!("{}/{}", self.stat(Stat::BestCost), phase_name(phase))
    }

    /// `<S>/<entity>`: a decision's numbers (`Decision::data`).
    pub fn data(&self, entity: &str) -> String {
        format!("{}/{entity}", self.strategy)
    }

    /// Whether `entity` is one of the growing tree's node entities (a cell;
    /// in older recordings a bucket or a sub-bucket), not `tree` itself.
    pub fn is_tree_node_entity(&self, entity: &str) -> bool {
        entity
            .strip_prefix(self.tree.as_str())
            .is_some_and(|rest| rest.starts_with('/') && rest != "/open")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_phase_has_one_spelling() {
        assert_eq!(phase_name(Phase::Prefix), "prefix");
        assert_eq!(phase_name(Phase::Suffix(3)), "suffix_3");
        let e = Entities::of("biased");
        assert_eq!(
            e.best_cost(Phase::Suffix(0)),
            "biased/stats/best_cost/suffix_0"
        );
    }

    #[test]
    fn paths_of_a_strategy() {
        let e = Entities::of("nn");
        assert_eq!(e.tree_cell(3), "nn/world/tree/3");
        assert_eq!(e.tree_tail(1), "nn/world/tree/open/1");
        assert_eq!(e.goal_bucket(0), "nn/world/goals/0");
        assert_eq!(e.checkpoint, "meta/runs/nn/checkpoint");
        assert_eq!(e.heatmap, "nn/world/guidance/heatmap");
        assert!(e.is_tree_node_entity("nn/world/tree/0"));
        assert!(e.is_tree_node_entity("nn/world/tree/open/0"));
        assert!(!e.is_tree_node_entity("nn/world/tree"));
        assert!(!e.is_tree_node_entity("nn/world/tree/open"));
        assert!(!e.is_tree_node_entity("nn/world/treetop"));
        assert_eq!(e.finished_tree_of(2), "nn/world/finished/tree/2");
        assert!(e.is_finished_tree_entity("nn/world/finished/tree"));
        assert!(e.is_finished_tree_entity(&e.finished_tree_of(0)));
        assert!(!e.is_finished_tree_entity("nn/world/finished/goals"));
    }
}
