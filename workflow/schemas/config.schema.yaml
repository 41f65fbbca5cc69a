$schema: "https://json-schema.org/draft/2020-12/schema"
description: Settings of the A2 figure workflow (config/config.yaml)
type: object
additionalProperties: false
properties:
  scale:
    description: training budget
    type: string
    enum: [paper, early, quick, smoke]
    default: paper
  seeds:
    description: the seeds of every curve, non-negative whole numbers, each once
    type: array
    items: {type: integer, minimum: 0}
    minItems: 1
    uniqueItems: true
    default: [11, 22, 33, 44, 55]
  band:
    type: string
    enum: [minmax, bootstrap95]
    default: minmax
  smoothing_window:
    type: integer
    minimum: 1
    default: 5
  allow_partial:
    type: boolean
    default: false
  batch:
    description: "how training runs are grouped into one a2 train process (a batch): variant = all seeds of one task/agent/variant, panel = all runs of a panel, none = one run per job"
    enum: [variant, panel, none]
    default: variant
  batch_max_runs:
    description: "split a batch of more runs into near-equal parts of at most this many (0 = no limit)"
    type: integer
    minimum: 0
    default: 0
  ceiling:
    type: boolean
    default: true
  ceiling_episodes:
    type: object
    additionalProperties: false
    properties:
      paper: {type: integer, minimum: 1}
      early: {type: integer, minimum: 1}
      quick: {type: integer, minimum: 1}
      smoke: {type: integer, minimum: 1}
    required: [paper, early, quick, smoke]
    default: {paper: 200, early: 200, quick: 30, smoke: 2}
  ceiling_seed:
    type: integer
    minimum: 0
    default: 0
  render:
    type: boolean
    default: false
  max_wall_hours:
    description: "a run whose training is estimated (config/cost_table.csv, config/batch_speedup.csv) to take longer than this many hours of wall time with the cores given (-j) or the cluster jobs at once (--profile profiles/slurm) stops before its first job; a dry run only says so"
    type: number
    exclusiveMinimum: 0
    default: 8
  numerics:
    description: "A2_NUMERICS of every training job: pinned (the same floats on every x86-64 CPU with AVX2 and FMA) or native (each library's fastest path for this CPU; not reproducible elsewhere)"
    enum: [pinned, native]
    default: pinned
  verify_epochs:
    description: "how many first epochs of each finished run `snakemake verify` re-trains (a2 verify --epochs)"
    type: integer
    minimum: 1
    default: 1
  train_threads:
    type: integer
    minimum: 1
    default: 1
  mem_mb_train:
    type: integer
    minimum: 100
    default: 4000
  mem_mb_default:
    type: integer
    minimum: 100
    default: 2000
  runtime_safety:
    type: number
    minimum: 1
    default: 1.5
  default_runtime_min:
    type: integer
    minimum: 1
    default: 1440
  final_epochs:
    type: integer
    minimum: 1
    default: 5
  bootstrap_samples:
    type: integer
    minimum: 100
    default: 10000
  bootstrap_seed:
    type: integer
    minimum: 0
    default: 0
  min_effect:
    type: number
    minimum: 0
    maximum: 1
    default: 0.05
  equivalence_margin:
    type: number
    exclusiveMinimum: 0
    maximum: 1
    default: 0.1
required: [scale, seeds, band, smoothing_window, allow_partial]
