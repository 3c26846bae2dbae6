#!/bin/bash
# One clonk sweep shard per Slurm array task (docs/sweep/README.md).
# Submit:  jobid=$(sbatch --parsable docs/sweep/slurm_array.sh)
# Merge:   sbatch --dependency=afterok:$jobid --wrap \
#            "clonk sweep merge out/sweep/merged.h5 out/sweep/shard_*_of_8.h5"
#SBATCH --job-name=clonk-sweep
#SBATCH --array=0-7              # N = 8 shards, 0-based like --shard i/N
#SBATCH --cpus-per-task=4        # rayon threads for the cases of one shard
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=out/sweep/slurm_%A_%a.log
set -euo pipefail

N=8                              # must match --array=0-(N-1)
i=${SLURM_ARRAY_TASK_ID:?run this script as a Slurm array job}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

mkdir -p out/sweep
clonk sweep models/clunk_rig_case2.toml \
    --over mesh.lash=2:10:5 \
    --over release.T1=-161,-196,-229,-263,-297,-335 \
    --metric solution_type --metric effective_pp_accel \
    --shard "${i}/${N}" \
    --out out/sweep
