"""Fixtures of the a2.experiments tests: the committed figure declaration and a results tree
(a folder with a copy of config/figures.yaml, where the tests write synthetic runs)."""

from __future__ import annotations

from pathlib import Path

import pytest

from a2.experiments.spec import FigureSpec, load

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def spec() -> FigureSpec:
    return load(REPO / "config" / "figures.yaml")


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    """A folder holding config/figures.yaml, for runs written under its results/."""
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "figures.yaml").write_text((REPO / "config" / "figures.yaml").read_text())
    return tmp_path
