#!/bin/bash
# A redrock experiment as a Slurm job array: one array task per shard of the grid, every
# task writing into one directory on a file system all nodes share (README: "On a Slurm
# cluster"). Submit from a directory where the task logs may go:
#
#   sbatch [--array=1-N] [--cpus-per-task=C] contrib/slurm/experiment.sbatch DIR --preset P [options]
#
# Task I of an N-task array runs shard I/N of the grid with C runs in parallel; any
# `redrock sim experiment` option may follow (--methods, --structures, --runs, --set ...).
# REDROCK_THREADS=T runs each NE run's epochs on T threads and C/T runs in parallel (at
# least one): REDROCK_THREADS=32 with --cpus-per-task=32 gives one run the whole node.
# The defaults below (4 tasks, 1 CPU each) are overridden by the same options on the
# sbatch command line. `redrock` must be on the PATH the tasks inherit (sbatch exports the
# submitting shell's environment), or name it: REDROCK=/path/to/redrock sbatch ...
#
# A task was killed (scancel, time limit, node failure)? Submit the same command again once
# the array has ended: --resume skips finished runs and resumes killed NE runs from their
# last checkpoint, so the directory ends byte-identical to an uninterrupted run. To rerun
# only some tasks, keep the shard count: REDROCK_SHARDS=4 sbatch --array=3 ...
#SBATCH --job-name=redrock-experiment
#SBATCH --array=1-4
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%A_%a.out
set -euo pipefail
dir=${1:?usage: sbatch contrib/slurm/experiment.sbatch DIR --preset smoke|quick|paper [experiment options]}
shift
task=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=1-N}
shards=${REDROCK_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?}}
cpus=${SLURM_CPUS_PER_TASK:-1}
threads=${REDROCK_THREADS:-1}
jobs=$((cpus / threads))
[ "$jobs" -ge 1 ] || jobs=1
echo "redrock: shard $task/$shards of $dir on $(hostname), $cpus CPU(s): $jobs run(s) of $threads thread(s)" >&2
exec "${REDROCK:-redrock}" sim experiment --out "$dir" --jobs "$jobs" --threads "$threads" \
    --shard "$task/$shards" --resume "$@"
