#!/usr/bin/env python3
"""CPU cost of the whole 60 s whiteboard closed loop against MuJoCo's physics step alone.

Both on the same core, in one run (absolute times drift 2x on a shared machine; the ratios are
the figures):
  * rtlplan, whole process: `rtlplan run whiteboard --events whiteboard_fig6 --duration 60`
    (start-up: scenario compile, automaton translation, planner analysis, the board's
    reachability map; then the closed loop: planner, QP, impedance control, physics; then
    verification; no trace output), the process's CPU time (user + system, from wait4).
  * rtlplan, closed loop only: what one more run of a sweep costs, i.e. the CPU of
    `rtlplan sweep whiteboard --events whiteboard_fig6 --duration 60 --runs K+1 --workers 1`
    minus that of `--runs 1`, divided by K (closed loop + verification, start-up excluded:
    a sweep compiles once).
  * rtlplan with the trace written: `rtlplan run ... --out DIR` (trace.csv, trace.json,
    run.mcap), whole process.
  * MuJoCo: the same URDF (server/robot/urdf/panda.urdf) loaded by the `mujoco` PyPI package,
    Euler, 1 ms, 60 000 steps stepped in C (`mujoco.rollout`, one call), this process's CPU
    time for the stepping only.
Medians of N repetitions. Prints one JSON line with the medians and the ratios rtlplan / MuJoCo
(goal < 1).

Benchmark only: `mujoco` is never a dependency of rtlplan. Use scripts/bench-vs-mujoco.sh,
which builds the release binary, makes the venv and pins the core.
"""

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import mujoco
from mujoco import rollout

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
URDF = os.path.join(ROOT, "server", "robot", "urdf", "panda.urdf")
STEPS = 60_000


RUN = ["whiteboard", "--events", "whiteboard_fig6", "--duration", "60"]
SWEEP_EXTRA_RUNS = 4


def child_cpu_s(argv):
    """CPU (user + system) of one child process, and its last stdout line as JSON."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(argv, check=False, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode not in (0, 1):
        sys.exit(f"{' '.join(argv)} failed: {out.stderr}")
    last = json.loads(out.stdout.strip().splitlines()[-1])
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, last


def rtlplan_cpu_s(binary):
    return child_cpu_s([binary, "run", *RUN])


def rtlplan_traced_cpu_s(binary, out_dir):
    return child_cpu_s([binary, "run", *RUN, "--out", out_dir])[0]


def rtlplan_loop_cpu_s(binary):
    sweep = [binary, "sweep", *RUN, "--workers", "1", "--quiet", "--runs"]
    one, _ = child_cpu_s(sweep + ["1"])
    more, _ = child_cpu_s(sweep + [str(1 + SWEEP_EXTRA_RUNS)])
    return (more - one) / SWEEP_EXTRA_RUNS


def mujoco_cpu_s(model):
    data = mujoco.MjData(model)
    state = np.zeros((1, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    mujoco.mj_getState(model, data, state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    control = np.zeros((1, STEPS, model.nu))
    t0 = time.process_time()
    rollout.rollout(model, data, state, control, nstep=STEPS)
    return time.process_time() - t0


def main():
    binary = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    model = mujoco.MjModel.from_xml_path(URDF)
    model.opt.timestep = 0.001
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    mujoco_cpu_s(model)  # warm up (page faults, lazy allocation)
    rt, loop, traced, mj, summary = [], [], [], [], None
    with tempfile.TemporaryDirectory() as out_dir:
        for _ in range(n):
            cpu, summary = rtlplan_cpu_s(binary)
            rt.append(cpu)
            mj.append(mujoco_cpu_s(model))
            loop.append(rtlplan_loop_cpu_s(binary))
            traced.append(rtlplan_traced_cpu_s(binary, out_dir))
    r, l, t, m = (statistics.median(x) for x in (rt, loop, traced, mj))
    print(
        json.dumps(
            {
                "runs": n,
                "cpu": os.sched_getaffinity(0).__repr__(),
                "rtlplan_whiteboard_60s_process_cpu_s": round(r, 4),
                "rtlplan_whiteboard_60s_closed_loop_cpu_s": round(l, 4),
                "rtlplan_whiteboard_60s_with_trace_cpu_s": round(t, 4),
                "mujoco_60000_euler_steps_cpu_s": round(m, 4),
                "ratio_process_over_mujoco": round(r / m, 3),
                "ratio_closed_loop_over_mujoco": round(l / m, 3),
                "ratio_with_trace_over_mujoco": round(t / m, 3),
                "mujoco_version": mujoco.__version__,
                "mujoco_model": {"nq": model.nq, "nv": model.nv, "nbody": model.nbody},
                "rtlplan_verdict": summary["verdict"],
                "rtlplan_sim_seconds": summary["sim_seconds"],
                "loadavg_1min": os.getloadavg()[0],
            }
        )
    )


if __name__ == "__main__":
    main()
