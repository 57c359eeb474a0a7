//! The NN-guided strategy with parts swapped out, to measure what each part
//! adds (`nn-flat`, `nn-regions`, `nn-weighted`, `nn-oracle`, `nn-nostate`): the heatmap C-2
//! draws from, and whether StateNet weights S-1 to S-3 (C-1); and whether
//! suffix trees need predictions of their own (`nn-reuse`). Each arm is the
//! [`super::NnSampler`] with another [`Arm`]; the heatmaps here are the
//! simplest stand-ins for PathNet, and the best it could learn.

use crate::nn::encode::{GRID, path_mask};
use crate::optimum::{OptimumOptions, optimum};
use crate::problem::Problem;
use crate::tree::Phase;
use crate::workspace::{Location, Point};

pub use super::arm::Arm;

/// Standard deviation of a region blob, in cells.
pub const BLOB_SD_CELLS: f64 = 3.0;
/// The hand prior's value far from every region.
pub const BLOB_FLOOR: f32 = 0.05;
/// The oracle heatmap's value off the optimal path.
pub const ORACLE_FLOOR: f32 = 0.01;

/// The heatmaps an arm draws from instead of PathNet's (`None`: PathNet's).
#[derive(Clone, Debug)]
pub enum Stand {
    /// PathNet's heatmap.
    PathNet,
    /// One heatmap for every tree.
    Fixed(Vec<f32>),
    /// The region blobs, weighted by each tree root's PathNet heatmap.
    Weighted(RegionBlobs),
    /// The optimal prefix for the prefix tree, the optimal cycle for suffix trees.
    ByPhase {
        /// The prefix tree's.
        prefix: Vec<f32>,
        /// Every suffix tree's.
        suffix: Vec<f32>,
    },
}

impl Stand {
    /// The stand-in heatmap of `arm` for `problem` (`GRID x GRID`, row 0 at
    /// the top); the oracle's fails when the problem has no optimum.
    pub fn of(arm: Arm, problem: &Problem) -> Result<Stand, String> {
        Ok(match arm {
            Arm::Full | Arm::NoState | Arm::Reuse => Stand::PathNet,
            Arm::Flat => Stand::Fixed(vec![1.0; GRID * GRID]),
            Arm::Regions => Stand::Fixed(region_prior(problem)),
            Arm::Weighted => Stand::Weighted(RegionBlobs::of(problem)),
            Arm::Oracle => {
                let opts = OptimumOptions {
                    max_resolution: 32,
                    ..OptimumOptions::default()
                };
                let opt = optimum(problem, &opts).map_err(|e| format!("nn-oracle: {e}"))?;
                let mask = |path: &[Point]| -> Vec<f32> {
                    path_mask(problem, path)
                        .into_iter()
                        .map(|v| if v > 0 { 1.0 } else { ORACLE_FLOOR })
                        .collect()
                };
                let mut cycle = opt.plan.suffix.clone();
                cycle.extend(opt.plan.suffix.first().copied());
                Stand::ByPhase {
                    prefix: mask(&opt.prefix.points),
                    suffix: mask(&cycle),
                }
            }
        })
    }

    /// The heatmap a tree of `phase` draws from instead of PathNet's
    /// `predicted` one (`None`: PathNet's own).
    pub fn stand_in(&self, phase: Phase, predicted: &[f32]) -> Option<Vec<f32>> {
        match (self, phase) {
            (Stand::PathNet, _) => None,
            (Stand::Fixed(h), _) => Some(h.clone()),
            (Stand::Weighted(blobs), _) => Some(blobs.weighted(predicted)),
            (Stand::ByPhase { prefix, .. }, Phase::Prefix) => Some(prefix.clone()),
            (Stand::ByPhase { suffix, .. }, Phase::Suffix(_)) => Some(suffix.clone()),
        }
    }
}

/// The hand prior: for every cell, `exp(-d^2 / (2 sd^2))` with `d` the
/// distance in cells from the cell's centre to the nearest region the
/// formula reads (0 inside it), at least [`BLOB_FLOOR`].
pub fn region_prior(problem: &Problem) -> Vec<f32> {
    let blobs = RegionBlobs::of(problem);
    blobs.combine(&vec![1.0; blobs.regions.len()])
}

/// One Gaussian blob per region the formula reads, kept apart so that each
/// can be scaled on its own ([`Arm::Weighted`]).
#[derive(Clone, Debug)]
pub struct RegionBlobs {
    regions: Vec<Blob>,
}

/// A region's blob: the cells inside it, and every cell where its blob is
/// above the floor with that value.
#[derive(Clone, Debug)]
struct Blob {
    inside: Vec<u32>,
    cells: Vec<(u32, f32)>,
}

impl RegionBlobs {
    /// The blobs of `problem`'s regions that the formula reads (distances
    /// from cell centres to the polygon, in cells, as [`region_prior`]).
    pub fn of(problem: &Problem) -> RegionBlobs {
        let ws = &problem.workspace;
        let (min, max) = crate::nn::encode::frame(ws);
        let (w, h) = (max.x - min.x, max.y - min.y);
        let cell = (w / GRID as f64).max(h / GRID as f64);
        let mut regions = Vec::new();
        for r in (0..ws.regions.len()).filter(|&r| problem.region_letter(r) != 0) {
            let poly = &ws.regions[r].polygon;
            let mut blob = Blob {
                inside: Vec::new(),
                cells: Vec::new(),
            };
            for row in 0..GRID {
                for col in 0..GRID {
                    let p = Point::new(
                        min.x + (col as f64 + 0.5) * w / GRID as f64,
                        max.y - (row as f64 + 0.5) * h / GRID as f64,
                    );
                    let index = (row * GRID + col) as u32;
                    let d = if poly.locate(&p) == Location::Outside {
                        poly.boundary_distance(&p) / cell
                    } else {
                        blob.inside.push(index);
                        0.0
                    };
                    let v = (-d * d / (2.0 * BLOB_SD_CELLS * BLOB_SD_CELLS)).exp() as f32;
                    if v > BLOB_FLOOR {
                        blob.cells.push((index, v));
                    }
                }
            }
            // A region smaller than a cell: its hottest cell stands for it.
            if blob.inside.is_empty()
                && let Some(&(c, _)) = blob.cells.iter().max_by(|a, b| a.1.total_cmp(&b.1))
            {
                blob.inside.push(c);
            }
            regions.push(blob);
        }
        RegionBlobs { regions }
    }

    /// The blobs scaled by `weights` (one per region) and combined by their
    /// maximum, at least [`BLOB_FLOOR`].
    fn combine(&self, weights: &[f32]) -> Vec<f32> {
        let mut out = vec![BLOB_FLOOR; GRID * GRID];
        for (blob, &w) in self.regions.iter().zip(weights) {
            for &(c, v) in &blob.cells {
                let o = &mut out[c as usize];
                *o = o.max(w * v);
            }
        }
        out
    }

    /// Each region's weight: `heat`'s mean over the region's cells, divided
    /// by the largest region's mean (all 1 when no region has any heat).
    pub fn weights(&self, heat: &[f32]) -> Vec<f32> {
        let means: Vec<f32> = self
            .regions
            .iter()
            .map(|b| {
                let sum: f32 = b.inside.iter().map(|&c| heat[c as usize]).sum();
                sum / b.inside.len().max(1) as f32
            })
            .collect();
        let top = means.iter().copied().fold(0.0f32, f32::max);
        if top > 0.0 {
            means.iter().map(|m| m / top).collect()
        } else {
            vec![1.0; means.len()]
        }
    }

    /// The blobs weighted by PathNet's `heat` ([`RegionBlobs::weights`]).
    pub fn weighted(&self, heat: &[f32]) -> Vec<f32> {
        self.combine(&self.weights(heat))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{Scenario, problem_of};

    #[test]
    fn the_region_prior_is_hot_on_the_regions_and_floored_elsewhere() {
        let text = "formula = \"<> l1\"\n[workspace]\nbounds = [[0.0, 0.0], [1.0, 1.0]]\nstart = [0.1, 0.1]\n[[workspace.regions]]\nlabel = \"l1\"\npolygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]\n[[workspace.regions]]\nlabel = \"l9\"\npolygon = [[0.1, 0.8], [0.2, 0.8], [0.2, 0.9], [0.1, 0.9]]\n";
        let sc = Scenario::from_toml_str(text, "t.toml").expect("scenario");
        let p = problem_of(&sc, None).expect("problem");
        let h = region_prior(&p);
        let at = |x: f64, y: f64| {
            let col = (x * GRID as f64) as usize;
            let row = ((1.0 - y) * GRID as f64) as usize;
            h[row * GRID + col]
        };
        assert_eq!(at(0.85, 0.85), 1.0, "inside l1");
        // The cell whose centre is 3.5 cells right of l1's edge (x = 0.9175).
        let expected = (-(3.5f32 * 3.5) / (2.0 * 9.0)).exp();
        assert!(
            (at(0.9175, 0.85) - expected).abs() < 1e-3,
            "{}",
            at(0.9175, 0.85)
        );
        // l9 is not in the formula: no blob there, the floor.
        assert_eq!(at(0.15, 0.85), BLOB_FLOOR);
        assert_eq!(at(0.5, 0.2), BLOB_FLOOR);
    }

    #[test]
    fn weighted_blobs_follow_the_heat_inside_each_region() {
        let text = "formula = \"<> l1 && <> l2\"\n[workspace]\nbounds = [[0.0, 0.0], [1.0, 1.0]]\nstart = [0.5, 0.5]\n[[workspace.regions]]\nlabel = \"l1\"\npolygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]\n[[workspace.regions]]\nlabel = \"l2\"\npolygon = [[0.1, 0.1], [0.2, 0.1], [0.2, 0.2], [0.1, 0.2]]\n";
        let sc = Scenario::from_toml_str(text, "t.toml").expect("scenario");
        let p = problem_of(&sc, None).expect("problem");
        let blobs = RegionBlobs::of(&p);
        let cell = |x: f64, y: f64| {
            let col = (x * GRID as f64) as usize;
            let row = ((1.0 - y) * GRID as f64) as usize;
            row * GRID + col
        };
        // With equal weights the blobs are the hand prior.
        assert_eq!(blobs.combine(&[1.0, 1.0]), region_prior(&p));
        // Heat 0.8 inside l1, 0.2 inside l2, 0.05 elsewhere.
        let mut heat = vec![0.05f32; GRID * GRID];
        for (i, v) in heat.iter_mut().enumerate() {
            let (row, col) = (i / GRID, i % GRID);
            let (x, y) = (
                (col as f64 + 0.5) / GRID as f64,
                1.0 - (row as f64 + 0.5) / GRID as f64,
            );
            if (0.8..=0.9).contains(&x) && (0.8..=0.9).contains(&y) {
                *v = 0.8;
            } else if (0.1..=0.2).contains(&x) && (0.1..=0.2).contains(&y) {
                *v = 0.2;
            }
        }
        let w = blobs.weights(&heat);
        assert_eq!(w[0], 1.0);
        assert!((w[1] - 0.25).abs() < 1e-6, "{w:?}");
        let h = blobs.weighted(&heat);
        assert_eq!(h[cell(0.85, 0.85)], 1.0);
        assert!((h[cell(0.15, 0.15)] - 0.25).abs() < 1e-6);
        assert_eq!(h[cell(0.5, 0.5)], BLOB_FLOOR);
        // No heat in any region: the plain prior.
        assert_eq!(blobs.weighted(&vec![0.0; GRID * GRID]), region_prior(&p));
    }
}
