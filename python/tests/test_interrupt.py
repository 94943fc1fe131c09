# Long calls release the GIL (other Python threads run meanwhile) and stop on Ctrl-C with
# KeyboardInterrupt soon after the signal, not when the work would have ended.
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np

import btfkit

# Sends SIGINT to itself `delay` s after the long call starts; prints how long the call took
# to give way after the signal.
SCRIPT = textwrap.dedent("""
    import os, signal, sys, threading, time
    import numpy as np
    import btfkit

    def long_call(kind):
        if kind == "render":
            # 777 captures at 128^2: well over ten seconds.
            return btfkit.render("coins", sampling="tensortextures-777", size=128, spp=4)
        if kind == "fit":
            rng = np.random.default_rng(1)
            data = rng.random((9, 5, 32, 32, 3), dtype=np.float32)
            mask = np.ones((9, 5), bool)
            mask[2, 3] = False
            s = btfkit.sampling(sys.argv[2])
            # Completion that never settles: 10^6 fits unless stopped.
            return btfkit.fit(data, ranks=(3, 2), mask=mask, views=s.views, lights=s.lights,
                              completion_tolerance=1e-300, completion_iterations=10**6,
                              completion_early_stop=False)

    signalled = []
    def poke():
        time.sleep(0.5)
        signalled.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)
    threading.Thread(target=poke, daemon=True).start()
    try:
        long_call(sys.argv[1])
    except KeyboardInterrupt:
        print(f"interrupted {time.monotonic() - signalled[0]:.3f}")
        sys.exit(0)
    print("finished without interruption")
    sys.exit(1)
""")


def interrupted_after(kind, sampling_file):
    r = subprocess.run([sys.executable, "-c", SCRIPT, kind, str(sampling_file)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    words = r.stdout.split()
    assert words[0] == "interrupted", r.stdout
    return float(words[1])


def test_ctrl_c_stops_a_sampling_render(sampling_file):
    assert interrupted_after("render", sampling_file) < 3.0


def test_ctrl_c_stops_a_fit(sampling_file):
    assert interrupted_after("fit", sampling_file) < 3.0


def test_long_calls_release_the_gil(sampling_file):
    rng = np.random.default_rng(2)
    data = rng.random((9, 5, 32, 32, 3), dtype=np.float32)
    mask = np.ones((9, 5), bool)
    mask[1, 1] = False
    s = btfkit.sampling(sampling_file)
    started, done = threading.Event(), threading.Event()
    result = {}

    def work():
        started.set()
        result["model"] = btfkit.fit(data, ranks=(3, 2), mask=mask, views=s.views,
                                     lights=s.lights, completion_tolerance=1e-300,
                                     completion_iterations=3000, completion_early_stop=False)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    ticks = 0
    t0 = time.monotonic()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    elapsed = time.monotonic() - t0
    t.join()
    assert result["model"].stats.completion_iterations == 3000
    # The fit ran for a while and this thread kept going meanwhile.
    assert elapsed > 0.05
    assert ticks > 10, (ticks, elapsed)
