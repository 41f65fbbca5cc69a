"""Training logs across attempts: Snakemake removes a job's declared log before each attempt,
so the declared log links to ``<stem>.history.log``, where every attempt appends its lines
after a dated separator."""

from conftest import snakemake

NO_PROFILE = ("--workflow-profile", "none")
SEPARATOR = ": a2 train, attempt started ==="


def test_a_rerun_keeps_the_earlier_attempts_lines_in_the_history_log(workdir, fake_a2):
    args = ("-j1", *NO_PROFILE, "results/smoke/runs/griddoorkey15-dqn/eta0.75-tau0.3/seed11/progress.csv",
            "--config", "scale=smoke", "seeds=[11]")
    snakemake(workdir, *args)
    logs = workdir / "results/smoke/logs/train"
    [log] = [p for p in logs.glob("*.log") if not p.name.endswith(".history.log")]
    history = log.with_name(log.stem + ".history.log")
    assert log.is_symlink() and log.resolve() == history.resolve()
    assert history.read_text().count(SEPARATOR) == 1
    first = history.read_text()

    (workdir / "results/smoke/runs/griddoorkey15-dqn/eta0.75-tau0.3/seed11/progress.csv").unlink()
    snakemake(workdir, *args)   # the job again, as after a Ctrl-C
    text = log.read_text()
    assert log.is_symlink() and text == history.read_text()
    assert text.startswith(first) and text.count(SEPARATOR) == 2
    assert text.splitlines()[0].startswith("=== 20") and "train_" in text.splitlines()[0]
