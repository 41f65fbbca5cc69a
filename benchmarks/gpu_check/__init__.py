"""The parts of benchmarks/bench_gpu.py (its docstring is the documentation; it is the script to run):

- ``agreement``: the device, agents, replay batches, weight snapshots, the float64 twin, CPU-drawn
  SAC noise and the gap measures (part 1);
- ``throughput``: update rates, the processes sharing the device, one paper epoch (parts 2-4);
- ``projection``: the CPU work per run (``--cpu-work``) and the wall-hour projection (part 5);
- ``report``: what ran where, and the printed tables.
"""
