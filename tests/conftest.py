"""Test-wide set-up: the toy tasks of ``a2.envs.toy`` (``pointgrid``, ``pointreach``) are
registered here, in this process and, through ``A2_TASK_MODULES``, in every ``a2`` command a
test starts as a subprocess; outside the tests the registry holds the paper's tasks only. The
numerics are pinned first, so that tests calling ``a2.cli.main`` in this process compute what
the command computes."""

import os

from a2 import numerics

numerics.pin()  # as every a2 command does, before numpy and torch load (a2/numerics.py)
# Load them now: torch fixes its kernel family and MKL its branch at their first use, which
# would otherwise come inside whichever test runs first, under that test's changed environment
# (tests/runs/test_provenance.py unsets the kernel variables), for the rest of the worker.
numerics.observed()

import a2.envs.toy  # noqa: F401  (registers the toy tasks)

os.environ["A2_TASK_MODULES"] = ",".join(
    m for m in [*os.environ.get("A2_TASK_MODULES", "").split(","), "a2.envs.toy"] if m)


def pytest_collection_modifyitems(config, items):
    """Longest first: the end-to-end DAG run, then the other slow tests, then the rest.

    The suite runs on every core (``-n auto --dist worksteal`` in pyproject.toml), and the
    end-to-end test alone takes longer than all the fast tests together; started last, it
    would leave the other workers idle at the end. The sort is stable, so each group keeps
    its module order (and every worker sees the same order, as pytest-xdist requires)."""
    items.sort(key=lambda item: (item.get_closest_marker("e2e") is None,
                                 item.get_closest_marker("slow") is None))
