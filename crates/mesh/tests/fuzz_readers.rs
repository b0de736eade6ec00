//! Stable-Rust stand-in for the cargo-fuzz targets in `fuzz/`: random bytes and mutated valid
//! files (bit flips, byte edits, truncations, splices, duplicated and deleted lines, numbers
//! replaced by extreme values) fed to every reader and to the repair pipeline. Every case must
//! return `Ok` with a valid mesh or an `Err` — never panic, never hang. Seeded: failures
//! reproduce.

use bodymark_mesh::io::{self, Encoding, Format, PlyExtras};
use bodymark_mesh::repair::{repair, RepairOptions};
use bodymark_mesh::topology::Topology;
use bodymark_mesh::{shapes, Mesh};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// Valid files of every format and encoding to mutate.
fn seeds() -> Vec<(Format, Vec<u8>)> {
    let mut m = shapes::icosphere(1.0, 1);
    let n = m.vertex_count();
    m.colors = Some((0..n).map(|i| [i as u8, 3, 200]).collect());
    m.labels = Some((0..n as i32).collect());
    m.normals = Some(m.vertex_normals());
    let heat: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut out = Vec::new();
    for encoding in [
        Encoding::Ascii,
        Encoding::BinaryLittleEndian,
        Encoding::BinaryBigEndian,
    ] {
        for double_precision in [true, false] {
            let extras = PlyExtras {
                encoding,
                double_precision,
                scalars: vec![("heat", &heat)],
                ..Default::default()
            };
            out.push((Format::Ply, io::encode_ply(&m, &extras).unwrap()));
        }
    }
    out.push((Format::Obj, io::encode(&m, Format::Obj).unwrap()));
    out.push((
        Format::Obj,
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -1 -2 -3\n"
            .to_vec(),
    ));
    out.push((Format::Off, io::encode(&m, Format::Off).unwrap()));
    out.push((
        Format::Off,
        b"NOFF\n# c\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n".to_vec(),
    ));
    out.push((Format::Stl, io::encode(&m, Format::Stl).unwrap()));
    out.push((Format::Stl, io::encode_stl_ascii(&m).unwrap()));
    out
}

const EXTREMES: [&[u8]; 12] = [
    b"nan",
    b"-inf",
    b"1e309",
    b"-0",
    b"4294967295",
    b"4294967296",
    b"-2147483649",
    b"99999999999999999999",
    b"0x10",
    b"",
    b"1e-320",
    b"-1",
];

fn mutate(rng: &mut ChaCha8Rng, data: &[u8]) -> Vec<u8> {
    let mut d = data.to_vec();
    let edits = if rng.random_bool(0.6) {
        1
    } else {
        rng.random_range(2..5)
    };
    for _ in 0..edits {
        if d.is_empty() {
            d.push(rng.random());
            continue;
        }
        let i = rng.random_range(0..d.len());
        match rng.random_range(0..8) {
            0 => d[i] ^= 1 << rng.random_range(0..8),
            1 => d[i] = rng.random(),
            2 => d.truncate(i),
            3 => {
                let j = rng.random_range(0..d.len());
                let (a, b) = (i.min(j), i.max(j));
                let chunk = d[a..b.min(a + 64)].to_vec();
                let at = rng.random_range(0..=d.len());
                d.splice(at..at, chunk);
            }
            4 => {
                let len = rng.random_range(0..16).min(d.len() - i);
                d.drain(i..i + len);
            }
            5 => {
                // Replace the token at i by an extreme value.
                let start = d[..i]
                    .iter()
                    .rposition(|c| c.is_ascii_whitespace())
                    .map_or(0, |p| p + 1);
                let end = d[i..]
                    .iter()
                    .position(|c| c.is_ascii_whitespace())
                    .map_or(d.len(), |p| i + p);
                let e = EXTREMES[rng.random_range(0..EXTREMES.len())];
                d.splice(start..end, e.iter().copied());
            }
            6 => {
                // Duplicate or delete a whole line.
                let start = d[..i]
                    .iter()
                    .rposition(|&c| c == b'\n')
                    .map_or(0, |p| p + 1);
                let end = d[i..]
                    .iter()
                    .position(|&c| c == b'\n')
                    .map_or(d.len(), |p| i + p + 1);
                if rng.random() {
                    let line = d[start..end].to_vec();
                    d.splice(end..end, line);
                } else {
                    d.drain(start..end);
                }
            }
            _ => {
                // Overwrite 4 bytes with an extreme little-endian integer (binary counts).
                let v: u32 = [0, 1, u32::MAX, 0x8000_0000, 3, 255][rng.random_range(0..6)];
                for (k, b) in v.to_le_bytes().iter().enumerate() {
                    if i + k < d.len() {
                        d[i + k] = *b;
                    }
                }
            }
        }
    }
    d
}

/// Read, and when that works check the result and push it through topology and repair.
fn exercise(format: Format, data: &[u8]) {
    let origin = Path::new("fuzz-case");
    let _ = Format::sniff(data);
    if let Ok((mesh, info)) = io::read_bytes(data, format, origin) {
        mesh.validate().expect("readers return valid meshes");
        assert!(!mesh.faces.is_empty());
        assert_eq!(info.triangles, mesh.face_count());
        pipeline(mesh);
    }
}

fn pipeline(mesh: Mesh) {
    if mesh.vertex_count() > 5000 {
        return; // keep the test fast; the fuzz target has no such limit
    }
    let t = Topology::new(&mesh);
    let _ = t.summary();
    let _ = bodymark_mesh::orient::guess_frame(&mesh);
    if let Ok((fixed, report)) = repair(mesh, &RepairOptions::default()) {
        fixed.validate().expect("repair returns a valid mesh");
        assert_eq!(report.vertex_map.len(), fixed.vertex_count());
        let t = Topology::new(&fixed);
        assert!(
            t.non_manifold_edges().is_empty(),
            "repair leaves no non-manifold edge"
        );
    }
}

fn run_cases(
    name: &str,
    seed: u64,
    cases: usize,
    mut make: impl FnMut(&mut ChaCha8Rng) -> (Format, Vec<u8>),
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for case in 0..cases {
        let (format, data) = make(&mut rng);
        let r = catch_unwind(AssertUnwindSafe(|| exercise(format, &data)));
        if r.is_err() {
            let path =
                std::env::temp_dir().join(format!("bodymark-{name}-{case}.{}", format.extension()));
            let _ = std::fs::write(&path, &data);
            panic!(
                "{name}: case {case} panicked; input saved to {}",
                path.display()
            );
        }
    }
}

#[test]
fn mutated_valid_files_never_panic() {
    let seeds = seeds();
    run_cases("mutated", 1, 10_000, |rng| {
        let (format, data) = &seeds[rng.random_range(0..seeds.len())];
        // Sometimes read with the wrong reader.
        let format = if rng.random_range(0..10) == 0 {
            [Format::Ply, Format::Obj, Format::Off, Format::Stl][rng.random_range(0..4)]
        } else {
            *format
        };
        (format, mutate(rng, data))
    });
}

#[test]
fn random_bytes_never_panic() {
    run_cases("random", 2, 4000, |rng| {
        let len = rng.random_range(0..400);
        let mut data: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        // Give the readers a chance past their magic words.
        const PREFIXES: [&[u8]; 5] = [
            b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
            b"OFF\n",
            b"solid x\nfacet normal 0 0 1\nouter loop\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf ",
            b"",
        ];
        let prefix = PREFIXES[rng.random_range(0..PREFIXES.len())];
        data.splice(0..0, prefix.iter().copied());
        let format = [Format::Ply, Format::Obj, Format::Off, Format::Stl][rng.random_range(0..4)];
        (format, data)
    });
}
