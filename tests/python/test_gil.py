# The GIL is released while the C++ simulator runs.
import os
import threading
import time

import pytest

import sprawl

# About 1 s of wall time per run here (12 s simulated at ~15-30x real time on one core).
RUN = dict(set={"simulation.transient": 0.3}, duration=12.0)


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


def test_two_threads_beat_two_runs_in_series():
    # Two cores: two threads should take about as long as one run (ideal ratio 0.5; with the GIL
    # held it would be ~1.0). Best of up to four tries, since the machine may be shared.
    ratios = []
    for _ in range(4):
        t0 = time.perf_counter()
        sprawl.simulate(None, **RUN)
        sprawl.simulate(None, **RUN)
        serial = time.perf_counter() - t0
        threads = [threading.Thread(target=sprawl.simulate, args=(None,), kwargs=RUN) for _ in range(2)]
        t0 = time.perf_counter()
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        parallel = time.perf_counter() - t0
        ratios.append(parallel / serial)
        print("GIL: serial %.2f s, parallel %.2f s, ratio %.2f" % (serial, parallel, ratios[-1]))
        if ratios[-1] < 0.8:
            break
    load = os.getloadavg()[0]
    cores = os.cpu_count() or 1
    if min(ratios) >= 0.8 and (cores < 2 or load > cores):
        # No free core to run the second thread on: the ratio says nothing about the GIL (the
        # test above still shows it is released).
        pytest.skip("machine busy (load %.1f on %d cores): parallel/serial ratios %s" %
                    (load, cores, ", ".join("%.2f" % r for r in ratios)))
    assert min(ratios) < 0.8, ratios
