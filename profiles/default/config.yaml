# Used automatically by `snakemake` run next to the top-level Snakefile
# (disable with --workflow-profile none). Command-line options win.
cores: 2
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
latency-wait: 10
