#!/usr/bin/env python3
"""CPU cost of the whole 60 s whiteboard closed loop against MuJoCo's physics step alone.

Both on the same core, in one run (absolute times drift 2x on a shared machine; the ratio is
the figure):
  * rtlplan: `rtlplan run whiteboard --events whiteboard_fig6 --duration 60` (planner, QP,
    impedance control, physics, verification; no trace output), the whole process's CPU time
    (user + system, from wait4), median of N runs.
  * MuJoCo: the same URDF (server/robot/urdf/panda.urdf) loaded by the `mujoco` PyPI package,
    Euler, 1 ms, 60 000 steps stepped in C (`mujoco.rollout`, one call), this process's CPU
    time for the stepping only, median of N runs.
Prints one JSON line with both medians and the ratio rtlplan / MuJoCo (goal < 1).

Benchmark only: `mujoco` is never a dependency of rtlplan. Use scripts/bench-vs-mujoco.sh,
which builds the release binary, makes the venv and pins the core.
"""

import json
import os
import resource
import statistics
import subprocess
import sys
import time

import numpy as np
import mujoco
from mujoco import rollout

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
URDF = os.path.join(ROOT, "server", "robot", "urdf", "panda.urdf")
STEPS = 60_000


def rtlplan_cpu_s(binary):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(
        [binary, "run", "whiteboard", "--events", "whiteboard_fig6", "--duration", "60"],
        check=False,
        capture_output=True,
        text=True,
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode not in (0, 1):
        sys.exit(f"rtlplan run failed: {out.stderr}")
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, summary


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
    rt, mj, summary = [], [], None
    for _ in range(n):
        cpu, summary = rtlplan_cpu_s(binary)
        rt.append(cpu)
        mj.append(mujoco_cpu_s(model))
    r, m = statistics.median(rt), statistics.median(mj)
    print(
        json.dumps(
            {
                "runs": n,
                "cpu": os.sched_getaffinity(0).__repr__(),
                "rtlplan_whiteboard_60s_cpu_s": round(r, 4),
                "mujoco_60000_euler_steps_cpu_s": round(m, 4),
                "ratio_rtlplan_over_mujoco": round(r / m, 3),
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
