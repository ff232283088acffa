//! Figure functions draw their data into SVG files.

use bauv::analysis::Cx;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::common::small_paper;
use bauv::figures::Scale;
use bauv::figures::nyquist::{NyquistData, REACH, arrows, clip, windows};
use bauv::figures::{
    self, CurvesData, FinForcingPlot, MarginMapData, Panel, PoleZeroData, ResponseData, Series,
    TrajectoryData, ZeroPath,
};
use bauv::{Results, run_study};

#[test]
fn figure_functions_render_svg_files() {
    let dir = tempfile::tempdir().unwrap();
    let Results::Paper(r) = run_study(&small_paper()).unwrap() else {
        panic!("a paper study")
    };
    let case = &r.cases[1];
    let trace = case.trace.as_ref().unwrap();
    let data = ResponseData::new("test", trace);
    assert_eq!(data.heading.y, trace.heading_deg.y);
    assert!(data.modified_output.is_some());
    let path = dir.path().join("r.svg");
    figures::response_figure(&data, &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(
        svg.starts_with("<svg")
            && svg.contains("time [s]")
            && svg.contains("ψ [deg]")
            && svg.contains("y_a[k]")
    );
    let pz = PoleZeroData {
        title: "pz".into(),
        zeros: vec![Cx { re: -1.5, im: 0.0 }],
        poles: vec![Cx { re: 1.0, im: 0.0 }],
        closed_loop_poles: vec![Cx { re: 0.3, im: 0.2 }],
        range: 2.0,
    };
    figures::pole_zero_figure(&pz, &dir.path().join("pz.svg")).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("pz.svg")).unwrap();
    assert!(svg.contains("Re z") && svg.contains("unit circle") && svg.contains("<circle"));
    let f = &r.fin_forcing;
    let plot = FinForcingPlot {
        title: "fins".into(),
        bias_deg: f.bias_deg.clone(),
        phase: f.phase.clone(),
        fin_force: f.fin_force.clone(),
        fin_moment: f.fin_moment.clone(),
        pair_force: f.pair_force.clone(),
        pair_moment: f.pair_moment.clone(),
    };
    figures::fin_forcing_figure(&plot, &dir.path().join("fin.svg")).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("fin.svg")).unwrap();
    assert!(svg.contains("β = 20°") && svg.contains("M_z [N·m]"));
}

#[test]
fn decimation_keeps_envelope_and_ends() {
    let x: Vec<f64> = (0..10_000).map(|i| i as f64 * 1e-3).collect();
    let y: Vec<f64> = x.iter().map(|t| (t * 300.0).sin() + t).collect();
    let (dx, dy) = bauv::trace::decimate(&x, &y, 100);
    assert!(dx.len() <= 400 && dx.len() >= 200);
    assert_eq!((dx[0], *dx.last().unwrap()), (x[0], *x.last().unwrap()));
    let max = y.iter().cloned().fold(f64::MIN, f64::max);
    let min = y.iter().cloned().fold(f64::MAX, f64::min);
    assert_eq!(dy.iter().cloned().fold(f64::MIN, f64::max), max);
    assert_eq!(dy.iter().cloned().fold(f64::MAX, f64::min), min);
    assert!(dx.windows(2).all(|w| w[0] < w[1]));
}

/// The committed reports, redrawn once from their results for the tests of this file.
fn reports() -> &'static [(String, PathBuf)] {
    static DIRS: OnceLock<(tempfile::TempDir, Vec<(String, PathBuf)>)> = OnceLock::new();
    &DIRS
        .get_or_init(|| {
            let tmp = tempfile::tempdir().unwrap();
            let dirs = [
                "paper",
                "zero-atlas",
                "robustness",
                "robust-tuning",
                "output-feedback",
            ]
            .iter()
            .map(|name| {
                let dir = tmp.path().join(name);
                bauv::write_report(crate::common::committed_results(name), &dir).unwrap();
                (name.to_string(), dir)
            })
            .collect();
            (tmp, dirs)
        })
        .1
}

fn report(name: &str) -> &'static Path {
    &reports().iter().find(|(n, _)| n == name).unwrap().1
}

fn svgs(dir: &Path) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

/// The value of every `name="…"` attribute in `text`.
fn attributes(text: &str, name: &str) -> Vec<String> {
    let key = format!(" {name}=\"");
    text.split(key.as_str())
        .skip(1)
        .map(|rest| rest.split('"').next().unwrap().to_string())
        .collect()
}

/// The SVG's width attribute \[px\].
fn svg_width(svg: &str) -> f64 {
    let head = &svg[svg.find("<svg").unwrap()..];
    let head = &head[..head.find('>').unwrap()];
    attributes(head, "width")[0].parse().unwrap()
}

/// The contents of every `<text>` element, trimmed.
fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let body = &t[t.find('>').unwrap() + 1..];
            body[..body.find("</text>").unwrap()]
                .trim()
                .replace("&gt;", ">")
                .replace("&lt;", "<")
                .replace("&amp;", "&")
        })
        .collect()
}

#[test]
fn every_figure_text_prints_at_8_pt_or_more() {
    // Printed on A4 with 15 mm margins a figure is 180 mm = 680 CSS px wide; a font of f px
    // in an SVG w px wide prints at f · 680 / w · 0.75 pt.
    let mut checked = 0;
    let mut bad = Vec::new();
    for (name, dir) in reports() {
        for (file, svg) in svgs(dir) {
            let w = svg_width(&svg);
            let sizes = attributes(&svg, "font-size");
            assert!(!sizes.is_empty(), "{name}/{file} has no text");
            for s in sizes {
                let px: f64 = s.parse().unwrap();
                let pt = px * 680.0 / w * 0.75;
                if pt < 8.0 - 1e-9 {
                    bad.push(format!(
                        "{name}/{file}: font-size {px} px in {w} px prints at {pt:.2} pt"
                    ));
                }
            }
            assert!(
                figures::min_text_px(w as u32) * 680.0 / w * 0.75 >= 8.0 - 1e-9,
                "the library's rule agrees"
            );
            checked += 1;
        }
    }
    assert!(checked >= 50, "{checked} figures");
    assert!(
        bad.is_empty(),
        "text below 8 pt in print:\n{}",
        bad.join("\n")
    );
}

#[test]
fn pole_zero_maps_share_one_range_and_show_multiplicities() {
    let dir = report("paper");
    let maps: Vec<(String, PoleZeroData)> = (6..=13)
        .map(|k| {
            let stem = format!("fig{k:02}-pz");
            let text = std::fs::read_to_string(dir.join(format!("{stem}.json"))).unwrap();
            (stem, serde_json::from_str(&text).unwrap())
        })
        .collect();
    let r = maps[0].1.range;
    for (stem, m) in &maps {
        assert_eq!(m.range, r, "{stem}");
        for z in m.zeros.iter().chain(&m.poles).chain(&m.closed_loop_poles) {
            assert!(
                z.re.abs() < r && z.im.abs() < r,
                "{stem}: {z:?} outside ±{r}"
            );
        }
    }
    assert!(r >= 1.0, "the unit circle is in view");
    // Titles in words with the controller.
    let svg = |stem: &str| std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
    let (_, fig08) = &maps[2];
    assert_eq!(
        fig08.title,
        "Fig. 8: LQR, 6 Hz, fins at the cg (d_cg = 0), n_s = 4"
    );
    assert!(
        maps[5]
            .1
            .title
            .starts_with("Fig. 11: Inverse control, 8 Hz, fins forward (d_cg = 0.15 m)")
    );
    // Fig. 8: the zero 0.0331 sits on the integrator's closed-loop pole near 0: both listed.
    let notes = figures::pole_zero::overlap_notes(fig08);
    assert!(
        notes
            .iter()
            .any(|n| n.contains("zero 0.0331") && n.contains("closed-loop pole 0.0001")),
        "{notes:?}"
    );
    assert!(svg("fig08-pz").contains("overlapping: zero 0.0331"));
    // … and drawn apart in a zoom; a map without overlapping markers has none.
    assert!(texts(&svg("fig08-pz")).iter().any(|t| t == "zoom"));
    let (_, fig06) = &maps[0];
    assert_eq!(
        figures::pole_zero::clusters(fig06).is_empty(),
        !texts(&svg("fig06-pz")).iter().any(|t| t == "zoom")
    );
    // Fig. 12, the inverse twin of Fig. 8: the deadbeat double pole at 0 is drawn once with
    // its multiplicity, and the cancelled zero is listed with its pole.
    let (_, fig12) = &maps[6];
    let cl = figures::pole_zero::markers(&fig12.closed_loop_poles);
    assert!(
        cl.iter().any(|m| m.count == 2 && m.at.0.abs() < 1e-3),
        "{cl:?}"
    );
    let t = texts(&svg("fig12-pz"));
    assert!(t.iter().any(|t| t == "×2"), "{t:?}");
    let notes = figures::pole_zero::overlap_notes(fig12);
    assert!(
        notes.iter().any(|n| n.contains("zero 0.0331")
            && n.contains("closed-loop pole 0.0331")
            && n.contains("(×2)")),
        "{notes:?}"
    );
}

#[test]
fn zero_trajectories_show_direction_and_say_what_is_clipped() {
    let dir = report("zero-atlas");
    for stem in ["zeros-dcg", "zeros-freq"] {
        let data: TrajectoryData = serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("{stem}.json"))).unwrap(),
        )
        .unwrap();
        assert!(data.all_real(), "{stem}: the zeros are real");
        // Re z against the swept parameter: the direction of travel is the x axis.
        for p in &data.paths {
            assert_eq!(p.values.len(), p.zeros.len());
            assert!(p.values.windows(2).all(|w| w[0] < w[1]));
        }
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains(&data.parameter), "{stem}: parameter axis");
        let n = data.beyond();
        assert!(n > 0, "{stem}: the committed atlas has zeros beyond ±3");
        let t = texts(&svg);
        assert!(
            t.iter()
                .any(|t| t.starts_with(&format!("{n} zeros beyond |z| > 3"))),
            "{stem}: {t:?}"
        );
    }
    // A trajectory within the view says nothing about clipping.
    let inside = TrajectoryData {
        title: "t".into(),
        parameter: "p".into(),
        limit: 3.0,
        paths: vec![ZeroPath {
            label: "a".into(),
            values: vec![0.0, 1.0],
            zeros: vec![vec![Cx { re: 0.5, im: 0.0 }], vec![Cx { re: 5.0, im: 0.0 }]],
        }],
    };
    assert_eq!(inside.beyond(), 1);
    assert_eq!(
        inside.clip_notice().unwrap(),
        "1 zero beyond |z| > 3 not to scale: pinned at the edge as ▲ / ▼"
    );
    let tmp = tempfile::tempdir().unwrap();
    figures::trajectory_figure(&inside, &tmp.path().join("t.svg")).unwrap();
    assert!(
        std::fs::read_to_string(tmp.path().join("t.svg"))
            .unwrap()
            .contains("1 zero beyond")
    );
}

#[test]
fn count_axes_have_integer_ticks_and_constants_a_tight_range() {
    let n: Vec<f64> = (1..=8).map(f64::from).collect();
    let data = CurvesData {
        title: "trade-off".into(),
        panels: vec![Panel {
            caption: "ripple".into(),
            x_desc: "n_s".into(),
            y_desc: "ripple [deg]".into(),
            series: vec![Series::new("ripple", n.clone(), vec![0.1005; 8])],
            markers: true,
            integer_x: true,
            y_max: None,
            scale: Scale::Linear,
            reference_y: None,
            vlines: Vec::new(),
            marks: Vec::new(),
        }],
    };
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("c.svg");
    figures::curves_figure(&data, &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    let ticks: Vec<f64> = texts(&svg)
        .iter()
        .filter_map(|t| t.replace('−', "-").parse().ok())
        .collect();
    let (x, y): (Vec<f64>, Vec<f64>) = ticks.iter().partition(|v| **v >= 1.0);
    assert_eq!(x, n, "n_s ticks are the integers 1 … 8");
    for t in texts(&svg)
        .iter()
        .filter(|t| t.parse::<f64>().is_ok_and(|v| v >= 1.0))
    {
        assert!(!t.contains('.'), "integer tick {t}");
    }
    assert!(!y.is_empty());
    for v in &y {
        assert!(
            (0.09..=0.111).contains(v),
            "ripple tick {v} far from the constant 0.1005"
        );
    }
    // The committed trade-off figures mark n_s as integers, in each of their four panels.
    let atlas = report("zero-atlas");
    for stem in ["tradeoff", "tradeoff-margins"] {
        let data: CurvesData = serde_json::from_str(
            &std::fs::read_to_string(atlas.join(format!("{stem}.json"))).unwrap(),
        )
        .unwrap();
        assert!(data.panels.iter().all(|p| p.integer_x && p.x_desc == "n_s"));
        let t = texts(&std::fs::read_to_string(atlas.join(format!("{stem}.svg"))).unwrap());
        for k in ["1", "2", "4", "8"] {
            let count = t.iter().filter(|t| *t == k).count();
            assert!(count >= data.panels.len(), "{stem}: tick {k} {count} times");
        }
    }
}

#[test]
fn clipped_colour_bars_say_so() {
    let atlas = report("zero-atlas");
    let t = texts(&std::fs::read_to_string(atlas.join("map-ns4.svg")).unwrap());
    assert!(t.iter().any(|t| t == "≥ 3"), "{t:?}");
    let map = |v: f64| MarginMapData {
        title: "m".into(),
        freq: vec![6.0, 8.0],
        d_cg: vec![0.0, 0.1],
        values: vec![vec![Some(10.0), Some(v)], vec![Some(20.0), None]],
        label: "PM [deg]".into(),
        scale: [0.0, 60.0],
        reference: 30.0,
        contours: Vec::new(),
        points: Vec::new(),
        points_label: String::new(),
    };
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("m.svg");
    figures::margin_map_figure(&map(75.0), &path).unwrap();
    let t = texts(&std::fs::read_to_string(&path).unwrap());
    assert!(t.iter().any(|t| t == "≥ 60"), "{t:?}");
    figures::margin_map_figure(&map(50.0), &path).unwrap();
    let t = texts(&std::fs::read_to_string(&path).unwrap());
    assert!(
        t.iter().any(|t| t == "60") && !t.iter().any(|t| t.starts_with('≥')),
        "{t:?}"
    );
}

#[test]
fn legends_name_each_series_as_drawn() {
    let paper = report("paper");
    let t = texts(&std::fs::read_to_string(paper.join("tune-robust-8hz.svg")).unwrap());
    assert!(t.iter().any(|t| t.starts_with("bias limit ±")), "{t:?}");
    assert!(t.iter().any(|t| t.ends_with("(settling band)")), "{t:?}");
    assert!(!t.iter().any(|t| t == "+B" || t == "−B"));
    // The gain curves name the frequencies once, above the panels.
    let atlas = report("zero-atlas");
    let svg = std::fs::read_to_string(atlas.join("gains-dcg.svg")).unwrap();
    assert_eq!(texts(&svg).iter().filter(|t| *t == "f = 6 Hz").count(), 1);
}

#[test]
fn a_probability_axis_stops_at_one() {
    // Every design stable: the values sit at 1, and no tick may read above it.
    let x: Vec<f64> = (0..6).map(f64::from).collect();
    let data = CurvesData {
        title: "front".into(),
        panels: vec![Panel {
            caption: "P(stable)".into(),
            x_desc: "margin [%]".into(),
            y_desc: "P(stable)".into(),
            series: vec![Series::new("front", x, vec![1.0; 6])],
            markers: true,
            integer_x: false,
            y_max: Some(1.0),
            scale: Scale::Linear,
            reference_y: None,
            vlines: Vec::new(),
            marks: Vec::new(),
        }],
    };
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("p.svg");
    figures::curves_figure(&data, &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    let ticks: Vec<f64> = texts(&svg)
        .iter()
        .filter_map(|t| t.replace('−', "-").parse().ok())
        .collect();
    assert!(ticks.iter().any(|t| (*t - 1.0).abs() < 1e-12), "{ticks:?}");
    assert!(ticks.iter().all(|t| *t <= 5.0 + 1e-9), "{ticks:?}");
    assert!(
        ticks
            .iter()
            .filter(|t| **t < 1.5 && t.fract() != 0.0)
            .all(|t| *t <= 1.0),
        "{ticks:?}"
    );
}

/// The ordinate scales: a value maps to the axis and back; a logarithmic axis leaves out what
/// it cannot draw; the committed atlas draws |z| on a log axis with |z| = 1 marked and the
/// gains that pass through ±∞ on a symmetric log axis.
#[test]
fn panel_scales_round_trip_and_the_atlas_uses_them() {
    for scale in [Scale::Linear, Scale::Log, Scale::SymLog] {
        for v in [1e-3, 0.5, 1.0, 7.0, 145.0, 3e4] {
            for v in [v, -v] {
                if let Some(x) = scale.to_axis(v) {
                    let back = scale.from_axis(x);
                    assert!(
                        (back - v).abs() <= 1e-12 * v.abs(),
                        "{scale:?} {v} → {x} → {back}"
                    );
                }
            }
        }
    }
    assert_eq!(Scale::Log.to_axis(0.0), None);
    assert_eq!(Scale::Log.to_axis(-2.0), None);
    assert_eq!(Scale::SymLog.to_axis(0.0), Some(0.0));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/zero-atlas");
    let data: CurvesData =
        serde_json::from_str(&std::fs::read_to_string(dir.join("gains-dcg.json")).unwrap())
            .unwrap();
    let z = data.panels.last().unwrap();
    assert_eq!((z.scale, z.reference_y), (Scale::Log, Some(1.0)));
    assert_eq!(data.panels[0].scale, Scale::SymLog);
    assert_eq!(data.panels[3].scale, Scale::Linear);
}

/// A tuning figure with a settling spec marks its deadline: the committed faster-8hz tuning
/// (settle within 4 s) draws a vertical line at t = 4 s across the headings.
#[test]
fn the_tuning_figure_marks_the_settling_deadline() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/paper/tune-faster-8hz.json");
    let d: bauv::figures::TuningData =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let line = d.deadline.expect("a deadline");
    assert_eq!(line.x, vec![4.0, 4.0]);
    let top = d.heading[0]
        .y
        .iter()
        .fold(f64::NEG_INFINITY, |a, b| a.max(*b));
    assert!(line.y[0] <= 0.0 && line.y[1] >= top);
}

/// The x pixel of every vertical `<polyline>` of `stroke` in `svg`.
fn vertical_lines(svg: &str, stroke: &str) -> Vec<f64> {
    svg.split("<polyline")
        .skip(1)
        .filter(|p| p.contains(&format!("stroke=\"{stroke}\"")))
        .filter_map(|p| {
            let pts: Vec<(f64, f64)> = attributes(p, "points")[0]
                .split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            (pts.len() == 2 && pts[0].0 == pts[1].0 && pts[0].1 != pts[1].1).then_some(pts[0].0)
        })
        .collect()
}

/// A distribution panel draws its vertical lines where their values lie: the limit solid
/// black with its text, the nominal value dashed in its series' colour.
#[test]
fn a_panel_draws_its_limits_and_marks_at_their_values() {
    let x: Vec<f64> = (0..=10).map(|i| f64::from(i) / 10.0).collect();
    let data = CurvesData {
        title: "cdf".into(),
        panels: vec![Panel {
            caption: "settling".into(),
            x_desc: "time [s]".into(),
            y_desc: "fraction of stable samples ≤ x".into(),
            series: vec![
                Series::new("a", x.clone(), x.clone()),
                Series::new("b", x.clone(), x.clone()),
            ],
            markers: false,
            integer_x: false,
            y_max: None,
            scale: Scale::Linear,
            reference_y: None,
            vlines: vec![figures::Mark {
                label: "spec ≤ 0.5 s".into(),
                x: 0.5,
            }],
            marks: vec![figures::Mark {
                label: "a".into(),
                x: 0.25,
            }],
        }],
    };
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("c.svg");
    figures::curves_figure(&data, &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    // The series' ends give the pixels of x = 0 and x = 1.
    let first = svg
        .split("<polyline")
        .find(|p| p.contains("stroke=\"#1B9E77\"") && attributes(p, "points")[0].len() > 40)
        .unwrap();
    let xs: Vec<f64> = attributes(first, "points")[0]
        .split_whitespace()
        .map(|xy| xy.split_once(',').unwrap().0.parse().unwrap())
        .collect();
    let at = |v: f64| xs[0] + v * (xs[xs.len() - 1] - xs[0]);
    let limit = vertical_lines(&svg, "#000000");
    assert!(
        limit.iter().any(|p| (p - at(0.5)).abs() <= 1.0),
        "{limit:?}"
    );
    let nominal = vertical_lines(&svg, "#1B9E77");
    assert!(
        nominal.len() > 3 && nominal.iter().all(|p| (p - at(0.25)).abs() <= 1.0),
        "dashed, at 0.25: {nominal:?}"
    );
    assert!(texts(&svg).iter().any(|t| t == "spec ≤ 0.5 s"));
    assert!(
        texts(&svg)
            .iter()
            .any(|t| t == bauv::figures::curves::MARKS_LEGEND)
    );
}

/// The margin map's contours: on a margin that grows linearly with d_cg (and not with f) the
/// level 0.5 runs straight up the map at d_cg = 0.5, through squares with a missing corner
/// not at all; a saddle gives two segments. The map draws a design point inside its range
/// and leaves out one beyond it (never on the edge).
#[test]
fn margin_maps_draw_contours_and_the_design_points_inside_them() {
    use bauv::figures::margin_map::{Level, contour};
    let d_cg = vec![0.0, 0.25, 0.75, 1.0];
    let freq = vec![2.0, 4.0, 6.0];
    let mut values: Vec<Vec<Option<f64>>> = freq
        .iter()
        .map(|_| d_cg.iter().map(|&d| Some(d)).collect())
        .collect();
    let segments = contour(&d_cg, &freq, &values, 0.5);
    assert_eq!(segments.len(), 2, "{segments:?}");
    for s in &segments {
        for (x, _) in s {
            assert!((x - 0.5).abs() < 1e-12, "{segments:?}");
        }
    }
    let ys: Vec<f64> = segments.iter().flat_map(|s| [s[0].1, s[1].1]).collect();
    assert!(ys.contains(&2.0) && ys.contains(&6.0), "{ys:?}");
    values[2][1] = None;
    assert_eq!(contour(&d_cg, &freq, &values, 0.5).len(), 1);
    let saddle = vec![vec![Some(1.0), Some(0.0)], vec![Some(0.0), Some(1.0)]];
    assert_eq!(contour(&[0.0, 1.0], &[0.0, 1.0], &saddle, 0.5).len(), 2);
    values[2][1] = Some(0.25);
    let map = MarginMapData {
        title: "m".into(),
        freq,
        d_cg,
        values,
        label: "α".into(),
        scale: [0.0, 1.0],
        reference: 0.5,
        contours: vec![Level {
            value: 0.5,
            label: "α = 0.5".into(),
        }],
        points: vec![[0.25, 4.0], [1.5, 4.0]],
        points_label: "design points".into(),
    };
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("m.svg");
    figures::margin_map_figure(&map, &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    // One triangle on the map and one in the legend.
    assert_eq!(
        svg.matches("<polygon opacity=\"1\" fill=\"#FFFFFF\"")
            .count(),
        2
    );
    let t = texts(&svg);
    assert!(t.iter().any(|t| t == "α = 0.5") && t.iter().any(|t| t == "design points"));
    // The contour: vertical black segments, one x pixel for both squares.
    let xs = vertical_lines(&svg, "#000000");
    assert!(
        xs.iter()
            .any(|x| xs.iter().filter(|y| *y == x).count() == 2),
        "{xs:?}"
    );
}

/// Every `<polyline>` of `stroke` in `svg`: its position in the file and its points.
fn polylines(svg: &str, stroke: &str) -> Vec<(usize, Vec<(f64, f64)>)> {
    let key = format!("stroke=\"{stroke}\"");
    svg.match_indices("<polyline")
        .map(|(at, _)| (at, &svg[at..at + svg[at..].find("/>").unwrap()]))
        .filter(|(_, p)| p.contains(&key))
        .map(|(at, p)| {
            let pts = attributes(p, "points")[0]
                .split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            (at, pts)
        })
        .collect()
}

/// The heading panels of the committed paper report's time responses, redrawn: Fig. 6's
/// ripple panel draws ψ* as a dashed line over ψ(t) (its set point, given by its ends at
/// t = 0 and t_end, is clipped to the window, not dropped); Fig. 10's heading draws its 81
/// samples small, hollow and thinned, under ψ(t), and y_r over both.
#[test]
fn response_headings_draw_the_set_point_and_the_curves_over_the_samples() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/paper");
    let tmp = tempfile::tempdir().unwrap();
    let draw = |fig: &str| -> String {
        let data: ResponseData = serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("{fig}.json"))).unwrap(),
        )
        .unwrap();
        let path = tmp.path().join(format!("{fig}.svg"));
        figures::response_figure(&data, &path).unwrap();
        std::fs::read_to_string(&path).unwrap()
    };
    let setpoint = "#CC007A";
    let heading = "#1F77B4";
    // The first row of panels: y below 350 px; the right column: x beyond 480 px.
    let right = |p: &[(f64, f64)]| p.iter().all(|q| q.0 > 480.0 && q.1 > 120.0 && q.1 < 350.0);
    let left = |p: &[(f64, f64)]| p.iter().all(|q| q.0 < 480.0 && q.1 > 120.0 && q.1 < 350.0);
    let svg = draw("fig06");
    let dashes: Vec<_> = polylines(&svg, setpoint)
        .into_iter()
        .filter(|(_, p)| right(p))
        .collect();
    assert!(dashes.len() > 10, "ψ* in the ripple panel: {dashes:?}");
    assert!(
        dashes
            .iter()
            .all(|(_, p)| p.iter().all(|q| q.1 == dashes[0].1[0].1))
    );
    let ripple = polylines(&svg, heading)
        .into_iter()
        .find(|(_, p)| p.len() > 50 && right(p))
        .unwrap();
    assert!(dashes.iter().all(|(at, _)| *at > ripple.0), "ψ* over ψ(t)");
    assert!(texts(&svg).iter().filter(|t| *t == "ψ*").count() >= 2);
    let svg = draw("fig10");
    let samples: Vec<usize> = svg
        .match_indices("<circle")
        .filter(|(at, _)| {
            let c = &svg[*at..*at + svg[*at..].find("/>").unwrap()];
            let (x, y): (f64, f64) = (
                attributes(c, "cx")[0].parse().unwrap(),
                attributes(c, "cy")[0].parse().unwrap(),
            );
            x < 480.0 && y > 120.0 && y < 350.0
        })
        .map(|(at, _)| {
            let c = &svg[at..at + svg[at..].find("/>").unwrap()];
            assert!(c.contains("fill=\"none\"") && c.contains("r=\"3\""), "{c}");
            at
        })
        .collect();
    assert!(
        (20..=bauv::figures::response::MAX_MARKERS).contains(&samples.len()),
        "{}",
        samples.len()
    );
    let psi = polylines(&svg, heading)
        .into_iter()
        .find(|(_, p)| p.len() > 50 && left(p))
        .unwrap();
    assert!(
        samples.iter().all(|at| *at < psi.0),
        "ψ(t) over the samples"
    );
    let yr = polylines(&svg, setpoint)
        .into_iter()
        .filter(|(_, p)| left(p))
        .collect::<Vec<_>>();
    assert!(
        yr.len() > 10 && yr.iter().all(|(at, _)| *at > psi.0),
        "y_r on top"
    );
    assert!(texts(&svg).iter().any(|t| t == "ψ[k], every 2nd"));
}

/// A Bode axis of at most two decades is labelled at 1, 2 and 5 × 10^k, a wider one at its
/// decades (1, 2 and 5 × 10^k again when fewer than three decades lie on it); the grid keeps
/// every multiple. The committed Fig. 6 Bode figure (0.0199 to 2π rad/s) labels 0.02 … 5.
#[test]
fn bode_axes_label_sub_decades_on_short_ranges() {
    use bauv::figures::bode::{omega_label, omega_ticks};
    let (bold, light) = omega_ticks(0.1, 10.0);
    assert_eq!(bold, [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0]);
    assert_eq!(light.len(), 12, "{light:?}");
    assert_eq!(omega_ticks(0.01, 100.0).0, [0.01, 0.1, 1.0, 10.0, 100.0]);
    assert_eq!(omega_ticks(0.003, 30.0).0, [0.01, 0.1, 1.0, 10.0]);
    assert_eq!(
        omega_ticks(0.0199, std::f64::consts::TAU).0,
        [0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0]
    );
    let labels: Vec<String> = [0.02, 0.5, 1.0, 20.0].map(omega_label).to_vec();
    assert_eq!(labels, ["0.02", "0.5", "1", "20"]);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/paper");
    let data: bauv::figures::BodeData =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fig06-bode.json")).unwrap())
            .unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("b.svg");
    figures::bode_figure(&data, &path).unwrap();
    let t = texts(&std::fs::read_to_string(&path).unwrap());
    for label in ["0.02", "0.05", "0.2", "0.5", "2", "5"] {
        // Once on each of the three panels.
        assert_eq!(
            t.iter().filter(|x| *x == label).count(),
            3,
            "{label}: {t:?}"
        );
    }
}

#[test]
fn clipping_cuts_segments_at_the_box() {
    let runs = clip(
        &[(-2.0, 0.0), (0.0, 0.0), (2.0, 0.0), (2.0, 5.0), (0.5, 0.5)],
        (-1.0, 1.0),
        (-1.0, 1.0),
    );
    // (2, 5) → (0.5, 0.5) enters through y = 1 at x = 2 − 1.5·8/9.
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0], [(-1.0, 0.0), (0.0, 0.0), (1.0, 0.0)]);
    assert!((runs[1][0].0 - 2.0 / 3.0).abs() < 1e-15 && runs[1][0].1 == 1.0);
    assert_eq!(runs[1][1], (0.5, 0.5));
}

#[test]
fn the_disk_spans_the_disk_margins_gain_range() {
    let d = NyquistData {
        title: String::new(),
        re: vec![],
        im: vec![],
        disk_margin: 0.5,
        gain_crossover: None,
        phase_crossovers: vec![],
    };
    let (c, r) = d.disk().unwrap();
    // g_lo = 0.75/1.25 = 0.6, g_hi = 5/3.
    assert!((c - r + 5.0 / 3.0).abs() < 1e-15 && (c + r + 0.6).abs() < 1e-15);
}

#[test]
fn the_zoom_tells_apart_what_crowds_minus_one() {
    // A curve passing 0.01 from −1, with a disk margin of 0.02.
    let re: Vec<f64> = (0..200).map(|i| -3.0 + 0.02 * i as f64).collect();
    let im: Vec<f64> = re.iter().map(|_| -0.01).collect();
    let d = NyquistData {
        title: String::new(),
        re,
        im,
        disk_margin: 0.02,
        gain_crossover: None,
        phase_crossovers: vec![[-1.0 / 1.01, 0.0]],
    };
    let (overview, zoom) = windows(&d);
    assert_eq!(overview, REACH);
    let (c, r) = d.disk().unwrap();
    let reach = ((c + 1.0).abs() + r).max(0.01);
    assert!((zoom - 2.5 * reach).abs() < 1e-12, "{zoom}");
    // Arrows point the way the curve runs, each tip on the curve.
    let pts: Vec<(f64, f64)> = (0..=100).map(|i| (i as f64 * 0.01, 0.0)).collect();
    let a = arrows(&pts, (-1.0, 2.0), (-1.0, 1.0), 0.05);
    assert_eq!(a.len(), 3);
    for chevron in a {
        let tip = chevron[1];
        assert!(chevron[0].0 < tip.0 && chevron[2].0 < tip.0 && tip.1 == 0.0);
        assert!(chevron[0].1 > 0.0 && chevron[2].1 < 0.0);
    }
}
