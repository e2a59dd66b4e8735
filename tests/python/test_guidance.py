"""Choosing an iso-value from Python: histogram and percentiles against NumPy on the
shipped volumes, the suggestion, ``iso="p99"``/``"auto"``, and the no-hit warning."""

import warnings

import numpy as np
import pytest

import lipvol
from conftest import DATA, sphere_array

SHIPPED = ["lobster", "headsq", "stent", "embryo"]


@pytest.fixture(scope="module", params=SHIPPED)
def shipped(request):
    path = DATA / f"{request.param}.nrrd"
    if not path.is_file():
        pytest.skip(f"{path} is missing")
    return lipvol.open(path)


def test_histogram_equals_numpy(shipped):
    a = shipped.to_numpy()
    for bins in (1, 7, 64, 256):
        counts, edges = shipped.histogram(bins)
        want_counts, want_edges = np.histogram(a, bins=bins)
        np.testing.assert_array_equal(counts, want_counts)
        np.testing.assert_array_equal(edges, want_edges)


def test_percentiles_equal_numpy(shipped):
    a = shipped.to_numpy()
    qs = [0, 1, 2.5, 25, 50, 75, 99, 99.9, 100]
    np.testing.assert_allclose(shipped.percentile(qs), np.percentile(a, qs), rtol=1e-12, atol=0)
    assert shipped.percentile(50) == pytest.approx(float(np.percentile(a, 50)), rel=1e-12)
    with pytest.raises(ValueError, match="0 .. 100"):
        shipped.percentile(101)


def test_suggestion_lies_between_modes(shipped):
    s = shipped.iso_suggestions()
    auto = shipped.suggest_iso()
    assert s["auto"] == auto
    lo, hi = shipped.value_range
    assert lo < auto < hi
    # A suggestion splits the samples: a real share on each side.
    a = shipped.to_numpy()
    share = float((a > auto).mean())
    assert 0.001 < share < 0.999, share
    assert s["valleys"] == sorted(s["valleys"])


def test_iso_forms_resolve_like_the_cli(lobster_renderer):
    a = lobster_renderer.volume.to_numpy()
    res = lobster_renderer.render("p99", width=16, height=12)
    assert res.iso == float(np.percentile(a, 99))
    res = lobster_renderer.render("auto", width=16, height=12)
    assert res.iso == lobster_renderer.volume.suggest_iso()
    with pytest.raises(ValueError, match="p50"):
        lobster_renderer.render("50%", width=8, height=8)


def test_no_hit_warns_with_the_data_range():
    r = lipvol.Renderer(lipvol.Volume.from_numpy(sphere_array(12)))
    lo, hi = r.volume.value_range
    with pytest.warns(UserWarning, match="above"):
        res = r.render(hi + 10, width=8, height=8)
    assert not np.isfinite(res.depth).any()
    with pytest.warns(UserWarning, match="no ray hit"):
        r.trace([0, 0, -100], [0, 0, -1], (lo + hi) / 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r.render((lo + hi) / 2, width=8, height=8)
