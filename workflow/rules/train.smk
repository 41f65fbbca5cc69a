# Training runs and the scripted-solver ceiling.
#
# Only progress.csv and run.json are declared: the trainer writes them
# atomically at the very end, so Snakemake never sees (nor deletes) the
# resume files progress.partial.csv / checkpoint.pt, and rerunning an
# interrupted job resumes it. The rule has no inputs and its shell command
# must stay byte-for-byte stable: Snakemake's code trigger compares it, and a
# change would schedule all runs again. Retrain on purpose with
# --forcerun train (or by deleting a run directory).


rule train:
    output:
        progress="results/{scale}/runs/{task}-{agent}/eta{eta}-tau{tau}/seed{seed}/progress.csv",
        run="results/{scale}/runs/{task}-{agent}/eta{eta}-tau{tau}/seed{seed}/run.json",
    log:
        "results/{scale}/logs/train/{task}-{agent}-eta{eta}-tau{tau}-seed{seed}.log",
    benchmark:
        "results/{scale}/benchmarks/train/{task}-{agent}-eta{eta}-tau{tau}-seed{seed}.tsv"
    params:
        out="results/{scale}/runs/{task}-{agent}/eta{eta}-tau{tau}/seed{seed}",
        tau=lambda wc: "" if wc.tau == "none" else f"--tau {wc.tau}",
    threads: config["train_threads"]
    resources:
        runtime=train_runtime,
        mem_mb=config["mem_mb_train"],
    shell:
        "OMP_NUM_THREADS={threads} MKL_NUM_THREADS={threads} "
        "a2 train --task {wildcards.task} --agent {wildcards.agent} --eta {wildcards.eta} {params.tau} "
        "--seed {wildcards.seed} --scale {wildcards.scale} --threads {threads} --out {params.out} >> {log} 2>&1"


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
