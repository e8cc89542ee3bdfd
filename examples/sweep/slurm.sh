#!/usr/bin/env bash
# A phs sweep spread over a Slurm array job: each array task runs one shard, shard 0 writes the
# header, and concatenating the shards in order gives the table one machine would write.
#
#   sbatch --array=0-3 examples/sweep/slurm.sh
#   cat runs-{0..3}.csv > runs.csv        # after the array has finished
#
# (phs-cli/tests/it/sweep.rs runs the `phs sweep` line below for every task index and checks exactly that.)
#SBATCH --job-name=phs-sweep
#SBATCH --cpus-per-task=2
#SBATCH --output=sweep-%a.log
set -euo pipefail
phs sweep examples/models/energy_tank_a.toml --t-end 1.0 --grid ctrl.energy_limit=2:1:6 --grid ctrl.power_limit=1,2,4 --metric ctrl.law.E_tot:max --metric ctrl.law.P_c:max --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --jobs "${SLURM_CPUS_PER_TASK:-0}" --out "runs-$SLURM_ARRAY_TASK_ID.csv"
