# The GIL is released while the C++ simulator runs.
import os
import threading
import time

import pytest

import sprawl

# About 1 s of wall time per run here (24 s simulated at ~25x real time on one core).
RUN = dict(set={"simulation.transient": 0.3}, duration=24.0)


def test_python_runs_while_a_simulation_runs():
    # Independent of the number of free cores: the main thread keeps executing Python bytecode
    # while another thread is inside sprawl.simulate. With the GIL held it could not run at all.
    done = threading.Event()
    t = threading.Thread(target=lambda: (sprawl.simulate(None, **RUN), done.set()))
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0)
    t.join()
    assert ticks > 1000


def test_two_simulations_on_two_threads_overlap():
    # Also independent of free cores: with the GIL held during a run, the second thread could not
    # even enter sprawl.simulate until the first returned; released, both runs are in C++ at the
    # same time (the OS shares the cores between them). Held, the overlap would be <= 0; released
    # it is 50-100 % (50 % when one thread had a core to itself and the other shared one).
    spans = [None, None]

    def run(i):
        t0 = time.perf_counter()
        sprawl.simulate(None, **RUN)
        spans[i] = (t0, time.perf_counter())

    threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    overlap = min(e for _, e in spans) - max(s for s, _ in spans)
    longest = max(e - s for s, e in spans)
    print("GIL: the two runs overlap for %.0f %% of the longer one" % (100 * overlap / longest))
    assert overlap > 0.25 * longest


def serial_and_parallel(one):
    t0 = time.perf_counter()
    one()
    one()
    serial = time.perf_counter() - t0
    threads = [threading.Thread(target=one) for _ in range(2)]
    t0 = time.perf_counter()
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return serial, time.perf_counter() - t0


def test_two_threads_beat_two_runs_in_series(cli):
    # Two cores: two threads should take about as long as one run (ideal ratio 0.5; with the GIL
    # held it would be ~1.0). Best of up to four tries.
    ratios = []
    for _ in range(4):
        serial, parallel = serial_and_parallel(lambda: sprawl.simulate(None, **RUN))
        ratios.append(parallel / serial)
        print("GIL: threads: serial %.2f s, parallel %.2f s, ratio %.2f" % (serial, parallel, ratios[-1]))
        if ratios[-1] < 0.8:
            return
    # Not below 0.8: is it the GIL or a machine whose second core is busy (it may be shared)?
    # The control: two CLI processes (no GIL at all) on the same runs.
    args = ["simulate", "--duration", RUN["duration"], "--set", "simulation.transient=0.3", "--out", os.devnull]
    controls = []
    for _ in range(2):
        serial, parallel = serial_and_parallel(lambda: cli(*args))
        controls.append(parallel / serial)
        print("GIL: processes: serial %.2f s, parallel %.2f s, ratio %.2f" % (serial, parallel, controls[-1]))
    # Threads must do as well as separate processes (with slack for the noise of a shared machine).
    assert min(ratios) < min(controls) + 0.15, (ratios, controls)
    if min(controls) >= 0.8:
        pytest.skip("no free second core (load %.1f on %d cores): two processes reach only %s, threads %s" %
                    (os.getloadavg()[0], os.cpu_count() or 1, ", ".join("%.2f" % r for r in controls),
                     ", ".join("%.2f" % r for r in ratios)))
    assert min(ratios) < 0.8, (ratios, controls)
