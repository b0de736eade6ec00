//! Shared by the integration tests that need the CC0 body assets.

use bodymark_synth::{AssetPaths, BodyModel};

/// The body model from the assets (`BODYMARK_ASSETS`, set by `scripts/test.sh`, or the default
/// folder); `None`, with a note on stderr, when they are missing, so the test skips. Panics
/// when `BODYMARK_ASSETS` is set but the assets do not load (a broken set-up must not pass as
/// a skip).
pub fn body_model() -> Option<BodyModel> {
    let assets = match AssetPaths::discover(None) {
        Ok(a) => a,
        Err(e) => {
            assert!(
                std::env::var_os("BODYMARK_ASSETS").is_none(),
                "BODYMARK_ASSETS is set but the assets do not load: {e}"
            );
            eprintln!("skipping: body assets missing (run scripts/fetch-assets.sh)");
            return None;
        }
    };
    Some(BodyModel::load(&assets).expect("assets load"))
}
