//! The atlas study and its report.

use crate::common;

use crate::common::{assert_sources_exist, point, small_atlas};
use bauv::{Results, run_study};

#[test]
fn atlas_study_runs_and_writes_its_report() {
    let results = run_study(&small_atlas()).unwrap();
    let Results::Sweep(r) = &results else {
        panic!("an atlas study")
    };
    assert_eq!(r.maps.len(), 2);
    assert_eq!(r.summary.points, 7 * 5 * 2);
    assert_eq!(r.maps[0].max_modulus.len(), 7);
    assert_eq!(r.maps[0].max_modulus[0].len(), 5);
    // The map agrees with single-point analysis.
    let direct = point(6.0, -0.1, 4).transfer.max_zero_modulus();
    assert!((r.maps[1].max_modulus[2][2] - direct).abs() < 1e-12);
    assert!(r.maps.iter().any(|m| !m.boundary.is_empty()));
    for m in &r.maps {
        for b in &m.boundary {
            assert!((b.modulus - 1.0).abs() <= 1e-9, "{b:?}");
        }
        assert!(m.boundary_error <= 1e-9);
        assert_eq!(
            m.crossings_negative + m.crossings_positive,
            m.boundary.len()
        );
    }
    assert_eq!(r.tradeoff.n_s, vec![1, 2, 4]);
    assert!(r.tradeoff.intersample_deg.iter().all(|x| x.is_some()));
    let dir = tempfile::tempdir().unwrap();
    let w = bauv::write_report(&results, &dir.path().join("a")).unwrap();
    // Two zero maps, five curves figures, a disk- and a phase-margin map per n_s and the
    // margins against n_s.
    assert_eq!(w.figures.len(), 2 + 5 + 2 * 2 + 1);
    let html = std::fs::read_to_string(dir.path().join("a/index.html")).unwrap();
    assert_eq!(html.matches("class=\"figure\"").count(), w.figures.len());
    assert!(html.contains("data-figures-expected=\"12\""));
    assert_sources_exist(&html, &dir.path().join("a"));
    let svg = std::fs::read_to_string(dir.path().join("a/map-ns4.svg")).unwrap();
    assert!(svg.contains("fin position d_cg [m]") && svg.contains("max |z|"));
    // The paper's points are drawn only where they are: at n_s = 4, inside the range (the
    // 0.15 m points lie beyond its d_cg = 0.1 m edge), and the text says so.
    let map = |ns: u32| -> bauv::figures::ZeroMapData {
        serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(format!("a/map-ns{ns}.json"))).unwrap(),
        )
        .unwrap()
    };
    assert!(map(1).points.is_empty());
    let mut drawn = map(4).points;
    drawn.sort_by(|a, b| a[1].total_cmp(&b[1]));
    assert_eq!(drawn, vec![[0.0, 6.0], [0.0, 8.0]]);
    assert!(
        map(4).points_label.contains("8 Hz, d_cg = 0 m") && !map(4).points_label.contains("0.15")
    );
    let ctx = bauv::kinds::sweep::report::context(r);
    assert_eq!(
        ctx.triangles,
        "The triangles are those of the paper's design points (all at n_s = 4) that lie in a map: 2 on the n_s = 4 map."
    );
    // The answer covers both sides of the cg, counted from the map.
    for (m, answer) in r.maps.iter().zip(&ctx.answer) {
        let aft_mp = (0..r.freq.len())
            .flat_map(|i| (0..r.d_cg.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| r.d_cg[j] < 0.0 && m.max_modulus[i][j] < 1.0)
            .count();
        let aft = r.freq.len() * r.d_cg.iter().filter(|d| **d < 0.0).count();
        assert!(
            answer.contains("with the fins aft of the cg (d_cg < 0)"),
            "{answer}"
        );
        if aft_mp > 0 {
            assert!(
                answer.contains(&format!("exists at {aft_mp} of {aft} grid points")),
                "{answer}"
            );
        } else {
            assert!(
                answer.contains("(d_cg < 0) no grid point is minimum phase"),
                "{answer}"
            );
        }
    }
    // The gains figure is as tall as its panels need.
    let gains = w
        .figures
        .iter()
        .find(|f| f.file == "gains-dcg.svg")
        .unwrap();
    let data: bauv::figures::CurvesData = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("a/gains-dcg.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(data.panels.len(), 6);
    assert_eq!(
        (gains.width, gains.height),
        bauv::figures::curves::size(&data.panels)
    );
}

#[test]
fn atlas_lists_the_stabilizability_line_and_states_its_answer() {
    let r = match bauv::run_study(&common::committed_study("zero-atlas.json")).unwrap() {
        bauv::Results::Sweep(r) => *r,
        _ => panic!("not an atlas"),
    };
    let m4 = r.maps.iter().find(|m| m.n_s == 4).unwrap();
    let at = |f: f64| {
        m4.stabilizability
            .iter()
            .find(|p| (p.freq_hz - f).abs() < 1e-9)
            .and_then(|p| p.unreachable_d_cg_m)
            .unwrap()
    };
    assert!((at(8.0) - 0.166495).abs() < 1e-6);
    assert!((at(6.0) - 0.166509).abs() < 1e-6);
    assert_eq!(r.paper_points.len(), 4);
    // With the fins at or forward of the cg only n_s = 1 has minimum-phase designs.
    assert!(r.maps[0].forward_minimum_phase > 0);
    assert!(r.maps[1..].iter().all(|m| m.forward_minimum_phase == 0));
    let ctx = bauv::kinds::sweep::report::context(&r);
    assert_eq!(ctx.answer.len(), r.maps.len() + 1);
    assert!(ctx.answer[2].contains("no grid point is minimum phase"));
    assert!(ctx.answer.last().unwrap().contains("0.1665 m"));
}

#[test]
fn atlas_margin_maps_and_tradeoff_agree_with_single_point_analysis() {
    let Results::Sweep(r) = run_study(&small_atlas()).unwrap() else {
        panic!("an atlas study")
    };
    assert_eq!(r.margin_maps.len(), 2);
    for (n, ns) in [(0, 1), (1, 4)] {
        let m = &r.margin_maps[n];
        assert_eq!(m.n_s, ns);
        assert_eq!(m.disk_margin.len(), 7);
        for (i, &f) in r.freq.iter().enumerate() {
            for (j, &d) in r.d_cg.iter().enumerate() {
                let p = point(f, d, ns);
                let direct = p.lqr_margins();
                assert_eq!(m.disk_margin[i][j], direct.map(|x| x.disk_margin));
                assert_eq!(
                    m.phase_margin_deg[i][j],
                    direct.and_then(|x| x.phase_margin_deg)
                );
            }
        }
        let best = m.best_disk_margin.unwrap();
        let all = m.disk_margin.iter().flatten().flatten();
        assert_eq!(best[0], all.fold(0.0, |a: f64, b| a.max(*b)));
    }
    // At 8 Hz, d_cg = 0, n_s = 4: the paper's LQR loop, 18.58° and α = 0.268.
    let t = &r.tradeoff;
    let k = t.n_s.iter().position(|&n| n == 4).unwrap();
    assert!((t.phase_margin_deg[k].unwrap() - 18.5837).abs() < 1e-3);
    assert!((t.disk_margin[k].unwrap() - 0.268191).abs() < 1e-5);
    // Longer holds cost margin here.
    let pm: Vec<f64> = t.phase_margin_deg.iter().map(|x| x.unwrap()).collect();
    assert!(pm.windows(2).all(|w| w[1] < w[0]), "{pm:?}");
    let ctx = bauv::kinds::sweep::report::context(&r);
    assert_eq!(ctx.margin_rows.len(), 2);
    assert_eq!(ctx.tradeoff_margin_rows[k][1], "18.58");
    assert!(
        ctx.margin_maps[0]
            .caption
            .contains("broken at the fin input β")
    );
}

#[test]
fn the_unreachability_sentence_quotes_the_gain_curves() {
    // The closed-loop spectral radius next to the line where the unstable mode becomes
    // unreachable, as the committed atlas's own gain curves give it (not the pole's modulus).
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("reports/zero-atlas");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let mut quoted = 0;
    for p in r["paper_points"].as_array().unwrap() {
        let (Some(d), true) = (
            p["unreachable_d_cg_m"].as_f64(),
            p["d_cg_m"].as_f64().unwrap() > 0.0,
        ) else {
            continue;
        };
        let f = p["freq_hz"].as_f64().unwrap();
        let t = r["trajectories_dcg"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| (t["fixed"].as_f64().unwrap() - f).abs() < 1e-9)
            .unwrap();
        let values: Vec<f64> = t["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let i = (0..values.len())
            .min_by(|&a, &b| (values[a] - d).abs().total_cmp(&(values[b] - d).abs()))
            .unwrap();
        let rho = t["spectral_radius"][i].as_f64().unwrap();
        assert!(rho < 1.0);
        assert!(
            html.contains(&format!("{rho:.3} at {f} Hz")),
            "ρ {rho:.3} at {f} Hz not quoted"
        );
        quoted += 1;
    }
    assert_eq!(quoted, 2);
}

/// A `feedback` block maps the margins with the Kalman filter in the loop: each cell is
/// `analyze --measure`'s margin at that point, the page says what is measured, and a full or
/// recovery block is refused by path.
#[test]
fn a_feedback_block_maps_the_margins_with_the_filter_in_the_loop() {
    let text = r#"{ "name": "aof", "kind": "sweep", "feedback": {"measurement": "psi,r"},
        "sweep": { "freq": {"start": 6, "stop": 8, "count": 3}, "d_cg": {"start": -0.1, "stop": 0.15, "count": 6}, "n_s": [4] } }"#;
    let results = bauv::run_study(&common::study(text)).unwrap();
    let Results::Sweep(r) = &results else {
        panic!("an atlas")
    };
    let m = &r.feedback_margin_maps[0];
    let fb = r.feedback.clone().unwrap();
    let mut checked = 0;
    for (i, &f) in r.freq.iter().enumerate() {
        for (j, &d) in r.d_cg.iter().enumerate() {
            let spec = common::spec(f, d, 4);
            let point = spec.analyze().unwrap();
            let want = bauv::feedback::design(&spec, &point, &fb)
                .unwrap()
                .ok()
                .map(|l| l.margins())
                .filter(|m| m.unavailable.is_none());
            let got = m.disk_margin[i][j];
            match (got, want) {
                (Some(g), Some(w)) => {
                    assert!(
                        (g - w.disk_margin).abs() < 1e-12,
                        "{f} {d}: {g} vs {}",
                        w.disk_margin
                    );
                    checked += 1;
                }
                (None, None) => {}
                (g, w) => panic!("{f} {d}: {g:?} vs {:?}", w.map(|m| m.disk_margin)),
            }
        }
    }
    assert!(checked >= 10, "{checked}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("aof");
    bauv::write_report(&results, &out).unwrap();
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("Kalman filter from the measured psi,r (current form"));
    assert!(out.join("disk-margin-of-ns4.svg").exists());
    for (block, path) in [
        (r#"{"measurement": "full"}"#, "feedback.measurement"),
        (r#"{"measurement": "psi", "ltr": [1]}"#, "feedback.ltr"),
        (
            r#"{"measurement": "psi", "noise": {"heading_noise_deg": -1}}"#,
            "feedback",
        ),
    ] {
        let text = format!(
            r#"{{"name": "x", "kind": "sweep", "feedback": {block}, "sweep": {{"freq": [8], "d_cg": [0], "n_s": [4]}}}}"#
        );
        let e = common::parse_err(&text);
        assert!(e.contains(path), "{block}: {e}");
    }
}

/// Generated atlases (random frequency and d_cg ranges, random n_s sets): each map draws only
/// the paper's points that lie in it at its own n_s, the answer counts each side of the cg
/// that the map has, the line is described only where drawn, and a settling panel names the
/// n_s it cannot draw.
#[test]
fn generated_atlases_state_what_their_maps_show() {
    let mut next = common::uniforms(0xa71a5_u64);
    for k in 0..3 {
        let f0 = 3.0 + (next() * 4.0).floor();
        let f1 = f0 + 2.0 + (next() * 4.0).floor();
        let d0 = -0.3 + 0.05 * (next() * 4.0).floor();
        let d1 = d0 + 0.1 + 0.05 * (next() * 6.0).floor();
        let ns = [[2, 4], [1, 3], [4, 8]][k];
        let text = format!(
            r#"{{"name": "a{k}", "kind": "sweep", "sweep": {{
                "freq": {{"start": {f0}, "stop": {f1}, "count": 5}},
                "d_cg": {{"start": {d0:.2}, "stop": {d1:.2}, "count": 5}},
                "n_s": [{}, {}], "boundary_freq_count": 9,
                "trajectory_freqs": [{f0}], "trajectory_dcgs": [{d0:.2}],
                "tradeoff_freq": {f1}, "tradeoff_d_cg": {d1:.2}, "tradeoff_n_s": [1, 2, 4],
                "duration": 8}}}}"#,
            ns[0], ns[1]
        );
        let results = run_study(&common::study(&text)).unwrap();
        let Results::Sweep(r) = &results else {
            panic!()
        };
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a");
        bauv::write_report(&results, &out).unwrap();
        let ctx = bauv::kinds::sweep::report::context(r);
        let tag = format!("a{k}: {text}");
        let (flo, fhi) = (r.freq[0], *r.freq.last().unwrap());
        let (dlo, dhi) = (r.d_cg[0], *r.d_cg.last().unwrap());
        let mut drawn = 0;
        for (m, answer) in r.maps.iter().zip(&ctx.answer) {
            let data: bauv::figures::ZeroMapData = serde_json::from_str(
                &std::fs::read_to_string(out.join(format!("map-ns{}.json", m.n_s))).unwrap(),
            )
            .unwrap();
            for p in &data.points {
                assert_eq!(m.n_s, 4, "{tag}");
                assert!(p[0] >= dlo - 1e-9 && p[0] <= dhi + 1e-9, "{tag}: {p:?}");
                assert!(p[1] >= flo - 1e-9 && p[1] <= fhi + 1e-9, "{tag}: {p:?}");
            }
            let expected = r
                .paper_points
                .iter()
                .filter(|p| {
                    p.n_s == m.n_s
                        && (dlo - 1e-9..=dhi + 1e-9).contains(&p.d_cg_m)
                        && (flo - 1e-9..=fhi + 1e-9).contains(&p.freq_hz)
                })
                .count();
            assert_eq!(data.points.len(), expected, "{tag}");
            drawn += expected;
            assert_eq!(answer.contains("(d_cg ≥ 0)"), dhi >= 0.0, "{tag}: {answer}");
            assert_eq!(answer.contains("(d_cg < 0)"), dlo < 0.0, "{tag}: {answer}");
        }
        assert_eq!(ctx.triangles.is_empty(), drawn == 0, "{tag}");
        let line = r.maps.iter().any(|m| {
            m.stabilizability
                .iter()
                .any(|p| p.unreachable_d_cg_m.is_some())
        });
        assert_eq!(ctx.has_line, line, "{tag}");
        let html = std::fs::read_to_string(out.join("index.html")).unwrap();
        assert_eq!(html.contains("The dashed line is where"), line, "{tag}");
        let trade: bauv::figures::CurvesData =
            serde_json::from_str(&std::fs::read_to_string(out.join("tradeoff.json")).unwrap())
                .unwrap();
        let unsettled = r
            .tradeoff
            .settling_time
            .iter()
            .filter(|s| s.is_none())
            .count();
        assert_eq!(
            trade.panels[0].caption == "Settling time (±2 %)",
            unsettled == 0,
            "{tag}"
        );
    }
}

/// The committed atlas's margin maps, redrawn: contour lines at α = 0.4 and 0.2 (phase
/// margin 30° and 15°), and the paper's four design points (all at n_s = 4) on the n_s = 4
/// maps only.
#[test]
fn margin_maps_carry_contours_and_the_paper_points_of_their_n_s() {
    let committed = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/zero-atlas");
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("a");
    let w = bauv::report::redraw(&committed, Some(&dir)).unwrap();
    let map = |stem: &str| -> bauv::figures::MarginMapData {
        serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{stem}.json"))).unwrap())
            .unwrap()
    };
    let levels = |m: &bauv::figures::MarginMapData| -> Vec<f64> {
        m.contours.iter().map(|l| l.value).collect()
    };
    let disk = map("disk-margin-ns4");
    assert_eq!(levels(&disk), [0.4, 0.2]);
    assert_eq!(levels(&map("phase-margin-ns4")), [30.0, 15.0]);
    let mut points = disk.points.clone();
    points.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(points, [[0.0, 6.0], [0.0, 8.0], [0.15, 6.0], [0.15, 8.0]]);
    assert!(map("disk-margin-ns2").points.is_empty());
    let svg = std::fs::read_to_string(dir.join("disk-margin-ns4.svg")).unwrap();
    assert!(svg.contains("α = 0.2") && svg.contains("the paper&apos;s design points (6 and 8 Hz"));
    let f = w
        .figures
        .iter()
        .find(|f| f.file == "disk-margin-ns4.svg")
        .unwrap();
    assert!(
        f.caption
            .contains("Black contours: α = 0.4 solid, α = 0.2 dashed; triangles"),
        "{}",
        f.caption
    );
    let f = w
        .figures
        .iter()
        .find(|f| f.file == "disk-margin-ns2.svg")
        .unwrap();
    assert!(!f.caption.contains("triangles"), "{}", f.caption);
}
