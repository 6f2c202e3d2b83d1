//! An evaluation's journal: each episode run's result, one JSON line, appended as the episode
//! ends. The study's evaluation of one task and split runs thousands of episodes (hours on two
//! cores, longer than the jobs that run it here), so an interrupted evaluation must go on from
//! the episodes it has, not start over.
//!
//! Each worker appends to its own file (`TASK_SPLIT.rankN.jsonl` in the journal's directory) and
//! every worker reads them all. A line is keyed by the method run's fingerprint
//! ([`Method::fingerprint`]: its configs and checkpoints), the evaluation seed and the episode,
//! so a result is reused only for the very run that made it (the code that ran it is not in the
//! key: a change to the simulator or the runner calls for a fresh journal). A process killed
//! mid-write leaves a torn last line: it is dropped (its episode runs again). Any other
//! unreadable line is an error that names the file and line.
//!
//! [`Method::fingerprint`]: super::method::Method::fingerprint

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::ChainError;
use super::runner::EpisodeResult;
use crate::episode::{Split, Task};

/// One journaled episode run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The method run's fingerprint (one training seed's skills).
    pub run: u32,
    /// The method's name and training seed, for a person reading the journal (`run-study
    /// --status`); the fingerprint is what counts.
    pub method: String,
    pub training_seed: Option<u64>,
    pub evaluation_seed: u64,
    pub result: EpisodeResult,
}

impl Entry {
    /// What the entry is the result of: (run, evaluation seed, episode).
    pub fn key(&self) -> (u32, u64, usize) {
        (self.run, self.evaluation_seed, self.result.episode_id)
    }
}

/// This worker's journal file of one task and split, open for appending.
pub struct Journal {
    path: PathBuf,
    file: File,
}

impl Journal {
    /// Reads every worker's journal of `task` and `split` in `dir` and opens this worker's
    /// (`rank`) for appending, first cutting off a torn last line.
    pub fn open(dir: &Path, task: Task, split: Split, rank: usize) -> Result<(Journal, Vec<Entry>), ChainError> {
        std::fs::create_dir_all(dir).map_err(|e| fail(dir, e.to_string()))?;
        let path = dir.join(format!("{}.rank{rank}.jsonl", stem(task, split)));
        let (entries, whole) = scan(dir, task, split, &path)?;
        let file = OpenOptions::new().create(true).append(true).open(&path).map_err(|e| fail(&path, e.to_string()))?;
        file.set_len(whole).map_err(|e| fail(&path, e.to_string()))?;
        Ok((Journal { path, file }, entries))
    }

    /// Every worker's journaled runs of `task` and `split` in `dir` (none where it has none),
    /// leaving the files as they are.
    pub fn entries(dir: &Path, task: Task, split: Split) -> Result<Vec<Entry>, ChainError> {
        if !dir.exists() {
            return Ok(Vec::new());
        }
        Ok(scan(dir, task, split, Path::new(""))?.0)
    }

    /// Appends `entry` as one line, in one write.
    pub fn append(&mut self, entry: &Entry) -> Result<(), ChainError> {
        let mut line = serde_json::to_vec(entry).expect("plain data serializes");
        line.push(b'\n');
        self.file.write_all(&line).map_err(|e| fail(&self.path, e.to_string()))
    }

    /// Deletes every worker's journal of `task` and `split` (once its report is written).
    pub fn remove(dir: &Path, task: Task, split: Split) -> Result<(), ChainError> {
        if !dir.exists() {
            return Ok(());
        }
        for path in files(dir, task, split)? {
            std::fs::remove_file(&path).map_err(|e| fail(&path, e.to_string()))?;
        }
        Ok(())
    }
}

fn stem(task: Task, split: Split) -> String {
    format!("{}_{}", task.name(), split.name())
}

fn fail(path: &Path, message: String) -> ChainError {
    ChainError::Journal { path: path.to_path_buf(), message }
}

/// The journal files of `task` and `split` in `dir`, every worker's, in name order.
fn files(dir: &Path, task: Task, split: Split) -> Result<Vec<PathBuf>, ChainError> {
    let prefix = format!("{}.rank", stem(task, split));
    let listing = std::fs::read_dir(dir).map_err(|e| fail(dir, e.to_string()))?;
    let mut paths = Vec::new();
    for entry in listing {
        let path = entry.map_err(|e| fail(dir, e.to_string()))?.path();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if name.starts_with(&prefix) && name.ends_with(".jsonl") {
            paths.push(path);
        }
    }
    paths.sort();
    Ok(paths)
}

/// Every worker's entries of `task` and `split` in `dir`, and the length of the whole lines of
/// `own` (0 where it is not among them), each file read once.
fn scan(dir: &Path, task: Task, split: Split, own: &Path) -> Result<(Vec<Entry>, u64), ChainError> {
    let mut entries = Vec::new();
    let mut own_whole = 0;
    for path in files(dir, task, split)? {
        let (theirs, whole) = read(&path)?;
        if path == own {
            own_whole = whole;
        }
        entries.extend(theirs);
    }
    Ok((entries, own_whole))
}

/// The entries of one journal file and the length of its whole lines (a last line without its
/// newline is torn: left out).
fn read(path: &Path) -> Result<(Vec<Entry>, u64), ChainError> {
    let bytes = std::fs::read(path).map_err(|e| fail(path, e.to_string()))?;
    let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut entries = Vec::new();
    for (number, line) in bytes[..whole].split(|&b| b == b'\n').enumerate().filter(|(_, l)| !l.is_empty()) {
        let entry = serde_json::from_slice(line)
            .map_err(|e| fail(path, format!("line {} is not a journaled episode ({e}); delete the file to run its episodes again", number + 1)))?;
        entries.push(entry);
    }
    Ok((entries, whole as u64))
}
