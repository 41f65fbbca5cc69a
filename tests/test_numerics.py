"""The pinned numerics (a2/numerics.py): what pin() sets and refuses, what run.json records, and
the cross-machine check: this CPU's fingerprint against the committed one."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from a2 import numerics
from a2.cli.fingerprint import first_difference

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "tests" / "data" / "fingerprint.json"


def test_pin_sets_every_pinned_variable_and_says_pinned():
    env = {"MKL_CBWR": "AUTO"}
    assert numerics.pin(env) == "pinned"
    assert {k: env[k] for k in numerics.PINNED} == numerics.PINNED


def test_native_mode_leaves_the_environment_alone():
    env = {numerics.MODE_VAR: "native", "MKL_CBWR": "AUTO"}
    assert numerics.pin(env) == "native"
    assert env == {numerics.MODE_VAR: "native", "MKL_CBWR": "AUTO"}


def test_an_unknown_mode_is_refused_naming_the_modes():
    with pytest.raises(numerics.NumericsError, match="pinned, native"):
        numerics.pin({numerics.MODE_VAR: "fast"})


def test_pinning_after_numpy_or_torch_loaded_with_other_settings_is_refused(monkeypatch):
    monkeypatch.setenv("MKL_CBWR", "AUTO")  # numpy (and torch) are loaded in this process already
    with pytest.raises(numerics.NumericsError, match="loaded before the numerics were pinned, so MKL_CBWR cannot take effect"):
        numerics.pin()


def test_a_cpu_without_avx2_is_refused_before_any_work(monkeypatch):
    monkeypatch.setattr(numerics, "cpu_flags", lambda: {"sse2", "fma"})
    with pytest.raises(numerics.NumericsError, match="lacks avx2.*A2_NUMERICS=native"):
        numerics.pin({})


def test_environment_for_a_pinned_record_sets_its_variables():
    env = numerics.environment_for({"settings": {numerics.MODE_VAR: "pinned", **numerics.PINNED}}, {"PATH": "/bin"})
    assert env == {"PATH": "/bin", numerics.MODE_VAR: "pinned", **numerics.PINNED}


def test_environment_for_a_native_record_drops_the_pinned_variables():
    here = {"PATH": "/bin", **numerics.PINNED}
    env = numerics.environment_for({"settings": {numerics.MODE_VAR: "native", "ATEN_CPU_CAPABILITY": "avx2"}}, here)
    assert env == {"PATH": "/bin", numerics.MODE_VAR: "native", "ATEN_CPU_CAPABILITY": "avx2"}


def test_a_run_without_recorded_numerics_is_read_as_native_with_its_cpu_kernel_variables():
    old_run = {"cpu": {"model": "x", "kernel_env": {"ATEN_CPU_CAPABILITY": "avx2"}}}
    assert numerics.recorded(old_run) == {"settings": {numerics.MODE_VAR: "native", "ATEN_CPU_CAPABILITY": "avx2"}}
    assert numerics.recorded({"cpu": "unknown"}) == {"settings": {numerics.MODE_VAR: "native"}}


def test_only_a_run_recorded_under_the_pinned_mode_counts_as_pinned():
    pinned = {"numerics": {"settings": {numerics.MODE_VAR: "pinned", **numerics.PINNED}}}
    native = {"numerics": {"settings": {numerics.MODE_VAR: "native"}}}
    assert numerics.run_is_pinned(pinned)
    assert not numerics.run_is_pinned(native)
    assert not numerics.run_is_pinned({"cpu": {"kernel_env": {numerics.MODE_VAR: "pinned"}}})
    assert not numerics.run_is_pinned({})


def test_pinned_paths_are_in_effect_in_this_process():
    seen = numerics.observed()  # the conftest pinned before torch and numpy loaded
    assert seen["torch_capability"] == "AVX2"
    assert seen["mkl_cbwr_branch"] == 3  # MKL_CBWR_COMPATIBLE
    assert seen["openblas_core"] == "Haswell"
    assert not any(f.startswith(("X86_V4", "AVX512")) for f in seen["numpy_dispatch"])


def test_a2_train_records_its_numerics_and_cpu_in_run_json(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in numerics.PINNED}  # as a fresh shell
    subprocess.run([sys.executable, "-m", "a2", "train", "--task", "pointgrid", "--agent", "dqn", "--scale",
                    "smoke", "--epochs", "1", "--out", str(tmp_path)], env=env, check=True, capture_output=True)
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["numerics"]["settings"] == {numerics.MODE_VAR: "pinned", **numerics.PINNED}
    assert info["numerics"]["in_effect"]["mkl_cbwr_branch"] == 3
    assert "avx2" in info["cpu"]["flags"].split() and info["cpu"]["vendor"]


def _changed(fp: dict, probe: str, field: str) -> dict:
    out = json.loads(json.dumps(fp))
    out["probes"][probe][field] = "0" * 64
    return out


def test_first_difference_names_the_probe_and_field():
    fp = json.loads(COMMITTED.read_text())
    assert first_difference(fp, fp) is None
    name = next(iter(fp["probes"]))
    assert first_difference(fp, _changed(fp, name, "params_sha256")).startswith(f"{name}: params_sha256")
    loss = json.loads(json.dumps(fp))
    key = next(iter(loss["probes"][name]["losses"][1]))
    loss["probes"][name]["losses"][1][key] = (0.5).hex()
    assert first_difference(fp, loss).startswith(f"{name}: episode 2 {key}: ")


def test_the_committed_fingerprint_covers_every_agent_at_paper_sizes():
    from a2.config import PAPER_AGENTS

    fp = json.loads(COMMITTED.read_text())
    assert sorted(p.split("/")[0] for p in fp["probes"]) == sorted(PAPER_AGENTS)
    assert fp["numerics"]["settings"] == {numerics.MODE_VAR: "pinned", **numerics.PINNED}
    assert fp["cpu"]["model"] and fp["cpu"]["flags"]


@pytest.mark.slow
def test_this_cpu_computes_the_committed_fingerprint_bit_for_bit():
    """The cross-machine check: tests/data/fingerprint.json was made on the CPU it names; any
    x86-64 CPU with AVX2 and FMA must give the same digests under the pinned numerics."""
    got = subprocess.run([sys.executable, "-m", "a2", "fingerprint", "--check", str(COMMITTED)],
                         capture_output=True, text=True)
    assert got.returncode == 0, got.stderr
    assert got.stdout.startswith("same: 3 probes equal bit for bit")


def test_a_subset_of_probes_is_compared_alone_and_an_unknown_agent_is_refused():
    fp = json.loads(COMMITTED.read_text())
    name = next(iter(fp["probes"]))
    one = {**fp, "probes": {name: fp["probes"][name]}}
    assert first_difference(fp, one) is None
    assert first_difference(one, fp) == f"{next(n for n in fp['probes'] if n != name)}: not in the committed fingerprint"
    got = subprocess.run([sys.executable, "-m", "a2", "fingerprint", "--check", str(COMMITTED), "--probes", "ppo"],
                         capture_output=True, text=True)
    assert got.returncode == 2 and "unknown agent(s) ppo" in got.stderr


def test_one_probe_can_be_checked_alone():
    got = subprocess.run([sys.executable, "-m", "a2", "fingerprint", "--check", str(COMMITTED), "--probes", "dqn"],
                         capture_output=True, text=True)
    assert got.returncode == 0, got.stderr
    assert got.stdout.startswith("same: 1 probe equal bit for bit")


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("qemu-x86_64") is None, reason="needs qemu-user (.ci/run installs it)")
def test_an_emulated_intel_haswell_computes_the_committed_fingerprint_and_native_paths_do_not():
    """Another vendor and ISA: QEMU answers CPUID as an Intel Haswell (AVX2, no AVX-512), so MKL,
    OpenBLAS, numpy and torch dispatch as there. Pinned, the DQN probe (MKL's GEMMs decide it)
    gives the committed bits; native, it does not (the control: the check can fail)."""
    script = ROOT / "benchmarks" / "check_emulated_cpus.py"
    lines = {}
    for mode in ("pinned", "native"):
        got = subprocess.run([sys.executable, str(script), "--models", "Haswell", "--probes", "dqn",
                              "--numerics", mode], capture_output=True, text=True, timeout=900)
        assert got.returncode == 0, got.stderr
        lines[mode] = got.stdout.splitlines()[-1].split(None, 3)[-1]
    assert lines["pinned"] == "same"
    assert lines["native"].startswith("dqn/griddoorkey15: episode 1 loss_critic:"), lines["native"]
