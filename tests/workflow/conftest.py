"""Fixtures of the workflow tests (the helpers they use are in workflow_helpers.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from a2.experiments.spec import FigureSpec, load
from workflow_helpers import FAKE_A2, REPO, copy_workflow, put_first_on_path


def pytest_configure(config):
    config.addinivalue_line("markers", "e2e: end-to-end run of the whole workflow at the smoke scale (slow)")


@pytest.fixture
def spec() -> FigureSpec:
    return load(REPO / "config" / "figures.yaml")


@pytest.fixture
def workdir(tmp_path) -> Path:
    return copy_workflow(tmp_path / "wf")


@pytest.fixture
def fake_a2(tmp_path, monkeypatch) -> Path:
    """Put an instant fake ``a2`` first on PATH (for tests of the DAG logic, not of training)."""
    bindir = tmp_path / "fakebin"
    bindir.mkdir()
    exe = bindir / "a2"
    exe.write_text(FAKE_A2.format(python=sys.executable))
    exe.chmod(0o755)
    put_first_on_path(monkeypatch, bindir)
    return exe
