//! The study of the paper's Section 5: train every learned skill that each method chains on
//! each task (every training seed), evaluate every method on each task's evaluation splits
//! (every evaluation seed), and report the average success beside the paper's own numbers.
//!
//! A study resumes where it stopped: a skill whose training finished (its `summary.json` has
//! a final evaluation at the training config's total steps) is kept, one with a checkpoint goes
//! on from it, a task and split whose report exists is not evaluated again (its tables are
//! drawn again from its JSON, in the current format), and one whose
//! evaluation was stopped goes on from its journal (`evaluation/journal/`). So a study longer
//! than any one job survives interruptions: run the same command again.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::journal::Journal;
use super::evaluate::evaluate_together;
use super::report::Report;
use super::ChainError;
use super::method::{Method, MethodConfig};
use crate::distributed::Workers;
use crate::episode::{DEFAULT_SEED, Split, Task, load_or_generate, read_episodes, split_path};
use crate::rl::checkpoint::Checkpoint;
use crate::rl::config::{EpisodeSource, TrainConfig};
use crate::rl::train::{TrainOptions, TrainSummary, train_together};
use crate::task::EnvConfig;

/// A study config (`configs/studies/`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    pub tasks: Vec<Task>,
    /// Method configs; their checkpoint paths say where each skill's training goes.
    pub methods: Vec<PathBuf>,
    /// The training config of every learned skill.
    pub train: PathBuf,
    #[serde(default = "both_splits")]
    pub splits: Vec<Split>,
    /// Episodes per split (the paper: 100).
    pub episodes: usize,
    pub evaluation_seeds: Vec<u64>,
}

fn both_splits() -> Vec<Split> {
    vec![Split::CrossConfiguration, Split::CrossLayout]
}

impl StudyConfig {
    pub fn from_file(path: &Path) -> Result<StudyConfig, ChainError> {
        let fail = |message: String| ChainError::Config { path: path.to_path_buf(), message };
        let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
        let config: StudyConfig = toml::from_str(&text).map_err(|e| fail(e.message().to_string()))?;
        if config.tasks.is_empty() || config.methods.is_empty() || config.splits.is_empty() || config.episodes == 0 || config.evaluation_seeds.is_empty() {
            return Err(fail("a study needs tasks, methods, splits, episodes and evaluation seeds".into()));
        }
        Ok(config)
    }
}

/// One skill to train: its config, the seed, and where its checkpoint goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrainingJob {
    pub skill: PathBuf,
    pub seed: u64,
    pub checkpoint: PathBuf,
}

impl TrainingJob {
    fn out(&self) -> PathBuf {
        self.checkpoint.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }

    /// The run's `summary.json`, where it has a readable one (a finished training writes it).
    fn summary(&self) -> Option<TrainSummary> {
        std::fs::read_to_string(self.out().join("summary.json")).ok().and_then(|t| serde_json::from_str(&t).ok())
    }

    /// Trained to `total_steps`: the run's summary says so and holds its final evaluation.
    fn finished(&self, total_steps: u64) -> bool {
        self.summary().is_some_and(|s| finished_summary(&s, total_steps))
    }
}

/// Whether a run's summary is that of a training to `total_steps`, with its final evaluation.
fn finished_summary(summary: &TrainSummary, total_steps: u64) -> bool {
    summary.final_evaluation.is_some() && summary.env_steps >= total_steps
}

/// A run summary's held-out success and training time, as the reports show them ("—" where it
/// has none).
fn held_out_and_time(summary: Option<&TrainSummary>) -> (String, String) {
    let held_out = summary.and_then(|s| s.final_evaluation.as_ref()).map_or("—".to_string(), |e| format!("{:.0}%", 100.0 * e.success_rate));
    let time = summary.map_or("—".to_string(), |s| format!("{:.0} min", s.seconds / 60.0));
    (held_out, time)
}

/// Every learned skill that the study's methods chain on its tasks, once per training seed
/// (a method without training seeds counts as seed 0), each checkpoint once.
pub fn training_jobs(config: &StudyConfig) -> Result<Vec<TrainingJob>, ChainError> {
    let mut jobs: Vec<TrainingJob> = Vec::new();
    for path in &config.methods {
        let method = MethodConfig::from_file(path)?;
        let seeds = if method.training_seeds.is_empty() { vec![0] } else { method.training_seeds.clone() };
        for &task in &config.tasks {
            for (skill, checkpoint) in method.learned_skills(task) {
                for &seed in &seeds {
                    let checkpoint = PathBuf::from(checkpoint.to_string_lossy().replace("{seed}", &seed.to_string()));
                    if !jobs.iter().any(|j| j.checkpoint == checkpoint) {
                        jobs.push(TrainingJob { skill: skill.clone(), seed, checkpoint });
                    }
                }
            }
        }
    }
    Ok(jobs)
}

/// How long each stage of a study took, added up over its invocations (`timings.json`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Timings {
    /// (what, seconds): "train CHECKPOINT", "evaluate TASK SPLIT", "generate TASK train".
    pub stages: Vec<(String, f64)>,
}

impl Timings {
    fn load(path: &Path) -> Timings {
        std::fs::read_to_string(path).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or_default()
    }

    /// The seconds spent on the stage `what` so far, where it has begun.
    fn spent(&self, what: &str) -> Option<f64> {
        self.stages.iter().find(|(w, _)| w == what).map(|&(_, seconds)| seconds)
    }

    fn add(&mut self, what: String, seconds: f64) {
        match self.stages.iter_mut().find(|(w, _)| *w == what) {
            Some((_, s)) => *s += seconds,
            None => self.stages.push((what, seconds)),
        }
    }
}

/// A stage's clock: it adds the time since its last tick to the stage's total in the timings and
/// saves them every so often as the stage goes, so a study stopped mid-stage (as a long one
/// is) still counts the time it spent. The first failure to save comes back from `finish`.
struct StageClock<'a> {
    what: String,
    timings: &'a mut Timings,
    save: &'a dyn Fn(&Timings) -> Result<(), ChainError>,
    ticked: Instant,
    saved: Instant,
    failure: Option<ChainError>,
}

impl<'a> StageClock<'a> {
    /// How often (s) the timings are saved while a stage goes.
    const SAVE_EVERY: f64 = 10.0;

    fn start(what: String, timings: &'a mut Timings, save: &'a dyn Fn(&Timings) -> Result<(), ChainError>) -> StageClock<'a> {
        StageClock { what, timings, save, ticked: Instant::now(), saved: Instant::now(), failure: None }
    }

    fn tick(&mut self) {
        self.timings.add(self.what.clone(), self.ticked.elapsed().as_secs_f64());
        self.ticked = Instant::now();
        if self.failure.is_none() && self.saved.elapsed().as_secs_f64() >= Self::SAVE_EVERY {
            self.failure = (self.save)(self.timings).err();
            self.saved = Instant::now();
        }
    }

    fn finish(mut self) -> Result<(), ChainError> {
        self.tick();
        match self.failure {
            Some(e) => Err(e),
            None => (self.save)(self.timings),
        }
    }
}

/// What one invocation of a study did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StudyProgress {
    pub trained: usize,
    pub kept: usize,
    pub evaluated: usize,
    pub reused: usize,
}

/// What the study tells its caller as it goes (a progress bar, a log line).
pub trait StudyWatcher {
    fn stage(&mut self, what: &str);
    fn update(&mut self, _env_steps: u64, _total_steps: u64) {}
    /// An episode run ended, `left` runs to go.
    fn episode(&mut self, _left: usize) {}
}

/// Runs (or resumes) the study of `config` with `workers` (they train each skill together and
/// share each evaluation), writing its reports, `timings.json` and `study.md` to `out`.
pub fn run_study(config: &StudyConfig, out: &Path, threads: usize, workers: &dyn Workers, watch: &mut dyn StudyWatcher) -> Result<StudyProgress, ChainError> {
    let train = TrainConfig::from_file(&config.train)?;
    let timings_path = out.join("timings.json");
    let mut timings = Timings::load(&timings_path);
    let mut progress = StudyProgress::default();
    let save_timings = |timings: &Timings| -> Result<(), ChainError> {
        if workers.is_leader() {
            crate::io::write_atomic(&timings_path, serde_json::to_string_pretty(timings).expect("plain data serializes").as_bytes())?;
        }
        Ok(())
    };

    for job in training_jobs(config)? {
        if job.finished(train.total_steps) {
            progress.kept += 1;
            continue;
        }
        let skill = EnvConfig::from_file(&job.skill)?;
        if train.episodes == EpisodeSource::Train {
            let started = Instant::now();
            if let Some(task) = ensure_train_split(&skill, workers, watch)? {
                timings.add(format!("generate {} train", task.name()), started.elapsed().as_secs_f64());
            }
        }
        let what = format!("train {}", job.checkpoint.display());
        watch.stage(&what);
        let options = TrainOptions {
            skill_path: job.skill.clone(),
            skill,
            train: train.clone(),
            seed: job.seed,
            out: job.out(),
            resume: job.checkpoint.exists(),
            // The study owns its checkpoint directories: one without a checkpoint holds
            // nothing a run could continue, and starts over.
            overwrite: true,
            threads,
            stop_after: None,
        };
        let mut clock = StageClock::start(what, &mut timings, &save_timings);
        train_together(&options, workers, |r| {
            watch.update(r.env_steps, r.total_steps);
            clock.tick();
        })?;
        clock.finish()?;
        progress.trained += 1;
    }

    let reports = out.join("evaluation");
    let journal = reports.join("journal");
    for &task in &config.tasks {
        let running = methods_running(config, task)?;
        if running.is_empty() {
            continue;
        }
        let methods = running.iter().map(|(p, _)| Method::for_task(p, task, None)).collect::<Result<Vec<_>, _>>()?;
        for &split in &config.splits {
            let path = report_path(&reports, task, split);
            if path.exists() {
                // Drawn again from its data, so that its tables follow the current format.
                if workers.is_leader() {
                    Report::read(&path)?.draw(&reports)?;
                }
                progress.reused += 1;
                continue;
            }
            let what = evaluation_stage(task, split);
            watch.stage(&what);
            let episodes = read_episodes(&split_path(Path::new("episodes"), task, split))?;
            let episodes = &episodes[..config.episodes.min(episodes.len())];
            let mut clock = StageClock::start(what, &mut timings, &save_timings);
            let report = evaluate_together(task, split, &methods, episodes, &config.evaluation_seeds, workers, threads, Some(&journal), |_, left| {
                watch.episode(left);
                clock.tick();
            })?;
            if let Some(report) = report {
                report.write(&reports)?;
                Journal::remove(&journal, task, split)?;
            }
            clock.finish()?;
            progress.evaluated += 1;
        }
    }
    if workers.is_leader() {
        let jobs = training_jobs(config)?;
        let curves = draw_training_curves(out, &jobs)?;
        let summary = summarize(config, out, &reports, &jobs, &curves, &timings)?;
        crate::io::write_atomic(&out.join("study.md"), summary.as_bytes())?;
    }
    Ok(progress)
}

/// Where the study of `config` (its outputs in `out`) stands, without running anything: each
/// training (finished, with its held-out success and time; stopped at an update; not started)
/// and each task and split's evaluation (reported; the episode runs journaled of those it
/// takes, and the time left at the pace of the runs so far; not started).
pub fn status(config: &StudyConfig, out: &Path) -> Result<String, ChainError> {
    let timings = Timings::load(&out.join("timings.json"));
    let train = TrainConfig::from_file(&config.train)?;
    let jobs = training_jobs(config)?;
    let mut finished = 0;
    let mut lines = String::new();
    for job in &jobs {
        let summary = job.summary().filter(|s| finished_summary(s, train.total_steps));
        let state = if let Some(summary) = &summary {
            finished += 1;
            let (held_out, time) = held_out_and_time(Some(summary));
            format!("finished, {held_out} held out, {time}")
        } else if job.checkpoint.exists() {
            match Checkpoint::load(&job.checkpoint) {
                Ok(c) => {
                    let p = &c.metadata.progress;
                    format!("at update {} of {} ({:.2}M of {:.2}M steps, {:.0} min so far)", p.updates, p.total_updates, p.env_steps as f64 / 1e6, train.total_steps as f64 / 1e6, p.seconds / 60.0)
                }
                Err(e) => format!("unreadable ({e})"),
            }
        } else {
            "not started".into()
        };
        lines.push_str(&format!("  {}: {state}\n", job.checkpoint.display()));
    }
    let mut text = format!("training: {finished} of {} runs finished\n{lines}", jobs.len());
    let reports = out.join("evaluation");
    text.push_str("evaluation:\n");
    for &task in &config.tasks {
        let running = methods_running(config, task)?;
        let runs_per_episode: usize = running.iter().map(|(_, method)| method.training_seeds.len().max(1) * config.evaluation_seeds.len()).sum();
        for &split in &config.splits {
            let state = if running.is_empty() {
                "no method of the study runs it".to_string()
            } else if report_path(&reports, task, split).exists() {
                "reported".to_string()
            } else {
                let episodes = read_episodes(&split_path(Path::new("episodes"), task, split))?.len().min(config.episodes);
                let journaled = Journal::entries(&reports.join("journal"), task, split)?;
                let total = runs_per_episode * episodes;
                if journaled.is_empty() {
                    format!("not started ({total} episode runs)")
                } else {
                    // Per method: runs journaled, and of those the full-task completions.
                    let mut methods: Vec<(String, usize, usize)> = Vec::new();
                    for entry in &journaled {
                        let full = usize::from(entry.result.completed_the_task());
                        match methods.iter_mut().find(|(name, ..)| *name == entry.method) {
                            Some((_, runs, done)) => (*runs, *done) = (*runs + 1, *done + full),
                            None => methods.push((entry.method.clone(), 1, full)),
                        }
                    }
                    let so_far = methods.iter().map(|(name, runs, done)| format!("{name} {runs} runs, {:.1}% full-task", 100.0 * *done as f64 / *runs as f64)).collect::<Vec<_>>();
                    // The pace of the runs this study journaled: runs copied in from elsewhere
                    // (an early evaluation) make it look faster than it is.
                    let spent = timings.spent(&evaluation_stage(task, split)).filter(|&seconds| seconds > 0.0);
                    let left = spent.map_or(String::new(), |seconds| {
                        let seconds_left = seconds / journaled.len() as f64 * total.saturating_sub(journaled.len()) as f64;
                        format!(", about {} left at the pace so far", duration(seconds_left))
                    });
                    format!("{} of {total} episode runs journaled ({}){left}", journaled.len(), so_far.join("; "))
                }
            };
            text.push_str(&format!("  {} {}: {state}\n", task.name(), split.name()));
        }
    }
    Ok(text)
}

/// The evaluation of `task` on `split` as a stage of `timings.json`: `run-study` clocks it under
/// this name and `status` reads its pace from it.
fn evaluation_stage(task: Task, split: Split) -> String {
    format!("evaluate {} {}", task.name(), split.name())
}

/// A span of time as a person reads it: minutes up to 90, hours beyond.
fn duration(seconds: f64) -> String {
    if seconds < 5400.0 { format!("{:.0} min", seconds / 60.0) } else { format!("{:.1} h", seconds / 3600.0) }
}

/// The method configs of `config` that run `task` (the monolithic baseline has no policy for
/// SetTable), with their paths.
fn methods_running(config: &StudyConfig, task: Task) -> Result<Vec<(&Path, MethodConfig)>, ChainError> {
    let mut running = Vec::new();
    for path in &config.methods {
        let method = MethodConfig::from_file(path)?;
        if method.runs(task) {
            running.push((path.as_path(), method));
        }
    }
    Ok(running)
}

/// The train split beside `skill`'s episodes, generated (by the leader, the others waiting
/// for it) when it is missing; the task generated, if it was.
fn ensure_train_split(skill: &EnvConfig, workers: &dyn Workers, watch: &mut dyn StudyWatcher) -> Result<Option<Task>, ChainError> {
    let path = skill.episodes.with_file_name("train.jsonl.gz");
    if path.exists() {
        return Ok(None);
    }
    let task = read_episodes(&skill.episodes)?.first().map(|e| e.task).ok_or_else(|| ChainError::Config { path: skill.episodes.clone(), message: "holds no episodes".into() })?;
    watch.stage(&format!("generate the {} train split ({} episodes)", task.name(), Split::Train.episode_count()));
    if workers.is_leader() {
        load_or_generate(&path, task, Split::Train, DEFAULT_SEED)?;
    }
    // The others read it once the leader has written it.
    workers.gather_all(0);
    Ok(Some(task))
}

fn report_path(dir: &Path, task: Task, split: Split) -> PathBuf {
    dir.join(format!("{}_{}.json", task.name(), split.name()))
}

/// `target` (relative to the working directory, or absolute) as a link from a file in `dir`:
/// relative when both are, so a report under `out/study` still finds `checkpoints/…` when the
/// repository is moved or the report is copied to a folder as deep (`docs/study`).
fn link_from(dir: &Path, target: &Path) -> PathBuf {
    let plain = |p: &Path| p.components().all(|c| matches!(c, std::path::Component::Normal(_) | std::path::Component::CurDir));
    if target.is_absolute() || !plain(dir) || !plain(target) {
        return std::path::absolute(target).unwrap_or_else(|_| target.to_path_buf());
    }
    let up = dir.components().filter(|c| matches!(c, std::path::Component::Normal(_))).count();
    let mut link: PathBuf = std::iter::repeat_n("..", up).collect();
    link.push(target);
    link
}

/// The paper's training budget of every skill run (`hab-m3-facts.md`: 100M steps per skill).
const PAPER_STEPS: f64 = 100e6;

/// Habitat 2.0's rate in one process on a GPU (`hab-m3-facts.md`: 1191 steps/s, each step 1/30 s
/// of physics and a 128×128 render). It prices the study on one GPU: this build has no GPU path
/// to measure, and the paper's skills were trained in Habitat.
const HABITAT_GPU_STEPS_PER_SECOND: f64 = 1191.0;

/// The paper's average success over its three tasks (cross-configuration, cross-layout), by
/// method config name (`hab-m3-facts.md`).
const PAPER: [(&str, &str, f64, f64); 11] = [
    ("m3", "M3", 71.2, 55.0),
    ("m_p", "M+P", 64.9, 36.2),
    ("s_p", "S+P", 57.4, 31.1),
    ("mono", "mono", 1.8, 1.8),
    ("s_l_p", "S(L)+P", 37.7, 18.1),
    ("s_p_c", "S+P(C)", 65.2, 44.6),
    ("m_p_c", "M+P(C)", 67.9, 49.2),
    ("m_s_r", "M(S)+R", 69.5, 52.1),
    ("m_l1_r", "M(L1)+R", 67.4, 49.7),
    ("m_l2_r", "M(L2)+R", 55.2, 38.9),
    ("m_l3_r", "M(L3)+R", 67.5, 46.4),
];

/// Draws each skill's training runs together in `OUT/training/SKILL.png`, a line per seed
/// (`rl::log::plot_runs_together`), for the skills with a training log; returns (skill config,
/// plot's path within `out`) for each skill drawn.
fn draw_training_curves(out: &Path, jobs: &[TrainingJob]) -> Result<Vec<(PathBuf, PathBuf)>, ChainError> {
    let mut drawn = Vec::new();
    let mut skills: Vec<&Path> = Vec::new();
    for job in jobs {
        if !skills.contains(&job.skill.as_path()) {
            skills.push(&job.skill);
        }
    }
    for skill in skills {
        let dirs: Vec<(String, PathBuf)> =
            jobs.iter().filter(|job| job.skill == skill).map(|job| (format!("seed {}", job.seed), job.out())).filter(|(_, dir)| dir.join("log.csv").is_file()).collect();
        if dirs.is_empty() {
            continue;
        }
        let stem = skill.file_stem().map_or_else(|| "skill".into(), |s| s.to_string_lossy().into_owned());
        let plot = Path::new("training").join(format!("{stem}.png"));
        std::fs::create_dir_all(out.join("training")).map_err(|e| crate::io::IoError::Write { path: out.join(&plot), source: e })?;
        let runs: Vec<(String, &Path)> = dirs.iter().map(|(name, dir)| (name.clone(), dir.as_path())).collect();
        crate::rl::log::plot_runs_together(&runs, &out.join(&plot), &format!("{} (training episodes)", skill.display()))?;
        drawn.push((skill.to_path_buf(), plot));
    }
    Ok(drawn)
}

/// The study's report: each method's full-task success (the last stage's progressive
/// completion) averaged over the tasks, per split, beside the paper's; the per-task tables and
/// plots; the training runs with their learning curves, and each skill's seeds drawn together
/// (`curves`, from `draw_training_curves`); those runs scaled to the paper's budget at their
/// own rates and on one GPU; how long each stage took.
fn summarize(config: &StudyConfig, out: &Path, reports: &Path, jobs: &[TrainingJob], curves: &[(PathBuf, PathBuf)], timings: &Timings) -> Result<String, ChainError> {
    // Per method name, per split: the tasks' full-task successes.
    let mut names: Vec<String> = Vec::new();
    let mut success: Vec<Vec<Vec<f64>>> = Vec::new();
    // The tasks that some method runs, so that they have reports.
    let mut reported: Vec<&str> = Vec::new();
    for &task in &config.tasks {
        if methods_running(config, task)?.is_empty() {
            continue;
        }
        reported.push(task.name());
        for (s, &split) in config.splits.iter().enumerate() {
            let report = Report::read(&report_path(reports, task, split))?;
            for method in report.methods {
                let full = method.stages.last().map_or(f64::NAN, |stage| stage.completion);
                let m = names.iter().position(|n| *n == method.method).unwrap_or_else(|| {
                    names.push(method.method);
                    success.push(vec![Vec::new(); config.splits.len()]);
                    names.len() - 1
                });
                success[m][s].push(full);
            }
        }
    }
    let splits: Vec<&str> = config.splits.iter().map(|s| s.name()).collect();
    let tasks: Vec<&str> = config.tasks.iter().map(|t| t.name()).collect();
    let mut md = format!(
        "# Study\n\nTasks: {}; {} episodes per split; evaluation seeds {:?}; skills trained with `{}`.\n\n## Average success\n\nFull-task success (the last stage's progressive completion), averaged over the tasks (a method that runs only some of them, as the monolithic baseline does not run SetTable, over those it runs), in %; the paper's average over its three tasks beside it.\n\n| method | {} | paper (cross_configuration / cross_layout) |\n|---|{}---|\n",
        tasks.join(", "),
        config.episodes,
        config.evaluation_seeds,
        config.train.display(),
        splits.join(" | "),
        "---|".repeat(splits.len()),
    );
    for (m, name) in names.iter().enumerate() {
        // A method that runs only some of the tasks is averaged over those, and says so.
        let ours: Vec<String> = success[m]
            .iter()
            .map(|v| {
                let mean = format!("{:.1}", 100.0 * v.iter().sum::<f64>() / v.len().max(1) as f64);
                if v.len() < tasks.len() { format!("{mean} ({} of {} tasks)", v.len(), tasks.len()) } else { mean }
            })
            .collect();
        let paper = PAPER.iter().find(|p| p.0 == name).map_or("—".to_string(), |p| format!("{} {:.1} / {:.1}", p.1, p.2, p.3));
        md.push_str(&format!("| {name} | {} | {paper} |\n", ours.join(" | ")));
    }
    md.push_str("\n## Per task\n\n");
    for task in &reported {
        for split in &splits {
            md.push_str(&format!("- {task}, {split}: [table](evaluation/{task}_{split}.md), [JSON](evaluation/{task}_{split}.json), plot:\n\n  ![{task} {split}](evaluation/{task}_{split}.png)\n\n"));
        }
    }
    md.push_str("## Training\n\nThe training time is the run's own clock, over all its resumes.\n\n| skill | seed | checkpoint | held-out success | training time | learning curve |\n|---|---|---|---|---|---|\n");
    // Per trained run: (its steps, its training time), to scale to the paper's budget below.
    let mut measured: Vec<(f64, f64)> = Vec::new();
    for job in jobs {
        let summary = job.summary();
        if let Some((steps, seconds)) = summary.as_ref().map(|s| (s.env_steps as f64, s.seconds)).filter(|&(n, t)| n > 0.0 && t > 0.0) {
            measured.push((steps, seconds));
        }
        let (held_out, time) = held_out_and_time(summary.as_ref());
        let curve = job.out().join("learning_curve.png");
        let curve = if curve.exists() { format!("[plot]({})", link_from(out, &curve).display()) } else { "—".to_string() };
        md.push_str(&format!("| {} | {} | `{}` | {held_out} | {time} | {curve} |\n", job.skill.display(), job.seed, job.checkpoint.display()));
    }
    if !curves.is_empty() {
        md.push_str("\n## Training curves\n\nEach skill's runs together, a line per seed: the training episodes' success rate (mean of 10 updates) and mean return (median of 10 updates).\n\n");
        for (skill, plot) in curves {
            md.push_str(&format!("- `{}`:\n\n  ![{}]({})\n\n", skill.display(), skill.display(), plot.display()));
        }
    }
    if !measured.is_empty() {
        let days: f64 = measured.iter().map(|&(steps, seconds)| PAPER_STEPS / (steps / seconds) / 86_400.0).sum();
        let mean_rate = measured.iter().map(|&(steps, _)| steps).sum::<f64>() / measured.iter().map(|&(_, seconds)| seconds).sum::<f64>();
        let (millions, runs) = (PAPER_STEPS / 1e6, measured.len());
        let gpu_hours = PAPER_STEPS / HABITAT_GPU_STEPS_PER_SECOND / 3600.0;
        let gpu_days = runs as f64 * gpu_hours / 24.0;
        md.push_str(&format!(
            "\n## At the paper's budget\n\nThe paper trains every skill run for {millions:.0}M steps. At each of the {runs} trained runs' own rate here (its steps over its training time, whatever else shared the machine; {mean_rate:.0} steps/s over them all), the same runs at {millions:.0}M steps each would take **{days:.1} days** on this machine, one after the other, with this study's observations and network (the paper's depth cameras and CNN cost more per step). On one GPU at Habitat 2.0's {HABITAT_GPU_STEPS_PER_SECOND:.0} steps/s in one process (the paper's simulator, with depth; not measured here, as this build has no GPU path) they would take at least {gpu_hours:.0} hours each, **{gpu_days:.1} GPU-days**, the learner's updates not counted.\n"
        ));
    }
    md.push_str("\n## Time\n\n");
    // The totals: the trainings by their own clocks (runs made outside the study included), the
    // evaluations by the study's.
    let training_hours = measured.iter().map(|&(_, seconds)| seconds).sum::<f64>() / 3600.0;
    let evaluation_hours = timings.stages.iter().filter(|(what, _)| what.starts_with("evaluate ")).map(|&(_, seconds)| seconds).sum::<f64>() / 3600.0;
    md.push_str(&format!("The {} trained runs took {training_hours:.1} hours of training here, one after the other; the evaluations {evaluation_hours:.1} hours.\n\n", measured.len()));
    md.push_str("Wall time of each stage under this study's runs (`timings.json`); a training's whole time, runs outside the study included, is in the table above.\n\n| stage | seconds |\n|---|---|\n");
    for (what, seconds) in &timings.stages {
        md.push_str(&format!("| {what} | {seconds:.0} |\n"));
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_links_to_the_repository_relatively_where_it_can() {
        let curve = Path::new("checkpoints/cpu/pick_mobile/seed0/learning_curve.png");
        assert_eq!(link_from(Path::new("out/study"), curve), Path::new("../../checkpoints/cpu/pick_mobile/seed0/learning_curve.png"));
        assert_eq!(link_from(Path::new("./report"), curve), Path::new("../checkpoints/cpu/pick_mobile/seed0/learning_curve.png"));
        let absolute = link_from(Path::new("/tmp/study"), curve);
        assert!(absolute.is_absolute() && absolute.ends_with(curve), "{absolute:?}");
        assert!(link_from(Path::new("../elsewhere"), curve).is_absolute(), "a report outside the working directory gets absolute links");
    }
}
