# Training runs and the scripted-solver ceiling.
#
# Training is grouped into batches (config key `batch`): one job runs one
# `a2 train --seeds/--run` process for several runs of a task and agent, which
# computes their gradient steps as one stacked computation; each run is still
# byte-for-byte its solo run, in its own folder. The groups are formed at plan
# time from the runs that are not finished yet, so adding a seed later trains
# only the new runs, and a finished run is never an output of a job (Snakemake
# would otherwise delete it before rerunning the group).
#
# Only progress.csv and run.json are declared: the trainer writes progress.csv
# atomically at the very end, so Snakemake never sees (nor deletes) the resume
# files progress.partial.csv / checkpoint.pt, and rerunning an interrupted job
# resumes it. The rules have no inputs. Retrain a run on purpose by deleting its
# run directory.

TRAIN_GROUPS = train_groups(SPEC, [r for r in RUNS if not Path(r.progress(SCALE)).exists()],
                            config["batch"], config["batch_max_runs"])


def _group_runtime(group):
    """Minutes for a group: the sum of its runs' solo estimates (batching only shortens it)."""
    return sum(train_runtime_of(r.task, r.agent, SCALE) for r in group.runs)


def _group_seconds(group):
    """Estimated CPU seconds of a group: the cost table's solo runs summed, or, where the table
    has no usable row, its runtime budget (so an unknown batch is taken for a long one)."""
    rows = [estimates.cost_row(COST_TABLE, r.task, r.agent, SCALE) or {} for r in group.runs]
    secs = [row.get("seconds_per_run", math.nan) for row in rows]
    if any(not math.isfinite(x) for x in secs):
        return 60 * _group_runtime(group)
    return int(sum(secs))


for _g in TRAIN_GROUPS:

    rule:
        name:
            _g.name
        output:
            progress=[r.progress(SCALE) for r in _g.runs],
            run=[f"{r.dir(SCALE)}/run.json" for r in _g.runs],
        log:
            f"results/{SCALE}/logs/train/{_g.stem}.log",  # a link to <stem>.history.log (below)
        benchmark:
            f"results/{SCALE}/benchmarks/train/{_g.stem}.tsv"
        params:
            out=_g.out_dir(SCALE),
            runs=_g.run_flags(),
            task=_g.task,
            agent=_g.agent,
            numerics=config["numerics"],
        threads: config["train_threads"]
        # longest first: with few cores (-j2) the long batches (e.g. quick's GridDoorKey15)
        # must not be left to the end, where they would run alone
        priority: _group_seconds(_g)
        resources:
            runtime=_group_runtime(_g),
            mem_mb=config["mem_mb_train"] * len(_g.runs),
        # Snakemake removes a job's log before each attempt, which would lose the lines of
        # a batch stopped by Ctrl-C. So the declared log is a link to <stem>.history.log
        # (not declared, never removed), and every attempt appends to it after a dated
        # separator. (The shell string is read when the job runs, after this loop, so
        # per-group values go through params.)
        shell:
            "ln -sfn $(basename {log} .log).history.log {log}; "
            "{{ echo \"=== $(date -u +%Y-%m-%dT%H:%M:%SZ) {rule}: a2 train, attempt started ===\"; "
            "OMP_NUM_THREADS={threads} MKL_NUM_THREADS={threads} A2_NUMERICS={params.numerics} "
            "a2 train --task {params.task} --agent {params.agent} {params.runs} "
            f"--scale {SCALE} " "--threads {threads} --out {params.out}; }} >> {log} 2>&1"


rule ceiling:
    output:
        "results/{scale}/ceiling/{task}.json",
    log:
        "results/{scale}/logs/ceiling/{task}.log",
    params:
        episodes=lambda wc: config["ceiling_episodes"][wc.scale],
        seed=config["ceiling_seed"],
    threads: 1
    resources:
        runtime=60,
        mem_mb=config["mem_mb_default"],
    shell:
        "a2 ceiling --task {wildcards.task} --episodes {params.episodes} --seed {params.seed} "
        "--out {output} > {log} 2>&1"


rule render:
    output:
        "figures/{scale}/tasks/{task}_strip.png",
    log:
        "results/{scale}/logs/render/{task}.log",
    params:
        out="figures/{scale}/tasks",
    threads: 1
    resources:
        runtime=30,
        mem_mb=config["mem_mb_default"],
    shell:
        "a2 render --task {wildcards.task} --out {params.out} > {log} 2>&1"
