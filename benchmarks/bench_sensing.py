"""Time of the certified solver with sensors, against the hidden solver in the same run.

Run: ``python benchmarks/bench_sensing.py [--repeat R] [--commands]``. On ``moderate-camera-eeg`` (20
turns, 3 levels), one process, one core (numpy's threads pinned to 1 below), after a warm-up
that loads or compiles the compiled inner loop: the hidden solver (no sensor, the reference),
then ``solve_sensing`` with one every-turn sensor (the camera, 3 readings), with two
every-turn sensors (the camera and a second one, 9 reading pairs), with the camera and the
on-request EEG, and the accuracy curve of ``pwdsim sensors`` at 15 points (30 solves). Each
figure is the best of ``--repeat`` timings in CPU seconds of this process (user + system,
``time.process_time``: on a shared machine wall time counts the others' work too), printed
with its ratio to the hidden solver's and the machine's load average. ``--commands`` also
times the whole commands (``pwdsim solve`` with no sensor, with one and with two every-turn
sensors, ``pwdsim sensors`` at 15 points), each in a new process (numpy's threads pinned to 1
there too: the environment is inherited).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402

import pwdsim  # noqa: E402
from pwdsim.sim.exact.belief import solve_pomdp  # noqa: E402
from pwdsim.sim.exact.oracle import session_references  # noqa: E402
from pwdsim.sim.exact.sensing import solve_sensing  # noqa: E402
from pwdsim.sim.exact.worth import accuracies_between, accuracy_curve  # noqa: E402
from pwdsim.sim.model.pomdp import from_session  # noqa: E402
from pwdsim.sim.model.sensing import (  # noqa: E402
    SensorSpec,
    sensor_specs,
    symmetric_sensor,
    with_sensors,
)


def best(repeat: int, work) -> tuple[float, object]:
    """The least CPU time (``time.process_time``: this process's user + system seconds, which
    other work on a shared machine does not inflate as it does wall time) of ``repeat`` runs
    of ``work``, and its result."""
    times, out = [], None
    for _ in range(repeat):
        start = time.process_time()
        out = work()
        times.append(time.process_time() - start)
    return min(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--commands", action="store_true",
                        help="Also time the whole commands, each in a new process.")
    args = parser.parse_args()
    profile = pwdsim.load_profile("moderate-camera-eeg")
    session, refs = session_references(profile, pwdsim.Settings())
    pomdp = from_session(session)
    camera = sensor_specs(profile, ["camera"])
    second = symmetric_sensor(3, 0.7, name="band", levels=pomdp.states)
    cases = {
        "hidden, no sensor (reference)": lambda: solve_pomdp(pomdp),
        "one every-turn sensor (3 readings)": lambda: solve_sensing(with_sensors(pomdp, camera)),
        "two every-turn sensors (9 pairs)": lambda: solve_sensing(
            with_sensors(pomdp, [*camera, SensorSpec(**{**second.__dict__})])),
        "every-turn camera + on-request eeg": lambda: solve_sensing(
            with_sensors(pomdp, sensor_specs(profile))),
    }
    solve_sensing(with_sensors(from_session(session), camera))  # warm-up: the compiled loop
    print(f"pwdsim {pwdsim.__version__}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
          f"load average {os.getloadavg()[0]:.1f}")
    reference = None
    for name, work in cases.items():
        seconds, solution = best(args.repeat, work)
        reference = reference or seconds
        gap = 100 * (solution.upper - solution.lower) / abs(solution.lower)
        print(f"{name:38s} {seconds:6.2f} s CPU  x{seconds / reference:5.1f}  "
              f"[{solution.lower:.4f}, {solution.upper:.4f}] gap {gap:.4f}%")
    hidden = solve_pomdp(pomdp).lower
    seconds, curve = best(1, lambda: accuracy_curve(pomdp, hidden, refs.oracle_value,
                                                     accuracies_between(0.34, 1.0, 15), 0.02))
    print(f"{'accuracy curve, 15 points (30 solves)':38s} {seconds:6.2f} s CPU  "
          f"x{seconds / reference:5.1f}")
    if args.commands:
        commands(args.repeat)
    print(f"load average after: {os.getloadavg()[0]:.1f}")


#: A second every-turn sensor for the two-sensor command: right 70% of the time.
BAND = """  band:
    source: a second every-turn sensor for the benchmark, right 70% of the time
    reads:
      high:   {high: 0.7, medium: 0.15, low: 0.15}
      medium: {high: 0.15, medium: 0.7, low: 0.15}
      low:    {high: 0.15, medium: 0.15, low: 0.7}
"""


def commands(repeat: int) -> None:
    """The whole commands, each in a new process (start-up, imports, every number ``pwdsim
    solve`` prints): CPU seconds of the child (user + system, ``RUSAGE_CHILDREN``), the best
    of ``repeat``, against ``pwdsim solve moderate-sessions`` (no sensor) in the same run."""
    import resource
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    camera = root / "users" / "sessions" / "moderate-camera.yaml"
    with tempfile.TemporaryDirectory() as folder:
        two = Path(folder) / "moderate-camera-band.yaml"
        two.write_text(camera.read_text(encoding="utf-8").replace(
            "name: moderate-camera", "name: moderate-camera-band") + BAND, encoding="utf-8")
        cases = {
            "pwdsim solve, no sensor (reference)": ["solve", "moderate-sessions"],
            "pwdsim solve, one every-turn sensor": ["solve", str(camera)],
            "pwdsim solve, two every-turn sensors": ["solve", str(two)],
            "pwdsim sensors, 15 points": ["sensors", "moderate-sessions", "--steps", "15",
                                          "--cost", "0.02"],
        }
        reference = None
        for name, argv in cases.items():
            times = []
            for _ in range(repeat):
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                subprocess.run([sys.executable, "-m", "pwdsim", *argv], check=True,
                               stdout=subprocess.DEVNULL)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                times.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
            reference = reference or min(times)
            print(f"{name:38s} {min(times):6.2f} s CPU  x{min(times) / reference:5.1f}")


if __name__ == "__main__":
    main()
