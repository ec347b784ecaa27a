//! Diagnostics of the key-frame fit on the evaluation's takes (not run by default):
//! `MOCAP_DIAG_BVH="a.bvh b.bvh" cargo test --release --test fit_diagnostics -- --ignored --nocapture`
//! with `MOCAP_DIAG_NOISE` (px, default 2), `MOCAP_DIAG_HINTS` (0 or 1, default 1),
//! `MOCAP_DIAG_CAMERA` (static or panzoom) and `MOCAP_DIAG_VARIANTS` (a comma-separated subset).

use mocap_annotator::body::fit::FitExperiment;
use mocap_annotator_eval::body::{BodyEvalSettings, CameraMode};
use mocap_annotator_eval::diagnose::{Diagnosis, VariantReport};

fn print(take: &str, r: &VariantReport) {
    println!(
        "{take:>18} {:>14} MPJPE {:7.1} rel {:6.1} dir {:5.2}° pelvis depth {:6.1} ({:+6.1}) lat {:5.1} len {:+5.1}% H {:.3} cost {:10.1}",
        r.label,
        r.mpjpe_mm,
        r.root_relative_mm,
        r.direction_deg,
        r.pelvis_depth_mm,
        r.pelvis_signed_depth_mm,
        r.pelvis_lateral_mm,
        r.length_bias_pct,
        r.stature_m,
        r.cost
    );
    let b: Vec<String> = [
        "reproj",
        "hint",
        "floor",
        "contact",
        "limits",
        "spine",
        "clav",
        "gauge",
        "lenprior",
        "ankle",
        "network",
        "one-view",
        "pose prior",
    ]
    .iter()
    .zip(r.breakdown)
    .map(|(n, v)| format!("{n} {v:.1}"))
    .collect();
    println!("{:>33} {}", "", b.join(" "));
    let l: Vec<String> = mocap_annotator::body::Bone::ALL
        .iter()
        .zip(r.length_ratio)
        .map(|(bone, v)| format!("{bone:?} {:+.0}%", 100.0 * (v - 1.0)))
        .collect();
    println!("{:>33} lengths {}", "", l.join(" "));
    println!(
        "{:>33} beyond 45°: {:.1} % of the directions, {:.1} % of the error",
        "",
        100.0 * r.gross_share,
        100.0 * r.gross_deg_share
    );
}

#[test]
#[ignore = "diagnostics: needs MOCAP_DIAG_BVH"]
fn diagnose_the_fit() {
    let Ok(files) = std::env::var("MOCAP_DIAG_BVH") else {
        return;
    };
    let env = |name: &str| std::env::var(name).ok();
    let settings = BodyEvalSettings {
        joint_noise_px: env("MOCAP_DIAG_NOISE").map_or(2.0, |v| v.parse().unwrap()),
        depth_hints: env("MOCAP_DIAG_HINTS").is_none_or(|v| v != "0"),
        camera: match env("MOCAP_DIAG_CAMERA").as_deref() {
            Some("panzoom") => CameraMode::PanZoom,
            _ => CameraMode::Static,
        },
        ..BodyEvalSettings::default()
    };
    let wanted = env("MOCAP_DIAG_VARIANTS")
        .unwrap_or_else(|| "fit,truth,ba_truth,ba_truth_fixed,len_fixed,len_start,cams".into());
    let wanted: Vec<&str> = wanted.split(',').collect();
    let mut sums: std::collections::BTreeMap<String, (f64, f64, f64, f64, usize)> =
        Default::default();
    let mut per_bone: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
    for file in files.split_whitespace() {
        let text = std::fs::read_to_string(file).unwrap();
        let motion = mocap_annotator::bvh::parse_bvh(&text).unwrap();
        let take = std::path::Path::new(file)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let d = Diagnosis::new(&motion, &settings).unwrap();
        let mut reports = Vec::new();
        let mut heights = mocap_annotator_eval::diagnose::contact_heights(&d);
        let q = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            let n = v.len() - 1;
            format!(
                "{:.0}/{:.0}/{:.0}/{:.0} mm",
                1000.0 * v[n / 10],
                1000.0 * v[n / 4],
                1000.0 * v[n / 2],
                1000.0 * v[3 * n / 4]
            )
        };
        let mut ankles: Vec<f64> = heights.iter().map(|h| h.0).collect();
        let mut toes: Vec<f64> = heights.drain(..).map(|h| h.1).collect();
        use mocap_annotator::body::Bone;
        for (a, b) in [
            (Bone::LeftForearm, Bone::LeftHand),
            (Bone::RightForearm, Bone::RightHand),
            (Bone::LeftShank, Bone::LeftFoot),
            (Bone::Trunk, Bone::Head),
            (Bone::LeftUpperArm, Bone::LeftForearm),
        ] {
            let mut v = mocap_annotator_eval::diagnose::truth_angles(&d, a, b);
            v.sort_by(f64::total_cmp);
            let n = v.len() - 1;
            println!(
                "{take:>18} angle {a:?}-{b:?} p10/50/90 {:.0}/{:.0}/{:.0}",
                v[n / 10],
                v[n / 2],
                v[9 * n / 10]
            );
        }
        println!(
            "{take:>18} contact: ankle-h p10/25/50/75 {} toe {}",
            q(&mut ankles),
            q(&mut toes)
        );
        if wanted.contains(&"fractions") {
            let list: Vec<String> = Bone::ALL
                .iter()
                .map(|b| {
                    format!(
                        "{b:?} {:.3}/{:.3}",
                        d.truth_lengths.get(*b) / d.scenario.stature_true_m,
                        b.stature_fraction()
                    )
                })
                .collect();
            println!("{take:>18} true/default fractions: {}", list.join(", "));
        }
        if wanted.contains(&"oracle") {
            let (mean, per_bone) = d.oracle_depth_direction_deg();
            let list: Vec<String> = Bone::ALL
                .iter()
                .map(|b| format!("{b:?} {:.1}", per_bone[b.index()]))
                .collect();
            println!(
                "{take:>18} oracle depth: dir {mean:5.2}° ({})",
                list.join(", ")
            );
            sums.entry("oracle".into()).or_default().1 += mean;
            sums.entry("oracle".into()).or_default().4 += 1;
        }
        for w in &wanted {
            let r = match *w {
                "fit" => d.run("fit", &FitExperiment::default(), false),
                "truth" => Some(d.truth_report(false)),
                "ba_truth" => d.run("ba_truth", &d.from_truth(false), false),
                "ba_truth_fixed" => d.run("ba_truth_fixed", &d.from_truth(true), false),
                "len_fixed" => d.run("len_fixed", &d.true_lengths(true), false),
                "len_start" => d.run("len_start", &d.true_lengths(false), false),
                "cams" => d.run("cams", &FitExperiment::default(), true),
                "truth_cams" => Some(d.truth_report(true)),
                "ba_truth_fixed_cams" => d.run("ba_truth_fixed_cams", &d.from_truth(true), true),
                "ba_truth_cams" => d.run("ba_truth_cams", &d.from_truth(false), true),
                "cams_len_fixed" => d.run("cams_len_fixed", &d.true_lengths(true), true),
                "stature_known" => {
                    let mut known = d.clone();
                    known.settings.stature_m = Some(d.scenario.stature_true_m);
                    known.run("stature_known", &FitExperiment::default(), false)
                }
                "no_flips" => d.run(
                    "no_flips",
                    &FitExperiment {
                        no_flips: true,
                        ..FitExperiment::default()
                    },
                    false,
                ),
                _ => None,
            };
            if let Some(r) = r {
                print(&take, &r);
                reports.push(r);
            }
        }
        for r in reports {
            let e = sums.entry(r.label.to_string()).or_default();
            e.0 += r.mpjpe_mm;
            e.1 += r.direction_deg;
            e.2 += r.root_relative_mm;
            e.3 += r.pelvis_depth_mm;
            e.4 += 1;
            let b = per_bone
                .entry(r.label.to_string())
                .or_insert_with(|| vec![0.0; r.per_bone_deg.len()]);
            for (s, v) in b.iter_mut().zip(r.per_bone_deg) {
                *s += v;
            }
        }
    }
    println!();
    for (label, (m, dir, rel, depth, n)) in &sums {
        let n = *n as f64;
        println!(
            "mean {label:>14}: MPJPE {:7.1} dir {:5.2}° rel {:6.1} pelvis depth {:6.1}",
            m / n,
            dir / n,
            rel / n,
            depth / n
        );
    }
    for (label, b) in &per_bone {
        let n = sums[label].4 as f64;
        let names = mocap_annotator::body::Bone::ALL;
        let s: Vec<String> = names
            .iter()
            .zip(b)
            .map(|(bone, v)| format!("{bone:?} {:.1}", v / n))
            .collect();
        println!("bones {label}: {}", s.join(", "));
    }
}
