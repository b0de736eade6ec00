//! Fuzz everything after reading: format detection, any reader, topology, orientation
//! guesses, repair, and a round trip through the PLY writer.
#![no_main]

use bodymark_mesh::io::{encode, read_bytes, Format};
use bodymark_mesh::repair::{repair, RepairOptions};
use bodymark_mesh::topology::Topology;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let format = Format::sniff(data).unwrap_or(Format::Obj);
    let Ok((mesh, _)) = read_bytes(data, format, Path::new("fuzz")) else {
        return;
    };
    let _ = Topology::new(&mesh).summary();
    let _ = bodymark_mesh::orient::guess_frame(&mesh);
    let ply = encode(&mesh, Format::Ply).expect("a valid mesh encodes");
    let (back, _) = read_bytes(&ply, Format::Ply, Path::new("fuzz.ply")).expect("round trip");
    assert_eq!(back, mesh);
    if let Ok((fixed, report)) = repair(mesh, &RepairOptions::default()) {
        fixed.validate().expect("repair returns a valid mesh");
        assert_eq!(report.vertex_map.len(), fixed.vertex_count());
        assert!(Topology::new(&fixed).non_manifold_edges().is_empty());
    }
});
