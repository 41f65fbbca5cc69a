"""Test-wide set-up: the toy tasks of ``a2.envs.toy`` (``pointgrid``, ``pointreach``) are
registered here, in this process and, through ``A2_TASK_MODULES``, in every ``a2`` command a
test starts as a subprocess; outside the tests the registry holds the paper's tasks only."""

import os

import a2.envs.toy  # noqa: F401  (registers the toy tasks)

os.environ["A2_TASK_MODULES"] = ",".join(
    m for m in [*os.environ.get("A2_TASK_MODULES", "").split(","), "a2.envs.toy"] if m)
