"""Zarr and OME-Zarr stores read over HTTP (fsspec's HTTPFileSystem, the client zarr-python
uses for URLs) from a real server on loopback: ``lipvol.open_zarr(url)`` reads the samples
and placement that the same store on disk gives, and ``lipvol.dask.render(url)`` — in one
process and on a two-process ``LocalCluster`` whose workers fetch the chunks themselves —
renders the depth of ``Renderer.render`` of the local level bit for bit."""

import functools
import http.server
import threading

import numpy as np
import pytest

import lipvol

zarr = pytest.importorskip("zarr")
pytest.importorskip("fsspec")
pytest.importorskip("aiohttp")  # fsspec's HTTP file system needs it
ome_format = pytest.importorskip("ome_zarr.format")

from test_zarr import CAM, as_dtype, blobs, write_ome  # noqa: E402


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """A directory of stores behind ``http.server`` on 127.0.0.1, and the paths it was asked
    for."""
    root = tmp_path_factory.mktemp("stores")
    arr = as_dtype(blobs((24, 40, 36), seed=7), "uint16")
    write_ome(root / "ngff04.zarr", arr, ome_format.FormatV04(), chunks=(8, 16, 12))
    write_ome(root / "ngff05.zarr", arr, ome_format.FormatV05(), chunks=(8, 16, 12))
    plain = zarr.open_array(str(root / "plain.zarr"), mode="w", shape=arr.shape, chunks=(8, 8, 8), dtype=arr.dtype)
    plain[...] = arr
    asked = []

    class Handler(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            asked.append(self.path)

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory=str(root)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield root, f"http://127.0.0.1:{server.server_address[1]}", asked
    server.shutdown()
    server.server_close()


@pytest.mark.parametrize("name, levels", [("ngff04.zarr", 3), ("ngff05.zarr", 3), ("plain.zarr", 1)])
def test_open_zarr_of_a_url_equals_the_store_on_disk(served, name, levels):
    root, base, asked = served
    for level in range(levels):
        kw = {"level": level} if levels > 1 else {}
        before = len(asked)
        got = lipvol.open_zarr(f"{base}/{name}", **kw)
        assert any(p.startswith(f"/{name}/") for p in asked[before:]), "the samples did not come over HTTP"
        want = lipvol.open_zarr(root / name, **kw)
        assert got.shape == want.shape and got.dtype == want.dtype
        assert got.spacing == want.spacing and got.origin == want.origin
        assert np.array_equal(got.to_numpy(), want.to_numpy())
        assert got.info["source"] == f"{base}/{name}"


def test_a_missing_url_is_refused_naming_it(served):
    _, base, _ = served
    with pytest.raises(lipvol.FileFormatError, match=r"missing\.zarr: is not a Zarr array or group"):
        lipvol.open_zarr(f"{base}/missing.zarr")


@pytest.mark.parametrize("where", ["in-process", "cluster"])  # in-process first: before the cluster exists
def test_dask_render_of_a_url_equals_the_local_render(served, request, where):
    pytest.importorskip("dask.array")
    import lipvol.dask as ldask

    c = request.getfixturevalue("dask_client") if where == "cluster" else None
    root, base, asked = served
    for kw in ({}, {"level": 1}):
        want_vol = lipvol.open_zarr(root / "ngff05.zarr", **kw)
        lo, hi = want_vol.value_range
        iso = lo + 0.45 * (hi - lo)
        want = lipvol.Renderer(want_vol).render(iso, camera=CAM, width=60, height=48)
        assert np.isfinite(want.depth).sum() > 100
        before = len(asked)
        got = ldask.render(f"{base}/ngff05.zarr", iso, camera=CAM, width=60, height=48, client=c, **kw)
        # Chunk reads (not only metadata) went over HTTP: by the workers, on a cluster.
        assert any("/ngff05.zarr/s" in p and "/c/" in p for p in asked[before:]), asked[before:][:5]
        assert np.array_equal(got.depth.view(np.uint32), want.depth.view(np.uint32)), kw
        assert np.array_equal(got.image, want.image)
        if c is not None:
            assert got.stats["workers"] == 2
