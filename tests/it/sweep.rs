//! Design-space sweeps: records agree with single-point analysis and the hybrid simulation;
//! failing points are recorded and counted.

use crate::common;
use bauv::discretize::OperatingPoint;

use bauv::FinData;
use bauv::control::lqr::LqrController;
use bauv::discretize::PeriodMap;
use bauv::sim::HybridPlant;
use bauv::sim::step::StepSpec;
use bauv::sweep::{Grid, SweepRecord, SweepSettings, parse_values, run};
use bauv::transfer::{characteristic, leverrier_columns};

fn collect(grid: &Grid, s: &SweepSettings) -> (Vec<SweepRecord>, bauv::sweep::SweepSummary) {
    let mut out = Vec::new();
    let summary = run(
        grid,
        s,
        |r| {
            out.push(r.clone());
            Ok(())
        },
        |_| {},
    )
    .unwrap();
    (out, summary)
}

#[test]
fn ranges_and_lists_parse() {
    assert_eq!(parse_values("freq", "2:4:3").unwrap(), vec![2.0, 3.0, 4.0]);
    assert_eq!(parse_values("freq", "6,8").unwrap(), vec![6.0, 8.0]);
    assert_eq!(parse_values("dcg", "-0.3:0.3:1").unwrap(), vec![-0.3]);
    let v = parse_values("dcg", "-0.3:0.3:200").unwrap();
    assert_eq!((v.len(), v[0], v[199]), (200, -0.3, 0.3));
    for bad in ["2:4", "2:4:0", "a:4:3", "2:4:x", "1,,2", "nan"] {
        assert!(parse_values("freq", bad).is_err(), "{bad}");
    }
}

#[test]
fn records_equal_single_point_analysis() {
    let grid = Grid {
        freq: vec![3.0, 6.0, 8.0, 11.5],
        d_cg: vec![-0.25, 0.0, 0.15, 0.3],
        n_s: vec![1, 4, 8],
    };
    let (records, summary) = collect(
        &grid,
        &SweepSettings {
            step: StepSpec {
                horizon: 10.0,
                ..StepSpec::default()
            },
            ..SweepSettings::default()
        },
    );
    assert_eq!(records.len(), 48);
    assert_eq!(summary.points, 48);
    // Grid order: frequency, then n_s, then d_cg.
    assert_eq!(
        (records[5].freq, records[5].n_s, records[5].d_cg),
        (3.0, 4, 0.0)
    );
    for r in records.iter().step_by(5) {
        let p = common::point(r.freq, r.d_cg, r.n_s);
        let lqr = p.lqr.as_ref().unwrap();
        let k = r.gain.unwrap();
        for (got, want) in k.iter().zip(lqr.gain.iter()) {
            assert!((got - want).abs() <= 1e-12 * (1.0 + want.abs()), "{r:?}");
        }
        assert!((r.spectral_radius.unwrap() - lqr.spectral_radius()).abs() < 1e-12);
        for (z, w) in r.zeros.iter().zip(&p.transfer.zeros) {
            assert!(
                (z.re - w.re).abs() <= 1e-12 * (1.0 + w.re.abs()) && (z.im - w.im).abs() <= 1e-12
            );
        }
        assert_eq!(r.nonminimum_phase, Some(!p.transfer.is_minimum_phase()));
        let ca = p.inverse.as_ref().unwrap().c_a;
        for i in 0..3 {
            assert!((r.c_a.unwrap()[i] - ca[i]).abs() <= 1e-12 * (1.0 + ca[i].abs()));
        }
    }
}

#[test]
fn step_figures_equal_the_hybrid_simulation() {
    let s = SweepSettings {
        step: StepSpec {
            horizon: 20.0,
            points_per_period: 20,
            ..StepSpec::default()
        },
        ..SweepSettings::default()
    };
    // Whether each settles: 6 Hz at 0.15 m (Fig. 9), 5 Hz at −0.2 m and 2 Hz swing out of the
    // band in their periodic steady state (0.43°, 1.32°, 1.28° against ±0.3°).
    for (f, d, ns, settles) in [
        (8.0, 0.0, 4, true),
        (8.0, 0.15, 4, true),
        (6.0, 0.15, 4, false),
        (5.0, -0.2, 2, false),
        (10.0, 0.1, 1, true),
        (2.0, 0.0, 1, false),
    ] {
        let grid = Grid {
            freq: vec![f],
            d_cg: vec![d],
            n_s: vec![ns],
        };
        let (records, _) = collect(&grid, &s);
        let step = records[0].step.unwrap();
        let p = common::point(f, d, ns);
        let hp = HybridPlant::new(
            &common::plant(),
            &FinData::default(),
            OperatingPoint {
                freq: f,
                n_s: ns,
                d_cg: d,
            },
            20,
        )
        .unwrap();
        let sp = s.step.setpoint();
        let (m, _) = s
            .step
            .run(&hp, &mut LqrController::new(p.lqr.as_ref().unwrap(), sp))
            .unwrap();
        let at = format!("{f} Hz {d} m n_s {ns}");
        assert_eq!((step.settled, m.settled), (settles, settles), "{at}");
        assert_eq!(step.settling_time.is_some(), settles, "{at}");
        if let (Some(a), Some(b)) = (step.settling_time, m.settling_time) {
            assert!((a - b).abs() < 1e-9, "{at}: {a} vs {b}");
        }
        for (name, a, b) in [
            ("max |β|", step.max_abs_bias_deg, m.max_abs_bias_deg),
            ("wrong way", step.wrong_way_deg, m.wrong_way_deg),
            ("overshoot", step.overshoot_deg, m.overshoot_deg),
            ("ripple", step.ripple_deg, m.ripple_deg),
            ("intersample", step.intersample_deg, m.intersample_deg),
            (
                "terminal",
                step.terminal_sample_error_deg,
                m.terminal_sample_error_deg,
            ),
            ("first sample", step.first_sample_deg, m.first_sample_deg),
            (
                "steady state",
                step.steady_state_deviation_deg.unwrap(),
                m.steady_state_deviation_deg.unwrap(),
            ),
        ] {
            assert!((a - b).abs() < 1e-9, "{at} {name}: {a} vs {b}");
        }
    }
}

#[test]
fn records_have_null_settling_times_where_the_heading_does_not_settle() {
    // 6 Hz, d_cg = 0.15 m: not settled on 20 or 40 s horizons (the settling time used to be
    // the horizon's end); in JSON a null settling time and `settled: false`, in CSV an empty
    // cell.
    for horizon in [20.0, 40.0] {
        let s = SweepSettings {
            step: StepSpec {
                horizon,
                ..StepSpec::default()
            },
            ..SweepSettings::default()
        };
        let grid = Grid {
            freq: vec![6.0, 8.0],
            d_cg: vec![0.15],
            n_s: vec![4],
        };
        let (records, _) = collect(&grid, &s);
        let json = serde_json::to_value(records[0].step.unwrap()).unwrap();
        assert_eq!(json["settled"], false);
        assert!(json["settling_time"].is_null());
        let row = bauv::sweep::csv_row(&records[0]);
        let header: Vec<&str> = bauv::sweep::CSV_HEADER.split(',').collect();
        let col = header.iter().position(|h| *h == "settling_time_s").unwrap();
        assert_eq!(row.split(',').nth(col), Some(""), "{row}");
        // 8 Hz settles at 3.72 s on either horizon.
        let t = records[1].step.unwrap().settling_time.unwrap();
        assert!((t - 3.725).abs() < 0.01, "{t}");
    }
}

#[test]
fn a_failing_point_is_recorded_and_counted() {
    // B_d is affine in d_cg, so the numerator at z = 1 is too: solve for the d_cg that puts
    // a zero exactly at z = 1 (6 Hz, n_s = 4), where the integrator cannot be stabilized.
    let map = PeriodMap::new(&common::plant(), &FinData::default(), 6.0).unwrap();
    let mp = map.multi(4);
    let n_at_1 = |b: nalgebra::Vector3<f64>| {
        let den = characteristic(&mp.A_d);
        let n = bauv::vehicle::C * leverrier_columns(&mp.A_d, &b, &den);
        n[0] + n[1] + n[2]
    };
    let (n0, n1) = (n_at_1(mp.S * map.B.base), n_at_1(mp.S * map.B.slope));
    let d_star = -n0 / n1;
    assert!((d_star - 0.41793456).abs() < 1e-6, "{d_star}");
    let grid = Grid {
        freq: vec![6.0],
        d_cg: vec![0.0, d_star, 0.3],
        n_s: vec![4],
    };
    let (records, summary) = collect(
        &grid,
        &SweepSettings {
            step: StepSpec {
                horizon: 10.0,
                ..StepSpec::default()
            },
            ..SweepSettings::default()
        },
    );
    assert_eq!(summary.points, 3);
    assert_eq!(summary.failed, 1, "{records:?}");
    assert_eq!(summary.ok, 2);
    let bad = &records[1];
    assert_eq!(bad.status, "failed");
    let reason = bad.reason.as_deref().unwrap();
    assert!(
        reason.contains("LQR") && reason.contains("not reachable"),
        "{reason}"
    );
    assert!(bad.gain.is_none() && bad.step.is_none());
    assert!(bad.zeros.iter().any(|z| (z.re - 1.0).abs() < 1e-9));
}

#[test]
fn sweep_cli_writes_csv_and_json_and_rejects_bad_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("s.json");
    let out = common::bauv_command(&[
        "sweep",
        "--freq",
        "6,8",
        "--dcg",
        "0:0.15:2",
        "--ns",
        "4",
        "--duration",
        "10",
        "--quiet",
        "--json",
        json.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["records"].as_array().unwrap().len(), 4);
    assert_eq!(v["summary"]["points"], 4);
    let z = v["records"][0]["zeros"][0]["re"].as_f64().unwrap();
    assert!((z + 1.6813).abs() < 1e-4);
    let out = common::bauv_command(&[
        "sweep",
        "--freq",
        "6",
        "--dcg",
        "0",
        "--ns",
        "4",
        "--duration",
        "5",
        "--quiet",
    ])
    .output()
    .unwrap();
    let csv = String::from_utf8(out.stdout).unwrap();
    assert_eq!(csv.lines().count(), 2);
    assert!(csv.starts_with("freq_hz,d_cg_m,n_s,status"));
    for (flag, value) in [
        ("--freq", "2:12"),
        ("--freq", "-1,2"),
        ("--dcg", "a:b:3"),
        ("--ns", "0,4"),
    ] {
        let out = common::bauv_command(&["sweep", flag, value, "--quiet"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.trim_end().lines().count() == 1,
            "{flag} {value}: {err}"
        );
        assert!(err.contains(value), "{err}");
    }
}

#[test]
fn boundary_points_have_a_zero_on_the_unit_circle() {
    let grid = Grid {
        freq: parse_values("freq", "2:12:11").unwrap(),
        d_cg: parse_values("dcg", "-0.3:0.3:25").unwrap(),
        n_s: vec![1, 2, 4],
    };
    let s = SweepSettings::default();
    let b = bauv::sweep::boundary(&grid, &s).unwrap();
    assert!(
        !b.is_empty(),
        "the minimum-phase region has an edge in this range"
    );
    for p in &b {
        assert!((p.modulus - 1.0).abs() <= 1e-9, "{p:?}");
        // Independently: the zeros at that design point, from a fresh analysis.
        let point = common::point(p.freq, p.d_cg, p.n_s);
        let m = point.transfer.max_zero_modulus();
        assert!((m - 1.0).abs() <= 1e-9, "{p:?}: {m}");
        // The side flips across the boundary.
        let mp = |d: f64| common::point(p.freq, d, p.n_s).transfer.is_minimum_phase();
        assert_eq!(mp(p.d_cg + 1e-6), p.minimum_phase_above, "{p:?}");
        assert_eq!(mp(p.d_cg - 1e-6), !p.minimum_phase_above, "{p:?}");
    }
}

#[test]
fn intersample_deviation_equals_the_hybrid_simulation() {
    let s = SweepSettings {
        step: StepSpec {
            horizon: 15.0,
            points_per_period: 20,
            ..StepSpec::default()
        },
        ..SweepSettings::default()
    };
    for (f, d, ns) in [(8.0, 0.0, 8), (6.0, 0.15, 2)] {
        let grid = Grid {
            freq: vec![f],
            d_cg: vec![d],
            n_s: vec![ns],
        };
        let (records, _) = collect(&grid, &s);
        let p = common::point(f, d, ns);
        let hp = HybridPlant::new(
            &common::plant(),
            &FinData::default(),
            OperatingPoint {
                freq: f,
                n_s: ns,
                d_cg: d,
            },
            20,
        )
        .unwrap();
        let resp = hp
            .simulate(
                &mut LqrController::new(p.lqr.as_ref().unwrap(), s.step.setpoint()),
                15.0,
            )
            .unwrap();
        let want = bauv::sim::step::intersample_deviation(&resp, 0.0).to_degrees();
        let got = records[0].step.unwrap().intersample_deg;
        assert!((got - want).abs() < 1e-9, "{f} Hz: {got} vs {want}");
    }
}

#[test]
fn records_stream_out_in_grid_order_window_by_window() {
    // 300 frequencies × 2 n_s × 3 d_cg: several windows of work. The sink receives every
    // record in grid order, and the first window's records before the rest are computed.
    let grid = Grid {
        freq: parse_values("freq", "2:12:300").unwrap(),
        d_cg: vec![-0.1, 0.0, 0.1],
        n_s: vec![1, 2],
    };
    let s = SweepSettings {
        step: StepSpec {
            horizon: 1e-9,
            ..StepSpec::default()
        },
        ..SweepSettings::default()
    };
    let mut order = Vec::new();
    let mut at_progress = Vec::new();
    let summary = bauv::sweep::run_mapped(
        &grid,
        &s,
        |r| (r.freq, r.n_s, r.d_cg),
        |key| {
            order.push(key);
            Ok(())
        },
        |done| at_progress.push(done),
    )
    .unwrap();
    let want: Vec<(f64, u32, f64)> = grid
        .freq
        .iter()
        .flat_map(|&f| {
            grid.n_s
                .iter()
                .flat_map(move |&n| [-0.1, 0.0, 0.1].map(|d| (f, n, d)))
        })
        .collect();
    assert_eq!(order, want);
    assert_eq!(summary.points, 1800);
    assert!(
        at_progress.len() >= 2 && at_progress[0] < 1800,
        "{at_progress:?}"
    );
    assert_eq!(*at_progress.last().unwrap(), 1800);
}

#[test]
fn records_carry_both_loops_margins_as_analyze_gives_them() {
    let grid = Grid {
        freq: vec![6.0, 8.0],
        d_cg: vec![0.0, 0.15],
        n_s: vec![1, 4],
    };
    let s = SweepSettings {
        step: StepSpec {
            horizon: 1e-9,
            ..StepSpec::default()
        },
        ..SweepSettings::default()
    };
    let (records, _) = collect(&grid, &s);
    assert_eq!(records.len(), 8);
    let header: Vec<&str> = bauv::sweep::CSV_HEADER.split(',').collect();
    assert_eq!(header.last(), Some(&"reason"));
    for r in &records {
        let o = common::bauv(&[
            "analyze",
            "--freq",
            &r.freq.to_string(),
            "--dcg",
            &r.d_cg.to_string(),
            "--ns",
            &r.n_s.to_string(),
            "--json",
        ]);
        let j: serde_json::Value = serde_json::from_str(&common::stdout(&o)).unwrap();
        let rec = serde_json::to_value(r).unwrap();
        for (loop_key, from_analyze) in [
            ("margins", &j["margins"]),
            ("inverse_margins", &j["inverse"]["margins"]),
        ] {
            for field in [
                "phase_margin_deg",
                "gain_crossover_rad_s",
                "gain_margin_lower",
                "gain_margin_upper",
                "delay_margin_s",
                "disk_margin",
                "disk_phase_margin_deg",
                "sensitivity_peak",
                "complementary_sensitivity_peak",
            ] {
                let (a, b) = (
                    rec[loop_key][field].as_f64().unwrap(),
                    from_analyze[field].as_f64().unwrap(),
                );
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs(),
                    "{loop_key}.{field} at {} Hz, {} m, n_s = {}: {a} vs {b}",
                    r.freq,
                    r.d_cg,
                    r.n_s
                );
            }
            assert_eq!(
                rec[loop_key]["disk_gain_range"],
                from_analyze["disk_gain_range"]
            );
        }
        // The CSV columns hold the same numbers.
        let row = bauv::sweep::csv_row(r);
        let cells: Vec<&str> = row.split(',').collect();
        let cell = |name: &str| -> f64 {
            let i = header.iter().position(|h| *h == name).unwrap();
            cells[i].parse().unwrap()
        };
        let m = r.margins.unwrap();
        assert_eq!(cell("phase_margin_deg"), m.phase_margin_deg.unwrap());
        assert_eq!(cell("disk_margin"), m.disk_margin);
        assert_eq!(cell("disk_gain_low"), m.disk_gain_range.0);
        assert_eq!(
            cell("inv_sensitivity_peak"),
            r.inverse_margins.unwrap().sensitivity_peak
        );
    }
    // The paper's point: 18.58° for the LQR loop.
    let p = records
        .iter()
        .find(|r| r.freq == 8.0 && r.d_cg == 0.0 && r.n_s == 4)
        .unwrap();
    assert!((p.margins.unwrap().phase_margin_deg.unwrap() - 18.5837).abs() < 1e-3);
}

/// The points between two progress calls of a sweep on a pool of `threads` threads, checking
/// on the way that every point is handed over once, in grid order, and refused (so that a
/// million of them cost no design).
fn windows_of(grid: &Grid, threads: usize) -> Vec<usize> {
    let s = SweepSettings::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let (nn, nd) = (grid.n_s.len(), grid.d_cg.len());
    let mut next = 0usize;
    let mut done = vec![0];
    let summary = pool
        .install(|| {
            bauv::sweep::run_mapped(
                grid,
                &s,
                |r| (r.freq, r.n_s, r.d_cg, r.status),
                |(f, n, d, status)| {
                    let (i_f, rest) = (next / (nn * nd), next % (nn * nd));
                    let want = (grid.freq[i_f], grid.n_s[rest / nd], grid.d_cg[rest % nd]);
                    assert_eq!((f, n, d), want, "record {next}");
                    assert_eq!(status, bauv::sweep::Status::Failed, "record {next}");
                    next += 1;
                    Ok(())
                },
                |points| done.push(points),
            )
        })
        .unwrap();
    assert_eq!((summary.points, next), (grid.len(), grid.len()));
    assert_eq!(*done.last().unwrap(), grid.len());
    done.windows(2).map(|w| w[1] - w[0]).collect()
}

/// Work is cut so that a window is bounded whatever the grid: on pools of 1 to 64 threads and
/// d_cg axes of 1 to a million points, each window (the points between two progress calls)
/// holds at least 4 chunks per thread unless it is the last, and at most
/// max(2^15, 4 · threads · CHUNK_POINTS) points, however long the axis. The points are ones
/// whose model is refused (n_s = 1000 at 2 to 8 Hz: e^{AT*} grows past its bound).
#[test]
fn work_is_cut_so_a_window_is_bounded_whatever_the_grid() {
    use bauv::sweep::CHUNK_POINTS;
    let axis =
        |n: usize| -> Vec<f64> { (0..n).map(|i| -0.1 + 0.2 * i as f64 / n as f64).collect() };
    for threads in [1, 2, 8, 64] {
        for d_len in [1, 7, 200, 512, 513, 1000, 40_000, 1_000_000] {
            let grid = Grid {
                freq: vec![8.0],
                d_cg: axis(d_len),
                n_s: vec![1000],
            };
            let w = windows_of(&grid, threads);
            // A chunk holds at least min(d_len, CHUNK_POINTS / 2) points (the axis cut evenly
            // into pieces of at most CHUNK_POINTS); only the last window holds the axis's
            // last, shorter chunk.
            let least = 4 * threads * d_len.min(CHUNK_POINTS / 2);
            assert!(
                w[..w.len() - 1].iter().all(|&p| p >= least),
                "{threads} threads, {d_len} points: {w:?}"
            );
            let held = (1 << 15).max(4 * threads * CHUNK_POINTS);
            assert!(
                w.iter().all(|&p| p <= held),
                "{threads} threads, {d_len} points: {w:?}"
            );
            // A million fin positions on 2 threads: 1954 chunks of 512 (the last of 64), 64 at
            // a time (32 768 points held).
            if (threads, d_len) == (2, 1_000_000) {
                let mut want = vec![64 * 512; 30];
                want.push(33 * 512 + 64);
                assert_eq!(w, want);
            }
        }
    }
    // The 200 × 200 × 8 sweep's d_cg axis on 2 threads: 128 whole d_cg axes per window, here
    // over 65 frequencies × 2 n_s.
    let grid = Grid {
        freq: (0..65).map(|i| 2.0 + 6.0 * f64::from(i) / 64.0).collect(),
        d_cg: axis(200),
        n_s: vec![1000, 50_000],
    };
    assert_eq!(windows_of(&grid, 2), [128 * 200, 2 * 200]);
}
