"""What the GPU check prints: what ran where, and one table or line per part as it finishes."""

from __future__ import annotations

import multiprocessing as mp
import sys
from collections.abc import Sequence
from typing import Any

import torch

from .projection import ASSUMPTIONS, rate_points, time_at


def describe(device: torch.device) -> dict[str, Any]:
    """What ran where: versions, the GPU, and the float32 settings the agreement depends on."""
    meta = {"device": device.type, "torch": torch.__version__, "cuda": torch.version.cuda,
            "python": sys.version.split()[0], "cpu_cores": mp.cpu_count(),
            "matmul_allow_tf32": bool(torch.backends.cuda.matmul.allow_tf32),
            "float32_matmul_precision": torch.get_float32_matmul_precision()}
    if device.type == "cuda":
        meta["gpu"] = torch.cuda.get_device_name(device)
    return meta


def print_agreement(rows: Sequence[dict]) -> None:
    """Part 1 as a table, with what its columns mean."""
    print("\n1. agreement: device against CPU, same initial weights, normalisers and replay batches")
    print(f"   {'agent':5} {'R':>3} {'steps':>5} {'max |dw|':>9} {'max |dl|':>9} {'update gap':>10} {'tol':>8} "
          f"{'loss gap':>9} {'tol':>8} {'f32-f64 u':>9} {'f32-f64 l':>9}  verdict")
    for r in rows:
        print(f"   {r['agent']:5} {r['runs']:3d} {r['steps']:5d} {r['max_weight_gap']:9.1e} {r['max_loss_gap']:9.1e} "
              f"{r['update_gap']:10.1e} {r['update_tol']:8.1e} {r['loss_gap']:9.1e} {r['loss_tol']:8.1e} "
              f"{r['f64_update_gap']:9.1e} {r['f64_loss_gap']:9.1e}  "
              + ("ok" if r["ok"] else "FAILS" + (" (initial weights differ)" if r["start_gap"] else "")))
    print("   max |dw|, |dl|: largest absolute difference of any weight (online, target, SAC's alpha) and loss;\n"
          "   update gap: per run |w_dev - w_cpu| / |w_cpu - w_start| (largest run);\n"
          "   loss gap: largest |dl| / mean |loss|;\n"
          "   f32-f64: the same two for CPU float32 against float64, the rounding scale; tol: 10x that (CPU: 0, bits)")


def print_throughput(rows: Sequence[dict], device: str) -> None:
    """Part 2: the device's rates beside the CPU's at every R."""
    print("\n2. stacked update throughput (numpy replay batch in, losses out; batch 128; CPU: one torch thread)")
    cpu = {(r["agent"], r["runs"]): r for r in rows if r["device"] == "cpu"}
    print(f"   {'agent':5} {'R':>3} {device + ' upd/s':>11} {'run-upd/s':>10} {'ms/upd':>8} "
          f"{'cpu upd/s':>10} {'run-upd/s':>10} {'ms/upd':>8} {'speed-up':>8} {'peak MB':>8}")
    for r in (x for x in rows if x["device"] == device):
        c = cpu[(r["agent"], r["runs"])]
        print(f"   {r['agent']:5} {r['runs']:3d} {r['updates_per_s']:11.1f} {r['run_updates_per_s']:10.0f} "
              f"{1e3 * r['s_per_update']:8.2f} {c['updates_per_s']:10.1f} {c['run_updates_per_s']:10.0f} "
              f"{1e3 * c['s_per_update']:8.2f} {c['s_per_update'] / r['s_per_update']:8.2f} {r['peak_device_mb']:8.0f}")


def print_contention(res: dict | None, rows: Sequence[dict], device: str) -> None:
    """Part 3: per agent, one update alone against one among many."""
    print("\n3. sharing the device")
    if not res or "error" in res:
        print("   not measured (--contention-procs 0)" if not res else f"   FAILED: {res['error']}")
        return
    alone = rate_points(rows, device)
    for name, s in res["s_per_update"].items():
        a = time_at(alone[name], res["runs"])
        print(f"   {name:5} R={res['runs']}: {1e3 * a:.2f} ms per update alone, {1e3 * s:.2f} ms with {res['procs']} "
              f"processes at once (x{s / a:.2f}); {res['procs'] * res['runs'] / s:,.0f} run-updates/s in all")


def print_epoch(ep: dict | None) -> None:
    """Part 4 in one line."""
    print("\n4. one paper epoch of GridDoorKey15 DQN (ADAE), a2.loop.Trainer")
    if not ep:
        print("   not measured (--epoch-cycles 0)")
        return
    how = f"extrapolated from {ep['cycles_run']} of 50 cycles" if ep["extrapolated"] else "all 50 cycles timed"
    size = "" if ep["paper_sized"] else (f", {ep['grad_steps_per_episode']} gradient steps per episode: "
                                          "not a paper epoch")
    print(f"   {ep['runs']} runs on {ep['device']}: {ep['epoch_s']:.1f} s per epoch ({how}{size}; first cycle "
          f"{ep['first_cycle_s']:.2f} s, then {ep['typical_cycle_s']:.2f} s per cycle, tests {ep['test_s']:.2f} s); "
          f"test success {', '.join(f'{x:.2f}' for x in ep['test_success'])}")


def print_projection(proj: dict | None, why_not: str = "") -> None:
    """Part 5: its assumptions, the consistency check of its inputs, one table per batching."""
    print(f"\n5. projection: every paper run on one machine of {proj['slots'] if proj else '-'} cores and one device")
    if not proj:
        print(f"   not computed: {why_not}")
        return
    f = proj["work_factor"]
    print(ASSUMPTIONS.format(slots=proj["slots"], procs=proj["contention_procs"], runs_c=proj["contention_runs"],
                             factor="- (no paper-sized epoch measured)" if f is None else f"{f:.2f}"))
    implied: dict[str, list[float]] = {}
    for pair, ms in proj["implied_update_ms"].items():
        implied.setdefault(pair.split("/")[1], []).append(ms)
    print("   check: the cost table's epochs less that CPU work leave 1-run CPU updates of "
          + ", ".join(f"{a} {min(v):.1f}-{max(v):.1f}" for a, v in implied.items()) + " ms;\n"
          "   timed above on this machine's CPU: "
          + ", ".join(f"{a} {v:.1f}" for a, v in proj["cpu_update_ms"].items()) + " ms")
    if proj["sharing"]:
        print("   sharing factors: " + ", ".join(f"{a} x{v:.2f}" for a, v in proj["sharing"].items()))
    for g in proj["groupings"]:
        print(f"   batching '{g['grouping']}': {g['runs']} runs in {g['batches']} batches of "
              f"{'/'.join(map(str, g['batch_sizes']))} runs")
        print(f"     {'scenario':46} {'wall h':>8} {'longest job h':>13} {'process h':>10} {'update h':>9}")
        for name, s in g["scenarios"].items():
            print(f"     {name:46} {s['wall_h']:8.1f} {s['longest_batch_h']:13.1f} {s['process_h']:10.0f} "
                  + (f"{s['update_h']:9.0f}" if s["update_h"] == s["update_h"] else f"{'-':>9}"))
