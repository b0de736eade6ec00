//! Fuzz the Obj reader: any bytes must give a valid mesh or an error, never a panic.
#![no_main]

use bodymark_mesh::io::{read_bytes, Format};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok((mesh, info)) = read_bytes(data, Format::Obj, Path::new("fuzz.obj")) {
        mesh.validate().expect("readers return valid meshes");
        assert_eq!(info.triangles, mesh.face_count());
    }
});
