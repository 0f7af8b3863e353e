"""The study engine's speed and its guarantees, measured.

    python benchmarks/bench_study.py [--dt 1e-3] [--out DIR] [--skip-external] [--skip-kill]

The study: HSLM-A1..A10 (EN 1991-2 Annex E) x two speeds on the straight Table 1 bridge, moving
forces, condensation formulation (20 cases of >= 1 s each at the default step on a quiet core).

1. Parallel speed: the 20 cases serially in this process (``scheduler="serial"``, after a
   discarded warm-up case), on the embedded LocalCluster (one worker per core; its start-up
   counted), and on an already running cluster of as many workers (start-up not counted):
   cases per second of each and their ratio to serial.  The tables must be identical.
2. Engine overhead per case, defined as the core-seconds per case the engine spends on anything
   but the solve itself:  (workers x study wall time - sum of the cases' solve times) / cases,
   the solve time being ``solve_wall_time_s``, timed around ``solve()`` on the worker.  It
   holds validation (every scenario built first), pickling and scheduling, the summary row, the
   store's writes, and on a cluster the idle cores at the tail.  Measured on the 20 cases
   (serial and running cluster) and on 40 near-zero-cost cases (one axle, coarse step), where
   it is nearly all of the wall time.
3. An explicitly started ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1,
   connected by address: the table must equal the embedded cluster's.
4. Resume: ``vbi-exudyn study`` on the 20 cases plus one deliberately failing case (its
   duration is shorter than one step) on an embedded two-worker cluster, killed with SIGKILL
   once half the cases are recorded, restarted: it must run only the missing cases, its table
   must equal an uninterrupted run's, and the failing case is in it with its message.

Tables are compared with the timing columns (``store.TIMING_COLUMNS``) dropped and every other
value exact.  Every process and cluster the script starts is stopped before it ends.  Timings on
a shared machine are noisy: the load average is printed beside each.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).parents[1]
sys.path.insert(0, str(ROOT))

from vbi_exudyn import MovingForce, Scenario, SolverOptions, kmh, table1_bridge  # noqa: E402
from vbi_exudyn.library.vehicles import hslm_a  # noqa: E402
from vbi_exudyn.study import Study, grid, run_study  # noqa: E402
from vbi_exudyn.study.runner import BLAS_ENV, LOOPBACK_ANY_PORT, SERIAL  # noqa: E402
from vbi_exudyn.study.store import TIMING_COLUMNS, load_table  # noqa: E402

#: [km/h] the two speeds of the 20-case study
SPEEDS_KMH = (250.0, 300.0)
#: near-zero-cost cases for the overhead: how many, and their time step [s]
TINY_CASES, TINY_DT = 40, 1e-2
#: [s] longest wait for a process to come up or write its first records
WAIT = 120.0
#: the issue's targets: speed-up of the embedded cluster on 2 cores, overhead per case [s],
#: shortest case [s] for which the speed-up target is set
TARGET_SPEEDUP, TARGET_OVERHEAD, TARGET_CASE_TIME = 1.7, 0.2, 1.0

STUDY_FILE = '''
import math
from vbi_exudyn import Scenario, SolverOptions, kmh, table1_bridge
from vbi_exudyn.library.vehicles import hslm_a
from vbi_exudyn.study import Study, grid

def build(k, speed_kmh, duration=None):
    return Scenario(bridge=table1_bridge(radius=math.inf), train=hslm_a(k), speed=kmh(speed_kmh),
                    duration=duration)

STUDY = Study(name="hslm20", build=build, options=SolverOptions(dt=DT_HERE),
              cases=grid(k=list(range(1, 11)), speed_kmh=SPEEDS_HERE)
              + ({"k": 1, "speed_kmh": 300.0, "duration": 1e-5},))
'''
#: cases of the resume demo: the 20 and the failing one
KILL_CASES = 21


def build(k: int, speed_kmh: float, duration: float | None = None) -> Scenario:
    """HSLM-A``k`` at ``speed_kmh`` over the straight Table 1 bridge."""
    return Scenario(bridge=table1_bridge(radius=math.inf), train=hslm_a(k), speed=kmh(speed_kmh),
                    duration=duration)


def tiny(speed: float) -> Scenario:
    """One axle over a coarse span: a case that costs next to nothing."""
    return Scenario(bridge=table1_bridge(radius=math.inf, elements_per_span=4),
                    train=MovingForce(axle_loads=(1e5,), axle_spacings=()), speed=speed)


def load() -> str:
    return "load average " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def comparable(df):
    return df.drop(columns=[c for c in TIMING_COLUMNS if c in df.columns]).reset_index(drop=True)


def equal_tables(a, b) -> bool:
    import pandas as pd

    try:
        pd.testing.assert_frame_equal(comparable(a), comparable(b), check_dtype=False,
                                      check_exact=True)
    except AssertionError as err:
        print(f"  tables differ: {err}")
        return False
    return True


def overhead(run, workers: int, elapsed: float | None = None) -> float:
    """[s] (workers x wall - sum of solve times) / cases (module docstring, item 2)."""
    solve = run.table["solve_wall_time_s"].astype(float).sum()
    return ((elapsed if elapsed is not None else run.elapsed) * workers - solve) / run.ran


def verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def parallel_speed(dt: float, out: Path):
    st = Study(name="hslm20", build=build, options=SolverOptions(dt=dt),
               cases=grid(k=list(range(1, 11)), speed_kmh=list(SPEEDS_KMH)))
    run_study(Study(name="warm", build=build, options=SolverOptions(dt=dt),
                    cases=({"k": 1, "speed_kmh": 300.0},)), out / "warm", scheduler=SERIAL,
              progress=False)  # imports and first-call costs out of the serial timing
    print(f"[1] before: {load()}")
    serial = run_study(st, out / "serial", scheduler=SERIAL, progress=False)
    solve = serial.table["solve_wall_time_s"].astype(float)
    print(f"[1] serial: {serial.ran} cases in {serial.elapsed:.1f} s = "
          f"{serial.ran / serial.elapsed:.3f} cases/s; solve per case {solve.min():.2f} .. "
          f"{solve.max():.2f} s (mean {solve.mean():.2f}); cases >= {TARGET_CASE_TIME:g} s: "
          f"{verdict(solve.min() >= TARGET_CASE_TIME)}; {load()}")
    from distributed import Client, LocalCluster

    t0 = time.monotonic()
    embedded = run_study(st, out / "embedded", progress=False)
    total = time.monotonic() - t0
    speedup = serial.elapsed / total
    print(f"[1] embedded cluster ({embedded.workers} workers): {embedded.ran} cases in "
          f"{total:.1f} s incl. start-up = {embedded.ran / total:.3f} cases/s; speed-up "
          f"{speedup:.2f}x (target >= {TARGET_SPEEDUP} on 2 cores: {verdict(speedup >= TARGET_SPEEDUP)})"
          f"; {load()}")
    print(f"[1] serial table == embedded table: {equal_tables(serial.table, embedded.table)}")
    on_workers = embedded.table["solve_wall_time_s"].astype(float).mean()
    print(f"[1] solve per case on the workers {on_workers:.2f} s, serially {solve.mean():.2f} s "
          f"(ratio {on_workers / solve.mean():.2f}: above 1 the cores were shared or the worker "
          f"slows its case; the speed-up is at most {embedded.workers} x its inverse)")
    t0 = time.monotonic()
    with LocalCluster(n_workers=embedded.workers, threads_per_worker=1, processes=True,
                      dashboard_address=LOOPBACK_ANY_PORT, env=dict(BLAS_ENV)) as cluster, \
            Client(cluster) as client:
        client.run(lambda: __import__("vbi_exudyn.api"))
        up = time.monotonic() - t0
        w = len(client.scheduler_info()["workers"])
        warm = run_study(st, out / "running", scheduler=client, progress=False)
        print(f"[1] running cluster ({w} workers, start-up {up:.1f} s not counted): {warm.ran} "
              f"cases in {warm.elapsed:.1f} s = {warm.ran / warm.elapsed:.3f} cases/s; speed-up "
              f"{serial.elapsed / warm.elapsed:.2f}x; {load()}")
        for label, r, workers in (("serial", serial, 1), ("running cluster", warm, w)):
            oh = overhead(r, workers)
            print(f"[2] overhead, 20 HSLM cases, {label}: {oh:.3f} s per case (target <= "
                  f"{TARGET_OVERHEAD}: {verdict(oh <= TARGET_OVERHEAD)})")
        tiny_study = Study(name="tiny", build=tiny, options=SolverOptions(dt=TINY_DT),
                           cases=grid(speed=[40.0 + i for i in range(TINY_CASES)]))
        run_study(Study(name="tiny-warm", build=tiny, options=SolverOptions(dt=TINY_DT),
                        cases=grid(speed=[1.0, 2.0, 3.0, 4.0])),
                  out / "tiny-warm", scheduler=client, progress=False)
        d = run_study(tiny_study, out / "tiny-dask", scheduler=client, progress=False)
        s = run_study(tiny_study, out / "tiny-serial", scheduler=SERIAL, progress=False)
        for label, r, workers in (("running cluster", d, w), ("serial", s, 1)):
            solve = r.table["solve_wall_time_s"].astype(float).mean()
            oh = overhead(r, workers)
            print(f"[2] overhead, {r.ran} near-zero cases, {label}: solve {solve * 1e3:.0f} ms, "
                  f"wall {r.elapsed / r.ran * 1e3:.0f} ms per case: {oh:.3f} s per case (target "
                  f"<= {TARGET_OVERHEAD}: {verdict(oh <= TARGET_OVERHEAD)}); {load()}")
    return embedded


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop(procs) -> None:
    for p in reversed(procs):
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def external_cluster(out: Path, embedded) -> None:
    address = f"tcp://127.0.0.1:{free_port()}"
    env = os.environ | {"PYTHONPATH": str(ROOT)} | BLAS_ENV
    log = (out / "dask-processes.log").open("w")
    procs = [subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port",
                               address.rsplit(":", 1)[1], "--dashboard-address",
                               LOOPBACK_ANY_PORT], env=env, stdout=log, stderr=log)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen(["dask", "worker", address, "--nthreads", "1",
                                           "--nworkers", "1", "--host", "127.0.0.1",
                                           "--dashboard-address", LOOPBACK_ANY_PORT],
                                          env=env, stdout=log, stderr=log))
        from distributed import Client

        with Client(address, timeout=WAIT) as client:
            client.wait_for_workers(2, timeout=WAIT)
        t0 = time.monotonic()
        run = run_study(embedded.study, out / "external", scheduler=address, progress=False)
        print(f"[3] `dask scheduler` at {address} + 2 `dask worker` processes: {run.ran} cases "
              f"in {time.monotonic() - t0:.1f} s on {run.workers} workers; table == embedded "
              f"table: {equal_tables(run.table, embedded.table)}; {load()}")
    finally:
        stop(procs)
        log.close()


def kill_and_resume(dt: float, out: Path) -> None:
    import psutil

    study_file = out / "hslm20.py"
    study_file.write_text(STUDY_FILE.replace("DT_HERE", repr(dt))
                          .replace("SPEEDS_HERE", repr(list(SPEEDS_KMH))))
    env = os.environ | {"PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "vbi_exudyn", "study", str(study_file), "--workers", "2",
           "--quiet", "--out"]
    whole = subprocess.run([*cmd, str(out / "whole")], env=env, capture_output=True, text=True)
    print(f"[4] uninterrupted CLI run: exit {whole.returncode} (1: a case failed): "
          f"{whole.stdout.strip()}")
    target = out / "killed"
    proc = subprocess.Popen([*cmd, str(target)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + WAIT
    while (len(list((target / "cases").glob("*.json"))) < KILL_CASES // 2
           and time.monotonic() < deadline and proc.poll() is None):
        time.sleep(0.05)
    children = psutil.Process(proc.pid).children(recursive=True)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    at_kill = len(list((target / "cases").glob("*.json")))
    time.sleep(5.0)
    orphans = [c for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]
    print(f"[4] killed the client (SIGKILL) with {at_kill}/{KILL_CASES} cases recorded; its "
          f"{len(children)} child processes: {len(orphans)} still alive 5 s later")
    for c in orphans:
        c.kill()
    again = subprocess.run([*cmd, str(target)], env=env, capture_output=True, text=True)
    print(f"[4] restarted: exit {again.returncode}: {again.stdout.strip()}")
    ran_now = again.stdout.split(" run now")[0].rsplit(" ", 1)[-1]
    a, b = load_table(target), load_table(out / "whole")
    bad = a[a["status"] != "ok"]
    print(f"[4] only the missing cases ran: {ran_now} == {KILL_CASES} - {at_kill}: "
          f"{verdict(ran_now.isdigit() and int(ran_now) == KILL_CASES - at_kill)}; resumed table "
          f"== uninterrupted table: {equal_tables(a, b)}; temporaries left: "
          f"{len(list(target.rglob('.*.tmp')))}; failed cases: "
          + "; ".join(f"{r.case_id} {r.error_type}: {r.error}" for r in bad.itertuples()))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=1e-3, help="time step [s] of the HSLM cases")
    ap.add_argument("--out", default=None, help="folder for the stores (default: a temporary one)")
    ap.add_argument("--skip-external", action="store_true", help="no [3]")
    ap.add_argument("--skip-kill", action="store_true", help="no [4]")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out or tmp)
        out.mkdir(parents=True, exist_ok=True)
        print(f"bench_study: dt = {args.dt:g} s, {os.cpu_count()} cores; {load()}")
        embedded = parallel_speed(args.dt, out)
        if not args.skip_external:
            external_cluster(out, embedded)
        if not args.skip_kill:
            kill_and_resume(args.dt, out)


if __name__ == "__main__":
    main(sys.argv[1:])
