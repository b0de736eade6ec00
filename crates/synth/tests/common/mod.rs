//! Shared test setup: the body model, loaded once per test binary, or `None` (the test then
//! skips) when the assets are missing and `BODYMARK_ASSETS` is unset.

#![allow(dead_code)]

use bodymark_synth::{AssetPaths, BodyModel};
use std::sync::OnceLock;

pub fn model() -> Option<&'static BodyModel> {
    static M: OnceLock<Option<BodyModel>> = OnceLock::new();
    M.get_or_init(|| {
        let a = AssetPaths::for_tests()?;
        Some(BodyModel::load(&a).expect("the body assets load"))
    })
    .as_ref()
}

pub fn assets() -> Option<AssetPaths> {
    AssetPaths::for_tests()
}
