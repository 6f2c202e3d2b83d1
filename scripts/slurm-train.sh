#!/usr/bin/env bash
# An example Slurm batch script: one skill trained by DD-PPO on 4 nodes × 8 workers, each
# worker on 2 cores with 8 environments (32 × 8 = 256 environments; at the paper's 128 steps,
# 32768 transitions per update). Adjust the partition, the time and the paths to your cluster;
# the repository, the episodes and the output directory must sit on a filesystem every node
# sees (every worker reads the configs, the episodes and, on --resume, the checkpoint).
#
#   sbatch scripts/slurm-train.sh configs/skills/pick_mobile.toml out/pick
#
# Preempted or out of time? Submit it again with RESUME=1: it continues from the last
# checkpoint, with any number of workers.
#SBATCH --job-name=m3-train
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=8
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
#SBATCH --output=%x-%j.log
set -euo pipefail

skill=${1:?usage: sbatch scripts/slurm-train.sh SKILL_CONFIG OUT_DIR}
out=${2:?usage: sbatch scripts/slurm-train.sh SKILL_CONFIG OUT_DIR}
resume=()
[[ "${RESUME:-0}" == 1 ]] && resume=(--resume)

# Built once, before submitting: cargo build --release --features mpi
mpirun --bind-to none target/release/train-skill "$skill" \
  --train configs/train/paper.toml --num-envs 8 --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$out" "${resume[@]}"
