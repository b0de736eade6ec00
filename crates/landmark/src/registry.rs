//! The registry of landmarking methods behind `--method`.

use crate::{Error, Landmarker, ModelFile, Result, TrainOptions};
use bodymark_data::dataset::Dataset;

/// Trains a landmarker on a dataset.
pub type TrainFn = fn(&Dataset, &TrainOptions) -> Result<Box<dyn Landmarker>>;
/// Loads a landmarker from a model file.
pub type LoadFn = fn(&ModelFile) -> Result<Box<dyn Landmarker>>;
/// Makes the built-in landmarker.
pub type BuiltinFn = fn() -> Result<Box<dyn Landmarker>>;

/// A landmarking method: how to train it, load it and (optionally) get its built-in model.
pub struct Method {
    /// The `--method` name.
    pub name: &'static str,
    /// One line for `--help` and `bodymark methods`.
    pub summary: &'static str,
    /// Train on a dataset (`None` for rule-based methods that need no training).
    pub train: Option<TrainFn>,
    /// Load a model file written by this method.
    pub load: LoadFn,
    /// The model built into the binary, if any (also used for rule-based methods).
    pub builtin: Option<BuiltinFn>,
}

/// Every registered method, in the order `--help` lists them.
pub static METHODS: &[Method] = &[
    crate::phds::PHDS,
    crate::baselines::RANDOM_VERTEX,
    crate::baselines::TEMPLATE_NN,
    crate::scan::SCAN,
    crate::heatkp::HEATKP,
    crate::mrf::MRF,
    crate::kcca::KCCA,
];

/// The names of all methods, comma-separated, for messages.
pub fn method_names() -> String {
    METHODS
        .iter()
        .map(|m| m.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Look a method up by name.
///
/// # Errors
/// [`Error::UnknownMethod`] listing the available ones.
pub fn method(name: &str) -> Result<&'static Method> {
    METHODS
        .iter()
        .find(|m| m.name == name)
        .ok_or_else(|| Error::UnknownMethod(name.to_string(), method_names()))
}

/// Load any model file, dispatching on the method named in its header.
///
/// # Errors
/// [`Error::UnknownMethod`] or the method's own load errors.
pub fn load_model(model: &ModelFile) -> Result<Box<dyn Landmarker>> {
    (method(&model.header.method)?.load)(model)
}
