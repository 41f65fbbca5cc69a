"""Training logs across attempts: Snakemake removes a job's declared log before each attempt,
so the declared log links to ``<stem>.history.log``, where every attempt appends its lines
after a dated separator."""

import sys

from workflow_helpers import put_first_on_path, snakemake

NO_PROFILE = ("--workflow-profile", "none")
SEPARATOR = ": a2 train, attempt started ==="
RUN = "results/smoke/runs/griddoorkey15-dqn/eta0.75-tau0.3/seed11"

# An `a2` that says which attempt it is on stdout and stderr, fails its first attempt (as a
# Ctrl-C'd or crashed batch would) and writes the run on the second.
TALKING_A2 = f'''#!{sys.executable}
import json, os, sys
attempt = 1 + os.path.exists("attempted")
open("attempted", "w").close()
print(f"fake a2 train, attempt {{attempt}}: stdout", flush=True)
print(f"fake a2 train, attempt {{attempt}}: stderr", file=sys.stderr, flush=True)
if attempt == 1:
    sys.exit(3)
os.makedirs("{RUN}", exist_ok=True)
open("{RUN}/progress.csv", "w").write("epoch,test_success\\n1,0.5\\n")
json.dump({{"task": "griddoorkey15"}}, open("{RUN}/run.json", "w"))
'''


def test_a_failed_attempt_and_its_rerun_both_stay_in_the_log(workdir, tmp_path, monkeypatch):
    bindir = tmp_path / "bin"
    bindir.mkdir()
    (bindir / "a2").write_text(TALKING_A2)
    (bindir / "a2").chmod(0o755)
    put_first_on_path(monkeypatch, bindir)
    args = ("-j1", *NO_PROFILE, f"{RUN}/progress.csv", "--config", "scale=smoke", "seeds=[11]")
    assert snakemake(workdir, *args, check=False).returncode != 0     # attempt 1 fails
    snakemake(workdir, *args)                                          # attempt 2 trains the run
    log = workdir / "results/smoke/logs/train/griddoorkey15-dqn-eta0.75-tau0.3.log"
    history = log.with_name(log.stem + ".history.log")
    assert log.is_symlink() and log.resolve() == history.resolve()
    lines = log.read_text().splitlines()
    assert [i for i, line in enumerate(lines) if line.endswith(SEPARATOR)] == [0, 3]
    assert lines[0].startswith("=== 20") and "train_griddoorkey15_dqn" in lines[0]
    assert lines[1:3] == ["fake a2 train, attempt 1: stdout", "fake a2 train, attempt 1: stderr"]
    assert lines[4:] == ["fake a2 train, attempt 2: stdout", "fake a2 train, attempt 2: stderr"]
