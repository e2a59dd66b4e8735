"""lipvol.view: the server from Python, and the page in a real headless Chromium.

The browser tests need Debian's ``chromium`` and ``chromium-driver`` (``.ci/run`` installs
them) and the ``selenium`` package; without them they are skipped, saying so.

Two environment variables turn the browser run into a measurement and a documentation
step (both off by default):
- ``LIPVOL_VIEWER_SHOT=PATH``: save a screenshot of the page (the README's picture);
- ``LIPVOL_VIEWER_LATENCY=PATH``: measure slider-to-screen latency and write it as JSON.
"""

import io
import json
import os
import pathlib
import shutil
import statistics
import tempfile
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

import lipvol

from conftest import LOBSTER

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")


def _get(url):
    with urllib.request.urlopen(url, timeout=30) as r:
        return r.status, r.read()


@pytest.fixture(scope="module")
def lobster_renderer():
    return lipvol.Renderer(lipvol.open(LOBSTER))


def test_view_serves_and_closes(lobster_renderer):
    v = lipvol.view(lobster_renderer, open_browser=False)
    try:
        assert v.running
        assert v.url.startswith("http://127.0.0.1:") and v.url.endswith("/")
        status, body = _get(v.url + "api/info")
        info = json.loads(body)
        assert status == 200
        assert info["dims"] == [301, 324, 56]
        assert info["name"] == "lobster.nrrd"
        base = v.url.rsplit("/", 2)[0]
        with pytest.raises(urllib.error.HTTPError) as e:
            _get(base + "/api/info")
        assert e.value.code == 403
    finally:
        v.close()
    assert not v.running
    v.close()  # twice is fine
    with pytest.raises(OSError):
        _get(v.url + "api/info")


def test_view_holds_screenshots_to_the_renderers_max_memory():
    import urllib.parse

    r = lipvol.Renderer(lipvol.open(LOBSTER), max_memory="40M")
    v = lipvol.view(r, open_browser=False)
    try:
        q = {"seq": 0, "iso": 40.0, "size": [2000, 2000], "quality": 95, "options": {"method": "lipschitz+"}}
        url = v.url + "api/screenshot?q=" + urllib.parse.quote(json.dumps(q))
        with pytest.raises(urllib.error.HTTPError) as e:
            _get(url)
        assert e.value.code == 400
        msg = e.value.read().decode()
        assert "2000 x 2000 frame" in msg and "more than max_memory 40.0 MiB" in msg, msg
        q["size"] = [64, 48]
        status, png = _get(v.url + "api/screenshot?q=" + urllib.parse.quote(json.dumps(q)))
        assert status == 200 and png[:8] == b"\x89PNG\r\n\x1a\n"
    finally:
        v.close()


def test_view_takes_a_volume_and_checks_arguments():
    z, y, x = np.mgrid[-1:1:24j, -1:1:24j, -1:1:24j]
    vol = lipvol.Volume.from_numpy((x * x + y * y + z * z).astype(np.float32))
    with lipvol.view(vol, open_browser=False) as v:
        info = json.loads(_get(v.url + "api/info")[1])
        assert info["name"] == "array" and info["dtype"] == "float32"
    assert not v.running
    with pytest.raises(TypeError):
        lipvol.view(np.zeros((4, 4, 4)), open_browser=False)
    with pytest.raises(ValueError):
        lipvol.view(vol, port=70000, open_browser=False)


# ---- real browser -----------------------------------------------------------------------

def _browser_missing():
    if not (CHROMIUM and CHROMEDRIVER):
        return (
            "no Chromium: the browser tests need Debian's chromium and chromium-driver "
            "(apt-get install -y chromium chromium-driver; .ci/run installs them)"
        )
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "the selenium package is not installed (scripts/test-python.sh installs it)"
    return None


browser = pytest.mark.skipif(_browser_missing() is not None, reason=str(_browser_missing()))


@pytest.fixture(scope="module")
def served(lobster_renderer):
    v = lipvol.view(lobster_renderer, open_browser=False)
    yield v
    v.close()


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    downloads = tmp_path_factory.mktemp("downloads")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--window-size=1280,800",
        "--force-device-scale-factor=1",
        f"--user-data-dir={tempfile.mkdtemp(prefix='lipvol-chromium-')}",
    ):
        opts.add_argument(flag)
    opts.add_experimental_option(
        "prefs",
        {"download.default_directory": str(downloads), "download.prompt_for_download": False},
    )
    d = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    d.set_script_timeout(60)
    d.downloads = downloads
    yield d
    d.quit()


def _wait(predicate, timeout=60, what="condition"):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = predicate()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _full_frame(driver, **want):
    """Waits for a full-resolution frame (the canvas size) whose header matches `want`."""

    def ok():
        h = driver.execute_script(
            "const v = window.lipvolView; const c = document.getElementById('view');"
            "if (!v || !v.lastHeader) return null;"
            "return Object.assign({}, v.lastHeader, {cw: c.width, ch: c.height,"
            " settled: performance.now() - 0});"
        )
        if not h or (h["width"], h["height"]) != (h["cw"], h["ch"]):
            return None
        for k, v in want.items():
            if isinstance(v, float):
                if abs(h[k] - v) > 1e-6:
                    return None
            elif h[k] != v:
                return None
        return h

    return _wait(ok, what=f"a full frame with {want}")


def _canvas_rgb(driver):
    from PIL import Image

    url = driver.execute_script("return document.getElementById('view').toDataURL('image/png');")
    import base64

    png = base64.b64decode(url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int16)


def _open(driver, served, hash_=""):
    driver.get("about:blank")
    driver.get(served.url + hash_)
    return _wait(
        lambda: driver.execute_script("return window.lipvolView && window.lipvolView.frames"),
        what="the first frame",
    )


def _set_iso(driver, iso):
    driver.execute_script(
        "const s = document.getElementById('iso-slider');"
        "s.value = arguments[0]; s.dispatchEvent(new Event('input'));",
        iso,
    )


def _server_render(renderer, driver, iso, w, h, **camera):
    opts = driver.execute_script("return structuredClone(window.lipvolView.info.defaults.options)")
    method = driver.execute_script("return document.getElementById('method').value")
    # The page's orbit has a fixed radius (info.default_distance at zoom 1): an explicit
    # distance, which Python reproduces exactly.
    distance = driver.execute_script("return window.lipvolView.info.default_distance")
    cam = lipvol.Camera.orbit(distance=distance, **camera)
    res = renderer.render(
        iso, camera=cam, width=w, height=h, method=method,
        color=tuple(opts["color"]), background=tuple(opts["background"]),
    )
    return res.image[:, :, :3].astype(np.int16)


@browser
def test_page_loads_and_the_slider_changes_the_frame(driver, served, lobster_renderer):
    _open(driver, served, "#iso=40")
    h = _full_frame(driver, iso=40.0)
    first = _canvas_rgb(driver)
    w, ht = h["width"], h["height"]
    assert first.shape == (ht, w, 3)
    ref40 = _server_render(lobster_renderer, driver, 40.0, w, ht)
    assert np.abs(first - ref40).mean() < 3.0

    _set_iso(driver, 110)
    _full_frame(driver, iso=110.0)
    moved = _canvas_rgb(driver)
    ref110 = _server_render(lobster_renderer, driver, 110.0, w, ht)
    same = np.abs(moved - ref110).mean()
    assert same < 3.0, same
    assert np.abs(moved - ref40).mean() > 3 * same
    _wait(lambda: "iso=110" in driver.current_url, what="the hash to follow the slider")
    assert driver.execute_script("return document.getElementById('iso').value") == "110"


@browser
def test_drag_orbits_and_the_hash_follows(driver, served):
    from selenium.webdriver.common.action_chains import ActionChains

    _open(driver, served, "#iso=40&az=-90&el=55")
    _full_frame(driver, iso=40.0)
    before = _canvas_rgb(driver)
    canvas = driver.find_element("id", "view")
    ActionChains(driver).move_to_element_with_offset(canvas, -200, 0).click_and_hold().move_by_offset(
        60, 0
    ).move_by_offset(60, 30).release().perform()
    az = _wait(
        lambda: (lambda a: a if a is not None and abs(a + 90) > 10 else None)(
            driver.execute_script("return window.lipvolView.state.camera.azimuth")
        ),
        what="the azimuth to change",
    )
    assert az is not None
    _wait(lambda: "az=-90&" not in driver.current_url, what="the hash to follow the orbit")
    _full_frame(driver, iso=40.0)
    after = _canvas_rgb(driver)
    assert np.abs(after - before).mean() > 2.0


@browser
def test_a_link_with_a_hash_reproduces_the_view(driver, served, lobster_renderer):
    _open(driver, served, "#iso=95&az=30&el=20&zoom=1&method=dda&fg=%23c87850&bg=%23142030")
    h = _full_frame(driver, iso=95.0, method="dda")
    assert driver.execute_script("return document.getElementById('method').value") == "dda"
    assert driver.execute_script("return document.getElementById('iso').value") == "95"
    got = _canvas_rgb(driver)
    ref = lobster_renderer.render(
        95.0,
        camera=lipvol.Camera.orbit(
            azimuth=30, elevation=20,
            distance=driver.execute_script("return window.lipvolView.info.default_distance"),
        ),
        width=h["width"],
        height=h["height"], method="dda", color=(200, 120, 80), background=(20, 32, 48),
    ).image[:, :, :3].astype(np.int16)
    assert np.abs(got - ref).mean() < 3.0


@browser
def test_screenshot_downloads_the_full_resolution_png(driver, served, lobster_renderer):
    from PIL import Image

    for f in driver.downloads.iterdir():
        f.unlink()
    _open(driver, served, "#iso=60")
    h = _full_frame(driver, iso=60.0)
    driver.find_element("id", "shot").click()
    png = _wait(
        lambda: next((p for p in driver.downloads.glob("*.png")), None),
        what="the screenshot download",
    )
    _wait(lambda: not list(driver.downloads.glob("*.crdownload")), what="the download to finish")
    assert png.name == "lobster-iso60.png"
    img = np.asarray(Image.open(png).convert("RGB")).astype(np.int16)
    assert img.shape == (h["height"], h["width"], 3)
    ref = _server_render(lobster_renderer, driver, 60.0, h["width"], h["height"])
    assert np.array_equal(img, ref), "the screenshot is the server's lossless render"

    shot = os.environ.get("LIPVOL_VIEWER_SHOT")
    if shot:
        _open(driver, served, "#iso=40&az=-62&el=38&zoom=0.9")
        _full_frame(driver, iso=40.0)
        time.sleep(0.3)
        driver.save_screenshot(shot)


@browser
def test_latency_slider_to_screen(driver, served):
    """Measures the time from a slider input to its frame on screen (written when
    LIPVOL_VIEWER_LATENCY is set; otherwise a short run that checks the bookkeeping)."""
    out = os.environ.get("LIPVOL_VIEWER_LATENCY")
    _open(driver, served, "#iso=40")
    _full_frame(driver, iso=40.0)
    steps = 40 if out else 4
    driver.execute_script("window.lipvolView.latencies.length = 0")
    # Separate moves: each input gets a preview and, 150 ms later, a full frame, which is
    # waited for before the next move.
    for i in range(steps):
        iso = 31.0 + (i % 20) * 3
        _set_iso(driver, iso)
        _full_frame(driver, iso=iso)
    # A continuous drag: an input every 16 ms for two seconds.
    t_end = time.monotonic() + (2.0 if out else 0.5)
    i = 0
    while time.monotonic() < t_end:
        _set_iso(driver, 30 + (i % 60))
        i += 1
        time.sleep(0.016)
    _full_frame(driver, iso=30.0 + ((i - 1) % 60))
    lat = driver.execute_script("return window.lipvolView.latencies")
    previews = [x for x in lat if not x["full"] and x["input_ms"] is not None]
    fulls = [x for x in lat if x["full"] and x["input_ms"] is not None]
    assert previews and fulls
    assert all(x["input_ms"] >= x["request_ms"] - 1e-6 for x in lat if x["input_ms"] is not None)
    # A full frame comes after the settle delay, never before it.
    assert min(x["input_ms"] for x in fulls) >= 150
    if out:
        def pct(xs, p):
            xs = sorted(xs)
            return xs[min(len(xs) - 1, int(round(p / 100 * (len(xs) - 1))))]

        def summary(rows, key):
            v = [r[key] for r in rows]
            return {"n": len(v), "p50": pct(v, 50), "p95": pct(v, 95), "mean": statistics.mean(v)}

        result = {
            "page": [driver.execute_script("return [innerWidth, innerHeight]")],
            "preview": {
                "input_to_screen_ms": summary(previews, "input_ms"),
                "render_ms": summary(previews, "render_ms"),
                "pixels": summary([dict(p=r["width"] * r["height"]) for r in previews], "p"),
            },
            "full": {
                "input_to_screen_ms": summary(fulls, "input_ms"),
                "request_to_screen_ms": summary(fulls, "request_ms"),
                "render_ms": summary(fulls, "render_ms"),
                "size": [fulls[-1]["width"], fulls[-1]["height"]],
            },
        }
        pathlib.Path(out).write_text(json.dumps(result, indent=2) + "\n")


# ---- surfaces, clip and colour controls ---------------------------------------------------


def _page_render(renderer, driver, w, h, **look):
    """The Python render of the page's current view: its iso, surfaces, clip and colour
    options given as `Renderer.render`'s keywords (the CLI's flags), at the page's camera."""
    s = driver.execute_script("return structuredClone(window.lipvolView.state)")
    o, c = s["options"], s["camera"]
    distance = driver.execute_script("return window.lipvolView.info.default_distance")
    cam = lipvol.Camera.orbit(azimuth=c["azimuth"], elevation=c["elevation"], distance=distance)
    if o["surfaces"] or o["opacity"] != 1:
        surfaces = [(s["iso"], tuple(o["color"]), o["opacity"])] + [
            (x["iso"], tuple(x["color"]), x["opacity"]) for x in o["surfaces"]
        ]
        kw = dict(surfaces=surfaces)
    else:
        kw = dict(iso=s["iso"], color=tuple(o["color"]))
    res = renderer.render(
        camera=cam, width=w, height=h, method=o["method"],
        background=tuple(o["background"]), **kw, **look,
    )
    return res.image[:, :, :3].astype(np.int16)


def _fire(driver, element_id, value, event="change"):
    driver.execute_script(
        "const e = document.getElementById(arguments[0]); e.value = arguments[1];"
        "e.dispatchEvent(new Event(arguments[2]));",
        element_id, value, event,
    )


def _settled(driver, **want):
    """Waits until the frame on screen is the full frame of the page's current view (every
    change made so far rendered), and returns its header, checked against `want`."""
    _wait(lambda: driver.execute_script("return window.lipvolView.settled()"),
          what="the full frame of the current view")
    h = driver.execute_script("return window.lipvolView.lastHeader")
    for k, v in want.items():
        assert h.get(k) == v, (k, h.get(k), v)
    return h


def _errors(driver):
    return driver.execute_script("return window.lipvolView.errors.slice()")


@browser
def test_surface_controls_composite_several_surfaces(driver, served, lobster_renderer):
    _open(driver, served, "#iso=40")
    h = _settled(driver, iso=40.0, surfaces=1)
    w, ht = h["width"], h["height"]
    plain = _canvas_rgb(driver)
    _fire(driver, "opacity", "0.5")
    driver.find_element("id", "add-surface").click()
    _wait(lambda: driver.find_elements("css selector", "#surfaces li"), what="a surface row")
    iso_box = driver.find_element("css selector", "#surfaces li .surface-iso")
    from selenium.webdriver.common.keys import Keys

    # Typed as a user does: select the suggested value, type over it, leave the box.
    iso_box.send_keys(Keys.CONTROL, "a")
    iso_box.send_keys("100", Keys.TAB)
    h = _settled(driver, iso=40.0, surfaces=2)
    sent = driver.execute_script("return structuredClone(window.lipvolView.state.options)")
    assert sent["opacity"] == 0.5
    assert sent["surfaces"] == [{"iso": 100, "color": [95, 168, 211], "opacity": 0.5}]
    got = _canvas_rgb(driver)
    ref = _page_render(lobster_renderer, driver, w, ht)
    same = np.abs(got - ref).mean()
    assert same < 3.0, same
    assert np.abs(got - plain).mean() > 3 * same, "the composite looks like the plain surface"
    _wait(lambda: "surf=100%3A5fa8d3%3A0.5" in driver.current_url, what="the surfaces in the hash")
    assert "op=0.5" in driver.current_url

    driver.find_element("css selector", "#surfaces li button.remove").click()
    _fire(driver, "opacity", "1")
    _settled(driver, iso=40.0, surfaces=1)
    assert not driver.find_elements("css selector", "#surfaces li")
    assert np.abs(_canvas_rgb(driver) - plain).mean() < 1.0
    assert not _errors(driver)


@browser
def test_clip_controls_cut_the_surface_and_draw_caps(driver, served, lobster_renderer):
    _open(driver, served, "#iso=40&az=-60&el=30")
    h = _settled(driver, iso=40.0, clip_planes=0)
    w, ht = h["width"], h["height"]
    plain = _canvas_rgb(driver)
    (lo, hi) = driver.execute_script("return window.lipvolView.info.world_bounds")
    driver.find_element("id", "add-plane").click()
    _settled(driver, iso=40.0, clip_planes=1)
    plane = driver.execute_script("return window.lipvolView.state.options.clip_planes[0]")
    mid = (lo[0] + hi[0]) / 2
    assert plane == [1, 0, 0, mid]
    cut = _canvas_rgb(driver)
    ref = _page_render(lobster_renderer, driver, w, ht, clip_planes=[plane])
    same = np.abs(cut - ref).mean()
    assert same < 3.0, same
    assert np.abs(cut - plain).mean() > 3 * same, "the clip plane changed nothing"

    # The plane's slider moves it; caps draw the cut faces.
    slider = driver.find_element("css selector", "#clip-planes li .plane-slider")
    driver.execute_script(
        "const s = arguments[0]; s.value = arguments[1]; s.dispatchEvent(new Event('input'));",
        slider, lo[0] + 0.6 * (hi[0] - lo[0]),
    )
    from selenium.webdriver.support.ui import Select

    Select(driver.find_element("id", "caps")).select_by_value("above")
    h = _settled(driver, iso=40.0, clip_planes=1)
    plane = driver.execute_script("return window.lipvolView.state.options.clip_planes[0]")
    assert abs(plane[3] - (lo[0] + 0.6 * (hi[0] - lo[0]))) < 1e-6 * (hi[0] - lo[0])
    capped = _canvas_rgb(driver)
    ref = _page_render(lobster_renderer, driver, w, ht, clip_planes=[plane], caps="above")
    same = np.abs(capped - ref).mean()
    assert same < 3.0, same
    assert h["color_scale"]["colormap"] == "viridis"

    # The box: the volume's bounds at first (six more planes), then a smaller one.
    driver.find_element("id", "clip-box-on").click()
    _settled(driver, iso=40.0, clip_planes=7)
    _fire(driver, "box-z1", str(lo[2] + 0.5 * (hi[2] - lo[2])))
    _settled(driver, iso=40.0, clip_planes=7)
    box = driver.execute_script("return window.lipvolView.state.options.clip_box")
    assert box[5] == lo[2] + 0.5 * (hi[2] - lo[2]) and box[:5] == [*lo, *hi][:5]
    got = _canvas_rgb(driver)
    ref = _page_render(
        lobster_renderer, driver, w, ht, clip_planes=[plane], clip_box=box, caps="above"
    )
    assert np.abs(got - ref).mean() < 3.0
    _wait(lambda: "caps=above" in driver.current_url and "box=" in driver.current_url,
          what="the clip in the hash")
    assert not _errors(driver)


@browser
def test_colour_by_controls_and_the_colour_bar(driver, served, lobster_renderer):
    from selenium.webdriver.support.ui import Select

    _open(driver, served, "#iso=40")
    h = _settled(driver, iso=40.0)
    w, ht = h["width"], h["height"]
    plain = _canvas_rgb(driver)
    Select(driver.find_element("id", "color-by")).select_by_value("gradient")
    Select(driver.find_element("id", "colormap")).select_by_value("magma")
    h = _settled(driver, iso=40.0)
    assert h["color_scale"]["colormap"] == "magma"
    lo, hi = h["color_scale"]["range"]
    assert lo == 0 and hi > 0, "the gradient's own range"
    got = _canvas_rgb(driver)
    ref = _page_render(lobster_renderer, driver, w, ht, color_by="gradient", colormap="magma")
    same = np.abs(got - ref).mean()
    assert same < 3.0, same
    assert np.abs(got - plain).mean() > 3 * same
    assert driver.find_element("id", "legend").is_displayed()
    assert "gradient" in driver.find_element("id", "legend-title").text

    # A given range and the colour bar in the image.
    _fire(driver, "range-lo", "0")
    _fire(driver, "range-hi", "40")
    driver.find_element("id", "colorbar").click()
    h = _settled(driver, iso=40.0)
    assert h["color_scale"]["range"] == [0, 40]
    got = _canvas_rgb(driver)
    ref = _page_render(
        lobster_renderer, driver, w, ht,
        color_by="gradient", colormap="magma", color_range=(0, 40), colorbar=True,
    )
    assert np.abs(got - ref).mean() < 3.0
    _wait(lambda: "cby=gradient" in driver.current_url and "cbar=1" in driver.current_url,
          what="the colour options in the hash")

    # A colour bar with nothing colour-mapped is refused by the server, and said so.
    Select(driver.find_element("id", "color-by")).select_by_value("")
    _wait(lambda: any("colour bar" in e for e in _errors(driver)), what="the server's refusal")
    assert driver.find_element("id", "toast").is_displayed()


@browser
def test_a_link_reproduces_surfaces_clip_and_colour(driver, served, lobster_renderer):
    _open(
        driver, served,
        "#iso=40&az=-70&el=35&op=0.6&surf=90:e07a5f:1&clip=0,1,0,150;0,0,-1,-8"
        "&caps=above&cby=value&cmap=turbo&crange=20,120",
    )
    h = _settled(driver, iso=40.0, surfaces=2, clip_planes=2)
    assert h["color_scale"] == {"colormap": "turbo", "range": [20, 120]}
    assert driver.execute_script("return document.getElementById('opacity').value") == "0.6"
    assert driver.execute_script("return document.getElementById('color-by').value") == "value"
    assert driver.execute_script("return document.getElementById('colormap').value") == "turbo"
    assert driver.execute_script("return document.getElementById('caps').value") == "above"
    rows = driver.find_elements("css selector", "#clip-planes li")
    assert len(rows) == 2
    assert driver.execute_script(
        "return document.querySelector('#clip-planes li .plane-axis').value") == "1"
    assert driver.find_element("css selector", "#surfaces li .surface-iso").get_attribute(
        "value") == "90"
    got = _canvas_rgb(driver)
    ref = _page_render(
        lobster_renderer, driver, h["width"], h["height"],
        clip_planes=[(0, 1, 0, 150), (0, 0, -1, -8)], caps="above",
        color_by="value", colormap="turbo", color_range=(20, 120),
    )
    assert np.abs(got - ref).mean() < 3.0
