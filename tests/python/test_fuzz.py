"""Junk in every argument of every entry point: always a Python exception, never a crash.

Runs in a subprocess, so that a crash (segfault, abort, Rust panic escaping) fails this
test instead of killing the test session.
"""

import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent(
    r'''
    import itertools, sys
    import numpy as np
    import lipvol

    JUNK = [
        None, True, -1, 0, 1.5, float("nan"), float("inf"), -float("inf"), 10**40, 2**63,
        "", "x", "1,2,3", b"\0", [], [1, 2], [1, 2, 3, 4], [[1, 2, 3]], (None, 1, 2),
        {}, {"a": 1}, object(), np.array([]), np.zeros((3,)), np.zeros((2, 3)),
        np.zeros((3, 3, 3), np.complex64), np.zeros((2, 2, 2), object), np.zeros((0, 3)),
        np.full((2, 3), np.nan), np.zeros((2, 2, 2, 2)), np.zeros((4, 4, 1), np.float32),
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
    for j in JUNK:
        calls += [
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
        ]
        for k in ("spacing", "origin", "dims", "dtype", "endian", "header_skip", "replace_nan", "max_bytes"):
            calls.append(lambda k=k, j=j: lipvol.open(path, **{k: j}))
        for k in ("camera", "width", "height", "method", "background", "shading", "color", "step", "step_histogram"):
            kw = dict(width=8, height=8)
            kw[k] = j
            calls.append(lambda kw=kw: r.render(0.5, **kw))
        for k in ("azimuth", "elevation", "distance", "fov"):
            calls.append(lambda k=k, j=j: lipvol.Camera.orbit(**{k: j}))
        for k in ("azimuth", "elevation", "distance", "height"):
            calls.append(lambda k=k, j=j: lipvol.Camera.orbit_ortho(**{k: j}))
        for k in ("target", "up", "fov"):
            calls.append(lambda k=k, j=j: lipvol.Camera.look_at((20, 20, 20), **{k: j}))
        for k in ("base", "ambient", "diffuse", "specular", "shininess"):
            calls.append(lambda k=k, j=j: lipvol.Shading(**{k: j}))

    raised = ok = 0
    for call in calls:
        try:
            call()
            ok += 1
        except Exception:
            raised += 1
    # Still usable afterwards.
    assert r.render(0.5, width=8, height=8).image.shape == (8, 8, 4)
    print(f"ok {len(calls)} calls, {raised} raised, {ok} returned")
    '''
)


def test_junk_never_crashes(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(tmp_path / "v.npy")],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr[-3000:]}"
    assert proc.stdout.startswith("ok "), proc.stdout
