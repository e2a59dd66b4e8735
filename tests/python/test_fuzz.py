"""Junk in every argument of every entry point: never a crash, never a Rust panic, and
always a Python exception for values that are valid for no argument at all.

Some junk (``0``, ``1.5``, ``None``, ``True``...) is a valid value for some arguments, so
those calls may return normally; values such as ``object()``, a dict or a complex array are
valid nowhere, and every call given one must raise an ``Exception`` subclass. A Rust panic
reaches Python as ``pyo3_runtime.PanicException``, a ``BaseException`` that is not an
``Exception``: it is counted apart and fails the test. Runs in a subprocess, so that a
crash (segfault, abort) fails this test instead of killing the test session.
"""

import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent(
    r'''
    import itertools, sys
    import numpy as np
    import lipvol

    # Valid for no argument of any entry point.
    NOWHERE_VALID = [
        object(), {"a": 1}, b"\0", np.zeros((3, 3, 3), np.complex64),
        np.zeros((2, 2, 2), object), np.zeros((2, 2, 2, 2)),
    ]
    # Valid for some arguments, junk for the others.
    JUNK = [
        None, True, -1, 0, 1.5, float("nan"), float("inf"), -float("inf"), 10**40, 2**63,
        "", "x", "1,2,3", [], [1, 2], [1, 2, 3, 4], [[1, 2, 3]], (None, 1, 2),
        {},  # valid as `shading` (a mapping of overrides, none given)
        np.array([]), np.zeros((3,)), np.zeros((2, 3)), np.zeros((0, 3)),
        np.full((2, 3), np.nan), np.zeros((4, 4, 1), np.float32),
        np.float64(np.nan), np.int64(-5), lipvol.Camera.orbit(), lipvol.Shading(),
    ]

    a = np.random.default_rng(0).random((6, 7, 8)).astype(np.float32)
    vol = lipvol.Volume.from_numpy(a)
    r = lipvol.Renderer(vol)
    np.save(sys.argv[1], a)
    path = sys.argv[1]
    o = np.array([[3.5, 3.0, -10.0]])
    d = np.array([[0.0, 0.0, 1.0]])

    calls = []
    for j in JUNK + NOWHERE_VALID:
        nowhere = any(j is n for n in NOWHERE_VALID)
        calls += [(nowhere, c) for c in [
            lambda j=j: lipvol.Volume.from_numpy(j),
            lambda j=j: lipvol.Volume.from_numpy(a, spacing=j),
            lambda j=j: lipvol.Volume.from_numpy(a, origin=j),
            lambda j=j: lipvol.Volume.from_numpy(a, replace_nan=j),
            lambda j=j: lipvol.open(j),
            lambda j=j: lipvol.Renderer(j),
            lambda j=j: r.render(j, width=8, height=8),
            lambda j=j: r.trace(j, d, 0.5),
            lambda j=j: r.trace(o, j, 0.5),
            lambda j=j: r.trace(o, d, j),
            lambda j=j: r.trace(o, d, 0.5, method=j),
            lambda j=j: r.trace(o, d, 0.5, step=j, method="march"),
            lambda j=j: lipvol.Camera.look_at(j),
            lambda j=j: lipvol.Camera.look_at_ortho(j),
            lambda j=j: lipvol.Camera.orbit().rays(j),
            lambda j=j: lipvol.Camera.orbit().rays(vol, j, 4),
        ]]
        for k in ("spacing", "origin", "dims", "dtype", "endian", "header_skip", "replace_nan", "max_bytes"):
            calls.append((nowhere, lambda k=k, j=j: lipvol.open(path, **{k: j})))
        for k in ("camera", "width", "height", "method", "background", "shading", "color", "step", "step_histogram", "threads"):
            kw = dict(width=8, height=8)
            kw[k] = j
            calls.append((nowhere, lambda kw=kw: r.render(0.5, **kw)))
        for k in ("azimuth", "elevation", "distance", "fov", "view", "up", "roll", "zoom", "margin", "frame"):
            calls.append((nowhere, lambda k=k, j=j: lipvol.Camera.orbit(**{k: j})))
        for k in ("azimuth", "elevation", "distance", "height"):
            calls.append((nowhere, lambda k=k, j=j: lipvol.Camera.orbit_ortho(**{k: j})))
        for k in ("target", "up", "fov"):
            calls.append((nowhere, lambda k=k, j=j: lipvol.Camera.look_at((20, 20, 20), **{k: j})))
        for k in ("base", "color", "ambient", "diffuse", "specular", "shininess"):
            calls.append((nowhere, lambda k=k, j=j: lipvol.Shading(**{k: j})))

    raised = ok = 0
    silent = []
    panics = []
    for i, (nowhere, call) in enumerate(calls):
        try:
            call()
            ok += 1
            if nowhere:
                line = call.__code__.co_firstlineno
                silent.append(f"line {line} {repr(call.__defaults__)[:60]}")
        except Exception:
            raised += 1
        except BaseException as e:  # a Rust panic (PanicException) or worse
            panics.append(f"call {i}: {type(e).__name__}: {e}")
    # Still usable afterwards.
    assert r.render(0.5, width=8, height=8).image.shape == (8, 8, 4)
    print(f"ok {len(calls)} calls, {raised} raised, {ok} returned")
    print(f"silent {len(silent)} {silent[:20]}")
    print(f"panics {len(panics)} {panics[:5]}")
    '''
)


def test_junk_never_crashes(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(tmp_path / "v.npy")],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr[-3000:]}"
    assert proc.stdout.startswith("ok "), proc.stdout
    lines = dict(line.split(" ", 1) for line in proc.stdout.splitlines())
    assert lines["panics"].startswith("0 "), f"Rust panics reached Python: {lines['panics']}"
    assert lines["silent"].startswith("0 "), (
        f"calls given a value valid nowhere returned instead of raising: {lines['silent']}"
    )
    n, raised = proc.stdout.split()[1], proc.stdout.split()[3]
    assert int(raised) > int(n) // 3, f"only {raised} of {n} junk calls raised: {proc.stdout}"
