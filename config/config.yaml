# Settings of the figure workflow (validated against workflow/schemas/config.schema.yaml).
# Override any key on the command line, e.g.  snakemake -j2 --config scale=quick

# Training budget: paper (the paper's budgets, docs/method.md section 6; cluster-sized), early (paper
# budgets per epoch, only the first 2-3 epochs: early learning of the robot tasks), quick (about 1.5 h on 2 cores:
# Fig. 4a's GridDoorKey15 runs train the paper's first 12 epochs and learn; every other run is a
# pipeline check at a tiny budget), smoke (CI: minutes). Results go to results/<scale>/, figures to figures/<scale>/.
scale: paper

# Training seeds (the paper: five).
seeds: [11, 22, 33, 44, 55]

# Band drawn around the mean curve: minmax (across seeds, as the original) or
# bootstrap95 (95% percentile-bootstrap CI of the mean across seeds).
band: minmax

# Centred running-mean window (epochs) applied to the plotted mean and band
# (the original plotted a 5-epoch running mean). 1 = no smoothing; curves
# shorter than two windows (the early scale's 3 epochs) are drawn unsmoothed.
smoothing_window: 5

# false: every declared run must exist before a figure is aggregated (missing
# ones are trained first). true: aggregate and plot whatever runs have finished,
# train nothing new for the figures, and mark curves with their number of seeds.
allow_partial: false

# How training runs are grouped into jobs. Each job trains its runs as one batch
# (a2 train --seeds / --run: one stacked network computation for all of them, every run
# still identical to its solo run): variant = all seeds of one task/agent/variant,
# panel = all runs of a panel, none = one run per job. Only runs that are not finished
# yet are grouped, so adding a seed later trains just the new runs.
batch: variant
# Split a larger batch into near-equal parts of at most this many runs (0 = no limit).
# On 2 cores, fig4a (15 runs) fits `--config batch=panel batch_max_runs=8`: two batches of
# 8 and 7, one per core. That halved the core time per run under the native numerics; under
# the pinned ones (the default) a grid batch gains only about 1.1-1.2x (docs/results.md).
batch_max_runs: 0

# Dashed ceiling line = success share of the scripted solver (a2 ceiling).
ceiling: true
ceiling_episodes: {paper: 200, early: 200, quick: 30, smoke: 2}
ceiling_seed: 0

# Task snapshots (a2 render) for the paper sheet's task figure.
render: false

# A run whose training is estimated to take longer than this many hours of wall time stops
# before its first job, saying so (the estimate: config/cost_table.csv per run, batches
# costed with config/batch_speedup.csv, divided by the cores given with -j, or by the jobs
# at once of --profile profiles/slurm). A working day by default; a dry run (-n) only warns.
max_wall_hours: 8

# Numerics of every training job (A2_NUMERICS, a2/numerics.py): pinned, the same floats on
# every x86-64 CPU with AVX2 and FMA (1.2-1.6x the native time, benchmarks/bench_numerics.py),
# or native, each library's fastest path for the CPU it finds (not reproducible elsewhere).
numerics: pinned

# `snakemake verify` (and verify_<panel>): how many first epochs of each finished run
# `a2 verify` re-trains and compares with its committed rows.
verify_epochs: 1

# Threads per training run (the rule's `threads:`; also OMP/MKL threads).
train_threads: 1

# Cluster resources. Runtime comes from config/cost_table.csv (seconds_per_run x
# runtime_safety, + 5 min); default_runtime_min is used where the table has no row.
mem_mb_train: 4000
mem_mb_default: 2000
runtime_safety: 1.5
default_runtime_min: 1440

# Statistics and claims.
final_epochs: 5            # final success of a seed = mean of its last this-many epochs
bootstrap_samples: 10000   # resamples for every bootstrap CI
bootstrap_seed: 0
min_effect: 0.05           # a difference must exceed this (success-rate units) to count
equivalence_margin: 0.10   # "changes little": the whole CI of the difference within +-this (docs/method.md s. 10)
