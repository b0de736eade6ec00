use bodymark_synth::*;
use glam::DVec3;
fn main() {
    let m = BodyModel::load(&AssetPaths::discover(None).unwrap()).unwrap();
    let rest = m.rest_body(&Phenotype::default()).unwrap();
    let ix = |n: &str| m.rig.index(n).unwrap();
    let (e, w) = (ix("lowerarm01.L"), ix("wrist.L"));
    let targets = [
        (
            "crossed",
            DVec3::new(-0.12, -0.20, 0.30),
            DVec3::new(0.22, -0.12, 0.28),
        ),
        (
            "hips",
            DVec3::new(0.19, -0.02, 0.19),
            DVec3::new(0.34, 0.06, 0.30),
        ),
        (
            "thigh",
            DVec3::new(0.12, -0.30, -0.02),
            DVec3::new(0.20, -0.06, 0.25),
        ),
    ];
    println!("rest elbow {} wrist {}", rest.heads[e], rest.heads[w]);
    for (name, wt, et) in targets {
        let mut best = (f64::MAX, [0.0; 5]);
        for x in (-30..=70).step_by(5) {
            for z in (-45..=30).step_by(5) {
                for y2 in (-90..=90).step_by(10) {
                    for ex in (-20..=100).step_by(5) {
                        let mut p = Pose::rest();
                        p.bones
                            .insert("upperarm01.L".into(), [x as f64, 0.0, z as f64]);
                        p.bones.insert("upperarm02.L".into(), [0.0, y2 as f64, 0.0]);
                        p.bones.insert("lowerarm01.L".into(), [ex as f64, 0.0, 0.0]);
                        let local = p.local_rotations(&m.rig).unwrap();
                        let t = rig::forward_kinematics(
                            &m.rig,
                            &rest.heads,
                            &rest.frames,
                            &local,
                            DVec3::ZERO,
                        );
                        let el = t[e].transform_point3(rest.heads[e]);
                        let wr = t[w].transform_point3(rest.heads[w]);
                        let c = (wr - wt).length_squared() + (el - et).length_squared();
                        if c < best.0 {
                            best = (c, [x as f64, 0.0, z as f64, y2 as f64, ex as f64]);
                        }
                    }
                }
            }
        }
        println!(
            "{name}: cost {:.4} upperarm01 ({},{},{}) upperarm02 y {} lowerarm01 x {}",
            best.0.sqrt(),
            best.1[0],
            best.1[1],
            best.1[2],
            best.1[3],
            best.1[4]
        );
    }
}
