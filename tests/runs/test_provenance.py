"""Which CPU kernels and which batches trained a run (a2.runs.provenance): recorded per start, a
resume on another kernel path warned about (its later epochs round differently), and each epoch's
core time charged to the batch that trained it."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest

from a2.runs import provenance

AVX512 = {"model": "AMD EPYC", "vendor": "AuthenticAMD", "torch_capability": "AVX512", "kernel_env": {}}
AVX2 = {**AVX512, "torch_capability": "AVX2",
        "kernel_env": {"ATEN_CPU_CAPABILITY": "avx2", "MKL_ENABLE_INSTRUCTIONS": "AVX2"}}


def folder_with(tmp_path, info: dict | None):
    f = SimpleNamespace(path=tmp_path / "run", info_file=tmp_path / "run.partial.json")
    if info is not None:
        f.info_file.write_text(json.dumps(info))
    return f


def test_cpu_description_records_the_kernel_settings_that_are_set(monkeypatch):
    for k in provenance.KERNEL_ENV:
        monkeypatch.delenv(k, raising=False)
    assert provenance.cpu_description()["kernel_env"] == {}
    monkeypatch.setenv("MKL_ENABLE_INSTRUCTIONS", "AVX2")
    monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", "")  # set but empty: the default path, not recorded
    assert provenance.cpu_description()["kernel_env"] == {"MKL_ENABLE_INSTRUCTIONS": "AVX2"}


def test_a_new_run_records_its_cpu_from_epoch_zero(tmp_path, capsys):
    assert provenance.cpu_history(folder_with(tmp_path, None), 0, AVX2) == [{"from_epoch": 0, **AVX2}]
    assert capsys.readouterr().err == ""


def test_a_resume_on_the_same_kernels_keeps_one_entry_silently(tmp_path, capsys):
    f = folder_with(tmp_path, {"cpu_history": [{"from_epoch": 0, **AVX2}]})
    assert provenance.cpu_history(f, 3, dict(AVX2)) == [{"from_epoch": 0, **AVX2}]
    assert capsys.readouterr().err == ""


def test_a_resume_without_the_kernel_settings_is_recorded_and_warned(tmp_path, capsys):
    provenance._warned.clear()
    f = folder_with(tmp_path, {"cpu_history": [{"from_epoch": 0, **AVX2}]})
    assert provenance.cpu_history(f, 3, AVX512) == [{"from_epoch": 0, **AVX2}, {"from_epoch": 3, **AVX512}]
    err = capsys.readouterr().err
    assert "run was trained up to epoch 3 on other CPU kernels" in err
    assert "torch_capability: 'AVX2' -> 'AVX512'" in err and "ATEN_CPU_CAPABILITY" in err
    second = folder_with(tmp_path, {"cpu_history": [{"from_epoch": 0, **AVX2}]})
    second.path = tmp_path / "other"
    provenance.cpu_history(second, 3, AVX512)  # the batch's next run: one line, not the whole text
    assert capsys.readouterr().err.strip().endswith(f"same change of CPU kernels as {tmp_path / 'run'})")


def test_a_description_before_cpu_history_gives_its_last_start(tmp_path, capsys):
    """Older run.json files hold one ``cpu`` (the last start's, without kernel_env): that start is
    the history, and a field it lacks is not judged."""
    old_cpu = {k: AVX512[k] for k in ("model", "vendor", "torch_capability")}
    f = folder_with(tmp_path, {"resumed_from_epoch": 2, "cpu": old_cpu})
    assert provenance.cpu_history(f, 5, AVX512) == [{"from_epoch": 2, **old_cpu}]
    assert capsys.readouterr().err == ""
    assert provenance.cpu_history(folder_with(tmp_path, {"resumed_from_epoch": 0}), 5, AVX512) == \
        [{"from_epoch": 5, **AVX512}]  # before cpu was recorded: known from this start on


def test_kernel_path_changes_names_each_field_that_differs():
    assert provenance.kernel_path_changes(AVX512, AVX512) == []
    assert provenance.kernel_path_changes(AVX2, AVX512) == [
        "torch_capability: 'AVX2' -> 'AVX512'",
        "kernel_env: {'ATEN_CPU_CAPABILITY': 'avx2', 'MKL_ENABLE_INSTRUCTIONS': 'AVX2'} -> {}"]


def test_each_start_adds_its_batch_to_the_history(tmp_path):
    """Seed 33 of Fig. 4a began in a batch of three and was resumed in a batch of two: both are kept."""
    assert provenance.batch_history(folder_with(tmp_path, None), 0, ["a", "b", "c"]) == [
        {"from_epoch": 0, "size": 3, "runs": ["a", "b", "c"]}]
    f = folder_with(tmp_path, {"batch_history": [{"from_epoch": 0, "size": 3, "runs": ["a", "b", "c"]},
                                                 {"from_epoch": 7, "size": 1, "runs": ["a"]}]})
    # resumed at epoch 5 (its checkpoint), the entry from epoch 7 on is no longer what trained it
    assert provenance.batch_history(f, 5, ["a", "b"]) == [
        {"from_epoch": 0, "size": 3, "runs": ["a", "b", "c"]}, {"from_epoch": 5, "size": 2, "runs": ["a", "b"]}]


def test_a_description_before_batch_history_gives_its_last_batch(tmp_path):
    f = folder_with(tmp_path, {"resumed_from_epoch": 5, "batch": {"size": 2, "runs": ["a", "b"]}})
    assert provenance.batch_history(f, 9, ["a"]) == [
        {"from_epoch": 5, "size": 2, "runs": ["a", "b"]}, {"from_epoch": 9, "size": 1, "runs": ["a"]}]


def test_core_seconds_charges_each_epoch_to_the_batch_that_trained_it():
    walls = [300.0, 600.0, 700.0, 800.0]  # cumulative: 300 s per epoch in the batch, 100 s alone
    history = {"threads": 1, "batch_history": [{"from_epoch": 0, "size": 3}, {"from_epoch": 2, "size": 1}]}
    assert provenance.core_seconds(history, walls) == pytest.approx(100 + 100 + 100 + 100)
    # before batch_history: the one batch recorded stands for every epoch
    assert provenance.core_seconds({"threads": 2, "batch": {"size": 4}}, walls) == pytest.approx(400.0)
    assert provenance.core_seconds({}, walls) == pytest.approx(800.0)
