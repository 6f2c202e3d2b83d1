//! The tasks and the dataset splits of the paper's "Dataset and Episodes" appendix:
//!
//! - train: macro layouts 0–3 × micro variations 0–15 (64 scenes) × 100 episodes = 6400;
//! - cross-configuration: macro layouts 0–3 × micro variations 16–20 (20 scenes), 100 episodes;
//! - cross-layout: macro layout 4 (its 21 variations), 100 episodes.
//!
//! A split is a pure function of (task, split, seed): episode i's own seed is derived from the
//! three and i, so episodes can be generated in any order, or in parallel, with the same result.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::generator::{GenerationStats, generate_episode};
use super::{Episode, EpisodeError, SceneId, read_episodes, write_episodes};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    TidyHouse,
    PrepareGroceries,
    SetTable,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    Train,
    CrossConfiguration,
    CrossLayout,
}

impl Task {
    pub const ALL: [Task; 3] = [Task::TidyHouse, Task::PrepareGroceries, Task::SetTable];

    pub fn name(self) -> &'static str {
        match self {
            Task::TidyHouse => "tidy_house",
            Task::PrepareGroceries => "prepare_groceries",
            Task::SetTable => "set_table",
        }
    }
}

impl Split {
    pub const ALL: [Split; 3] = [Split::Train, Split::CrossConfiguration, Split::CrossLayout];

    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::CrossConfiguration => "cross_configuration",
            Split::CrossLayout => "cross_layout",
        }
    }

    /// The scenes the split draws from.
    pub fn scenes(self) -> Vec<SceneId> {
        let (macros, micros) = match self {
            Split::Train => (0..4, 0..16),
            Split::CrossConfiguration => (0..4, 16..21),
            Split::CrossLayout => (4..5, 0..21),
        };
        macros.flat_map(|m| micros.clone().map(move |u| SceneId { macro_id: m, micro_id: u })).collect()
    }

    /// Number of episodes in the split.
    pub fn episode_count(self) -> usize {
        match self {
            Split::Train => 100 * self.scenes().len(),
            Split::CrossConfiguration | Split::CrossLayout => 100,
        }
    }

    /// The scene of episode `index`: training takes 100 consecutive episodes per scene; the
    /// evaluation splits go round their scenes.
    pub fn scene_of(self, index: usize) -> SceneId {
        let scenes = self.scenes();
        match self {
            Split::Train => scenes[index / 100],
            _ => scenes[index % scenes.len()],
        }
    }
}

/// The seed of episode `index` of (task, split, seed): SplitMix64 over the four, so that
/// neighbouring indices and seeds give unrelated streams.
pub fn episode_seed(task: Task, split: Split, seed: u64, index: usize) -> u64 {
    let mut x = seed;
    for part in [task as u64 + 1, split as u64 + 1, index as u64] {
        x = splitmix64(x ^ part.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    }
    x
}

fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// Where a split lives in the repository (the evaluation splits are committed).
/// The seed of the committed evaluation splits (and of the train splits `generate-episodes`
/// writes by default).
pub const DEFAULT_SEED: u64 = 2023;

pub fn split_path(root: &Path, task: Task, split: Split) -> PathBuf {
    root.join(task.name()).join(format!("{}.jsonl.gz", split.name()))
}

/// Generates episodes `indices` of (task, split, seed) on all cores, in order, calling
/// `progress` after each.
pub fn generate(
    task: Task,
    split: Split,
    seed: u64,
    indices: std::ops::Range<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<(Vec<Episode>, GenerationStats), EpisodeError> {
    let results: Vec<Result<(Episode, GenerationStats), EpisodeError>> = indices
        .into_par_iter()
        .map(|i| {
            let result = generate_episode(task, split, i, split.scene_of(i), episode_seed(task, split, seed, i));
            progress();
            result
        })
        .collect();
    let mut episodes = Vec::with_capacity(results.len());
    let mut stats = GenerationStats::default();
    for result in results {
        let (episode, s) = result?;
        episodes.push(episode);
        stats.merge(&s);
    }
    Ok((episodes, stats))
}

/// The split from `path` if it exists, else generated (with seed `seed`) and written there.
pub fn load_or_generate(path: &Path, task: Task, split: Split, seed: u64) -> Result<Vec<Episode>, EpisodeError> {
    if path.exists() {
        let episodes = read_episodes(path)?;
        if episodes.iter().any(|e| e.task != task || e.split != split) {
            return Err(EpisodeError::File { path: path.to_path_buf(), message: format!("is not the {} split of {}", split.name(), task.name()) });
        }
        return Ok(episodes);
    }
    let (episodes, _) = generate(task, split, seed, 0..split.episode_count(), &|| {})?;
    write_episodes(path, &episodes)?;
    Ok(episodes)
}
