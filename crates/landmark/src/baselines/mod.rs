//! The baselines every method must beat, behind the same [`Landmarker`] interface:
//!
//! * [`random_vertex`] (`random-vertex`) – a seeded random vertex per landmark;
//! * [`template_nn`] (`template-nn`) – a labelled template aligned rigidly by principal axes,
//!   then the nearest surface point per landmark.
//!
//! A report always shows them beside a real method, so one can see where it stands against
//! trivial ones.

mod frame;
pub mod random_vertex;
pub mod template_nn;

pub use random_vertex::RandomVertex;
pub use template_nn::{TemplateNn, TemplateSettings};

use crate::{Landmarker, Method, Result};

/// The `random-vertex` entry of the method registry (built-in: all 44 landmarks, seed 0).
pub const RANDOM_VERTEX: Method = Method {
    name: random_vertex::NAME,
    summary: "baseline: a seeded random surface vertex per landmark",
    train: Some(|ds, o| Ok(Box::new(RandomVertex::train(ds, o)?) as Box<dyn Landmarker>)),
    load: |m| Ok(Box::new(RandomVertex::from_model(m)?) as Box<dyn Landmarker>),
    builtin: Some(builtin_random_vertex),
};

/// The `template-nn` entry of the method registry.
pub const TEMPLATE_NN: Method = Method {
    name: template_nn::NAME,
    summary: "baseline: template aligned by principal axes, nearest surface point",
    train: Some(|ds, o| Ok(Box::new(TemplateNn::train(ds, o)?) as Box<dyn Landmarker>)),
    load: |m| Ok(Box::new(TemplateNn::from_model(m)?) as Box<dyn Landmarker>),
    builtin: None,
};

fn builtin_random_vertex() -> Result<Box<dyn Landmarker>> {
    let all = bodymark_data::catalog::LANDMARKS
        .iter()
        .map(|d| d.name)
        .collect();
    Ok(Box::new(RandomVertex::new(all, 0)))
}
