//! DD-PPO's scaling (`cargo bench --features mpi --bench ddppo`, ≈3 min): global environment
//! steps per second of `train-skill` as 1 MPI rank and as 2, each rank bound to its own core
//! with one environment thread and the same 16 environments × 64 steps per update
//! (benches/ddppo.toml, Pick mobile, laser + state), and where rank 0's update time goes:
//! its rollout, waiting for the other's, PPO's epochs, and within them the gradient sums.
//!
//! Each round runs 1 rank then 2 (alternating, so that the machine's noise falls on both);
//! every run trains `UPDATES` updates and the first, which warms up, is left out.

mod common;

use std::path::Path;
use std::process::Command;

use common::median;

const UPDATES: usize = 8;
const TRAIN: &str = env!("CARGO_BIN_EXE_train-skill");

/// One run's rates: (global steps per second, shares of the update time: rollout, wait,
/// learn, gradient sums).
fn run(ranks: usize, out: &Path) -> (f64, [f64; 4]) {
    let _ = std::fs::remove_dir_all(out);
    let status = Command::new("mpirun")
        .args(["--allow-run-as-root", "--bind-to", "core", "--map-by", "core", "-x", "RAYON_NUM_THREADS=1", "-np", &ranks.to_string(), TRAIN])
        .args(["configs/skills/pick_mobile.toml", "--train", "benches/ddppo.toml", "--threads", "1", "--stop-after", &UPDATES.to_string()])
        .arg("--out")
        .arg(out)
        .stdout(std::process::Stdio::null())
        .status()
        .expect("mpirun runs");
    assert!(status.success(), "the {ranks}-rank run failed");
    let log = std::fs::read_to_string(out.join("log.csv")).expect("a training log");
    let mut lines = log.lines();
    let names: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let column = |name: &str| names.iter().position(|n| *n == name).expect("a logged column");
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect()).collect();
    let (steps, wall) = (column("env_steps"), column("wall_seconds"));
    let measured = &rows[1..];
    let total_steps = measured.last().unwrap()[steps] - rows[0][steps];
    let seconds = measured.last().unwrap()[wall] - rows[0][wall];
    let sum = |name: &str| measured.iter().map(|r| r[column(name)]).sum::<f64>() / seconds;
    (total_steps / seconds, [sum("rollout_seconds"), sum("wait_seconds"), sum("learn_seconds"), sum("gradient_sync_seconds")])
}

fn main() {
    let rounds: usize = std::env::var("M3_BENCH_ROUNDS").ok().and_then(|v| v.parse().ok()).unwrap_or(3);
    let dir = std::env::temp_dir().join(format!("m3-bench-ddppo-{}", std::process::id()));
    let mut results: [Vec<(f64, [f64; 4])>; 2] = [Vec::new(), Vec::new()];
    for round in 0..rounds {
        for (i, ranks) in [1, 2].into_iter().enumerate() {
            let result = run(ranks, &dir.join(format!("{ranks}-{round}")));
            eprintln!("round {round}, {ranks} rank(s): {:.0} steps/s, gradient sums {:.2}% of the update time", result.0, 100.0 * result.1[3]);
            results[i].push(result);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let rate = |i: usize| median(results[i].iter().map(|r| r.0).collect());
    let share = |i: usize, k: usize| 100.0 * median(results[i].iter().map(|r| r.1[k]).collect());
    let ratios: Vec<f64> = results[1].iter().zip(&results[0]).map(|(two, one)| two.0 / one.0).collect();
    println!("DD-PPO, Pick mobile (laser + state), 16 envs × 64 steps per rank and update, {rounds} rounds × {} measured updates, medians", UPDATES - 1);
    println!("| ranks | steps/s | rollout | waiting for the other | PPO epochs | of which gradient sums |");
    println!("|---|---|---|---|---|---|");
    for (i, ranks) in [1, 2].into_iter().enumerate() {
        println!("| {ranks} | {:.0} | {:.1}% | {:.1}% | {:.1}% | {:.2}% |", rate(i), share(i, 0), share(i, 1), share(i, 2), share(i, 3));
    }
    println!("2 ranks / 1 rank: {:.2} (median of the rounds' ratios; {:.2} from the medians)", median(ratios), rate(1) / rate(0));
}
