//! `bodymark._bodymark`: the native module of the `bodymark` Python package.
//!
//! Arrays cross the boundary as little-endian bytes (`ndarray.tobytes()` one way,
//! `numpy.frombuffer` the other), documents as the JSON text the CLI writes; the Python layer
//! (`python/bodymark/__init__.py`) checks shapes and dtypes, converts, and parses the JSON, so
//! that this module needs only the stable ABI (abi3) and no numpy headers. Every call copies
//! its input, then releases the GIL for the work. Errors become `bodymark.BodymarkError` with
//! the CLI's message; a panic becomes pyo3's `PanicException`, never a crash.

use bodymark_api::measure::On;
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::{DVec3, Mesh, Units};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::{Path, PathBuf};
use std::str::FromStr;

create_exception!(
    _bodymark,
    BodymarkError,
    PyException,
    "A bodymark command failed: the message is the one the CLI prints."
);

/// A processing error as a `BodymarkError` with the message the CLI prints (the error and
/// its causes, one per line).
fn err(e: anyhow::Error) -> PyErr {
    BodymarkError::new_err(bodymark_api::error_lines(&e).join("\n"))
}

/// Vertices from `n × 3` float64 bytes and faces from `m × 3` int64 bytes, checked.
fn mesh_from(vertices: &[u8], faces: &[u8]) -> PyResult<Mesh> {
    if vertices.len() % 24 != 0 || faces.len() % 24 != 0 {
        return Err(PyValueError::new_err(format!(
            "vertices ({} bytes) and faces ({} bytes) must be whole rows of 3 float64 / 3 int64",
            vertices.len(),
            faces.len()
        )));
    }
    let p: Vec<f64> = vertices
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    let f: Vec<i64> = faces
        .chunks_exact(8)
        .map(|b| i64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    let n = p.len() / 3;
    let positions: Vec<DVec3> = p
        .chunks_exact(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect();
    let mut tris = Vec::with_capacity(f.len() / 3);
    for (i, c) in f.chunks_exact(3).enumerate() {
        let mut t = [0u32; 3];
        for k in 0..3 {
            if c[k] < 0 || c[k] as u64 >= n as u64 {
                return Err(PyValueError::new_err(format!(
                    "faces[{i}] = {c:?}: index {} is out of range for {n} vertices",
                    c[k]
                )));
            }
            t[k] = c[k] as u32;
        }
        tris.push(t);
    }
    Mesh::new(positions, tris).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Units from their name (`m`, `cm`, `mm`, `in`, `unknown`), or `None`.
fn units_of(u: Option<&str>) -> PyResult<Option<Units>> {
    u.map(|s| Units::from_str(s).map_err(|e| PyValueError::new_err(format!("units: {e}"))))
        .transpose()
}

/// A landmark document from its JSON text, checked; `label` names it in messages.
fn landmarks_of(
    json: Option<&str>,
    path: Option<&str>,
) -> PyResult<Option<(LandmarkFile, String)>> {
    if let Some(p) = path {
        let lf = LandmarkFile::read(Path::new(p)).map_err(|e| err(e.into()))?;
        return Ok(Some((lf, p.to_string())));
    }
    let Some(text) = json else { return Ok(None) };
    let lf: LandmarkFile = serde_json::from_str(text)
        .map_err(|e| PyValueError::new_err(format!("landmarks: not a landmarks document: {e}")))?;
    lf.check(Path::new("landmarks"))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(Some((lf, "the landmarks".to_string())))
}

fn f64_bytes<'py>(py: Python<'py>, v: &[DVec3]) -> Bound<'py, PyBytes> {
    let flat: Vec<u8> = v
        .iter()
        .flat_map(|p| p.to_array())
        .flat_map(f64::to_le_bytes)
        .collect();
    PyBytes::new(py, &flat)
}

fn i64_bytes<'py>(py: Python<'py>, f: &[[u32; 3]]) -> Bound<'py, PyBytes> {
    let flat: Vec<u8> = f
        .iter()
        .flat_map(|t| t.map(i64::from))
        .flat_map(i64::to_le_bytes)
        .collect();
    PyBytes::new(py, &flat)
}

/// Read a mesh file: `(vertex bytes, face bytes)` as float64 and int64 rows of 3. A point
/// cloud (`.xyz`, `.pts`, `.pcd`, a PLY of vertices) gives the surface made from it.
#[pyfunction]
fn read_mesh<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<(Bound<'py, PyBytes>, Bound<'py, PyBytes>)> {
    let mesh = py
        .detach(|| bodymark_api::scan::read(&path).map(|s| s.mesh))
        .map_err(err)?;
    Ok((f64_bytes(py, &mesh.positions), i64_bytes(py, &mesh.faces)))
}

/// Landmarks of a mesh: the JSON text of the `.landmarks.json` document `bodymark detect`
/// writes.
#[pyfunction]
#[pyo3(signature = (vertices, faces, name, method=None, model=None, landmarks=None, units=None))]
#[allow(clippy::too_many_arguments)]
fn detect(
    py: Python<'_>,
    vertices: &[u8],
    faces: &[u8],
    name: &str,
    method: Option<&str>,
    model: Option<PathBuf>,
    landmarks: Option<&str>,
    units: Option<&str>,
) -> PyResult<String> {
    let mesh = mesh_from(vertices, faces)?;
    let units = units_of(units)?.unwrap_or(Units::Unknown);
    let only = landmarks
        .map(bodymark_data::catalog::landmark_set)
        .transpose()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.detach(|| {
        let chosen = bodymark_api::choose(model.as_deref(), method)?;
        let file = bodymark_api::detect(&mesh, name, name, &chosen, only.as_deref(), units, None)?;
        Ok(serde_json::to_string(&file)?)
    })
    .map_err(err)
}

/// Parts and body frame: `(parts document JSON, frame document JSON)`.
#[pyfunction]
#[pyo3(signature = (vertices, faces, name, parts8=false, model=None, refine=true))]
fn segment(
    py: Python<'_>,
    vertices: &[u8],
    faces: &[u8],
    name: &str,
    parts8: bool,
    model: Option<PathBuf>,
    refine: bool,
) -> PyResult<(String, String)> {
    let mesh = mesh_from(vertices, faces)?;
    py.detach(|| {
        let seg = bodymark_api::segment::load_segmenter(model.as_deref(), None, refine)?;
        let r = seg
            .segment(&mesh)
            .map_err(|e| anyhow::anyhow!("cannot segment {name}: {e}"))?;
        let parts = bodymark_api::segment::parts_file(&r, name, parts8);
        let frame = bodymark_api::segment::frame_json(&r, name);
        Ok((
            serde_json::to_string(&parts)?,
            serde_json::to_string(&frame)?,
        ))
    })
    .map_err(err)
}

/// The mesh moved into its body frame: `(vertex bytes, frame document JSON)`.
#[pyfunction]
#[pyo3(signature = (vertices, faces, name, model=None, refine=true))]
fn align<'py>(
    py: Python<'py>,
    vertices: &[u8],
    faces: &[u8],
    name: &str,
    model: Option<PathBuf>,
    refine: bool,
) -> PyResult<(Bound<'py, PyBytes>, String)> {
    let mesh = mesh_from(vertices, faces)?;
    let (aligned, frame) = py
        .detach(|| -> anyhow::Result<(Mesh, String)> {
            let seg = bodymark_api::segment::load_segmenter(model.as_deref(), None, refine)?;
            let r = seg
                .segment(&mesh)
                .map_err(|e| anyhow::anyhow!("cannot align {name}: {e}"))?;
            let frame = bodymark_api::segment::frame_json(&r, name);
            Ok((
                bodymark_api::segment::aligned(&mesh, &r),
                serde_json::to_string(&frame)?,
            ))
        })
        .map_err(err)?;
    Ok((f64_bytes(py, &aligned.positions), frame))
}

/// The measurement sheet: the JSON text of the `.measurements.json` document.
#[pyfunction]
#[pyo3(signature = (vertices, faces, name, units=None, landmarks_json=None, landmarks_path=None, only=None, on="scan", keep_noise=false))]
#[allow(clippy::too_many_arguments)]
fn measure(
    py: Python<'_>,
    vertices: &[u8],
    faces: &[u8],
    name: &str,
    units: Option<&str>,
    landmarks_json: Option<&str>,
    landmarks_path: Option<&str>,
    only: Option<Vec<String>>,
    on: &str,
    keep_noise: bool,
) -> PyResult<String> {
    let mesh = mesh_from(vertices, faces)?;
    let units = units_of(units)?;
    let lms = landmarks_of(landmarks_json, landmarks_path)?;
    if let Some(o) = &only {
        bodymark_api::measure::check_names(o).map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    let on = match on {
        "scan" => On::Scan,
        "fitted" => On::Fitted,
        "combined" => On::Combined,
        other => {
            return Err(PyValueError::new_err(format!(
                "on must be 'scan', 'fitted' or 'combined'; got '{other}'"
            )))
        }
    };
    py.detach(|| {
        let m = bodymark_api::measure::measure(
            &mesh,
            name,
            name,
            lms.as_ref().map(|(lf, l)| (lf, l.as_str())),
            units,
            only.as_deref(),
            on,
            !keep_noise,
        )?;
        Ok(serde_json::to_string(&m.file)?)
    })
    .map_err(err)
}

/// The body model fitted to a mesh: `(vertex bytes, face bytes, parameters document JSON)`.
#[pyfunction]
#[pyo3(signature = (vertices, faces, name, units=None, landmarks_json=None, landmarks_path=None, offsets=true))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn fit<'py>(
    py: Python<'py>,
    vertices: &[u8],
    faces: &[u8],
    name: &str,
    units: Option<&str>,
    landmarks_json: Option<&str>,
    landmarks_path: Option<&str>,
    offsets: bool,
) -> PyResult<(Bound<'py, PyBytes>, Bound<'py, PyBytes>, String)> {
    let mesh = mesh_from(vertices, faces)?;
    let units = units_of(units)?;
    let lms = landmarks_of(landmarks_json, landmarks_path)?;
    let (body, params) = py
        .detach(|| -> anyhow::Result<(Mesh, String)> {
            let fitter = bodymark_api::fit::fitter()?;
            let opts = bodymark_fit::FitOptions {
                offsets,
                ..Default::default()
            };
            let one = bodymark_api::fit::fit(
                fitter,
                &mesh,
                name,
                lms.as_ref().map(|(lf, l)| (lf, l.as_str())),
                units,
                &opts,
            )?;
            let params = bodymark_api::fit::params_json(fitter, &mesh, name, &one);
            Ok((one.fit.fitted.mesh, serde_json::to_string(&params)?))
        })
        .map_err(err)?;
    Ok((
        f64_bytes(py, &body.positions),
        i64_bytes(py, &body.faces),
        params,
    ))
}

/// A document of type `T` from its JSON text (`what` names it in messages).
fn doc_of<T: serde::de::DeserializeOwned>(json: Option<&str>, what: &str) -> PyResult<Option<T>> {
    json.map(|t| {
        serde_json::from_str(t)
            .map_err(|e| PyValueError::new_err(format!("{what}: not a {what} document: {e}")))
    })
    .transpose()
}

/// The viewer page of a mesh (`bodymark view`): one self-contained HTML document.
#[pyfunction]
#[pyo3(signature = (vertices, faces, name, landmarks=None, truth=None, parts=None, measurements=None, units=None, display_faces=400_000))]
#[allow(clippy::too_many_arguments)]
fn view(
    py: Python<'_>,
    vertices: &[u8],
    faces: &[u8],
    name: &str,
    landmarks: Option<&str>,
    truth: Option<&str>,
    parts: Option<&str>,
    measurements: Option<&str>,
    units: Option<&str>,
    display_faces: usize,
) -> PyResult<String> {
    let mesh = mesh_from(vertices, faces)?;
    let units = units_of(units)?;
    let side = bodymark_api::view::Sidecars {
        landmarks: doc_of(landmarks, "landmarks")?,
        truth: doc_of(truth, "truth")?,
        parts: doc_of(parts, "parts")?,
        measurements: doc_of(measurements, "measurements")?,
    };
    let stem = name.split('.').next().unwrap_or(name).to_string();
    let opts = bodymark_api::view::ViewOptions { display_faces };
    py.detach(|| bodymark_api::view::page(&mesh, name, &stem, name, &side, units, &opts))
        .map_err(err)
}

/// The meshes of a directory as the CLI's directory runs list them: `(path, output stem)`,
/// sorted, hidden files skipped, stems that two files share made whole file names.
#[pyfunction]
fn list_meshes(dir: PathBuf) -> PyResult<Vec<(String, String)>> {
    let listing = bodymark_data::dataset::list_meshes(&dir).map_err(|e| err(e.into()))?;
    Ok(listing
        .meshes
        .into_iter()
        .map(|m| (m.path.display().to_string(), m.output_stem))
        .collect())
}

/// The stem of a mesh file name (`scan.ply.gz` -> `scan`), or `None` if it is not a mesh.
#[pyfunction]
fn mesh_stem(name: &str) -> Option<String> {
    bodymark_data::dataset::mesh_stem(name).map(|(s, _)| s)
}

/// The landmark methods: JSON text of a list of `{name, summary, kind}`.
#[pyfunction]
fn methods() -> PyResult<String> {
    serde_json::to_string(&bodymark_api::methods()).map_err(|e| err(e.into()))
}

/// The landmark catalog: JSON text of a list of `{name, definition}`, and the named sets.
#[pyfunction]
fn catalog() -> PyResult<String> {
    use bodymark_data::catalog;
    let lms: Vec<serde_json::Value> = catalog::LANDMARKS
        .iter()
        .map(|d| serde_json::json!({"name": d.name, "definition": d.definition}))
        .collect();
    let mut sets = serde_json::Map::new();
    for s in catalog::SET_NAMES {
        let names = catalog::landmark_set(s).map_err(|e| err(e.into()))?;
        sets.insert(s.to_string(), serde_json::json!(names));
    }
    serde_json::to_string(&serde_json::json!({"landmarks": lms, "sets": sets}))
        .map_err(|e| err(e.into()))
}

/// The native module.
#[pymodule]
fn _bodymark(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", bodymark_api::VERSION)?;
    m.add("BodymarkError", m.py().get_type::<BodymarkError>())?;
    m.add_function(wrap_pyfunction!(read_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(detect, m)?)?;
    m.add_function(wrap_pyfunction!(segment, m)?)?;
    m.add_function(wrap_pyfunction!(align, m)?)?;
    m.add_function(wrap_pyfunction!(measure, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(methods, m)?)?;
    m.add_function(wrap_pyfunction!(view, m)?)?;
    m.add_function(wrap_pyfunction!(list_meshes, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_stem, m)?)?;
    m.add_function(wrap_pyfunction!(catalog, m)?)?;
    Ok(())
}
