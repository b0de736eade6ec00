"""`bodymark view` pages in a real headless Chromium (Debian's chromium and chromium-driver,
driven by selenium): offline, not blank, every label there, a landmark dragged and saved."""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

import bodymark
from conftest import run

webdriver = pytest.importorskip("selenium.webdriver")
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
if not (Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()):
    if os.environ.get("BODYMARK_REQUIRE_BROWSER"):
        raise RuntimeError("BODYMARK_REQUIRE_BROWSER is set but chromium/chromedriver are missing")
    pytest.skip("no chromium/chromedriver (apt-get install chromium chromium-driver)",
                allow_module_level=True)

from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402


@pytest.fixture()
def browser(tmp_path):
    o = webdriver.ChromeOptions()
    o.binary_location = CHROMIUM
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
              "--no-first-run", "--disable-background-networking", "--disable-component-update",
              "--disable-sync", "--window-size=1200,900", "--use-angle=swiftshader",
              "--enable-unsafe-swiftshader", f"--user-data-dir={tmp_path / 'profile'}"]:
        o.add_argument(a)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    d = webdriver.Chrome(service=Service(CHROMEDRIVER), options=o)
    downloads = tmp_path / "downloads"
    downloads.mkdir()
    d.execute_cdp_cmd("Browser.setDownloadBehavior",
                      {"behavior": "allow", "downloadPath": str(downloads)})
    d.downloads = downloads
    yield d
    d.quit()


def open_page(d, page: Path, timeout: float = 60) -> float:
    """Load a page; seconds until the viewer is ready."""
    d.get("about:blank")
    d.get_log("performance")  # drop the start page's own requests
    t = time.perf_counter()
    d.get(page.as_uri())
    return wait_ready(d, t, timeout)


def wait_ready(d, t: float, timeout: float = 60) -> float:
    while time.perf_counter() - t < timeout:
        state = d.execute_script(
            "const v = window.bodymarkViewer; return v && (v.ready ? 'ready' : v.error || null)")
        if state == "ready":
            return time.perf_counter() - t
        assert state is None, f"the viewer failed: {state}"
        time.sleep(0.05)
    raise AssertionError(f"{d.current_url} not ready in {timeout} s")


def drawn_pixels(d) -> int:
    """Pixels of the WebGL canvas that differ from the background."""
    return d.execute_script("""
        const gl = document.querySelector('#bm-view canvas');
        const c = document.createElement('canvas');
        c.width = gl.width; c.height = gl.height;
        const ctx = c.getContext('2d');
        ctx.drawImage(gl, 0, 0);
        const px = ctx.getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < px.length; i += 4)
          if (Math.abs(px[i] - 244) + Math.abs(px[i + 1] - 244) + Math.abs(px[i + 2] - 246) > 30) n++;
        return n;""")


def requests(d):
    """URLs of every request the page made (from the performance log)."""
    urls = []
    for e in d.get_log("performance"):
        m = json.loads(e["message"])["message"]
        if m.get("method") == "Network.requestWillBeSent":
            urls.append(m["params"]["request"]["url"])
    return urls


def distance_to_surface(p, v, f) -> float:
    """Distance from point p to the triangle mesh (v, f), brute force (independent of bodymark)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    ab, ac, ap = b - a, c - a, p - a
    n = np.cross(ab, ac)
    nn = (n * n).sum(1)
    # barycentric coordinates of the projection, clamped onto the triangle by sampling edges
    w = np.stack([(np.cross(ap, ac) * n).sum(1) / nn, (np.cross(ab, ap) * n).sum(1) / nn], 1)
    inside = (w[:, 0] >= 0) & (w[:, 1] >= 0) & (w.sum(1) <= 1)
    plane = np.abs((ap * n).sum(1)) / np.sqrt(nn)
    best = plane[inside].min() if inside.any() else np.inf
    return float(min(best, np.sqrt(((v - p) ** 2).sum(1)).min()))


@pytest.fixture()
def page(cli, bodies, tmp_path):
    body = bodies / "000000.ply"
    pred = tmp_path / "pred.landmarks.json"
    run(cli, "detect", str(body), "-o", str(pred), "-q")
    sheet = tmp_path / "m.measurements.json"
    run(cli, "measure", str(body), "-o", str(sheet), "--only", "hip_girth,stature", "-q")
    out = tmp_path / "view.html"
    run(cli, "view", str(body), "--landmarks", str(pred), "--truth",
        str(bodies / "000000.landmarks.json"), "--parts", str(bodies / "000000.parts.json"),
        "--measurements", str(sheet), "-o", str(out), "-q")
    return body, pred, out


def test_the_page_loads_offline_and_draws_every_landmark(browser, page):
    body, pred, out = page
    seconds = open_page(browser, out)
    time.sleep(0.3)
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors
    urls = requests(browser)
    assert urls and all(u.startswith(("file:", "data:", "blob:")) for u in urls), urls
    assert drawn_pixels(browser) > 20000
    names = [lm["name"] for lm in json.loads(pred.read_text())["landmarks"]]
    for n in names:
        assert browser.find_elements(By.CSS_SELECTOR, f'.bm-lm[data-name="{n}"]'), n
    # tapes and the error panel
    assert "hip_girth" in browser.find_element(By.ID, "bm-labels").text
    assert "mean error to the truth" in browser.find_element(By.ID, "bm-summary").text
    # each view button draws something else
    shots = []
    for v in ("front", "left", "back", "top"):
        browser.find_element(By.CSS_SELECTOR, f'[data-view="{v}"]').click()
        time.sleep(0.15)
        shots.append(browser.get_screenshot_as_png())
    assert len(set(shots)) == 4
    print(f"ready in {seconds:.2f} s")


def test_a_dragged_landmark_is_saved_on_the_surface(browser, page, cli, tmp_path):
    body, pred, out = page
    open_page(browser, out)
    browser.find_element(By.CSS_SELECTOR, '[data-view="front"]').click()
    time.sleep(0.2)
    name = "navel"
    before = next(lm for lm in browser.execute_script("return bodymarkViewer.landmarks()")
                  if lm["name"] == name)
    s = browser.execute_script(f"return bodymarkViewer.screenOf('{name}')")
    canvas = browser.find_element(By.CSS_SELECTOR, "#bm-view canvas")
    r = canvas.rect
    ActionChains(browser).move_to_element_with_offset(
        canvas, int(s["x"] - r["x"] - r["width"] / 2), int(s["y"] - r["y"] - r["height"] / 2)
    ).click_and_hold().move_by_offset(25, 40).move_by_offset(5, 5).release().perform()
    after = next(lm for lm in browser.execute_script("return bodymarkViewer.landmarks()")
                 if lm["name"] == name)
    assert after["edited"] and after["position"] != before["position"]
    # delete another one, then save
    ActionChains(browser).move_to_element_with_offset(canvas, 0, 0).perform()
    browser.find_element(By.ID, "bm-save").click()
    saved = browser.downloads / f"{body.stem}.landmarks.json"
    for _ in range(100):
        if saved.exists():
            break
        time.sleep(0.05)
    doc = json.loads(saved.read_text())
    got = {lm["name"]: lm for lm in doc["landmarks"]}
    assert got[name]["edited"] is True and got[name]["position"] == after["position"]
    assert sum(lm["edited"] for lm in doc["landmarks"]) == 1
    moved = np.array(got[name]["position"])
    assert np.linalg.norm(moved - np.array(before["position"])) > 0.01  # metres
    v, f = bodymark.read_mesh(body)
    assert distance_to_surface(moved, v, f) < 1e-5
    assert np.linalg.norm(v[got[name]["vertex"]] - moved) < 0.02
    assert doc["mesh"] == json.loads(pred.read_text())["mesh"]
    # bodymark reads it as a dataset's landmarks: eval scores the original against it
    data = tmp_path / "data"
    data.mkdir()
    shutil.copy(body, data / body.name)
    shutil.copy(saved, data / saved.name)
    preds = tmp_path / "preds"
    preds.mkdir()
    shutil.copy(pred, preds / f"{body.stem}.landmarks.json")
    rep = tmp_path / "rep"
    run(cli, "eval", "--truth", str(data), "--pred", str(preds), "--report", str(rep), "-q")
    report = json.loads((rep / "report.json").read_text())
    errs = {lm["name"]: lm for lm in report["models"][0]["per_sample"][0]["landmarks"]}
    assert errs[name]["error"]["euclidean"] > 0.01 and errs["head_top"]["error"]["euclidean"] == 0
    # and `bodymark train` takes it as it is
    model = tmp_path / "m.bmm"
    run(cli, "train", "--method", "template-nn", "--data", str(data), "-o", str(model), "-q")
    assert model.stat().st_size > 1000


def test_add_and_delete(browser, page):
    _, _, out = page
    open_page(browser, out)
    canvas = browser.find_element(By.CSS_SELECTOR, "#bm-view canvas")
    names = lambda: [lm["name"] for lm in browser.execute_script("return bodymarkViewer.landmarks()")]  # noqa: E731
    # select a landmark by clicking it, then delete it
    before_delete = next(lm for lm in browser.execute_script("return bodymarkViewer.landmarks()")
                         if lm["name"] == "chin")
    s = browser.execute_script("return bodymarkViewer.screenOf('chin')")
    r = canvas.rect
    ActionChains(browser).move_to_element_with_offset(
        canvas, int(s["x"] - r["x"] - r["width"] / 2), int(s["y"] - r["y"] - r["height"] / 2)
    ).click().perform()
    browser.find_element(By.ID, "bm-delete").click()
    assert "chin" not in names()
    assert not browser.find_elements(By.CSS_SELECTOR, '.bm-lm[data-name="chin"]')
    # now chin can be added back: choose it, click Add, click the body's middle
    browser.find_element(By.CSS_SELECTOR, '#bm-add-name option[value="chin"]').click()
    browser.find_element(By.ID, "bm-add").click()
    ActionChains(browser).move_to_element_with_offset(canvas, 0, -40).click().perform()
    assert "chin" in names()
    added = next(lm for lm in browser.execute_script("return bodymarkViewer.landmarks()")
                 if lm["name"] == "chin")
    assert added["edited"] and added["vertex"] is not None
    # undo takes back the addition, then the deletion
    browser.find_element(By.ID, "bm-undo").click()
    assert "chin" not in names()
    ActionChains(browser).key_down(Keys.CONTROL).send_keys("z").key_up(Keys.CONTROL).perform()
    assert "chin" in names()
    back = next(lm for lm in browser.execute_script("return bodymarkViewer.landmarks()")
                if lm["name"] == "chin")
    assert back["edited"] is False and back["position"] == before_delete["position"]
    assert browser.find_element(By.ID, "bm-undo").get_attribute("disabled")


def test_a_100k_vertex_scan_opens_and_a_decimated_one_keeps_every_landmark(browser, cli, tmp_path):
    d = tmp_path / "big"
    run(cli, "synth", "--count", "1", "--seed", "3", "-o", str(d), "-q")
    mesh = d / "big.ply"
    run(cli, "convert", str(d / "000000.ply"), str(mesh), "--vertices", "100000", "-q")
    v, f = bodymark.read_mesh(mesh)
    assert len(v) >= 95000, len(v)
    truth = d / "000000.landmarks.json"
    n_truth = len(json.loads(truth.read_text())["landmarks"])
    out = tmp_path / "big.html"
    run(cli, "view", str(mesh), "--landmarks", str(truth), "-o", str(out), "-q")
    size = out.stat().st_size
    assert size < 15e6, size
    seconds = open_page(browser, out)
    assert drawn_pixels(browser) > 20000
    assert len(browser.find_elements(By.CSS_SELECTOR, ".bm-lm")) == n_truth
    print(f"{len(v)}-vertex page: {size / 1e6:.1f} MB, ready in {seconds:.2f} s")
    small = tmp_path / "small.html"
    run(cli, "view", str(mesh), "--landmarks", str(truth), "-o", str(small),
        "--display-faces", "40000", "-q")
    assert '"decimated":true' in small.read_text() and small.stat().st_size < size / 3
    open_page(browser, small)
    assert len(browser.find_elements(By.CSS_SELECTOR, ".bm-lm")) == n_truth
    # a landmark moved on the decimated display lands on a vertex of the full mesh
    s = browser.execute_script("return bodymarkViewer.screenOf('navel')")
    canvas = browser.find_element(By.CSS_SELECTOR, "#bm-view canvas")
    r = canvas.rect
    ActionChains(browser).move_to_element_with_offset(
        canvas, int(s["x"] - r["x"] - r["width"] / 2), int(s["y"] - r["y"] - r["height"] / 2)
    ).click_and_hold().move_by_offset(20, 30).release().perform()
    lm = next(x for x in browser.execute_script("return bodymarkViewer.landmarks()")
              if x["name"] == "navel")
    assert lm["edited"] and np.abs(v[lm["vertex"]] - np.array(lm["position"])).max() < 1e-12


def test_a_dataset_index_sorts_worst_first(browser, cli, bodies, tmp_path):
    preds = tmp_path / "preds"
    run(cli, "detect", str(bodies), "--out", str(preds), "-q")
    rep = tmp_path / "rep"
    run(cli, "eval", "--truth", str(bodies), "--pred", str(preds), "--report", str(rep), "-q")
    out = tmp_path / "pages"
    run(cli, "view", str(bodies), "--pred", str(preds), "--report", str(rep), "-o", str(out), "-q")
    for i in range(4):
        assert (out / f"00000{i}.html").exists() and (out / f"00000{i}.png").exists()
    open_index = (out / "index.html").as_uri()
    browser.get(open_index)
    cards = browser.find_elements(By.CSS_SELECTOR, ".card")
    errs = [float(c.get_attribute("data-error")) for c in cards]
    assert len(cards) == 4 and errs == sorted(errs, reverse=True) and errs[-1] > 0
    worst = cards[0].get_attribute("data-stem")
    cards[0].click()
    wait_ready(browser, time.perf_counter())
    assert browser.current_url.endswith(f"/{worst}.html")
    assert browser.find_elements(By.CSS_SELECTOR, ".bm-truth")


def test_the_python_view_is_the_cli_page(browser, cli, bodies, tmp_path):
    body = bodies / "000001.ply"
    v, f = bodymark.read_mesh(body)
    doc = bodymark.detect(v, f, name=body.name)
    parts = bodymark.segment(v, f, name=body.name)
    out = tmp_path / "py.html"
    page = bodymark.view(v, f, landmarks=doc, parts=parts, name=body.name, path=out)
    assert out.read_text(encoding="utf-8") == page
    with pytest.raises(FileExistsError):
        bodymark.view(v, f, name=body.name, path=out)
    lm = tmp_path / "l.json"
    lm.write_text(json.dumps(doc))
    pp = tmp_path / "p.parts.json"
    run(cli, "segment", str(body), "-o", str(pp), "-q")
    cli_page = tmp_path / "cli.html"
    run(cli, "view", str(body), "--landmarks", str(lm), "--parts", str(pp), "-o", str(cli_page), "-q")
    # the same page: the same data (the body frame to 1e-9, see test_fit_agrees_with_the_cli)
    def data_of(html):
        a = html.index('id="bm-data">') + len('id="bm-data">')
        return json.loads(html[a:html.index("</script>", a)])
    from test_bodymark import assert_same
    assert_same(data_of(cli_page.read_text(encoding="utf-8")), data_of(page))
    strip = lambda h: h[: h.index('id="bm-data">')] + h[h.index("</script>", h.index('id="bm-data">')):]  # noqa: E731
    assert strip(cli_page.read_text(encoding="utf-8")) == strip(page)
    open_page(browser, out)
    assert len(browser.find_elements(By.CSS_SELECTOR, ".bm-lm")) == len(doc["landmarks"])
    with pytest.raises(ValueError, match="landmarks"):
        bodymark.view(v, f, landmarks=42)
