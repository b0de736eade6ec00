"""The Python package against the CLI on the same meshes, and its input checks."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import bodymark
from conftest import run

# Wall-clock stage times differ from run to run; everything else must be the same.
TIMING_KEYS = {"timings", "timings_s"}


def assert_same(a, b, where="$", tol=1e-9):
    """Equal documents: same keys and lists, numbers within `tol`, timings ignored."""
    if isinstance(a, dict):
        assert isinstance(b, dict), f"{where}: dict vs {type(b).__name__}"
        ka, kb = set(a) - TIMING_KEYS, set(b) - TIMING_KEYS
        assert ka == kb, f"{where}: keys differ: {sorted(ka ^ kb)}"
        for k in ka:
            assert_same(a[k], b[k], f"{where}.{k}", tol)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{where}: lists differ in length"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]", tol)
    elif isinstance(a, float) or isinstance(b, float):
        assert abs(float(a) - float(b)) <= tol, f"{where}: {a} != {b}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def read_off(path: Path):
    """An OFF file parsed here, independently of bodymark's readers."""
    words = [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    assert words[0] == "OFF"
    nv, nf, _ = map(int, words[1].split())
    v = np.array([[float(x) for x in ln.split()] for ln in words[2 : 2 + nv]])
    f = np.array([[int(x) for x in ln.split()[1:4]] for ln in words[2 + nv : 2 + nv + nf]])
    return v, f


def test_read_mesh_matches_an_independent_reader(cli, body, tmp_path):
    off = tmp_path / "b.off"
    run(cli, "convert", str(body), str(off), "-q")
    v, f = bodymark.read_mesh(body)
    rv, rf = read_off(off)
    assert v.dtype == np.float64 and f.dtype == np.int64
    assert v.shape == rv.shape and f.shape == rf.shape
    assert np.abs(v - rv).max() < 1e-12
    assert (f == rf).all()


def test_detect_equals_the_cli(cli, body, tmp_path):
    out = tmp_path / "cli.landmarks.json"
    run(cli, "detect", str(body), "-o", str(out), "-q")
    want = json.loads(out.read_text())
    v, f = bodymark.read_mesh(body)
    got = bodymark.detect(v, f, name=body.name)
    assert len(got["landmarks"]) == 44
    assert_same(got, want)
    # and on another method, with a landmark subset and given units
    run(cli, "detect", str(body), "-o", str(out), "--force", "--method", "scan",
        "--landmarks", "seed8", "--units", "m", "-q")
    want = json.loads(out.read_text())
    got = bodymark.detect(v, f, method="scan", landmarks="seed8", units="m",
                          name=body.name)
    assert 0 < len(got["landmarks"]) <= 8 and got["units"] == "m"
    assert {lm["name"] for lm in got["landmarks"]} <= set(bodymark.catalog()["sets"]["seed8"])
    assert_same(got, want)


def test_detect_takes_every_accepted_dtype(body):
    v, f = bodymark.read_mesh(body)
    v32 = v.astype(np.float32)
    ref = bodymark.detect(v32.astype(np.float64), f)
    for vv, ff in [(v32, f.astype(np.int32)), (v32, f.astype(np.uint32)),
                   (np.asfortranarray(v32), f[:, ::-1][:, ::-1])]:
        assert_same(bodymark.detect(vv, ff), ref)


def test_mesh_objects_of_trimesh_and_open3d_shape(body):
    v, f = bodymark.read_mesh(body)

    class Trimeshish:  # trimesh.Trimesh: .vertices, .faces
        vertices, faces = v, f

    class Open3dish:  # open3d TriangleMesh: .vertices, .triangles (array-likes)
        vertices, triangles = v.tolist(), f.tolist()

    want = bodymark.detect(v, f)
    assert_same(bodymark.detect(Trimeshish()), want)
    assert_same(bodymark.detect(Open3dish()), want)
    with pytest.raises(ValueError, match="faces are missing"):
        bodymark.detect(v)


@pytest.mark.parametrize(
    "v, f, what",
    [
        (np.zeros((10, 2)), np.zeros((1, 3), np.int64), r"vertices must have shape \(n, 3\); got shape \(10, 2\)"),
        (np.zeros(30), np.zeros((1, 3), np.int64), r"got shape \(30,\)"),
        (np.zeros((10, 3)), np.zeros((2, 4), np.int64), r"faces must have shape \(m, 3\).*\(2, 4\)"),
        (np.zeros((10, 3), np.int64), np.zeros((1, 3), np.int64), r"float64 or float32; got dtype int64"),
        (np.zeros((10, 3)), np.zeros((1, 3)), r"int32, int64 or uint32; got dtype float64"),
        (np.zeros((10, 3)), np.array([[0, 1, 10]]), r"faces\[0\].*index 10 is out of range for 10 vertices"),
        (np.zeros((10, 3)), np.array([[0, -1, 2]]), r"index -1 is out of range"),
        (np.full((3, 3), np.nan), np.array([[0, 1, 2]]), r"(?i)finite|nan"),
    ],
)
def test_wrong_shapes_and_dtypes_raise_value_error(v, f, what):
    with pytest.raises(ValueError, match=what):
        bodymark.detect(v, f)


def test_failures_are_python_exceptions_with_the_cli_message(cli, tmp_path):
    bad = tmp_path / "bad.ply"
    bad.write_text("not a mesh\n")
    with pytest.raises(bodymark.BodymarkError, match=r"bad\.ply.*not a PLY file"):
        bodymark.read_mesh(bad)
    # a sphere is not a body: the detector's refusal, as the CLI says it
    t = np.linspace(0, np.pi, 20)[1:-1]
    p = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    v = np.array([[np.sin(a) * np.cos(b), np.sin(a) * np.sin(b), np.cos(a)] for a in t for b in p])
    v = np.vstack([v, [[0, 0, 1], [0, 0, -1]]])
    from_ring = []
    n = len(p)
    for i in range(len(t) - 1):
        for j in range(n):
            a, b = i * n + j, i * n + (j + 1) % n
            from_ring += [[a, a + n, b], [b, a + n, b + n]]
    top, bottom = len(v) - 2, len(v) - 1
    for j in range(n):
        from_ring += [[top, j, (j + 1) % n], [bottom, (len(t) - 1) * n + (j + 1) % n, (len(t) - 1) * n + j]]
    f = np.array(from_ring)
    with pytest.raises(bodymark.BodymarkError) as e:
        bodymark.fit(v, f, units="m")
    assert "not a body" in str(e.value) or "cannot fit" in str(e.value)
    with pytest.raises(bodymark.BodymarkError, match="unknown method"):
        bodymark.detect(v, f, method="no-such-method")
    with pytest.raises(ValueError, match="units"):
        bodymark.detect(v, f, units="furlongs")
    with pytest.raises(bodymark.BodymarkError, match="no-such.bmm"):
        bodymark.detect(v, f, model=tmp_path / "no-such.bmm")


def test_segment_and_align_equal_the_cli(cli, body, tmp_path):
    parts = tmp_path / "p.parts.json"
    frame = tmp_path / "f.json"
    run(cli, "segment", str(body), "-o", str(parts), "--frame", str(frame), "-q")
    v, f = bodymark.read_mesh(body)
    got = bodymark.segment(v, f, name=body.name)
    want = json.loads(parts.read_text())
    assert got["labels"].dtype == np.int32 and got["labels"].shape == (len(v),)
    assert got["parts"] == want["parts"] and len(got["parts"]) == 14
    assert (got["labels"] == np.array(want["labels"])).all()
    assert_same(got["frame"], json.loads(frame.read_text()))
    p8 = bodymark.segment(v, f, labels="parts8")
    assert len(p8["parts"]) == 8
    aligned = tmp_path / "a.off"
    run(cli, "align", str(body), "-o", str(aligned), "-q")
    av, frame_doc = bodymark.align(v, f, name=body.name)
    rv, _ = read_off(aligned)
    assert np.abs(av - rv).max() < 1e-9
    # in its frame the body stands on +Z and faces -Y
    assert np.ptp(av[:, 2]) > 1.5 * np.ptp(av[:, 1])
    assert frame_doc["mesh"] == body.name


def test_measure_equals_the_cli(cli, body, tmp_path):
    out = tmp_path / "m.measurements.json"
    run(cli, "measure", str(body), "-o", str(out), "--units", "m", "-q")
    v, f = bodymark.read_mesh(body)
    got = bodymark.measure(v, f, units="m", name=body.name)
    assert_same(got, json.loads(out.read_text()))
    # from given landmarks (a file, as the CLI's --landmarks) and only two measurements
    lm_file = tmp_path / "b.landmarks.json"
    lm_file.write_text(json.dumps(bodymark.detect(v, f, units="m")))
    run(cli, "measure", str(body), "-o", str(out), "--force", "--units", "m",
        "--landmarks", str(lm_file), "--only", "stature,hip_girth", "-q")
    two = bodymark.measure(v, f, units="m", landmarks=lm_file, only=["stature", "hip_girth"],
                           name=body.name)
    assert [m["name"] for m in two["measurements"]] == ["stature", "hip_girth"]
    assert_same(two, json.loads(out.read_text()))
    # the same landmarks given as a document: the same values
    as_doc = bodymark.measure(v, f, units="m", landmarks=json.loads(lm_file.read_text()),
                              only=["stature", "hip_girth"], name=body.name)
    assert_same(as_doc["measurements"], two["measurements"])
    assert 900 < two["measurements"][0]["value"] < 2200
    with pytest.raises(ValueError, match="unknown measurement"):
        bodymark.measure(v, f, units="m", only=["no_such_girth"])


def test_fit_agrees_with_the_cli(cli, body, tmp_path):
    """The fit is the CLI's exactly. The two binaries once read the embedded models' numbers 1 ulp
    apart (serde_json's float_roundtrip was in the CLI's dependency graph only), and the
    iterative fit carried that to millimetres; the feature is now the workspace's."""
    out = tmp_path / "fitted.off"
    params = tmp_path / "fit.json"
    run(cli, "fit", str(body), "-o", str(out), "--params", str(params), "--no-offsets", "-q")
    v, f = bodymark.read_mesh(body)
    bv, bf, got = bodymark.fit(v, f, offsets=False, name=body.name)
    rv, rf = read_off(out)
    want = json.loads(params.read_text())
    assert bv.shape == (13348, 3) and (bf == rf).all()
    assert np.abs(bv - rv).max() < 1e-12
    assert set(got) == set(want) and got["units"] == want["units"] == "m"
    for k in ("scan_to_body_median_mm", "body_to_scan_mean_mm"):
        assert abs(got["residuals"][k] - want["residuals"][k]) < 1e-9
    assert got["residuals"]["scan_to_body_median_mm"] < 5
    again, _, _ = bodymark.fit(v, f, offsets=False, name=body.name)
    assert np.array_equal(again, bv)


def test_measure_combined_agrees_with_the_cli(cli, body, tmp_path):
    """`on="combined"`: the scan with the fitted body's landmarks and parts. The fit inside is
    the CLI's exactly (see test_fit_agrees_with_the_cli), so are the tapes."""
    out = tmp_path / "c.measurements.json"
    run(cli, "measure", str(body), "--on", "combined", "-o", str(out), "--units", "m", "-q")
    want = json.loads(out.read_text())
    v, f = bodymark.read_mesh(body)
    got = bodymark.measure(v, f, units="m", on="combined", name=body.name)
    assert got["measured_on"] == want["measured_on"] == "scan, with the fitted body under its holes"
    a = {m["name"]: m["value"] for m in got["measurements"]}
    b = {m["name"]: m["value"] for m in want["measurements"]}
    assert set(a) == set(b)
    for n in ("stature", "hip_girth", "waist_girth", "thigh_girth_l"):
        assert abs(a[n] - b[n]) < 1e-9, (n, a[n], b[n])
    assert abs(got["deformed_cylinders"]["volume_l"] - a["body_volume"]) < 0.05 * a["body_volume"]
    with pytest.raises(ValueError, match="combined"):
        bodymark.measure(v, f, units="m", on="both")
    # the noise filter ran in both, and found the same spread of the scan against its fit
    assert abs(got["denoised"]["detail_rms_mm"] - want["denoised"]["detail_rms_mm"]) < 1e-9
    assert 0.0 <= got["denoised"]["detail_kept"] <= 1.0
    with pytest.raises(ValueError, match="keep_noise"):
        bodymark.measure(v, f, units="m", on="scan", keep_noise=True)


def test_methods_and_catalog():
    names = [m["name"] for m in bodymark.methods()]
    assert "phds" in names and "fit" in names
    cat = bodymark.catalog()
    assert len(cat["landmarks"]) == 44 and len(cat["sets"]["seed8"]) == 8
    assert bodymark.__version__.count(".") == 2


def test_the_gil_is_released_during_the_work(body):
    v, f = bodymark.read_mesh(body)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.002)

    th = threading.Thread(target=tick)
    th.start()
    time.sleep(0.05)
    t0 = time.perf_counter()
    bodymark.detect(v, f)
    t1 = time.perf_counter()
    stop.set()
    th.join()
    during = [t for t in ticks if t0 < t < t1]
    # a held GIL would leave the other thread no tick during the call
    assert t1 - t0 > 0.05
    assert len(during) >= 10, f"{len(during)} ticks in {t1 - t0:.2f} s"


def test_batch_helpers(body, tmp_path):
    from bodymark.batch import detect_file, finished, list_meshes, mesh_stem

    assert mesh_stem("scan.PLY.gz") == "scan" and mesh_stem("a.b.obj") == "a.b"
    assert mesh_stem(".ply") is None and mesh_stem("notes.txt") is None
    d = tmp_path / "in"
    d.mkdir()
    for n in ("b.stl", "a.ply", ".hidden.ply", "readme.md"):
        (d / n).write_text("x")
    assert [s for _, s in list_meshes(d)] == ["a", "b"]
    (d / "a.obj").write_text("x")  # two files of one stem: outputs named after the whole name
    assert sorted(s for _, s in list_meshes(d)) == ["a.obj", "a.ply", "b"]
    (d / "a.obj").unlink()
    out = tmp_path / "a.landmarks.json"
    with pytest.raises(bodymark.BodymarkError):
        detect_file(d / "a.ply", out)
    assert not out.exists() and not list(tmp_path.glob(".*.tmp"))
    assert not finished(out)
    detect_file(body, out)
    assert finished(out)
    v, f = bodymark.read_mesh(body)
    assert_same(json.loads(out.read_text()), bodymark.detect(v, f, name=body.name))
    out.write_text(out.read_text()[:100])
    assert not finished(out)
