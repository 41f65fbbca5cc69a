"""Pinned numerics: one floating-point code path for every x86-64 CPU, chosen before torch and
numpy load.

Why. Training is chaotic: a difference in the last bit of one GEMM grows, within an epoch,
into a different run (one ChestPush DDPG computation opened the door on one machine and never
on another). Which code path a library takes is decided at load time from the CPU it finds:

- torch's GEMMs go to MKL, whose default path depends on the CPU's vendor and ISA. On an AMD
  CPU, MKL maps every ISA-named reproducibility branch (``MKL_CBWR=AVX2``, ``AVX512``) to its
  AUTO branch (measured: ``mkl_serv_cbwr_get`` reads 2 back), while an Intel CPU takes the
  named branch. The only branch that is the same on both vendors is ``COMPATIBLE``.
- torch's own vectorised kernels (activations, reductions, Adam) dispatch on
  ``ATEN_CPU_CAPABILITY``; oneDNN on ``ONEDNN_MAX_CPU_ISA``.
- the actors act in numpy (``a2.nets.NumpyStackedMLP``): its matrix products go to OpenBLAS,
  whose kernel is chosen by core type (``OPENBLAS_CORETYPE``), and its ufuncs (tanh, exp) to
  SIMD loops dispatched by CPU feature (``NPY_DISABLE_CPU_FEATURES`` turns off the AVX-512
  groups).
- subnormal floats are flushed to zero on every training thread (``a2.loop.flush_denormals``),
  so their slow path and its rounding never enter.

``pin()`` sets all of these to their AVX2-level value (``PINNED``), which every x86-64 CPU
with AVX2 and FMA runs, Intel or AMD, with or without AVX-512. Instructions at that level are
exact IEEE operations, so equal code gives equal bits. The price is the speed of the paths not
taken (``benchmarks/bench_numerics.py`` prints it). ``A2_NUMERICS=native`` leaves every
library to choose for itself (faster, and not reproducible across machines).

Set in one place: ``a2.cli.main`` calls ``pin()`` before it imports anything that loads torch
or numpy, for every ``a2`` command; ``a2 verify`` passes a run's recorded settings to its
retraining in the environment. ``describe()`` is what run.json records: the mode, the
variables, and what the libraries report back once loaded. This module imports nothing of
``a2`` and loads neither library itself until ``describe()`` is called.
"""

from __future__ import annotations

import os
import sys
from typing import Any

MODE_VAR = "A2_NUMERICS"
"""Environment variable choosing the mode: ``pinned`` (the default) or ``native``."""

MODES = ("pinned", "native")

PINNED: dict[str, str] = {
    "MKL_CBWR": "COMPATIBLE",                  # MKL: the one branch both vendors share
    "MKL_ENABLE_INSTRUCTIONS": "AVX2",         # MKL's other dispatch (VML, service code)
    "ATEN_CPU_CAPABILITY": "avx2",             # torch's vectorised kernels
    "ONEDNN_MAX_CPU_ISA": "AVX2",              # oneDNN, where torch calls it
    "OPENBLAS_CORETYPE": "Haswell",            # numpy's BLAS kernels (the AVX2 + FMA ones)
    "OPENBLAS_NUM_THREADS": "1",               # one thread per run: no split of numpy's products
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",  # numpy's AVX-512 loops off
}
"""The variables ``pin()`` sets, and their values."""

LIBRARIES = ("torch", "numpy")
REQUIRED_CPU_FLAGS = ("avx2", "fma")


class NumericsError(RuntimeError):
    """The pinned numerics cannot hold in this process or on this CPU."""


def mode(environ: dict[str, str] | None = None) -> str:
    """The mode asked for by ``A2_NUMERICS`` (unset or empty: ``pinned``)."""
    env = os.environ if environ is None else environ
    value = (env.get(MODE_VAR) or "pinned").strip().lower()
    if value not in MODES:
        raise NumericsError(f"{MODE_VAR}={env.get(MODE_VAR)!r} is not a mode; use one of: {', '.join(MODES)}")
    return value


def cpu_info() -> dict[str, Any]:
    """The CPU's model, vendor and feature flags as Linux lists them (/proc/cpuinfo's first
    processor; "unknown" and no flags where it is missing): the one reader of that file."""
    found = {"model name": "unknown", "vendor_id": "unknown", "flags": ""}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                key, _, value = line.partition(":")
                if key.strip() in found and found[key.strip()] in ("unknown", ""):
                    found[key.strip()] = value.strip()
                if not line.strip():  # the first processor's block is enough
                    break
    except OSError:
        pass
    return {"model": found["model name"], "vendor": found["vendor_id"], "flags": set(found["flags"].split())}


def cpu_flags() -> set[str]:
    """The CPU's feature flags (empty where /proc/cpuinfo is missing)."""
    return cpu_info()["flags"]


def pin(environ: dict[str, str] | None = None) -> str:
    """Set ``PINNED`` in ``environ`` (default: this process's) unless the mode is ``native``;
    returns the mode. Raises ``NumericsError`` where pinning cannot take effect: torch or
    numpy is already loaded in this process with other settings, or the CPU lacks AVX2 or FMA
    (its results could not be compared with anyone's)."""
    env = os.environ if environ is None else environ
    chosen = mode(env)
    if chosen == "native":
        return chosen
    flags = cpu_flags()
    missing = [f for f in REQUIRED_CPU_FLAGS if flags and f not in flags]
    if missing:
        raise NumericsError(f"this CPU lacks {', '.join(missing)}, which the pinned numerics need; set "
                            f"{MODE_VAR}=native to train anyway (its runs cannot be verified elsewhere)")
    differs = {k: v for k, v in PINNED.items() if env.get(k) != v}
    if environ is None and differs:
        loaded = [lib for lib in LIBRARIES if lib in sys.modules]
        if loaded:
            raise NumericsError(f"{' and '.join(loaded)} loaded before the numerics were pinned, so "
                                f"{', '.join(sorted(differs))} cannot take effect: call a2.numerics.pin() "
                                f"before importing them, or set {MODE_VAR}=native")
    env.update(PINNED)
    return chosen


def settings(environ: dict[str, str] | None = None) -> dict[str, str]:
    """The mode and the ``PINNED`` variables as they stand in ``environ`` (unset ones left out)."""
    env = os.environ if environ is None else environ
    return {MODE_VAR: mode(env), **{k: env[k] for k in PINNED if env.get(k)}}


def environment_for(recorded: dict[str, Any], environ: dict[str, str] | None = None) -> dict[str, str]:
    """An environment that reproduces the numerics ``recorded`` (a run.json's ``numerics``):
    ``environ`` (default: this process's) with the recorded mode and variables, and the
    ``PINNED`` variables the record did not have removed."""
    env = dict(os.environ if environ is None else environ)
    for k in PINNED:
        env.pop(k, None)
    wanted = recorded.get("settings", {})
    env.update({k: str(v) for k, v in wanted.items() if k == MODE_VAR or k in PINNED})
    return env


def recorded(info: dict[str, Any]) -> dict[str, Any]:
    """The numerics a run.json ``info`` records; for a run made before they were recorded, the
    native paths with the kernel variables its ``cpu`` entry lists (the best guess there is)."""
    if isinstance(info.get("numerics"), dict):
        return info["numerics"]
    cpu = info.get("cpu") if isinstance(info.get("cpu"), dict) else {}
    return {"settings": {MODE_VAR: "native", **(cpu.get("kernel_env") or {})}}


def run_is_pinned(info: dict[str, Any]) -> bool:
    """Whether the run of run.json ``info`` was trained under the pinned numerics, which is what
    lets ``a2 verify`` re-derive it on any CPU with AVX2 and FMA: a native-mode run, or one from
    before the numerics were recorded, reproduces only on a machine like the one that made it."""
    record = info.get("numerics")
    return isinstance(record, dict) and record.get("settings", {}).get(MODE_VAR) == "pinned"


def describe() -> dict[str, Any]:
    """What run.json records: the settings, and what torch, MKL, OpenBLAS and numpy report back
    (each ``"unknown"`` where it cannot be read). Loads torch and numpy."""
    return {"settings": settings(), "in_effect": observed()}


def observed() -> dict[str, Any]:
    """The code paths the loaded libraries say they take."""
    import ctypes
    import glob

    import numpy as np
    import torch

    torch.ones(2, 2) @ torch.ones(2, 2)  # MKL reads MKL_CBWR at its first call: make it now
    out: dict[str, Any] = {"torch_capability": str(torch.backends.cpu.get_cpu_capability())}
    try:
        lib = ctypes.CDLL(os.path.join(os.path.dirname(torch.__file__), "lib", "libtorch_cpu.so"))
        # MKL_CBWR_BRANCH = 1: the branch MKL runs (1 off, 2 AUTO, 3 COMPATIBLE, 10 AVX2, 12 AVX512)
        out["mkl_cbwr_branch"] = int(lib.mkl_serv_cbwr_get(1))
    except (OSError, AttributeError):
        out["mkl_cbwr_branch"] = "unknown"
    out["openblas_core"] = "unknown"
    for path in glob.glob(os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs", "*openblas*")):
        try:
            fn = ctypes.CDLL(path).scipy_openblas_get_corename64_
        except (OSError, AttributeError):
            continue
        fn.restype = ctypes.c_char_p
        out["openblas_core"] = fn().decode()
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
        out["numpy_dispatch"] = [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
    except ImportError:
        out["numpy_dispatch"] = "unknown"
    return out
