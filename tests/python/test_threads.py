"""The GIL is released while rendering, and Ctrl-C interrupts a long render.

No assertion here depends on how fast the machine is: concurrency is shown by intervals
recorded inside the native code (which cannot overlap, nor contain a Python thread's
timestamps, if the GIL were held), and the interrupt test sizes its render from a
calibration run so that an uninterrupted render would take many times longer than the
bound it checks.
"""

import _thread
import signal
import threading
import time

import numpy as np
import pytest

import lipvol


def test_two_threads_render_at_the_same_time(lobster_renderer):
    r = lobster_renderer
    barrier = threading.Barrier(2)
    intervals = [[], []]
    errors = []

    def work(i):
        try:
            barrier.wait()
            for _ in range(4):
                res = r.render(40.0, width=192, height=192, method="dda")
                intervals[i].append(res.interval)
        except BaseException as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    overlap = [
        (a, b)
        for a in intervals[0]
        for b in intervals[1]
        if a[0] < b[1] and b[0] < a[1]
    ]
    assert overlap, f"renders never ran at the same time: {intervals}"


def test_a_python_thread_runs_during_a_render(lobster_renderer):
    stamps = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        before = time.perf_counter()
        res = lobster_renderer.render(40.0, width=384, height=384, method="dda")
        after = time.perf_counter()
    finally:
        stop.set()
        t.join()
    start, end = res.interval
    # The native timestamps are on time.perf_counter()'s clock (calibrated at import).
    assert before - 1e-3 <= start <= end <= after + 1e-3
    during = [s for s in stamps if start < s < end]
    assert during, "the counter thread never ran while the render was in progress"


def _slow_render_setup(renderer):
    """A camera, iso and size that make a dda render walk every cell of every ray (the iso
    is above every sample, so nothing is hit; culling off, or every tile would be proved
    empty and filled with the background in a fraction of a second), sized to take >= ~30 s
    uninterrupted."""
    vol = renderer.volume
    (x0, y0, z0), (x1, y1, z1) = vol.bounds
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    cam = lipvol.Camera.look_at_ortho(
        (cx, cy, z1 + 10), target=(cx, cy, z0), up=(0, 1, 0), height=(y1 - y0)
    )
    iso = vol.value_range[1] + 1000.0
    t0 = time.perf_counter()
    renderer.render(iso, camera=cam, width=128, height=128, method="dda", culling=False)
    per_pixel = (time.perf_counter() - t0) / (128 * 128)
    side = 1024
    while side < 8192 and per_pixel * side * side < 30.0:
        side *= 2
    return cam, iso, side, per_pixel * side * side


def _interrupt_soon(delay=0.3):
    def fire():
        time.sleep(delay)
        _thread.interrupt_main()

    t = threading.Thread(target=fire)
    t.start()
    return t


def test_ctrl_c_interrupts_a_long_render(lobster_renderer):
    r = lobster_renderer
    cam, iso, side, expected = _slow_render_setup(r)
    if expected < 3.0:
        pytest.skip(f"this machine renders too fast to tell ({expected:.1f} s expected)")
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        start = time.perf_counter()
        fired = _interrupt_soon()
        with pytest.raises(KeyboardInterrupt):
            r.render(iso, camera=cam, width=side, height=side, method="dda", culling=False)
        elapsed = time.perf_counter() - start
        fired.join()
    finally:
        signal.signal(signal.SIGINT, old)
    assert elapsed < expected / 3, (
        f"the render stopped after {elapsed:.1f} s of an expected {expected:.1f} s"
    )
    # No half state: the renderer still works and renders as before.
    a = r.render(40.0, width=64, height=64)
    b = lipvol.Renderer(r.volume).render(40.0, width=64, height=64)
    np.testing.assert_array_equal(a.image, b.image)


class Stop(Exception):
    pass


def test_signal_handler_exceptions_propagate(lobster_renderer):
    r = lobster_renderer
    cam, iso, side, expected = _slow_render_setup(r)
    if expected < 3.0:
        pytest.skip(f"this machine renders too fast to tell ({expected:.1f} s expected)")
    calls = []

    def handler(signum, frame):
        calls.append(signum)
        raise Stop("stopped by the handler")

    old = signal.signal(signal.SIGINT, handler)
    try:
        fired = _interrupt_soon()
        with pytest.raises(Stop, match="stopped by the handler"):
            r.render(iso, camera=cam, width=side, height=side, method="dda", culling=False)
        fired.join()
    finally:
        signal.signal(signal.SIGINT, old)
    assert calls == [signal.SIGINT]
