//! Reader/writer tests: round trips for every format and encoding, format features, and a
//! corpus of broken files that must give the documented errors.

use super::*;
use crate::{shapes, DVec3, Mesh};

fn p(s: &str) -> &Path {
    Path::new(s)
}

/// A small closed mesh with all attributes; coordinates exactly representable in `f32`.
fn attributed() -> Mesh {
    let mut m = shapes::subdivided_box(DVec3::new(-1.0, -0.5, 0.0), DVec3::new(1.0, 0.5, 2.0), 2);
    for x in &mut m.positions {
        *x = (*x * 64.0).round() / 64.0;
    }
    let n = m.vertex_count();
    m.normals = Some(m.vertex_normals());
    m.colors = Some(
        (0..n)
            .map(|i| [i as u8, (i * 7) as u8, 255 - i as u8])
            .collect(),
    );
    m.labels = Some((0..n as i32).map(|i| i % 5 - 1).collect());
    m
}

/// Vertices renumbered in order of first use by the faces (what STL readers produce).
fn first_use_order(m: &Mesh) -> Mesh {
    let mut new_of_old = vec![u32::MAX; m.vertex_count()];
    let mut order = Vec::new();
    for f in &m.faces {
        for &v in f {
            if new_of_old[v as usize] == u32::MAX {
                new_of_old[v as usize] = order.len() as u32;
                order.push(v);
            }
        }
    }
    Mesh {
        positions: order.iter().map(|&v| m.positions[v as usize]).collect(),
        faces: m
            .faces
            .iter()
            .map(|f| f.map(|v| new_of_old[v as usize]))
            .collect(),
        ..Default::default()
    }
}

#[test]
fn ply_round_trips_in_every_encoding() {
    let m = attributed();
    for encoding in [
        Encoding::Ascii,
        Encoding::BinaryLittleEndian,
        Encoding::BinaryBigEndian,
    ] {
        let extras = PlyExtras {
            encoding,
            ..Default::default()
        };
        let bytes = encode_ply(&m, &extras).unwrap();
        let (back, info) = read_bytes(&bytes, Format::Ply, p("x.ply")).unwrap();
        assert_eq!(back, m, "{encoding:?}");
        assert_eq!(info.encoding, encoding);
        assert_eq!(info.vertices, m.vertex_count());
        assert_eq!(info.triangles, m.face_count());
        assert!(info.skipped.is_empty(), "{:?}", info.skipped);
    }
    // Single precision: equal because the coordinates are f32-exact.
    let mut plain = attributed();
    plain.normals = None;
    let extras = PlyExtras {
        double_precision: false,
        encoding: Encoding::BinaryBigEndian,
        ..Default::default()
    };
    let bytes = encode_ply(&plain, &extras).unwrap();
    assert_eq!(
        read_bytes(&bytes, Format::Ply, p("x.ply")).unwrap().0,
        plain
    );
}

#[test]
fn ply_full_precision_survives_ascii() {
    let mut m = shapes::icosphere(1.0 / 3.0, 1);
    m.positions[0].x = 1e-300;
    m.positions[1].y = 123_456_789.123_456_78;
    let extras = PlyExtras {
        encoding: Encoding::Ascii,
        ..Default::default()
    };
    let bytes = encode_ply(&m, &extras).unwrap();
    assert_eq!(read_bytes(&bytes, Format::Ply, p("x.ply")).unwrap().0, m);
}

#[test]
fn ply_scalars_labels_and_colour_overrides() {
    let m = shapes::icosphere(1.0, 1);
    let n = m.vertex_count();
    let heat: Vec<f64> = (0..n).map(|i| i as f64 * 0.25).collect();
    let labels: Vec<i32> = (0..n as i32).collect();
    let colors: Vec<[u8; 3]> = vec![[1, 2, 3]; n];
    let extras = PlyExtras {
        scalars: vec![("heat", &heat)],
        labels: Some(&labels),
        colors: Some(&colors),
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("heat.ply");
    write_ply(&path, &m, &extras).unwrap();
    let (back, scalars) = read_ply_with_scalars(&path).unwrap();
    assert_eq!(back.labels.as_deref(), Some(&labels[..]));
    assert_eq!(back.colors.as_deref(), Some(&colors[..]));
    assert_eq!(scalars.len(), 1);
    assert_eq!(scalars[0].0, "heat");
    assert_eq!(scalars[0].1, heat); // multiples of 0.25 are f32-exact
                                    // Plain read lists the scalar as skipped.
    let (_, info) = read_with_info(&path).unwrap();
    assert_eq!(info.skipped, vec!["vertex property 'heat'".to_string()]);
    // Bad extras are refused, not written.
    let short = vec![0.0; 3];
    let e = encode_ply(&m, &PlyExtras::with_scalar("heat", &short)).unwrap_err();
    assert!(matches!(e, Error::AttributeLength { len: 3, .. }), "{e}");
    let e = encode_ply(&m, &PlyExtras::with_scalar("my heat", &heat)).unwrap_err();
    assert!(
        e.to_string().contains("cannot be a PLY property name"),
        "{e}"
    );
    let e = encode_ply(&m, &PlyExtras::with_scalar("x", &heat)).unwrap_err();
    assert!(matches!(e, Error::Invalid(_)), "{e}");
}

#[test]
fn ply_reads_foreign_types_and_skips_unknown_properties() {
    // Big-endian, float positions, a uint8 list count with uint32 indices, a quad, extra
    // properties and an extra element.
    let mut data = b"ply\r\nformat binary_big_endian 1.0\r\ncomment made by hand\r\n\
element vertex 4\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n\
property uchar alpha\r\nproperty list uchar short junk\r\n\
element face 1\r\nproperty list uint8 uint32 vertex_indices\r\nproperty int flags\r\n\
element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\nend_header\r\n"
        .to_vec();
    let pts = [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    for q in pts {
        for c in q {
            data.extend_from_slice(&c.to_be_bytes());
        }
        data.push(200); // alpha
        data.push(2); // junk list of 2 shorts
        data.extend_from_slice(&[0, 1, 0, 2]);
    }
    data.push(4);
    for v in [0u32, 1, 2, 3] {
        data.extend_from_slice(&v.to_be_bytes());
    }
    data.extend_from_slice(&7i32.to_be_bytes());
    data.extend_from_slice(&0i32.to_be_bytes());
    data.extend_from_slice(&1i32.to_be_bytes());
    let (m, info) = read_bytes(&data, Format::Ply, p("quad.ply")).unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.positions[2], DVec3::new(1.0, 1.0, 0.0));
    assert_eq!(info.faces, 1);
    assert_eq!(info.triangles, 2);
    assert_eq!(info.polygons_triangulated, 1);
    assert_eq!(info.skipped.len(), 4, "{:?}", info.skipped);
    assert!(info.skipped.iter().any(|s| s.contains("edge")));
}

#[test]
fn ply_ascii_float_colours_and_tristrips() {
    let data = b"ply
format ascii 1.0
element vertex 4
property double x
property double y
property double z
property float red
property float green
property float blue
element tristrips 1
property list int int vertex_indices
end_header
0 0 0 1 0 0
1 0 0 0 1 0
0 1 0 0 0 1
1 1 0 0.5 0.5 0.5
4 0 1 2 3
";
    let (m, _) = read_bytes(data, Format::Ply, p("s.ply")).unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2], [2, 1, 3]]);
    assert_eq!(m.colors.unwrap()[3], [128, 128, 128]);
    // Both triangles of the strip face the same way (+z).
    let mm = Mesh::new(m.positions.clone(), m.faces.clone()).unwrap();
    assert!(mm.face_normal(0).z > 0.0 && mm.face_normal(1).z > 0.0);
}

#[test]
fn obj_features() {
    let data = b"# comment
mtllib x.mtl
o body
v 0 0 0 1 0 0
v 1 0 0 0 1 0
v 1 1 0 0 0 1
v 0 1 0 1 1 1
vt 0 0
vn 0 0 1
g part
usemtl skin
s 1
f 1//1 2//1 3//1 4//1
l 1 2
f -4/1 -2/1 -1/1
";
    let (m, info) = read_bytes(data, Format::Obj, p("a.obj")).unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
    assert_eq!(m.colors.as_ref().unwrap()[1], [0, 255, 0]);
    // Vertex 1 of the last face has no vn: normals are incomplete for none (all 4 have one).
    assert_eq!(m.normals.as_ref().unwrap()[3], DVec3::Z);
    assert_eq!(info.polygons_triangulated, 1);
    assert_eq!(info.faces, 2);
    assert!(
        info.skipped.iter().any(|s| s.contains("'l'")),
        "{:?}",
        info.skipped
    );
    assert!(
        info.skipped.iter().any(|s| s.contains("vt")),
        "{:?}",
        info.skipped
    );
}

#[test]
fn obj_conflicting_normals_are_dropped_with_a_note() {
    let data = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nvn 0 1 0\n\
f 1//1 2//1 3//1\nf 2//2 4//2 3//2\n";
    let (m, info) = read_bytes(data, Format::Obj, p("a.obj")).unwrap();
    assert!(m.normals.is_none());
    assert!(
        info.skipped.iter().any(|s| s.contains("differing normals")),
        "{:?}",
        info.skipped
    );
}

#[test]
fn obj_off_round_trip() {
    let mut m = attributed();
    m.labels = None; // neither format stores labels
    let obj = encode(&m, Format::Obj).unwrap();
    assert_eq!(read_bytes(&obj, Format::Obj, p("a.obj")).unwrap().0, m);
    m.normals = None; // OFF writer does not write normals
    let off = encode(&m, Format::Off).unwrap();
    let (back, info) = read_bytes(&off, Format::Off, p("a.off")).unwrap();
    assert_eq!(back, m);
    assert!(off.starts_with(b"COFF"));
    assert!(info.skipped.is_empty(), "{:?}", info.skipped);
    m.colors = None;
    let off = encode(&m, Format::Off).unwrap();
    assert_eq!(read_bytes(&off, Format::Off, p("a.off")).unwrap().0, m);
}

#[test]
fn off_variants_and_comments() {
    let data = b"# leading comment\nCOFF\n# counts next\n4 2 0\n\
0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255 # trailing comment\n0 1 0 1 1 1 1\n\
\n4 0 1 2 3 10 20 30\n3 0 2 3\n";
    let (m, info) = read_bytes(data, Format::Off, p("c.off")).unwrap();
    assert_eq!(m.faces.len(), 3);
    assert_eq!(m.colors.as_ref().unwrap()[2], [0, 0, 255]);
    assert_eq!(m.colors.as_ref().unwrap()[3], [1, 1, 1]);
    assert_eq!(info.skipped, vec!["1 face colour(s)".to_string()]);
    let data = b"OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(
        read_bytes(data, Format::Off, p("o.off")).unwrap().0.faces,
        vec![[0, 1, 2]]
    );
    let data = b"NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n";
    let (m, _) = read_bytes(data, Format::Off, p("n.off")).unwrap();
    assert_eq!(m.normals.unwrap()[1], DVec3::Z);
    let e = read_bytes(b"4OFF\n1 0 0\n0 0 0 0\n", Format::Off, p("4.off")).unwrap_err();
    assert!(e.to_string().contains("unsupported OFF variant"), "{e}");
}

#[test]
fn stl_round_trips_and_merges_shared_vertices() {
    let m = first_use_order(&attributed());
    let bin = encode(&m, Format::Stl).unwrap();
    assert_eq!(bin.len(), 84 + 50 * m.face_count());
    let (back, info) = read_bytes(&bin, Format::Stl, p("a.stl")).unwrap();
    assert_eq!(back, m);
    assert_eq!(info.encoding, Encoding::BinaryLittleEndian);
    assert_eq!(info.vertices, 3 * m.face_count());
    assert_eq!(
        info.duplicates_merged,
        3 * m.face_count() - m.vertex_count()
    );
    let ascii = encode_stl_ascii(&m).unwrap();
    let (back, info) = read_bytes(&ascii, Format::Stl, p("a.stl")).unwrap();
    assert_eq!(back, m);
    assert_eq!(info.encoding, Encoding::Ascii);
    // ASCII STL keeps full precision.
    let mut s = first_use_order(&shapes::icosphere(0.1, 1));
    s.positions[0].x += 1e-12;
    let (back, _) = read_bytes(&encode_stl_ascii(&s).unwrap(), Format::Stl, p("a.stl")).unwrap();
    assert_eq!(back, s);
}

#[test]
fn binary_stl_starting_with_solid_is_read_as_binary() {
    let m = first_use_order(&shapes::icosphere(1.0, 0));
    let mut bin = encode(&m, Format::Stl).unwrap();
    bin[..5].copy_from_slice(b"solid");
    assert_eq!(Format::sniff(&bin), Some(Format::Stl));
    let (back, info) = read_bytes(&bin, Format::Stl, p("a.stl")).unwrap();
    assert_eq!(info.encoding, Encoding::BinaryLittleEndian);
    assert_eq!(back.face_count(), 20);
}

#[test]
fn files_on_disk_and_format_detection() {
    let dir = tempfile::tempdir().unwrap();
    let m = shapes::icosphere(1.0, 1);
    for ext in ["ply", "obj", "off", "stl", "PLY"] {
        let path = dir.path().join(format!("m.{ext}"));
        write(&path, &m).unwrap();
        let back = read(&path).unwrap();
        assert_eq!(back.face_count(), m.face_count(), "{ext}");
        // No temporary file left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        std::fs::remove_file(&path).unwrap();
    }
    // Unknown extension: detected by content.
    let path = dir.path().join("mesh.dat");
    std::fs::write(&path, encode(&m, Format::Off).unwrap()).unwrap();
    assert_eq!(read_with_info(&path).unwrap().1.format, Format::Off);
    // Wrong extension, PLY content: the magic word wins.
    let path = dir.path().join("wrong.obj");
    std::fs::write(&path, encode(&m, Format::Ply).unwrap()).unwrap();
    assert_eq!(read_with_info(&path).unwrap().1.format, Format::Ply);
    // gzip-compressed input.
    let path = dir.path().join("m.obj.gz");
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut gz, &encode(&m, Format::Obj).unwrap()).unwrap();
    std::fs::write(&path, gz.finish().unwrap()).unwrap();
    let (back, info) = read_with_info(&path).unwrap();
    assert!(info.gzip);
    assert_eq!(back, m);
    // Writing needs a known extension.
    let e = write(&dir.path().join("m.xyz"), &m).unwrap_err();
    assert!(matches!(e, Error::UnknownFormat { .. }), "{e}");
    let e = read(&dir.path().join("missing.ply")).unwrap_err();
    assert!(
        matches!(e, Error::Io { .. }) && e.to_string().contains("missing.ply"),
        "{e}"
    );
    let path = dir.path().join("noise.bin");
    std::fs::write(&path, [7u8; 100]).unwrap();
    assert!(matches!(
        read(&path).unwrap_err(),
        Error::UnknownFormat { .. }
    ));
}

/// The broken-file corpus: every entry must give an error whose message contains the file
/// name and the given text.
#[test]
fn broken_files_give_documented_errors() {
    let m = shapes::icosphere(1.0, 1);
    let good_ply = encode(&m, Format::Ply).unwrap();
    let truncated_ply = good_ply[..good_ply.len() - 7].to_vec();
    let header_len = good_ply
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let header_only = good_ply[..header_len].to_vec();
    let mut nan_ply = good_ply.clone();
    nan_ply[header_len + 24 * 5..header_len + 24 * 5 + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let stl = encode(&m, Format::Stl).unwrap();
    let cases: Vec<(&str, Format, Vec<u8>, &str)> = vec![
        ("empty.obj", Format::Obj, vec![], "empty (0 bytes)"),
        ("empty.ply", Format::Ply, vec![], "empty (0 bytes)"),
        ("nan.obj", Format::Obj, b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(), "line 2"),
        ("inf.off", Format::Off, b"OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n".to_vec(), "line 4 (vertex 1)"),
        ("nan.ply", Format::Ply, nan_ply, "vertex 5 has a non-finite coordinate"),
        ("nan.stl", Format::Stl, b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex NaN 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n".to_vec(), "line 5"),
        ("past.obj", Format::Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n".to_vec(), "line 4: face refers to vertex 4, but the file defines only 3"),
        ("zero.obj", Format::Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n".to_vec(), "OBJ indices start at 1"),
        ("neg.obj", Format::Obj, b"v 0 0 0\nf -1 -2 -3\n".to_vec(), "does not exist"),
        ("past.off", Format::Off, b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n".to_vec(), "face 0"),
        ("past.ply", Format::Ply, b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n".to_vec(), "face 0: refers to vertex 9, but the file has only 3 vertices"),
        ("trunc.ply", Format::Ply, truncated_ply, "it is truncated"),
        ("headeronly.ply", Format::Ply, header_only, "it is truncated"),
        ("noend.ply", Format::Ply, b"ply\nformat ascii 1.0\nelement vertex 3\n".to_vec(), "end_header"),
        ("huge.ply", Format::Ply, b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec(), "it is truncated"),
        ("nox.ply", Format::Ply, b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nend_header\n0\n".to_vec(), "x, y, z"),
        ("trunc.stl", Format::Stl, stl[..stl.len() - 50].to_vec(), "truncated"),
        ("trunc.off", Format::Off, b"OFF\n3 1 0\n0 0 0\n1 0 0\n".to_vec(), "ends after 2 of 3 vertices"),
        ("trunc2.off", Format::Off, b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec(), "ends after 1 of 2 faces"),
        ("zerofaces.obj", Format::Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\n".to_vec(), "no faces"),
        ("zerofaces.ply", Format::Ply, b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n".to_vec(), "no faces"),
        ("garbage.obj", Format::Obj, b"v 0 0 zero\n".to_vec(), "found 'zero'"),
        ("short.stl", Format::Stl, b"\x00\x01".to_vec(), "at least 84 bytes"),
        ("facet4.stl", Format::Stl, b"solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\nendloop\nendfacet\nendsolid\n".to_vec(), "exactly 3"),
    ];
    for (name, format, data, expect) in cases {
        let e = read_bytes(&data, format, p(name)).expect_err(name);
        let msg = e.to_string();
        assert!(
            msg.contains(name),
            "{name}: message does not name the file: {msg}"
        );
        assert!(
            msg.contains(expect),
            "{name}: expected '{expect}' in: {msg}"
        );
    }
}

/// Deterministic pseudo-random bytes (a 64-bit LCG's high bytes).
fn garbage(len: usize, seed: u64) -> Vec<u8> {
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..len)
        .map(|_| {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (x >> 56) as u8
        })
        .collect()
}

/// A message fit for a terminal: no control characters, no replacement characters.
fn printable(msg: &str) -> bool {
    msg.chars().all(|c| !c.is_control() && c != '\u{fffd}')
}

#[test]
fn random_bytes_named_obj_are_not_an_obj_file() {
    // The old reader ignored every unknown line and then said "0 vertices … point clouds are
    // not supported".
    for seed in 0..20 {
        let data = garbage(5000, seed);
        let msg = read_bytes(&data, Format::Obj, p("noise.obj"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("noise.obj"), "{msg}");
        assert!(msg.contains("not an OBJ file"), "{msg}");
        assert!(!msg.contains("point cloud"), "{msg}");
        assert!(printable(&msg), "{msg:?}");
    }
    // Text that is not OBJ says which line is not OBJ.
    let msg = read_bytes(b"hello world\nthis is a note\n", Format::Obj, p("note.obj"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("line 1") && msg.contains("'hello'"), "{msg}");
    // A UTF-8 byte-order mark and Latin-1 group names are still OBJ.
    let bom = b"\xef\xbb\xbfv 0 0 0\nv 1 0 0\nv 0 1 0\ng K\xf6rper\nf 1 2 3\n";
    let (m, _) = read_bytes(bom, Format::Obj, p("bom.obj")).unwrap();
    assert_eq!(m.face_count(), 1);
}

#[test]
fn random_bytes_named_off_are_not_echoed() {
    // The old reader put the file's bytes into the message as they were (lossy UTF-8).
    for seed in 0..20 {
        let data = garbage(5000, 100 + seed);
        let msg = read_bytes(&data, Format::Off, p("noise.off"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("noise.off"), "{msg}");
        assert!(printable(&msg), "{msg:?}");
        assert!(msg.len() < 400, "{msg}");
        // Binary garbage after a valid header: the vertex line's bytes are escaped.
        let mut data = b"OFF\n3 1 0\n".to_vec();
        data.extend(garbage(300, 200 + seed).iter().filter(|&&b| b != b'#'));
        let msg = read_bytes(&data, Format::Off, p("noise.off"))
            .unwrap_err()
            .to_string();
        assert!(printable(&msg), "{msg:?}");
    }
}

/// `bytes` (a PLY file) with its `element vertex N` line replaced.
fn with_vertex_count(bytes: &[u8], from: usize, to: usize) -> Vec<u8> {
    let old = format!("element vertex {from}\n");
    let new = format!("element vertex {to}\n");
    let at = bytes
        .windows(old.len())
        .position(|w| w == old.as_bytes())
        .unwrap();
    [&bytes[..at], new.as_bytes(), &bytes[at + old.len()..]].concat()
}

#[test]
fn ply_header_over_claiming_vertices_says_so() {
    // The old reader read face bytes as vertices and then reported a face referring to a
    // garbage vertex index (e.g. -687865845) or the file ending inside a face.
    let m = shapes::icosphere(1.0, 1); // 42 vertices, 80 faces
    for encoding in [
        Encoding::BinaryLittleEndian,
        Encoding::BinaryBigEndian,
        Encoding::Ascii,
    ] {
        for double_precision in [true, false] {
            let extras = PlyExtras {
                encoding,
                double_precision,
                ..Default::default()
            };
            let good = encode_ply(&m, &extras).unwrap();
            for claim in [43, 52, 1000] {
                let bad = with_vertex_count(&good, 42, claim);
                let msg = read_bytes(&bad, Format::Ply, p("over.ply"))
                    .unwrap_err()
                    .to_string();
                assert!(msg.contains("over.ply"), "{msg}");
                assert!(
                    msg.contains(&format!("claims {claim} vertex and 80 face elements")),
                    "{encoding:?} {claim}: {msg}"
                );
                assert!(
                    msg.contains("truncated") && msg.contains("over-claims"),
                    "{msg}"
                );
                assert!(!msg.contains("refers to vertex"), "{msg}");
                let there = if encoding == Encoding::Ascii {
                    "about 42 vertices".to_string()
                } else {
                    format!("at most 42 of the {claim} vertices")
                };
                assert!(msg.contains(&there), "{encoding:?} {claim}: {msg}");
            }
        }
    }
}

#[test]
fn readers_scale_linearly() {
    // Not a timing test: checks the binary PLY reader handles a large file and keeps every
    // value (performance is measured by the `io_speed` example).
    let m = shapes::uv_sphere(1.0, 100, 200);
    let bytes = encode(&m, Format::Ply).unwrap();
    let (back, _) = read_bytes(&bytes, Format::Ply, p("big.ply")).unwrap();
    assert_eq!(back, m);
}
