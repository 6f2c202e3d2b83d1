//! Evaluation reports as the paper gives them: every stage's progressive completion rate per
//! method, averaged over its runs (training seeds × evaluation seeds, 3 × 3 in the paper) with
//! the standard error over those runs, as a Markdown table, a JSON file and a plot.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::ChainError;
use super::runner::{Ending, EpisodeResult};
use crate::episode::{Split, Task};
use crate::plot::{Chart, Corner, Series, line_chart};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRate {
    pub stage: String,
    pub completion: f64,
    pub standard_error: f64,
}

/// One run: one training seed's skills on every episode from one evaluation seed's starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    pub training_seed: Option<u64>,
    pub evaluation_seed: u64,
    /// Per stage, the fraction of episodes that completed it.
    pub completion: Vec<f64>,
    pub episodes: Vec<EpisodeResult>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodReport {
    pub method: String,
    pub stages: Vec<StageRate>,
    pub runs: Vec<Run>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub task: Task,
    pub split: Split,
    pub episodes: usize,
    pub evaluation_seeds: Vec<u64>,
    pub methods: Vec<MethodReport>,
}

impl Run {
    /// The run of `training_seed`'s skills from `evaluation_seed`'s starts that gave `episodes`,
    /// with each of the task's `stages` completion rate.
    pub fn of(training_seed: Option<u64>, evaluation_seed: u64, stages: usize, episodes: Vec<EpisodeResult>) -> Run {
        let n = episodes.len().max(1) as f64;
        let completion = (0..stages).map(|i| episodes.iter().filter(|r| r.stages_completed > i).count() as f64 / n).collect();
        Run { training_seed, evaluation_seed, completion, episodes }
    }
}

impl MethodReport {
    /// `method`'s report over its `runs`, the task's stages named `names`.
    pub fn of(method: String, names: &[String], runs: Vec<Run>) -> MethodReport {
        MethodReport { method, stages: stage_rates(names, &runs), runs }
    }
}

/// The mean of each stage over the runs, and its standard error: over the runs when there are
/// several, else over the episodes of the one run (binomial).
fn stage_rates(names: &[String], runs: &[Run]) -> Vec<StageRate> {
    let k = runs.len() as f64;
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let values: Vec<f64> = runs.iter().map(|r| r.completion[i]).collect();
            let (completion, standard_error) = if runs.len() > 1 {
                mean_and_standard_error(&values)
            } else {
                let mean = values.iter().sum::<f64>() / k.max(1.0);
                let n = runs.first().map_or(1, |r| r.episodes.len().max(1)) as f64;
                (mean, (mean * (1.0 - mean) / n).sqrt())
            };
            StageRate { stage: name.clone(), completion, standard_error }
        })
        .collect()
}

/// The mean of two or more `values` and its standard error (the sample standard deviation over
/// √n).
fn mean_and_standard_error(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    (mean, (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / n.sqrt())
}

impl Report {
    /// Stages down, methods across: "mean% ± standard error".
    pub fn table(&self) -> String {
        let runs = |m: &MethodReport| m.runs.len();
        let mut table = format!(
            "| stage | {} |\n|---|{}\n",
            self.methods.iter().map(|m| format!("{} ({} episodes × {} runs)", m.method, self.episodes, runs(m))).collect::<Vec<_>>().join(" | "),
            "---|".repeat(self.methods.len())
        );
        let stage_count = self.methods.first().map_or(0, |m| m.stages.len());
        for i in 0..stage_count {
            table.push_str(&format!("| {} |", self.methods[0].stages[i].stage));
            for m in &self.methods {
                table.push_str(&format!(" {:.1}% ± {:.1} |", 100.0 * m.stages[i].completion, 100.0 * m.stages[i].standard_error));
            }
            table.push('\n');
        }
        table
    }

    /// Where the chains stop: per method and kind of skill, how its runs ended, in % of them,
    /// and their mean length. "done" is the runner's termination rule for the skill (Pick's:
    /// something held and the arm back at rest; not a check of success); a skill that runs to
    /// its time limit hands the next one a state it did not reach.
    pub fn endings_table(&self) -> String {
        const ENDINGS: [Ending; 4] = [Ending::Done, Ending::TimeLimit, Ending::TaskLimit, Ending::Diverged];
        let mut table = format!("| method | skill | runs | {} | mean steps |\n|---|---|---|{}---|\n", ENDINGS.map(|e| e.to_string()).join(" | "), "---|".repeat(ENDINGS.len()));
        for m in &self.methods {
            // Per kind of skill, in plan order: its runs' endings and steps.
            let mut kinds: Vec<(&str, ([usize; ENDINGS.len()], usize))> = Vec::new();
            for outcome in m.runs.iter().flat_map(|r| &r.episodes).flat_map(|e| &e.outcomes) {
                let (counts, steps) = entry(&mut kinds, skill_kind(&outcome.step));
                counts[ENDINGS.iter().position(|e| *e == outcome.ending).expect("every ending is listed")] += 1;
                *steps += outcome.steps;
            }
            for (kind, (counts, steps)) in kinds {
                let runs: usize = counts.iter().sum();
                let shares: Vec<String> = counts.iter().map(|&c| format!("{:.1}%", 100.0 * c as f64 / runs as f64)).collect();
                table.push_str(&format!("| {} | {kind} | {runs} | {} | {:.0} |\n", m.method, shares.join(" | "), steps as f64 / runs as f64));
            }
        }
        table
    }

    /// How a chaining error carries over: per method and kind of skill, how often its runs end
    /// done after the plan step before it ended done, and after that step did not (it ran out
    /// of time, mostly). The paper's claim is that a mobile skill recovers from what the step
    /// before left undone (a Navigate that stopped short) where a stationary one cannot. A
    /// plan's first step has no step before it, and a step cut off by the task's limit did
    /// not run: neither is counted.
    pub fn handoffs_table(&self) -> String {
        let mut table = String::from("| method | skill | after a done step: runs | done | after a step not done: runs | done |\n|---|---|---|---|---|---|\n");
        let rate = |(runs, done): (usize, usize)| if runs == 0 { "—".to_string() } else { format!("{:.1}%", 100.0 * done as f64 / runs as f64) };
        for m in &self.methods {
            // Per kind of skill, in plan order: (runs, done) after a done step, then after one not done.
            let mut kinds: Vec<(&str, [(usize, usize); 2])> = Vec::new();
            for pair in m.runs.iter().flat_map(|r| &r.episodes).flat_map(|e| e.outcomes.windows(2)) {
                let (before, outcome) = (&pair[0], &pair[1]);
                if outcome.ending == Ending::TaskLimit {
                    continue;
                }
                let counts = &mut entry(&mut kinds, skill_kind(&outcome.step))[usize::from(before.ending != Ending::Done)];
                counts.0 += 1;
                counts.1 += usize::from(outcome.ending == Ending::Done);
            }
            for (kind, [after_done, after_not_done]) in kinds {
                table.push_str(&format!("| {} | {kind} | {} | {} | {} | {} |\n", m.method, after_done.0, rate(after_done), after_not_done.0, rate(after_not_done)));
            }
        }
        table
    }

    /// Whether two methods' full-task success differs beyond chance on these episodes: per pair
    /// of methods, the difference of their full-task success, each averaged per episode over
    /// its runs, then over the episodes, with its standard error over the episodes. The pairing
    /// (the same episodes and starts) removes the episodes' spread; the methods' training seeds
    /// are taken as they are, whose spread the stage table's standard error (over the runs)
    /// includes.
    pub fn differences_table(&self) -> String {
        let mut table = String::from("| methods | full-task success, difference (points) | standard error | episodes |\n|---|---|---|---|\n");
        // Per method: episode → its runs' full-task success rate.
        let per_episode: Vec<HashMap<usize, f64>> = self
            .methods
            .iter()
            .map(|m| {
                let mut tally: HashMap<usize, (usize, usize)> = HashMap::new();
                for e in m.runs.iter().flat_map(|r| &r.episodes) {
                    let (runs, full) = tally.entry(e.episode_id).or_default();
                    *runs += 1;
                    *full += usize::from(e.completed_the_task());
                }
                tally.into_iter().map(|(episode, (runs, full))| (episode, full as f64 / runs as f64)).collect()
            })
            .collect();
        for (i, a) in self.methods.iter().enumerate() {
            for (j, b) in self.methods.iter().enumerate().skip(i + 1) {
                let differences: Vec<f64> = per_episode[i].iter().filter_map(|(episode, x)| per_episode[j].get(episode).map(|y| x - y)).collect();
                if differences.len() < 2 {
                    continue;
                }
                let (mean, standard_error) = mean_and_standard_error(&differences);
                table.push_str(&format!("| {} − {} | {:+.1} | {:.1} | {} |\n", a.method, b.method, 100.0 * mean, 100.0 * standard_error, differences.len()));
            }
        }
        table
    }

    /// Reads a report's JSON, as `write` wrote it.
    pub fn read(path: &Path) -> Result<Report, ChainError> {
        let unreadable = |message: String| ChainError::Report { path: path.to_path_buf(), message };
        let text = std::fs::read_to_string(path).map_err(|e| unreadable(e.to_string()))?;
        serde_json::from_str(&text).map_err(|e| unreadable(format!("not an evaluation report ({e})")))
    }

    /// Writes `dir/TASK_SPLIT.{json,md,png}` atomically; returns `dir/TASK_SPLIT`.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, crate::io::IoError> {
        let stem = self.draw(dir)?;
        crate::io::write_atomic(&stem.with_extension("json"), serde_json::to_string_pretty(self).expect("plain data serializes").as_bytes())?;
        Ok(stem)
    }

    /// Writes what is drawn from the report's data, atomically: `dir/TASK_SPLIT.md` (the stage
    /// table, the endings table, the handoffs table, the differences table) and `dir/TASK_SPLIT.png` (the stages'
    /// progressive completion); returns `dir/TASK_SPLIT`. A report read back from its JSON is
    /// drawn again this way, so its tables follow the current format.
    pub fn draw(&self, dir: &Path) -> Result<PathBuf, crate::io::IoError> {
        let stem = dir.join(format!("{}_{}", self.task.name(), self.split.name()));
        let with = |extension: &str| stem.with_extension(extension);
        let markdown = format!(
            "{}\nHow each kind of skill's runs ended (\"done\": the runner's termination rule for it, e.g. Pick's: something held and the arm back at rest; \"time limit\": the skill's maximum steps; \"task limit\": the task's):\n\n{}\nHow often each kind of skill ended done after the plan step before it ended done, and after that step did not (a chaining error it starts from):\n\n{}\nHow the methods' full-task success differs, paired by episode (each method's runs of an episode averaged; the standard error over the episodes, for these training seeds):\n\n{}",
            self.table(),
            self.endings_table(),
            self.handoffs_table(),
            self.differences_table()
        );
        crate::io::write_atomic(&with("md"), markdown.as_bytes())?;
        let names: Vec<String> = self.methods.first().map(|m| m.stages.iter().map(|s| s.stage.clone()).collect()).unwrap_or_default();
        let title = format!("{} ({}, {} episodes)", self.task.name(), self.split.name(), self.episodes);
        let chart = Chart { title: &title, x_label: "", y_label: "progressive completion (%)", y_range: Some((0.0, 100.0)), x_names: Some(&names), legend: Corner::LowerLeft };
        let series: Vec<Series> = self
            .methods
            .iter()
            .map(|m| Series { name: m.method.clone(), points: m.stages.iter().enumerate().map(|(i, s)| (i as f64, 100.0 * s.completion)).collect() })
            .collect();
        line_chart(&with("png"), &chart, &series)?;
        Ok(stem)
    }
}

/// A plan step's kind of skill: its label up to the parenthesis ("Pick(s0^1)" → "Pick").
fn skill_kind(step: &str) -> &str {
    step.split('(').next().unwrap_or(step)
}

/// The counts kept for `kind` in `kinds` (in the order the kinds first came), new ones zero.
fn entry<'k, 'a, T: Default>(kinds: &'k mut Vec<(&'a str, T)>, kind: &'a str) -> &'k mut T {
    let i = kinds.iter().position(|k| k.0 == kind).unwrap_or_else(|| {
        kinds.push((kind, T::default()));
        kinds.len() - 1
    });
    &mut kinds[i].1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::runner::StepOutcome;

    fn episode(steps: &[(&str, Ending)]) -> EpisodeResult {
        let outcomes = steps.iter().map(|&(step, ending)| StepOutcome { step: step.to_string(), ending, steps: 10, divergence: None }).collect();
        EpisodeResult { episode_id: 0, stages_completed: 0, stages: 2, steps: 10 * steps.len(), outcomes }
    }

    fn report(methods: Vec<MethodReport>) -> Report {
        Report { task: Task::TidyHouse, split: Split::CrossLayout, episodes: 2, evaluation_seeds: vec![0], methods }
    }

    /// A method of one run, its episodes given as (episode id, whether it completed the task).
    fn method(name: &str, outcomes: &[(usize, bool)]) -> MethodReport {
        let episodes = outcomes.iter().map(|&(id, full)| EpisodeResult { episode_id: id, stages_completed: if full { 2 } else { 1 }, stages: 2, steps: 1, outcomes: Vec::new() }).collect();
        MethodReport { method: name.into(), stages: Vec::new(), runs: vec![Run { training_seed: None, evaluation_seed: 0, completion: vec![0.0, 0.0], episodes }] }
    }

    #[test]
    fn methods_differ_by_their_success_paired_by_episode() {
        // a: episode 0 always, episode 1 never; b: never; c: episode 0 only, and not episode 1 at all.
        let a = method("a", &[(0, true), (0, true), (1, false), (1, false)]);
        let b = method("b", &[(0, false), (1, false)]);
        let c = method("c", &[(0, true)]);
        let rows: Vec<String> = report(vec![a, b, c]).differences_table().lines().skip(2).map(str::to_string).collect();
        // Differences 1 and 0 over the two episodes: mean 0.5, standard deviation √0.5, standard error 0.5.
        assert_eq!(rows, ["| a − b | +50.0 | 50.0 | 2 |"], "a pair with one episode in common has no standard error, and no row");
    }

    #[test]
    fn a_handoff_is_counted_by_how_the_step_before_ended_and_a_step_cut_off_by_the_task_is_not() {
        use Ending::{Done, TaskLimit, TimeLimit};
        let episodes = vec![
            episode(&[("Navigate(a)", Done), ("Pick(a)", TimeLimit), ("Navigate(b)", Done), ("Place(b)", Done)]),
            episode(&[("Navigate(a)", TimeLimit), ("Pick(a)", Done), ("Navigate(b)", TimeLimit), ("Place(b)", TaskLimit)]),
        ];
        let run = Run { training_seed: Some(0), evaluation_seed: 0, completion: vec![0.0, 0.0], episodes };
        let report = report(vec![MethodReport { method: "m".into(), stages: Vec::new(), runs: vec![run] }]);
        let rows: Vec<String> = report.handoffs_table().lines().skip(2).map(str::to_string).collect();
        assert_eq!(
            rows,
            [
                "| m | Pick | 1 | 0.0% | 1 | 100.0% |",     // after a done Navigate it ran out of time; after one that did not, it was done
                "| m | Navigate | 1 | 0.0% | 1 | 100.0% |", // the second only: the first has no step before it
                "| m | Place | 1 | 100.0% | 0 | — |",      // the second episode's Place was cut off by the task
            ]
        );
    }
}
