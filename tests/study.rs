//! The study runner on a study small enough for a test: it trains the one learned skill that
//! its methods chain on the task, evaluates both methods, writes the report, says where it
//! stands, and run again it keeps everything it has (and draws its report's tables again from
//! the report's JSON); the monolithic baseline is left out of SetTable, which it has no policy
//! for; a study config or a report it cannot use is a one-line error.

use std::path::{Path, PathBuf};

use m3::chain::study::{StudyConfig, StudyProgress, StudyWatcher, run_study, status, training_jobs};
use m3::distributed::Solo;

struct Quiet;

impl StudyWatcher for Quiet {
    fn stage(&mut self, _: &str) {}
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("m3-study-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A study of PrepareGroceries (1 episode, cross-configuration, evaluation seed 0) comparing the
/// oracle with the oracle whose plain Pick is learned (32 steps of training on laser + state).
fn tiny_study(dir: &Path) -> PathBuf {
    let train = dir.join("train.toml");
    std::fs::write(
        &train,
        "total_steps = 32\nepisodes = \"skill\"\ncheckpoint_every = 1\n[observation]\ndepth = \"laser\"\nlaser_beams = 8\n\
         [ppo]\nnum_envs = 2\nsteps = 8\n[policy]\nhidden = 16\n[evaluation]\nevery = 0\nfinal_episodes = 2\n",
    )
    .unwrap();
    let oracle = std::fs::read_to_string("configs/methods/oracle.toml").unwrap();
    let learned = oracle.replace("name = \"oracle\"", "name = \"learned pick\"\ntraining_seeds = [0]")
        + &format!("\n[checkpoints]\npick = \"{}/checkpoints/pick/seed{{seed}}/checkpoint.safetensors\"\n", dir.display());
    std::fs::write(dir.join("learned.toml"), learned).unwrap();
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "tasks = [\"prepare_groceries\"]\nmethods = [\"configs/methods/oracle.toml\", \"{}\"]\ntrain = \"{}\"\nsplits = [\"cross_configuration\"]\nepisodes = 1\nevaluation_seeds = [0]\n",
            dir.join("learned.toml").display(),
            train.display()
        ),
    )
    .unwrap();
    study
}

#[test]
fn a_study_trains_evaluates_reports_and_keeps_what_it_has_when_run_again() {
    let dir = scratch("tiny");
    let config = StudyConfig::from_file(&tiny_study(&dir)).unwrap();
    let jobs = training_jobs(&config).unwrap();
    assert_eq!(jobs.len(), 1, "only the learned Pick needs training: {jobs:?}");
    assert_eq!(jobs[0].skill, Path::new("configs/skills/pick_mobile.toml"));
    let out = dir.join("out");
    let before = status(&config, &out).unwrap();
    assert!(before.starts_with("training: 0 of 1 runs finished\n") && before.contains("seed0/checkpoint.safetensors: not started"), "{before}");
    assert!(before.contains("prepare_groceries cross_configuration: not started (2 episode runs)"), "{before}");

    let first = run_study(&config, &out, 2, &Solo, &mut Quiet).unwrap();
    assert_eq!(first, StudyProgress { trained: 1, kept: 0, evaluated: 1, reused: 0 });
    assert!(jobs[0].checkpoint.exists());
    let report = std::fs::read_to_string(out.join("evaluation/prepare_groceries_cross_configuration.json")).unwrap();
    assert!(report.contains("\"method\": \"oracle\"") && report.contains("\"method\": \"learned pick\""));
    let study = std::fs::read_to_string(out.join("study.md")).unwrap();
    assert!(study.contains("| oracle |") && study.contains("| learned pick |"), "{study}");
    assert!(study.contains("configs/skills/pick_mobile.toml | 0 |"), "the training run is listed: {study}");
    let row = study.lines().find(|l| l.contains("configs/skills/pick_mobile.toml | 0 |")).unwrap();
    assert!(row.contains(" min |"), "with its training time: {row}");
    let curve = row.split("[plot](").nth(1).and_then(|rest| rest.split(')').next()).unwrap_or_else(|| panic!("with a link to its learning curve: {row}"));
    assert!(out.join(curve).is_file(), "the link {curve} leads from the report to the curve");
    assert!(study.contains("## Training curves") && study.contains("![configs/skills/pick_mobile.toml](training/pick_mobile.png)"), "{study}");
    assert!(out.join("training/pick_mobile.png").is_file(), "the skill's seeds drawn together");
    let budget = study.split("## At the paper's budget").nth(1).unwrap_or_else(|| panic!("the report scales the training to the paper's budget: {study}"));
    assert!(budget.contains("100M steps") && budget.contains("of the 1 trained runs") && budget.contains(" days**"), "{budget}");
    assert!(budget.contains("at least 23 hours each, **1.0 GPU-days**"), "and on one GPU at Habitat's rate: {budget}");
    assert!(!out.join("evaluation/journal/prepare_groceries_cross_configuration.rank0.jsonl").exists(), "the journal goes once the report is written");
    assert!(study.contains("The 1 trained runs took ") && study.contains(" hours of training here"), "the report adds up the stages' time: {study}");
    let timings = std::fs::read_to_string(out.join("timings.json")).unwrap();
    assert!(timings.contains("train ") && timings.contains("evaluate prepare_groceries cross_configuration"), "{timings}");

    let after = status(&config, &out).unwrap();
    assert!(after.starts_with("training: 1 of 1 runs finished\n") && after.contains("prepare_groceries cross_configuration: reported"), "{after}");

    let checkpoint = std::fs::read(&jobs[0].checkpoint).unwrap();
    let tables = out.join("evaluation/prepare_groceries_cross_configuration.md");
    let drawn = std::fs::read_to_string(&tables).unwrap();
    assert!(drawn.contains("| method | skill | after a done step: runs |"), "the report has its handoffs table: {drawn}");
    std::fs::remove_file(&tables).unwrap();
    let again = run_study(&config, &out, 2, &Solo, &mut Quiet).unwrap();
    assert_eq!(again, StudyProgress { trained: 0, kept: 1, evaluated: 0, reused: 1 });
    assert_eq!(std::fs::read(&jobs[0].checkpoint).unwrap(), checkpoint, "a finished training is kept as it is");
    assert_eq!(std::fs::read_to_string(&tables).unwrap(), drawn, "a kept report's tables are drawn again from its JSON");

    let json = out.join("evaluation/prepare_groceries_cross_configuration.json");
    std::fs::write(&json, b"{\"task\": \"prepare_groceries\"").unwrap();
    let message = run_study(&config, &out, 2, &Solo, &mut Quiet).err().expect("a corrupt report stops the study").to_string();
    assert!(message.starts_with("evaluation report ") && message.contains("cross_configuration.json") && !message.contains('\n'), "{message}");
    assert_eq!(std::fs::read(&json).unwrap(), b"{\"task\": \"prepare_groceries\"", "the file is left as it was");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_monolithic_baseline_is_left_out_of_the_task_it_has_no_policy_for() {
    let dir = scratch("mono");
    let study = dir.join("study.toml");
    let write = |tasks: &str, methods: &str| {
        let text = format!("tasks = [{tasks}]\nmethods = [{methods}]\ntrain = \"configs/train/cpu.toml\"\nsplits = [\"cross_configuration\"]\nepisodes = 1\nevaluation_seeds = [0]\n");
        std::fs::write(&study, text).unwrap();
        StudyConfig::from_file(&study).unwrap()
    };
    let config = write("\"prepare_groceries\", \"set_table\"", "\"configs/methods/oracle.toml\", \"configs/methods/mono_oracle.toml\"");
    let out = dir.join("out");
    let before = status(&config, &out).unwrap();
    assert!(before.contains("prepare_groceries cross_configuration: not started (2 episode runs)"), "{before}");
    assert!(before.contains("set_table cross_configuration: not started (1 episode runs)"), "the baseline has no SetTable policy: {before}");
    let progress = run_study(&config, &out, 2, &Solo, &mut Quiet).unwrap();
    assert_eq!(progress, StudyProgress { trained: 0, kept: 0, evaluated: 2, reused: 0 });
    let set_table = std::fs::read_to_string(out.join("evaluation/set_table_cross_configuration.json")).unwrap();
    assert!(set_table.contains("\"method\": \"oracle\"") && !set_table.contains("mono_oracle"), "{set_table}");
    let summary = std::fs::read_to_string(out.join("study.md")).unwrap();
    let row = |name: &str| summary.lines().find(|l| l.starts_with(&format!("| {name} |"))).unwrap_or_else(|| panic!("{name}: {summary}")).to_string();
    assert!(row("mono_oracle").contains("(1 of 2 tasks)"), "averaged over the task it ran, and says so: {summary}");
    assert!(!row("oracle").contains("tasks)"), "{summary}");

    // A task that no method of the study runs is neither evaluated nor reported.
    let config = write("\"set_table\"", "\"configs/methods/mono_oracle.toml\"");
    let out = dir.join("none");
    assert!(status(&config, &out).unwrap().contains("set_table cross_configuration: no method of the study runs it"));
    assert_eq!(run_study(&config, &out, 2, &Solo, &mut Quiet).unwrap(), StudyProgress::default());
    assert!(!std::fs::read_to_string(out.join("study.md")).unwrap().contains("set_table_cross_configuration"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_corrupt_checkpoint_is_reported_by_status_and_stops_the_study_with_one_line() {
    let dir = scratch("corrupt");
    let config = StudyConfig::from_file(&tiny_study(&dir)).unwrap();
    let jobs = training_jobs(&config).unwrap();
    std::fs::create_dir_all(jobs[0].checkpoint.parent().unwrap()).unwrap();
    std::fs::write(&jobs[0].checkpoint, b"not a checkpoint").unwrap();
    let out = dir.join("out");
    let text = status(&config, &out).unwrap();
    let line = text.lines().find(|l| l.contains("seed0/checkpoint.safetensors")).unwrap();
    assert!(line.contains(": unreadable (checkpoint "), "{text}");
    assert!(text.starts_with("training: 0 of 1 runs finished\n"), "{text}");

    let message = run_study(&config, &out, 2, &Solo, &mut Quiet).err().expect("a study cannot go on from a corrupt checkpoint").to_string();
    assert!(message.contains("checkpoint.safetensors") && !message.contains('\n'), "{message}");
    assert_eq!(std::fs::read(&jobs[0].checkpoint).unwrap(), b"not a checkpoint", "the file is left as it was");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_study_config_it_cannot_use_is_a_one_line_error() {
    let dir = scratch("bad");
    let path = dir.join("study.toml");
    std::fs::write(&path, "tasks = []\nmethods = [\"configs/methods/oracle.toml\"]\ntrain = \"configs/train/cpu.toml\"\nepisodes = 1\nevaluation_seeds = [0]\n").unwrap();
    let message = StudyConfig::from_file(&path).err().unwrap().to_string();
    assert!(message.contains("a study needs tasks") && !message.contains('\n'), "{message}");
    std::fs::write(&path, "tasks = [\"tidy_house\"]\nmethods = [\"configs/methods/missing.toml\"]\ntrain = \"configs/train/cpu.toml\"\nepisodes = 1\nevaluation_seeds = [0]\n").unwrap();
    let config = StudyConfig::from_file(&path).unwrap();
    let message = training_jobs(&config).err().unwrap().to_string();
    assert!(message.contains("configs/methods/missing.toml") && !message.contains('\n'), "{message}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_committed_studies_name_skills_that_load() {
    let config = StudyConfig::from_file(Path::new("configs/studies/cpu_tidy_house.toml")).unwrap();
    let jobs = training_jobs(&config).unwrap();
    // navigate_region, pick_mobile, place_mobile (M3; M+P shares Pick and Place), navigate_point
    // (M+P and S+P), pick_stationary, place_stationary (S+P), mono_tidy_house (the monolithic
    // baseline): 7 skill configs × 3 seeds.
    let mut skills: Vec<_> = jobs.iter().map(|j| j.skill.clone()).collect();
    skills.dedup();
    assert_eq!(jobs.len(), 21, "{skills:?}");
    assert!(skills.contains(&Path::new("configs/skills/mono_tidy_house.toml").to_path_buf()), "{skills:?}");
    let ablations = StudyConfig::from_file(Path::new("configs/studies/cpu_tidy_house_ablations.toml")).unwrap();
    // The three tasks: one Navigate and nine mobile manipulation skills (M3), one more Navigate
    // and nine stationary skills (M+P, S+P), the baseline's TidyHouse and PrepareGroceries
    // policies: 22 skill configs × 3 seeds, TidyHouse's 21 among them.
    let paper = training_jobs(&StudyConfig::from_file(Path::new("configs/studies/cpu_paper.toml")).unwrap()).unwrap();
    assert_eq!(paper.len(), 66, "{paper:?}");
    assert!(jobs.iter().all(|job| paper.contains(job)), "the whole paper's study keeps TidyHouse's checkpoints");
    for job in jobs.iter().chain(&training_jobs(&ablations).unwrap()).chain(&paper) {
        m3::task::EnvConfig::from_file(&job.skill).unwrap_or_else(|e| panic!("{}: {e}", job.skill.display()));
        assert!(job.checkpoint.starts_with("checkpoints/cpu"), "{}", job.checkpoint.display());
    }
}
