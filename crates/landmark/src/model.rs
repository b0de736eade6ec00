//! The versioned model file every trained landmarker is saved as.
//!
//! Layout: the magic line `BODYMARK-MODEL\n`, a little-endian `u32` header length, the header
//! as JSON (readable with `head -c`), then the method's payload, gzip-compressed. The payload's
//! encoding belongs to the method (see [`encode_payload`] for the usual one).

use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8] = b"BODYMARK-MODEL\n";

/// The version of the container format written by this build.
pub const FORMAT_VERSION: u32 = 1;

/// What the model was trained on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TrainingSummary {
    /// Dataset name or directory.
    pub dataset: String,
    /// Number of training samples.
    pub samples: usize,
    /// Number of distinct subjects.
    pub subjects: usize,
    /// Training seed.
    pub seed: u64,
    /// Training wall time, seconds.
    #[serde(default)]
    pub seconds: f64,
}

/// The model file header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelHeader {
    /// Container format version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// Method name (`phds`, …).
    pub method: String,
    /// Version of the method's payload encoding (each method checks its own).
    pub method_version: u32,
    /// The landmarks the model places.
    pub landmarks: Vec<String>,
    /// What it was trained on.
    pub training: TrainingSummary,
    /// Feature and method settings, for the record.
    pub settings: serde_json::Value,
    /// The bodymark version that wrote it.
    pub bodymark_version: String,
}

/// A model: header plus method-specific payload bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFile {
    /// The header.
    pub header: ModelHeader,
    /// Uncompressed payload.
    pub payload: Vec<u8>,
}

impl ModelFile {
    /// A model for `method` with the given payload.
    pub fn new(
        method: &str,
        method_version: u32,
        landmarks: &[&str],
        training: TrainingSummary,
        settings: serde_json::Value,
        payload: Vec<u8>,
    ) -> ModelFile {
        ModelFile {
            header: ModelHeader {
                format_version: FORMAT_VERSION,
                method: method.to_string(),
                method_version,
                landmarks: landmarks.iter().map(|s| s.to_string()).collect(),
                training,
                settings,
                bodymark_version: env!("CARGO_PKG_VERSION").to_string(),
            },
            payload,
        }
    }

    /// A model for `method` whose header records `settings` (serialised to JSON): what every
    /// method's [`crate::Landmarker::to_model`] writes.
    ///
    /// # Errors
    /// [`Error::Other`] when the settings do not serialise.
    pub fn with_settings<S: serde::Serialize>(
        method: &str,
        method_version: u32,
        landmarks: &[&str],
        training: TrainingSummary,
        settings: &S,
        payload: Vec<u8>,
    ) -> Result<ModelFile> {
        let settings = serde_json::to_value(settings)
            .map_err(|e| Error::Other(format!("encoding settings: {e}")))?;
        Ok(ModelFile::new(
            method,
            method_version,
            landmarks,
            training,
            settings,
            payload,
        ))
    }

    /// Encode to bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = serde_json::to_vec(&self.header).expect("header serialises");
        let mut out = Vec::with_capacity(self.payload.len() / 2 + header.len() + 32);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        let mut gz = flate2::write::GzEncoder::new(out, flate2::Compression::new(6));
        gz.write_all(&self.payload).expect("writing to memory");
        gz.finish().expect("writing to memory")
    }

    /// Decode from bytes; `origin` names the source in errors.
    ///
    /// # Errors
    /// [`Error::Model`] when the bytes are not a model file, are truncated, or come from a newer
    /// container version.
    pub fn from_bytes(bytes: &[u8], origin: &Path) -> Result<ModelFile> {
        let err = |m: String| Error::Model {
            path: origin.to_path_buf(),
            message: m,
        };
        let rest = bytes.strip_prefix(MAGIC).ok_or_else(|| {
            err("not a bodymark model file (bad magic); train one with `bodymark train`".into())
        })?;
        if rest.len() < 4 {
            return Err(err("truncated model file".into()));
        }
        let n = u32::from_le_bytes(rest[..4].try_into().expect("4 bytes")) as usize;
        let rest = &rest[4..];
        if rest.len() < n {
            return Err(err("truncated model header".into()));
        }
        let header: ModelHeader = serde_json::from_slice(&rest[..n])
            .map_err(|e| err(format!("malformed model header: {e}")))?;
        if header.format_version > FORMAT_VERSION {
            return Err(err(format!(
                "model format version {} is newer than this bodymark ({}) understands; upgrade bodymark",
                header.format_version, FORMAT_VERSION
            )));
        }
        let mut payload = Vec::new();
        flate2::read::GzDecoder::new(&rest[n..])
            .read_to_end(&mut payload)
            .map_err(|e| err(format!("corrupt model payload: {e}")))?;
        Ok(ModelFile { header, payload })
    }

    /// Read a model file from disk.
    ///
    /// # Errors
    /// I/O or format errors naming the file.
    pub fn read(path: &Path) -> Result<ModelFile> {
        let bytes = std::fs::read(path).map_err(|e| Error::Model {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        ModelFile::from_bytes(&bytes, path)
    }

    /// Write a model file (refuses to replace an existing file unless `overwrite`).
    ///
    /// # Errors
    /// I/O errors naming the file.
    pub fn write(&self, path: &Path, overwrite: bool) -> Result<()> {
        Ok(bodymark_data::format::write_bytes(
            path,
            &self.to_bytes(),
            overwrite,
        )?)
    }

    /// Check that this model belongs to `method` and has a payload version it understands.
    ///
    /// # Errors
    /// [`Error::Model`] otherwise.
    pub fn expect_method(&self, method: &str, max_version: u32) -> Result<()> {
        if self.header.method != method {
            return Err(Error::Model {
                path: "<model>".into(),
                message: format!(
                    "this is a '{}' model, not a '{method}' model",
                    self.header.method
                ),
            });
        }
        if self.header.method_version > max_version {
            return Err(Error::Model {
                path: "<model>".into(),
                message: format!(
                    "'{method}' model version {} is newer than this bodymark supports ({max_version})",
                    self.header.method_version
                ),
            });
        }
        Ok(())
    }
}

/// Encode a payload with `postcard` (compact binary serde).
///
/// # Errors
/// When `value` cannot be serialised.
pub fn encode_payload<T: Serialize>(value: &T) -> Result<Vec<u8>> {
    postcard::to_allocvec(value).map_err(|e| Error::Other(format!("encoding model: {e}")))
}

/// Decode a payload written by [`encode_payload`].
///
/// # Errors
/// [`Error::Model`] when the payload does not decode.
pub fn decode_payload<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T> {
    postcard::from_bytes(bytes).map_err(|e| Error::Model {
        path: "<model>".into(),
        message: format!("corrupt or incompatible model payload: {e}"),
    })
}

/// A model embedded in the binary, decoded once per process into `cache` and cloned on each
/// call: what every method's built-in model (`builtin`) does. `name` labels the bytes in
/// errors (`<embedded NAME>`).
///
/// # Errors
/// [`Error::Model`] if the bytes do not decode (a build problem).
pub fn embedded<T: Clone + Send + Sync>(
    cache: &'static std::sync::OnceLock<std::result::Result<T, String>>,
    bytes: &[u8],
    name: &str,
    decode: fn(&ModelFile) -> Result<T>,
) -> Result<T> {
    let origin = format!("<embedded {name}>");
    let r = cache.get_or_init(|| {
        ModelFile::from_bytes(bytes, Path::new(&origin))
            .and_then(|m| decode(&m))
            .map_err(|e| e.to_string())
    });
    match r {
        Ok(m) => Ok(m.clone()),
        Err(message) => Err(Error::Model {
            path: origin.into(),
            message: message.clone(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let payload = encode_payload(&(vec![1.5f64, -2.0], "x".to_string())).unwrap();
        let m = ModelFile::new(
            "phds",
            3,
            &["knee_l"],
            TrainingSummary::default(),
            serde_json::json!({"tau": 0.05}),
            payload,
        );
        let bytes = m.to_bytes();
        let back = ModelFile::from_bytes(&bytes, Path::new("m.bmm")).unwrap();
        assert_eq!(back, m);
        let (v, s): (Vec<f64>, String) = decode_payload(&back.payload).unwrap();
        assert_eq!((v, s.as_str()), (vec![1.5, -2.0], "x"));
        back.expect_method("phds", 3).unwrap();
        assert!(back.expect_method("phds", 2).is_err());
        assert!(back.expect_method("kcca", 9).is_err());
        let e = ModelFile::from_bytes(b"hello", Path::new("m.bmm")).unwrap_err();
        assert!(e.to_string().contains("m.bmm: not a bodymark model"), "{e}");
        let e = ModelFile::from_bytes(&bytes[..bytes.len() - 6], Path::new("m")).unwrap_err();
        assert!(e.to_string().contains("corrupt"), "{e}");
    }
}
