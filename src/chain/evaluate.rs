//! The evaluation driver: every method (once per training seed) on every episode from every
//! evaluation seed's starts, episodes on threads and shared among workers, journaled so a
//! stopped evaluation goes on where it stopped; gathered into a [`Report`].

use std::collections::HashMap;
use std::path::Path;

use super::ChainError;
use super::journal::{Entry, Journal};
use super::method::Method;
use super::report::{MethodReport, Report, Run};
use super::runner::{EpisodeResult, run_episode};
use super::stages::stages;
use crate::distributed::{DistributedError, Solo, Workers};
use crate::episode::{Episode, Split, Task};

/// Evaluates each method (given once per training seed) on `episodes` from each evaluation
/// seed's starts, `threads` episodes at a time; `on_episode` is called after every episode with
/// its method's name and the episode runs still to go (a progress bar).
pub fn evaluate(
    task: Task,
    split: Split,
    methods: &[Vec<Method>],
    episodes: &[Episode],
    seeds: &[u64],
    threads: usize,
    on_episode: impl FnMut(&str, usize),
) -> Result<Report, ChainError> {
    let report = evaluate_together(task, split, methods, episodes, seeds, &Solo, threads, None, on_episode)?;
    Ok(report.expect("a worker alone is the leader"))
}

/// `evaluate` shared among `workers` (all call it with the same arguments): each runs every
/// `count`-th episode run, `threads` at a time, and the leader gathers them into the report
/// (`None` elsewhere), the same as one process on one thread would write, since an episode's
/// result depends only on its episode, method and seed. With a `journal` directory, the runs
/// journaled there are not run again and each new one is journaled as it ends (see
/// [`Journal`]). `on_episode` is called after each of this worker's episodes, on the calling
/// thread, with its method's name and this worker's runs still to go.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_together(
    task: Task,
    split: Split,
    methods: &[Vec<Method>],
    episodes: &[Episode],
    seeds: &[u64],
    workers: &dyn Workers,
    threads: usize,
    journal: Option<&Path>,
    mut on_episode: impl FnMut(&str, usize),
) -> Result<Option<Report>, ChainError> {
    // Every (method, training seed, evaluation seed, episode), in report order.
    let jobs: Vec<(&Method, u64, &Episode)> =
        methods.iter().flatten().flat_map(|method| seeds.iter().flat_map(move |&seed| episodes.iter().map(move |episode| (method, seed, episode)))).collect();
    let mut results: Vec<Option<EpisodeResult>> = vec![None; jobs.len()];
    let mut journal = match journal {
        Some(dir) => {
            let (journal, entries) = Journal::open(dir, task, split, workers.rank())?;
            let index: HashMap<(u32, u64, usize), usize> =
                jobs.iter().enumerate().map(|(i, (method, seed, episode))| ((method.fingerprint(), *seed, episode.episode_id), i)).collect();
            for entry in entries {
                if let Some(&i) = index.get(&entry.key()) {
                    results[i] = Some(entry.result);
                }
            }
            // Every worker has read the journal before any appends to it.
            workers.gather_all(0);
            Some(journal)
        }
        None => None,
    };
    // The runs left, episode by episode (each with every seed and method run): a stopped
    // evaluation's journal then holds the same episodes of every method.
    let mut left: Vec<usize> = (0..jobs.len()).filter(|&i| results[i].is_none()).collect();
    left.sort_by_key(|&i| (i % episodes.len().max(1), i / episodes.len().max(1) % seeds.len().max(1), i));
    let indices: Vec<usize> = left.iter().copied().skip(workers.rank()).step_by(workers.count()).collect();
    let mut left_here = indices.len();
    let mine = run_in_parallel(&jobs, &indices, threads, |index, result| {
        if let Some(journal) = journal.as_mut() {
            let (method, evaluation_seed, _) = jobs[index];
            let entry = Entry { run: method.fingerprint(), method: method.name.clone(), training_seed: method.training_seed, evaluation_seed, result: result.clone() };
            journal.append(&entry)?;
        }
        left_here -= 1;
        on_episode(&jobs[index].0.name, left_here);
        Ok(())
    })?;
    let bytes = serde_json::to_vec(&mine).expect("plain data serializes");
    let Some(gathered) = workers.gather_bytes(&bytes) else { return Ok(None) };
    for (rank, bytes) in gathered.iter().enumerate() {
        let theirs: Vec<(usize, EpisodeResult)> = serde_json::from_slice(bytes).map_err(|e| DistributedError::Worker { rank, message: format!("sent unreadable results ({e})") })?;
        for (index, result) in theirs {
            if let Some(slot) = results.get_mut(index) {
                *slot = Some(result);
            }
        }
    }
    let rank_of = |index: usize| left.iter().position(|&i| i == index).map_or(0, |p| p % workers.count());
    let mut results = results.into_iter().enumerate().map(|(index, r)| r.ok_or_else(|| DistributedError::Worker { rank: rank_of(index), message: format!("sent no result for run {index}") }));

    let names: Vec<String> = stages(task).into_iter().map(|s| s.name).collect();
    let mut reports = Vec::new();
    for per_seed in methods {
        let mut runs = Vec::new();
        for method in per_seed {
            for &seed in seeds {
                let results = results.by_ref().take(episodes.len()).collect::<Result<Vec<_>, _>>()?;
                runs.push(Run::of(method.training_seed, seed, names.len(), results));
            }
        }
        let name = per_seed.first().map_or_else(String::new, |m| m.name.clone());
        reports.push(MethodReport::of(name, &names, runs));
    }
    Ok(Some(Report { task, split, episodes: episodes.len(), evaluation_seeds: seeds.to_vec(), methods: reports }))
}

/// Runs the episode runs `indices` of `jobs` on `threads` threads (each episode builds its own
/// simulation and renderer), calling `on_result` on this thread as each ends; their results by
/// index, in index order. An error (a run's, or `on_result`'s) stops the threads taking new
/// runs, and the error of the earliest failed run comes back.
fn run_in_parallel(
    jobs: &[(&Method, u64, &Episode)],
    indices: &[usize],
    threads: usize,
    mut on_result: impl FnMut(usize, &EpisodeResult) -> Result<(), ChainError>,
) -> Result<Vec<(usize, EpisodeResult)>, ChainError> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let (sender, receiver) = std::sync::mpsc::channel();
    let mut done = Vec::with_capacity(indices.len());
    let mut errors = Vec::new();
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, indices.len().max(1)) {
            let sender = sender.clone();
            let (next, failed) = (&next, &failed);
            scope.spawn(move || {
                while !failed.load(Ordering::Relaxed) {
                    let Some(&index) = indices.get(next.fetch_add(1, Ordering::Relaxed)) else { break };
                    let (method, seed, episode) = jobs[index];
                    let result = run_episode(episode, method, seed);
                    failed.fetch_or(result.is_err(), Ordering::Relaxed);
                    if sender.send((index, result)).is_err() {
                        break;
                    }
                }
            });
        }
        // The threads' senders are all that is left: the loop ends when the last one ends.
        drop(sender);
        for (index, result) in receiver {
            match result.and_then(|result| on_result(index, &result).map(|()| result)) {
                Ok(result) => done.push((index, result)),
                Err(e) => {
                    failed.store(true, Ordering::Relaxed);
                    errors.push((index, e));
                }
            }
        }
    });
    if let Some((_, e)) = errors.into_iter().min_by_key(|(index, _)| *index) {
        return Err(e);
    }
    done.sort_by_key(|(index, _)| *index);
    Ok(done)
}
