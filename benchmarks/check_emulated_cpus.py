"""The pinned numerics on CPUs this machine is not: ``a2 fingerprint --check`` under QEMU's
user-mode emulation of other x86-64 models.

QEMU (``apt-get install qemu-user``) runs the same Python, torch and numpy binaries while
answering CPUID as the model asked for: vendor, family and feature flags. So MKL, OpenBLAS,
numpy and torch choose their code paths as they would on that CPU (an Intel Haswell takes
MKL's Intel dispatch and no AVX-512), and the emulator executes every instruction with IEEE
semantics. A model passes when its digests equal ``tests/data/fingerprint.json``'s. Run with
``--numerics native`` as the control: without the pinning, the emulated CPU computes other bits.
(/proc/cpuinfo is the host's under user-mode emulation, so the printed model names the host.)

    .venv/bin/python benchmarks/check_emulated_cpus.py [--models Haswell,EPYC-Rome] [--probes dqn]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def check(model: str, probes: str, numerics: str, reference: Path) -> tuple[str, float]:
    """(a2 fingerprint's verdict line, wall seconds) for one emulated model."""
    from a2.numerics import PINNED

    # native: none of the pinned variables, even where the calling shell (or a test) set them
    env = {k: v for k, v in os.environ.items() if numerics == "pinned" or k not in PINNED}
    env["A2_NUMERICS"] = numerics
    argv = ["qemu-x86_64", "-cpu", model, sys.executable, "-m", "a2", "fingerprint", "--check", str(reference),
            "--probes", probes]
    t0 = time.perf_counter()
    out = subprocess.run(argv, env=env, capture_output=True, text=True, cwd=ROOT)
    lines = [x for x in (out.stdout + out.stderr).splitlines() if x and "TCG doesn't support" not in x]
    verdict = "same" if out.returncode == 0 else (lines[-1].rsplit("): ", 1)[-1] if lines else f"exit {out.returncode}")
    return verdict, time.perf_counter() - t0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--models", default="Haswell,EPYC-Rome", help="QEMU CPU models (qemu-x86_64 -cpu help)")
    p.add_argument("--probes", default="dqn,ddpg,sac", help="a2 fingerprint --probes (robot probes are slow)")
    p.add_argument("--numerics", default="pinned", choices=("pinned", "native"))
    p.add_argument("--reference", default=str(ROOT / "tests" / "data" / "fingerprint.json"))
    a = p.parse_args()
    if shutil.which("qemu-x86_64") is None:
        print("check_emulated_cpus: qemu-x86_64 not found; install it (apt-get install qemu-user)", file=sys.stderr)
        return 2
    print(f"{'model':14} {'numerics':8} {'seconds':>8}  verdict against {Path(a.reference).name} ({a.probes})")
    for model in a.models.split(","):
        verdict, secs = check(model, a.probes, a.numerics, Path(a.reference))
        print(f"{model:14} {a.numerics:8} {secs:>8.0f}  {verdict}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
