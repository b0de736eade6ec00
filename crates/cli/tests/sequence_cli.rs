//! `bodymark sequence` end to end against the built binary: the frames of one capture, one
//! with its arms read on the wrong sides, come back consistent; the input is never touched;
//! a damaged file is listed and the others still written; `--out` may not be the input.

mod common;
use bodymark_data::format::{LandmarkFile, LandmarkRecord};
use bodymark_mesh::Units;
use common::{bodymark, stderr};
use std::path::Path;

/// Frame `t` of a person standing in one place, swinging the arms a little (millimetres).
fn frame(t: usize) -> LandmarkFile {
    let swing = 40.0 * (t as f64 * 0.8).sin();
    let mut l = Vec::new();
    let mut put = |name: String, p: [f64; 3]| {
        l.push(LandmarkRecord {
            name,
            position: p,
            vertex: None,
            confidence: Some(0.9),
        })
    };
    put("head_top".into(), [0.0, 0.0, 1750.0]);
    put("crotch".into(), [0.0, 0.0, 800.0]);
    for (side, y) in [("l", 1.0), ("r", -1.0)] {
        let s = swing * y;
        put(format!("acromion_{side}"), [0.0, 200.0 * y, 1450.0]);
        put(format!("hip_{side}"), [0.0, 100.0 * y, 900.0]);
        put(format!("elbow_{side}"), [s, 250.0 * y, 1150.0]);
        put(format!("wrist_{side}"), [2.0 * s, 270.0 * y, 850.0]);
        put(format!("knee_{side}"), [0.0, 100.0 * y, 500.0]);
        put(format!("ankle_{side}"), [0.0, 100.0 * y, 80.0]);
    }
    LandmarkFile {
        mesh: format!("frame{t}.ply"),
        units: Units::Millimetres,
        landmarks: l,
        extra: Default::default(),
    }
}

fn position(f: &LandmarkFile, name: &str) -> [f64; 3] {
    f.get(name).unwrap().position
}

#[test]
fn a_frame_whose_arms_traded_sides_is_given_them_back_and_the_input_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pred = d.join("pred");
    std::fs::create_dir(&pred).unwrap();
    // frames 0..12, named so that only a numeric sort orders them (frame2 before frame10)
    for t in 0..12 {
        let mut f = frame(t);
        if t == 7 {
            for l in &mut f.landmarks {
                if let Some(base) = l.name.strip_suffix("_l") {
                    if ["elbow", "wrist"].contains(&base) {
                        l.name = format!("{base}_r");
                        continue;
                    }
                }
                if let Some(base) = l.name.strip_suffix("_r") {
                    if ["elbow", "wrist"].contains(&base) {
                        l.name = format!("{base}_l");
                    }
                }
            }
        }
        if t == 9 {
            // the arms exchanged and the true right elbow missing: its right elbow is the left
            for l in &mut f.landmarks {
                for (a, b) in [("elbow_l", "elbow_r"), ("wrist_l", "wrist_r")] {
                    if l.name == a {
                        l.name = b.into();
                    } else if l.name == b {
                        l.name = a.into();
                    }
                }
            }
            f.landmarks.retain(|l| l.name != "elbow_l");
        }
        f.write(&pred.join(format!("frame{t}.landmarks.json")), false)
            .unwrap();
    }
    std::fs::write(pred.join("frame12.landmarks.json"), "{ not json").unwrap();
    let before = std::fs::read(pred.join("frame7.landmarks.json")).unwrap();
    let o = bodymark(&["sequence", "pred", "--out", "tracked"], d);
    // the damaged frame fails the run (exit 1: the work failed), after the others are written
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("frame12.landmarks.json") && err.contains("1 of 13 files failed"),
        "{err}"
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("12 frames, 2 exchanged: arms in frame7.landmarks.json, arms in frame9"),
        "{out}"
    );
    // the input is as it was, the output has the arms back
    assert_eq!(
        std::fs::read(pred.join("frame7.landmarks.json")).unwrap(),
        before
    );
    let fixed = LandmarkFile::read(&d.join("tracked/frame7.landmarks.json")).unwrap();
    let want = frame(7);
    for n in [
        "elbow_l", "elbow_r", "wrist_l", "wrist_r", "knee_l", "hip_r",
    ] {
        assert_eq!(position(&fixed, n), position(&want, n), "{n}");
    }
    assert_eq!(fixed.extra["sequence"]["exchanged"][0], "arms");
    // the one-sided elbow changed sides with its name
    let nine = LandmarkFile::read(&d.join("tracked/frame9.landmarks.json")).unwrap();
    assert!(nine.get("elbow_r").is_none());
    assert_eq!(position(&nine, "elbow_l"), position(&frame(9), "elbow_l"));
    assert_eq!(position(&nine, "wrist_l"), position(&frame(9), "wrist_l"));
    let other = LandmarkFile::read(&d.join("tracked/frame2.landmarks.json")).unwrap();
    assert_eq!(other, {
        let mut f = frame(2);
        f.extra = other.extra.clone();
        f
    });
    // the summary: frames in numeric order, the one decision taken, jumps shrunk
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("tracked/sequence.json")).unwrap()).unwrap();
    assert_eq!(s["frames"][2], "frame2.landmarks.json");
    assert_eq!(s["frames"][10], "frame10.landmarks.json");
    assert_eq!(s["exchanged"], 2);
    let w = &s["jumps"]["wrist_l"];
    assert!(w["max_before"].as_f64().unwrap() > 400.0);
    assert!(w["max_after"].as_f64().unwrap() < 200.0, "{w}");
    // again: refused without --force (exit 2) before anything is written, done with it
    std::fs::remove_file(d.join("tracked/frame3.landmarks.json")).unwrap();
    let o = bodymark(&["sequence", "pred", "--out", "tracked"], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--force"));
    assert!(!d.join("tracked/frame3.landmarks.json").exists());
    std::fs::remove_file(pred.join("frame12.landmarks.json")).unwrap();
    let o = bodymark(
        &["sequence", "pred", "--out", "tracked", "--force", "-q"],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // never into the input directory
    let o = bodymark(&["sequence", "pred", "--out", "pred"], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("never replaced"));
    let o = bodymark(&["sequence", "pred", "--out", "t2", "--swap-cost", "0"], d);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        std::fs::read(pred.join("frame7.landmarks.json")).unwrap(),
        before
    );
}

#[test]
fn a_frame_in_other_units_than_most_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d: &Path = dir.path();
    // the odd one is not the first: the units most frames have decide
    for t in 0..3 {
        let mut f = frame(t);
        if t == 2 {
            f.units = Units::Metres;
        }
        f.write(&d.join(format!("f{t}.landmarks.json")), false)
            .unwrap();
    }
    let o = bodymark(&["sequence", ".", "--out", "out"], d);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("f2.landmarks.json: units m where the other frames have mm"),
        "{err}"
    );
    assert!(d.join("out/f0.landmarks.json").is_file());
}
