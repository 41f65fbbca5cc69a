# SLURM cluster profile (snakemake-executor-plugin-slurm).
#   snakemake --profile profiles/slurm                 # paper scale, 255 runs
#   snakemake --profile profiles/slurm --config scale=quick
# Fill in your account/partition below (or pass --default-resources slurm_account=...).
# Each training job (one batch of runs, config key `batch`) asks for 1 CPU, mem_mb_train
# per run and the sum of its runs' runtimes from config/cost_table.csv (seconds_per_run
# x runtime_safety + 5 min; default_runtime_min where the table has no row).
executor: slurm
jobs: 300                    # concurrent SLURM jobs
rerun-incomplete: true       # an interrupted run resumes from its checkpoint
retries: 2                   # a run that hits its time limit is resubmitted and resumes
printshellcmds: true
latency-wait: 60
max-jobs-per-second: 5
# Job states from squeue, not sacct: plugin 2.8.0 takes sacct's "CANCELLED by <uid>" for a
# live job, so a cancelled or preempted job would be waited on forever instead of retried.
# squeue sees a finished job for MinJobAge seconds (SLURM's default 300); where a site sets
# it below 3 x 40 s the plugin goes back to sacct by itself.
slurm-status-command: squeue
default-resources:
  slurm_partition: "standard"     # change to your site's partition
  # slurm_account: "myproject"
  mem_mb: 2000
  runtime: 30
  cpus_per_task: 1
set-resources:
  ceiling:
    runtime: 60
# Cheap rules (aggregation, plots, stats, claims, cost, sheet) are `localrules` in the
# Snakefile: they run where snakemake runs, not as SLURM jobs.
