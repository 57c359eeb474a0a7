//! Which parts of the NN-guided strategy run: the published strategy and
//! its ablation arms, each one row of the registry ([`super::Registry`])
//! with its name here and nowhere else.

/// Which parts of the NN-guided strategy run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arm {
    /// PathNet's heatmap and StateNet's weights (the strategy as published).
    Full,
    /// C-2 from a constant heatmap: uniform over the rectangle's free cells.
    Flat,
    /// C-2 from a hand prior: Gaussian blobs on the formula's regions.
    Regions,
    /// C-2 from the hand prior's blobs, each region's scaled by PathNet's
    /// mean heat inside it (the hottest region's by 1): the prior's shape,
    /// PathNet's choice among the regions.
    Weighted,
    /// C-2 from the optimal path's cells (`nngtl optimum`): the training
    /// label itself, the best PathNet could predict.
    Oracle,
    /// PathNet's heatmap, StateNet never consulted (alpha = 0).
    NoState,
    /// Both networks run once, at the prefix tree's root; every suffix tree
    /// reuses that prediction instead of running them at its own root.
    Reuse,
}

impl Arm {
    /// The strategy's name (the command line's, the recording's).
    pub const fn name(self) -> &'static str {
        match self {
            Arm::Full => "nn",
            Arm::Flat => "nn-flat",
            Arm::Regions => "nn-regions",
            Arm::Weighted => "nn-weighted",
            Arm::Oracle => "nn-oracle",
            Arm::NoState => "nn-nostate",
            Arm::Reuse => "nn-reuse",
        }
    }

    /// One line of what the arm does.
    pub const fn doc(self) -> &'static str {
        match self {
            Arm::Full => "NN-guided: the biased steps with StateNet and PathNet (C-1, C-2)",
            Arm::Flat => "ablation: NN-guided with a flat heatmap in C-2 (no PathNet)",
            Arm::Regions => {
                "ablation: NN-guided with a hand prior on the task's regions in C-2 (no PathNet)"
            }
            Arm::Weighted => {
                "ablation: NN-guided with the hand prior's region blobs, each weighted by PathNet's heat in its region"
            }
            Arm::Oracle => {
                "ablation: NN-guided with the optimal path's cells in C-2 (PathNet's label, an upper bound)"
            }
            Arm::NoState => "ablation: NN-guided without StateNet (alpha = 0)",
            Arm::Reuse => {
                "ablation: NN-guided, the suffix trees reusing the prefix tree's predictions"
            }
        }
    }
}
