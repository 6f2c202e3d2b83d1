//! DD-PPO and sharded evaluation over MPI, with real `mpirun` jobs of 2 ranks (Open MPI, the
//! `mpi` feature): the workers stay bit-identical and a fixed seed repeats; rollouts cut short
//! by preemption are counted; a checkpoint of 2 workers resumes on 1 and continues the schedule; a killed worker ends the job, named, and
//! leaves a valid checkpoint; a sharded evaluation writes the single process's report, and a sharded
//! study's evaluation goes on from its journal.

#![cfg(feature = "mpi")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use m3::rl::checkpoint::Checkpoint;

/// One MPI job at a time: the machine has 2 cores, and each job wants both.
static ONE_JOB: Mutex<()> = Mutex::new(());

const TRAIN: &str = env!("CARGO_BIN_EXE_train-skill");
const EVALUATE: &str = env!("CARGO_BIN_EXE_evaluate-task");
const STUDY: &str = env!("CARGO_BIN_EXE_run-study");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("m3-distributed-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn mpirun(ranks: usize, program: &str) -> Command {
    let mut command = Command::new("mpirun");
    command.args(["--allow-run-as-root", "--oversubscribe", "-np", &ranks.to_string(), program]);
    command
}

fn succeeded(output: Output) -> String {
    let text = format!("{}{}", String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr));
    assert!(output.status.success(), "the job failed: {text}");
    text
}

/// A training config of `total_steps` with 4 environments × 16 steps per worker and update, a
/// GRU of 32 on laser + state, a checkpoint every update, a final evaluation of 4 episodes.
fn tiny_config(dir: &Path, total_steps: u64) -> PathBuf {
    let path = dir.join("train.toml");
    let text = format!(
        "total_steps = {total_steps}\nepisodes = \"skill\"\ncheckpoint_every = 1\n[observation]\ndepth = \"laser\"\nlaser_beams = 16\n\
         [ppo]\nnum_envs = 4\nsteps = 16\n[policy]\nhidden = 32\n[evaluation]\nevery = 0\nfinal_episodes = 4\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn train_args(config: &Path, out: &Path) -> Vec<String> {
    ["configs/skills/pick_mobile.toml", "--train", config.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"].map(String::from).to_vec()
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// log.csv's column `name` as written (empty where a value is missing).
fn log_text(out: &Path, name: &str) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines = text.lines();
    let column = lines.next().unwrap().split(',').position(|c| c == name).unwrap();
    lines.map(|l| l.split(',').nth(column).unwrap().to_string()).collect()
}

fn log_column(out: &Path, name: &str) -> Vec<f64> {
    log_text(out, name).iter().map(|v| v.parse().unwrap()).collect()
}

fn policy_tensors(out: &Path) -> Vec<(String, Vec<f32>)> {
    let bytes = std::fs::read(out.join("checkpoint.safetensors")).unwrap();
    let tensors = candle_core::safetensors::load_buffer(&bytes, &candle_core::Device::Cpu).unwrap();
    let mut policy: Vec<(String, Vec<f32>)> =
        tensors.into_iter().filter(|(n, _)| n.starts_with("policy.")).map(|(n, t)| (n, t.flatten_all().unwrap().to_vec1().unwrap())).collect();
    policy.sort_by(|a, b| a.0.cmp(&b.0));
    policy
}

#[test]
fn two_workers_hold_identical_parameters_and_a_fixed_seed_repeats() {
    let _job = ONE_JOB.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("identical");
    // 4 updates of 2 × 64 steps.
    let config = tiny_config(&dir, 512);
    let runs: Vec<PathBuf> = ["first", "second"].iter().map(|n| dir.join(n)).collect();
    for out in &runs {
        succeeded(mpirun(2, TRAIN).args(train_args(&config, out)).output().unwrap());
    }
    let first = summary(&runs[0]);
    assert_eq!(first["workers"], 2);
    assert_eq!(first["updates"], 4);
    assert_eq!(first["env_steps"], 512, "steps are counted over both workers");
    let checksums = first["parameter_checksums"].as_array().unwrap();
    assert_eq!(checksums.len(), 2);
    assert_eq!(checksums[0], checksums[1], "both ranks end with bit-identical parameters");

    assert_eq!(summary(&runs[1])["parameter_checksums"], first["parameter_checksums"]);
    assert_eq!(policy_tensors(&runs[0]), policy_tensors(&runs[1]), "the same seed gives the same policy, bit for bit");
    for column in ["env_steps", "mean_return", "policy_loss", "value_loss", "grad_norm"] {
        assert_eq!(log_text(&runs[0], column), log_text(&runs[1], column), "{column} repeats");
    }

    // The same seed alone gives other parameters: the two workers' gradients were averaged.
    let alone = dir.join("alone");
    let solo_config = tiny_config(&dir, 256);
    succeeded(Command::new(TRAIN).args(train_args(&solo_config, &alone)).output().unwrap());
    assert_eq!(summary(&alone)["updates"], 4);
    assert_ne!(summary(&alone)["parameter_checksums"][0], checksums[0]);
}

#[test]
fn preempted_rollouts_are_counted_and_the_workers_stay_identical() {
    let _job = ONE_JOB.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("preempt");
    let config = tiny_config(&dir, 2048);
    // Either worker finishing cuts the other's rollout short (after 4 of its 16 steps).
    std::fs::write(&config, std::fs::read_to_string(&config).unwrap() + "[distributed]\nsync_fraction = 0.5\n").unwrap();
    let out = dir.join("run");
    succeeded(mpirun(2, TRAIN).args(train_args(&config, &out)).output().unwrap());
    let steps = log_column(&out, "env_steps");
    let per_update: Vec<f64> = std::iter::once(0.0).chain(steps.iter().copied()).collect::<Vec<_>>().windows(2).map(|w| w[1] - w[0]).collect();
    // 2 workers × 4 environments × between 4 and 16 steps.
    assert!(per_update.iter().all(|&n| (32.0..=128.0).contains(&n) && n % 4.0 == 0.0), "{per_update:?}");
    assert!(per_update.iter().any(|&n| n < 128.0), "some rollout was cut short: {per_update:?}");
    assert!(*steps.last().unwrap() >= 2048.0);
    let checksums = &summary(&out)["parameter_checksums"];
    assert_eq!(checksums[0], checksums[1], "the workers stay identical with rollouts of different lengths");
}

#[test]
fn a_two_worker_checkpoint_resumes_on_one_worker_and_continues_the_schedule() {
    let _job = ONE_JOB.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("resume");
    let total = 640;
    let config = tiny_config(&dir, total);
    let out = dir.join("run");
    let mut args = train_args(&config, &out);
    succeeded(mpirun(2, TRAIN).args(&args).args(["--stop-after", "2"]).output().unwrap());
    let checkpoint = Checkpoint::load(&out.join("checkpoint.safetensors")).unwrap();
    assert_eq!((checkpoint.metadata.progress.env_steps, checkpoint.metadata.progress.updates), (256, 2));

    args.push("--resume".into());
    succeeded(Command::new(TRAIN).args(&args).output().unwrap());
    // Two updates of 128 steps (2 workers), then six of 64 (1 worker), to the total.
    let steps = log_column(&out, "env_steps");
    assert_eq!(steps, [128.0, 256.0, 320.0, 384.0, 448.0, 512.0, 576.0, 640.0]);
    // The learning rate decays linearly in the steps done before each update, across the change.
    let learning_rate = m3::rl::ppo::PpoConfig::default().learning_rate;
    let before = std::iter::once(0.0).chain(steps.iter().copied());
    for (logged, done) in log_column(&out, "learning_rate").into_iter().zip(before) {
        let expected = learning_rate * (1.0 - done / total as f64);
        assert!((logged - expected).abs() < 1e-12, "learning rate {logged} after {done} steps, expected {expected}");
    }
    let resumed = summary(&out);
    assert_eq!((resumed["workers"].as_u64(), resumed["env_steps"].as_u64()), (Some(1), Some(total)));
    assert!(resumed["final_evaluation"].is_object(), "the finished run is evaluated");
}

/// The process that is rank `rank` of the job whose command line mentions `marker`.
fn rank_process(rank: usize, marker: &str) -> Option<u32> {
    let wanted = format!("OMPI_COMM_WORLD_RANK={rank}");
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|entry| {
        let pid: u32 = entry.file_name().to_str()?.parse().ok()?;
        let environ = std::fs::read(entry.path().join("environ")).ok()?;
        let cmdline = String::from_utf8_lossy(&std::fs::read(entry.path().join("cmdline")).ok()?).into_owned();
        let is_rank = environ.split(|&b| b == 0).any(|v| v == wanted.as_bytes());
        (is_rank && cmdline.contains(marker) && cmdline.contains("train-skill")).then_some(pid)
    })
}

#[test]
fn a_worker_that_dies_ends_the_job_naming_it_and_leaves_a_valid_checkpoint() {
    let _job = ONE_JOB.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("dies");
    let config = tiny_config(&dir, 10_000_000);
    let out = dir.join("run");
    let job = mpirun(2, TRAIN).args(train_args(&config, &out)).stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let checkpoint = out.join("checkpoint.safetensors");
    let started = Instant::now();
    while !checkpoint.exists() {
        assert!(started.elapsed() < Duration::from_secs(120), "no checkpoint within 2 minutes");
        std::thread::sleep(Duration::from_millis(100));
    }
    let victim = rank_process(1, out.to_str().unwrap()).expect("rank 1 is running");
    // SAFETY: kill only sends a signal, to a process of this test's own job.
    unsafe { libc::kill(victim as i32, libc::SIGKILL) };
    let output = job.wait_with_output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr));
    assert!(!output.status.success(), "the job ends with a failure");
    assert!(text.contains("rank 1"), "the message names the dead rank: {text}");

    let kept = Checkpoint::load(&checkpoint).unwrap();
    assert!(kept.metadata.progress.updates >= 1);
    let mut args = train_args(&config, &out);
    args.extend(["--resume", "--stop-after", "1"].map(String::from));
    succeeded(Command::new(TRAIN).args(&args).output().unwrap());
    assert!(Checkpoint::load(&checkpoint).unwrap().metadata.progress.updates > kept.metadata.progress.updates, "the run goes on from it");
}

#[test]
fn a_sharded_evaluation_writes_the_single_process_report() {
    let _job = ONE_JOB.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("evaluate");
    let args = |out: &Path| ["--task", "prepare-groceries", "--episodes", "2", "--seeds", "0,1", "--out", out.to_str().unwrap()].map(String::from);
    let (alone, sharded) = (dir.join("alone"), dir.join("sharded"));
    succeeded(Command::new(EVALUATE).args(args(&alone)).output().unwrap());
    // Journaled as it goes (`--resume`): the journal is no part of the report and goes after it.
    let printed = succeeded(mpirun(2, EVALUATE).args(args(&sharded)).arg("--resume").output().unwrap());
    assert_eq!(std::fs::read_dir(sharded.join("journal")).unwrap().count(), 0, "the journal is gone");
    assert_eq!(printed.matches("| pick_0 |").count(), 1, "only rank 0 prints the table: {printed}");
    let json = "prepare_groceries_cross_configuration.json";
    let report = std::fs::read_to_string(alone.join(json)).unwrap();
    assert_eq!(std::fs::read_to_string(sharded.join(json)).unwrap(), report, "the same JSON, byte for byte");
    assert!(report.contains("\"evaluation_seed\": 1"));
}

#[test]
fn a_sharded_study_evaluation_goes_on_from_its_journal() {
    let _job = ONE_JOB.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("journal");
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        "tasks = [\"prepare_groceries\"]\nmethods = [\"configs/methods/oracle.toml\"]\ntrain = \"configs/train/cpu.toml\"\nsplits = [\"cross_configuration\"]\nepisodes = 2\nevaluation_seeds = [0, 1]\n",
    )
    .unwrap();
    let run_study = |out: &Path| [study.to_str().unwrap(), "--out", out.to_str().unwrap()].map(String::from);
    let (alone, sharded) = (dir.join("alone"), dir.join("sharded"));
    succeeded(Command::new(STUDY).args(run_study(&alone)).output().unwrap());
    let report = |out: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("evaluation/prepare_groceries_cross_configuration.json")).unwrap()).unwrap()
    };
    let whole = report(&alone);

    // A stopped evaluation journaled the first run (seed 0, the first episode), marked here with
    // a step count no run takes, so the report shows whether it was run again.
    let mut first = whole["methods"][0]["runs"][0]["episodes"][0].clone();
    first["steps"] = 99_999.into();
    let methods = m3::chain::Method::for_task(Path::new("configs/methods/oracle.toml"), m3::episode::Task::PrepareGroceries, None).unwrap();
    let run = methods[0].fingerprint();
    let journal = sharded.join("evaluation/journal");
    std::fs::create_dir_all(&journal).unwrap();
    let line = serde_json::json!({ "run": run, "method": "oracle", "training_seed": null, "evaluation_seed": 0, "result": first });
    std::fs::write(journal.join("prepare_groceries_cross_configuration.rank0.jsonl"), format!("{line}\n")).unwrap();

    succeeded(mpirun(2, STUDY).args(run_study(&sharded)).output().unwrap());
    let resumed = report(&sharded);
    let episodes = |r: &serde_json::Value| r["methods"][0]["runs"].as_array().unwrap().iter().flat_map(|run| run["episodes"].as_array().unwrap().clone()).collect::<Vec<_>>();
    let (theirs, ours) = (episodes(&resumed), episodes(&whole));
    assert_eq!(theirs.len(), 4);
    assert_eq!(theirs[0], first, "the journaled run is taken from the journal");
    assert_eq!(theirs[1..], ours[1..], "the ranks ran the other three as one process does");
    assert!(!journal.join("prepare_groceries_cross_configuration.rank0.jsonl").exists(), "the journal goes once the report is written");
}
