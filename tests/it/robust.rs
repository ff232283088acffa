//! Robustness: the uncertainty model, the Monte Carlo of one design point, the realism
//! controller, sharding and merging, and `bauv robust` / `bauv merge`.

use crate::common::{bauv, code, stderr, stdout};
use bauv::analysis::DesignSpec;
use bauv::control::lqr::LqrController;
use bauv::discretize::OperatingPoint;
use bauv::robust::montecarlo::{Figure, Spec};
use bauv::robust::stats::{
    Proportion, binomial_tail, clopper_pearson_lower, ln_gamma, samples_to_certify, wilson,
};
use bauv::robust::uncertainty::Stream;
use bauv::robust::{
    Distribution, Evaluator, Realism, RealisticLqr, RobustRequest, Shard, Uncertainty, merge, run,
    run_shard,
};
use bauv::sim::HybridPlant;
use bauv::sim::step::{StepFigures as SimStep, StepSpec};

fn uncertainty(uniform: &str, normal: &str) -> Uncertainty {
    let mut u = Uncertainty::none();
    if !uniform.is_empty() {
        u.push_list(Distribution::Uniform, uniform).unwrap();
    }
    if !normal.is_empty() {
        u.push_list(Distribution::Normal, normal).unwrap();
    }
    u
}

fn request(freq: f64, d_cg: f64, u: Uncertainty, samples: usize) -> RobustRequest {
    RobustRequest {
        design: DesignSpec {
            freq,
            d_cg,
            ..DesignSpec::default()
        },
        uncertainty: u,
        samples,
        seed: 11,
        ..RobustRequest::default()
    }
}

/// The hybrid simulation's step figures of `design`'s vehicle under the gain `k_from`.
fn simulated(design: &DesignSpec, gain_from: &DesignSpec, s: &StepSpec) -> SimStep {
    let lqr = gain_from.analyze().unwrap().lqr.unwrap();
    let plant = HybridPlant::new(
        &design.plant().unwrap(),
        &design.fins,
        design.operating_point(),
        s.points_per_period,
    )
    .unwrap();
    s.run(&plant, &mut LqrController::new(&lqr, s.setpoint()))
        .unwrap()
        .0
}

#[test]
fn zero_uncertainty_reproduces_the_nominal_design_exactly() {
    for (f, d) in [(8.0, 0.0), (8.0, 0.15), (6.0, 0.0), (6.0, 0.15)] {
        // Widths of zero: every sample is the nominal plant.
        let req = request(f, d, uncertainty("y_v=0,f_b=0,d_cg=0", "n_r=0"), 8);
        let s = run(&req).unwrap();
        let point = req.design.analyze().unwrap();
        let lqr = point.lqr.as_ref().unwrap();
        assert_eq!(s.stable_fraction, 1.0);
        assert_eq!(s.nonminimum_phase_fraction, 1.0);
        let q = &s.quantiles;
        // The closed loop, the zeros and the margins of the analysis, bit for bit.
        assert_eq!(q.spectral_radius.max, Some(lqr.spectral_radius()));
        assert_eq!(q.spectral_radius.p5, Some(lqr.spectral_radius()));
        assert_eq!(s.nominal.spectral_radius, lqr.spectral_radius());
        assert_eq!(
            s.nominal.max_zero_modulus,
            point.transfer.max_zero_modulus()
        );
        let m = point.lqr_margins().unwrap();
        let n = s.nominal.margins.unwrap();
        assert_eq!(n.disk_margin, m.disk_margin);
        assert_eq!(n.gain_margin_upper, m.gain_margin_upper);
        assert_eq!(n.phase_margin_deg, m.phase_margin_deg);
        assert_eq!(q.disk_margin.max, Some(m.disk_margin));
        assert_eq!(s.gain, [lqr.gain[0], lqr.gain[1], lqr.gain[2], lqr.gain[3]]);
        // The step of the hybrid simulation, at the same output points.
        let sim = simulated(&req.design, &req.design, &req.step);
        let step = s.nominal.step.unwrap();
        assert_eq!(step.settling_s, sim.settling_time, "{f} Hz, {d} m");
        assert!((step.max_bias_deg - sim.max_abs_bias_deg).abs() < 1e-9);
        assert!((step.wrong_way_deg - sim.wrong_way_deg).abs() < 1e-9);
        assert!((step.ripple_deg - sim.ripple_deg).abs() < 1e-9);
        assert_eq!(q.settling_s.p50, step.settling_s);
        assert_eq!(s.sensitivity.len(), 4);
        assert!(s.sensitivity.iter().all(|x| x.spearman == 0.0));
    }
}

#[test]
fn a_sample_equals_the_analysis_and_simulation_of_its_perturbed_vehicle() {
    let req = request(
        8.0,
        0.0,
        uncertainty(
            "mass=0.1,iz=0.1,y_v=0.2,n_r=0.2,f_b=0.1,m_b=0.1",
            "d_cg=0.003",
        ),
        20,
    );
    let ev = Evaluator::new(&req).unwrap();
    let all = ev.samples(0..20).unwrap();
    for i in [0u64, 7, 19] {
        let rec = ev.sample(i).unwrap();
        assert_eq!(
            rec, all[i as usize],
            "a sample does not depend on its neighbours"
        );
        let p = ev.perturb(&rec.delta).unwrap();
        let spec = DesignSpec {
            vehicle: p.vehicle.clone(),
            fins: p.fins.clone(),
            d_cg: p.d_cg,
            ..req.design.clone()
        };
        // The sampled vehicle's own design point: its zeros and its discrete model.
        let point = spec.analyze().unwrap();
        assert_eq!(
            rec.figures.max_zero_modulus,
            point.transfer.max_zero_modulus()
        );
        assert_eq!(
            rec.figures.nonminimum_phase,
            !point.transfer.is_minimum_phase()
        );
        // The nominal gain on it.
        let k = ev.design().gain;
        let (a, b) = bauv::control::lqr::augment(&point.model);
        let rho = bauv::riccati::spectral_radius(&(a - b * k));
        assert_eq!(rec.figures.spectral_radius, rho);
        assert!(rec.figures.stable);
        // The hybrid simulation of the perturbed vehicle under the nominal controller.
        let sim = simulated(&spec, &req.design, &req.step);
        let step = rec.figures.step.unwrap();
        assert_eq!(step.settling_s, sim.settling_time);
        assert!((step.max_bias_deg - sim.max_abs_bias_deg).abs() < 1e-9);
        assert!((step.wrong_way_deg - sim.wrong_way_deg).abs() < 1e-9);
        assert!((step.ripple_deg - sim.ripple_deg).abs() < 1e-9);
        // Parameters really moved.
        assert!(rec.delta.iter().all(|d| *d != 0.0));
        assert_ne!(p.vehicle.mass, req.design.vehicle.mass);
    }
}

#[test]
fn draws_stay_in_their_box_and_physical() {
    let u = uncertainty("mass=0.5,y_vdot=0.9", "iz=0.3,n_rdot=0.3,d_cg=0.3");
    let (v, fins) = (bauv::Vehicle::default(), bauv::FinData::default());
    let mut redraws = 0;
    for i in 0..2000 {
        let (delta, draws) = u.draw(5, i, &v, &fins, 0.0).unwrap();
        redraws += draws - 1;
        assert!(delta[0].abs() <= 0.5 && delta[1].abs() <= 0.9);
        assert!(delta[2..].iter().all(|d| d.abs() <= 0.9 + 1e-15));
        let p = u.apply(&delta, &v, &fins, 0.0).unwrap();
        assert!(p.vehicle.model().is_ok());
        assert!(p.vehicle.mass > 0.0 && p.vehicle.iz > 0.0);
    }
    // The same (seed, index), the same draw.
    assert_eq!(
        u.draw(5, 1234, &v, &fins, 0.0).unwrap(),
        u.draw(5, 1234, &v, &fins, 0.0).unwrap()
    );
    assert_ne!(
        u.draw(5, 1234, &v, &fins, 0.0).unwrap().0,
        u.draw(6, 1234, &v, &fins, 0.0).unwrap().0
    );
    assert_eq!(redraws, 0, "these widths never make the vehicle unphysical");
    // Widths that could flip a sign are refused, naming the parameter.
    let mut bad = Uncertainty::none();
    let e = bad.push_list(Distribution::Uniform, "n_r=1.0").unwrap_err();
    assert!(e.to_string().contains("n_r"), "{e}");
    let e = bad.push_list(Distribution::Normal, "f_b=0.4").unwrap_err();
    assert!(e.to_string().contains("f_b"), "{e}");
}

#[test]
fn the_wilson_interval_covers_a_known_probability_at_its_rate() {
    // Bernoulli(0.3) events from the sample streams: 4000 runs of 60 trials.
    let (p, n, runs) = (0.3, 60, 4000);
    let mut covered = 0;
    for seed in 0..runs {
        let k = (0..n)
            .filter(|&i| Stream::new(seed, i as u64).uniform() < p)
            .count();
        let [lo, hi] = wilson(k, n);
        covered += usize::from(lo <= p && p <= hi);
    }
    let rate = covered as f64 / runs as f64;
    assert!((0.93..=0.97).contains(&rate), "coverage {rate}");
    assert_eq!(Proportion::new(0, 0).ci95, [0.0, 1.0]);
    let [lo, hi] = wilson(0, 100);
    assert_eq!(lo, 0.0);
    assert!((hi - 0.036994).abs() < 1e-5, "{hi}");
}

#[test]
fn the_stable_fraction_covers_a_known_probability_of_stability() {
    // Fins 0.15 m ahead at 8 Hz: the nominal loop is stable only for d_cg within a few
    // millimetres of the design; the interval of d_cg offsets that keep it stable is found by
    // bisection, so with d_cg uniform on ±1 cm the probability of stability is known.
    let u = uncertainty("d_cg=0.01", "");
    let base = RobustRequest {
        step: StepSpec {
            horizon: 0.5,
            points_per_period: 1,
            ..StepSpec::default()
        },
        search: bauv::robust::montecarlo::SearchSettings {
            starts: 0,
            rounds: 0,
        },
        ..request(8.0, 0.15, u, 50)
    };
    let ev = Evaluator::new(&base).unwrap();
    let edge = |outside: f64| {
        let (mut a, mut b) = (0.0, outside);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if ev.radius(&[m]).unwrap() < 1.0 {
                a = m;
            } else {
                b = m;
            }
        }
        a
    };
    let (lo, hi) = (edge(-0.01), edge(0.01));
    let p = (hi - lo) / 0.02;
    assert!(p > 0.1 && p < 0.5, "P(stable) = {p}");
    let runs = 120;
    let mut covered = 0;
    for seed in 0..runs {
        let s = run(&RobustRequest {
            seed,
            ..base.clone()
        })
        .unwrap();
        covered += usize::from(s.stable_ci95[0] <= p && p <= s.stable_ci95[1]);
    }
    let rate = covered as f64 / runs as f64;
    assert!(rate >= 0.88, "coverage {rate} of P = {p}");
}

#[test]
fn saturation_above_the_peak_bias_changes_nothing() {
    let u = uncertainty("y_v=0.2,n_r=0.2,f_b=0.1", "");
    let plain = request(8.0, 0.0, u, 40);
    let saturated = RobustRequest {
        realism: Realism {
            max_bias_deg: Some(20.0),
            rate_limit_deg: Some(30.0),
            anti_windup: true,
            ..Realism::default()
        },
        ..plain.clone()
    };
    let (a, b) = (run(&plain).unwrap(), run(&saturated).unwrap());
    assert!(a.quantiles.max_bias_deg.max.unwrap() < 3.0);
    assert_eq!(a, b);
    // With every effect off the law is the LQR controller's, bias for bias.
    let design = DesignSpec::default();
    let lqr = design.analyze().unwrap().lqr.unwrap();
    let plant = HybridPlant::new(
        &design.plant().unwrap(),
        &design.fins,
        OperatingPoint {
            freq: 8.0,
            n_s: 4,
            d_cg: 0.0,
        },
        10,
    )
    .unwrap();
    let sp = 15f64.to_radians();
    let r1 = plant
        .simulate(&mut LqrController::new(&lqr, sp), 20.0)
        .unwrap();
    let r2 = plant
        .simulate(
            &mut RealisticLqr::new(lqr.gain, sp, Realism::default(), 0),
            20.0,
        )
        .unwrap();
    assert_eq!(r1.samples.beta, r2.samples.beta);
    assert_eq!(r1.psi, r2.psi);
}

#[test]
fn anti_windup_keeps_the_integral_state_bounded_when_the_limit_binds() {
    let design = DesignSpec::default();
    let lqr = design.analyze().unwrap().lqr.unwrap();
    let plant = HybridPlant::new(
        &design.plant().unwrap(),
        &design.fins,
        OperatingPoint {
            freq: 8.0,
            n_s: 4,
            d_cg: 0.0,
        },
        5,
    )
    .unwrap();
    let sp = 15f64.to_radians();
    let run_for = |limit: f64, anti_windup: bool, duration: f64| {
        let realism = Realism {
            max_bias_deg: Some(limit),
            anti_windup,
            ..Realism::default()
        };
        let mut c = RealisticLqr::new(lqr.gain, sp, realism, 0);
        let r = plant.simulate(&mut c, duration).unwrap();
        let peak = r.beta.iter().fold(0.0f64, |m, b| m.max(b.abs()));
        assert!(peak <= limit.to_radians() + 1e-15);
        (c.largest_integral(), peak, *r.psi.last().unwrap())
    };
    // The unlimited loop uses 1.42°; at 1.2° the limit binds and the loop still settles.
    let (x_free, _, _) = run_for(90.0, true, 60.0);
    let (x_held, peak, last) = run_for(1.2, true, 60.0);
    assert!(
        (peak - 1.2f64.to_radians()).abs() < 1e-15,
        "the limit binds"
    );
    assert!((last - sp).abs() < 0.02 * sp);
    assert!(x_held < 1.1 * x_free, "{x_held} against {x_free}");
    // At 1.0° the directionally unstable vehicle escapes under the limit (with or without
    // anti-windup); without anti-windup the integral state grows without bound, with it the
    // integral state stays within twice the unlimited loop's.
    let (x_wound, _, _) = run_for(1.0, false, 60.0);
    let (x_held_60, _, _) = run_for(1.0, true, 60.0);
    let (x_held_120, _, psi) = run_for(1.0, true, 120.0);
    assert!(psi.abs() > 1.0, "the heading escapes: ψ = {psi} rad");
    assert!(x_wound > 1e6, "{x_wound}");
    assert!(x_held_60 < 2.0 * x_free, "{x_held_60} against {x_free}");
    assert_eq!(x_held_120, x_held_60, "held: no growth after 60 s");
}

#[test]
fn sharded_and_merged_equals_the_whole_run() {
    let mut req = request(
        6.0,
        0.0,
        uncertainty("y_v=0.2,n_v=0.2,f_b=0.1", "d_cg=0.002"),
        37,
    );
    req.specs = vec![
        Spec {
            figure: Figure::SettlingS,
            bound: 6.0,
        },
        Spec {
            figure: Figure::DiskMargin,
            bound: 0.2,
        },
    ];
    let whole = run(&req).unwrap();
    for m in [1, 3, 5] {
        let mut shards: Vec<_> = (0..m)
            .map(|k| run_shard(&req, Shard { k, m }).unwrap())
            .collect();
        // Through their files' text, in any order.
        shards.reverse();
        let shards: Vec<_> = shards
            .iter()
            .map(|s| serde_json::from_str(&serde_json::to_string(s).unwrap()).unwrap())
            .collect();
        assert_eq!(merge(&shards).unwrap(), whole, "{m} shards");
    }
    // A missing or repeated shard is refused.
    let s0 = run_shard(&req, Shard { k: 0, m: 2 }).unwrap();
    assert!(
        merge(std::slice::from_ref(&s0))
            .unwrap_err()
            .to_string()
            .contains("missing")
    );
    assert!(
        merge(&[s0.clone(), s0.clone()])
            .unwrap_err()
            .to_string()
            .contains("twice")
    );
    // A shard written while the step's horizon was named `duration` merges with one of today.
    let text = serde_json::to_string(&s0).unwrap();
    assert!(text.contains(r#""horizon":30.0"#), "{text}");
    let old: bauv::robust::montecarlo::ShardFile =
        serde_json::from_str(&text.replace(r#""horizon":30.0"#, r#""duration":30.0"#)).unwrap();
    assert_eq!(old, s0);
    let s1 = run_shard(&req, Shard { k: 1, m: 2 }).unwrap();
    assert_eq!(merge(&[old, s1]).unwrap(), whole);
}

#[test]
fn cli_robust_is_reproducible_shards_merge_to_the_same_bytes_and_bad_options_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "robust",
        "--freq",
        "8",
        "--dcg",
        "0",
        "--ns",
        "4",
        "--uniform",
        "y_v=0.1,n_r=0.1,f_b=0.05",
        "--normal",
        "d_cg=0.002",
        "--samples",
        "30",
        "--seed",
        "4",
        "--spec",
        "settling_s=6,phase_margin_deg=15",
        "--json",
    ];
    let whole = bauv(&args);
    assert_eq!(code(&whole), 0, "{}", stderr(&whole));
    assert_eq!(
        stdout(&whole),
        stdout(&bauv(&args)),
        "same seed, same bytes"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&whole)).unwrap();
    assert_eq!(v["samples"], 30);
    assert!(v["stable_fraction"].as_f64().unwrap() > 0.9);
    assert_eq!(v["stable_ci95"].as_array().unwrap().len(), 2);
    assert!(
        v["worst_found"]["point"]["figures"]["spectral_radius"]
            .as_f64()
            .unwrap()
            >= v["worst"]["figures"]["spectral_radius"].as_f64().unwrap()
    );
    let mut files = Vec::new();
    for k in 0..3 {
        let f = dir.path().join(format!("s{k}.json"));
        let shard = format!("{k}/3");
        let mut a: Vec<&str> = args[..args.len() - 1].to_vec();
        a.extend(["--shard", &shard, "--out", f.to_str().unwrap()]);
        let o = bauv(&a);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        assert!(stderr(&o).contains("wrote samples"));
        files.push(f);
    }
    let mut m = vec!["merge", "--json"];
    m.extend(files.iter().rev().map(|f| f.to_str().unwrap()));
    let merged = bauv(&m);
    assert_eq!(code(&merged), 0, "{}", stderr(&merged));
    assert_eq!(stdout(&merged), stdout(&whole));
    // The table, too.
    let table = bauv(&args[..args.len() - 1]);
    assert!(stdout(&table).contains("Wilson"), "{}", stdout(&table));
    for (bad, option) in [
        (vec!["robust", "--samples", "5000000"], "--samples"),
        (vec!["robust", "--uniform", "y_q=0.1"], "--uniform"),
        (vec!["robust", "--normal", "n_r=0.5"], "--normal"),
        (vec!["robust", "--spec", "speed=3"], "--spec"),
        (
            vec!["robust", "--shard", "4/4", "--out", "/tmp/x"],
            "--shard",
        ),
    ] {
        let o = bauv(&bad);
        assert_eq!(code(&o), 2, "{bad:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(option), "{bad:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).trim_end().lines().count(), 1);
    }
    let o = bauv(&["robust", "--samples", "5000000"]);
    assert!(stderr(&o).contains("1000000"), "{}", stderr(&o));
}

/// The progress hooks of `bauv robust` and `bauv robust-atlas`: every sample (grid point) is
/// counted once, the counts reach the total, and the results are those of the plain runs.
#[test]
fn progress_counts_every_sample_and_changes_nothing() {
    use std::sync::Mutex;
    let req = request(8.0, 0.0, uncertainty("y_v=0.1,n_r=0.1", ""), 40);
    let seen = Mutex::new(Vec::new());
    let s = bauv::robust::run_with_progress(&req, &|n| seen.lock().unwrap().push(n)).unwrap();
    assert_eq!(s, run(&req).unwrap());
    let mut seen = seen.into_inner().unwrap();
    seen.sort_unstable();
    assert_eq!(seen, (1..=40).collect::<Vec<u64>>());

    let shard = Shard { k: 1, m: 3 };
    let top = Mutex::new(0u64);
    let file = bauv::robust::run_shard_with_progress(&req, shard, &|n| {
        let mut t = top.lock().unwrap();
        *t = (*t).max(n);
    })
    .unwrap();
    assert_eq!(file, run_shard(&req, shard).unwrap());
    assert_eq!(top.into_inner().unwrap(), file.records.len() as u64);

    let atlas = bauv::robust::atlas::AtlasRequest {
        vehicle: Default::default(),
        fins: Default::default(),
        weights: Default::default(),
        uncertainty: uncertainty("y_v=0.1", ""),
        freq: vec![6.0, 8.0, 10.0],
        d_cg: vec![-0.1, 0.0, 0.1, 0.2],
        n_s: 4,
        samples: 5,
        seed: 1,
    };
    let seen = Mutex::new(Vec::new());
    let a =
        bauv::robust::atlas::run_with_progress(&atlas, &|n| seen.lock().unwrap().push(n)).unwrap();
    assert_eq!(a, bauv::robust::atlas::run(&atlas).unwrap());
    let mut seen = seen.into_inner().unwrap();
    seen.sort_unstable();
    assert_eq!(
        seen,
        [4, 8, 12],
        "one count per frequency row of four points"
    );
}

/// P(X ≥ k) by direct summation of the binomial probabilities.
fn tail_by_sum(k: usize, n: usize, p: f64) -> f64 {
    let ln_choose = |n: usize, j: usize| {
        ln_gamma(n as f64 + 1.0) - ln_gamma(j as f64 + 1.0) - ln_gamma((n - j) as f64 + 1.0)
    };
    (k..=n)
        .map(|j| (ln_choose(n, j) + j as f64 * p.ln() + (n - j) as f64 * (1.0 - p).ln()).exp())
        .sum()
}

#[test]
fn ln_gamma_matches_factorials() {
    let mut f = 1.0f64;
    for n in 1..=30 {
        f *= n as f64;
        let rel = (ln_gamma(n as f64 + 1.0) - f.ln()).abs() / f.ln().max(1.0);
        assert!(rel < 1e-13, "{n}: {rel}");
    }
    // Γ(1/2) = √π.
    assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
}

#[test]
fn the_binomial_tail_agrees_with_the_sum() {
    for &(k, n) in &[(1, 1), (3, 10), (15, 20), (40, 50), (95, 100), (2, 200)] {
        for &p in &[0.01, 0.2, 0.5, 0.77, 0.99] {
            let (a, b) = (binomial_tail(k, n, p), tail_by_sum(k, n, p));
            assert!(
                (a - b).abs() < 1e-12 * b.max(1e-3),
                "{k}/{n} at {p}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn the_clopper_pearson_bound_solves_its_equation() {
    for &(k, n) in &[(1, 10), (7, 10), (180, 200), (19_000, 20_000), (3, 1000)] {
        let p = clopper_pearson_lower(k, n, 0.95);
        assert!((binomial_tail(k, n, p) - 0.05).abs() < 1e-9, "{k}/{n}: {p}");
        assert!(p < k as f64 / n as f64);
    }
    // All successes: 0.05^{1/n}; none: 0.
    assert!((clopper_pearson_lower(20, 20, 0.95) - 0.05f64.powf(1.0 / 20.0)).abs() < 1e-15);
    assert_eq!(clopper_pearson_lower(0, 20, 0.95), 0.0);
    // Reference: 7 of 10 at 95 % one-sided, 0.393375783894587 (the root of
    // I_p(7, 4) = 0.05 in 30-digit arithmetic).
    assert!((clopper_pearson_lower(7, 10, 0.95) - 0.393_375_783_894_587).abs() < 1e-12);
    assert_eq!(samples_to_certify(0.99, 0.95), 299);
}

#[test]
fn the_bound_covers_a_known_probability_at_its_rate() {
    // 2000 experiments of n = 60 Bernoulli(0.8) trials (a fixed stream): the bound at
    // 95 % lies at or below 0.8 in at least 95 % of them, less the sampling slack.
    let mut state = 0x1234_5678_9abc_def0u64;
    let mut covered = 0;
    let runs = 2000;
    for _ in 0..runs {
        let mut k = 0;
        for _ in 0..60 {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            if ((z >> 11) as f64 / (1u64 << 53) as f64) < 0.8 {
                k += 1;
            }
        }
        if clopper_pearson_lower(k, 60, 0.95) <= 0.8 {
            covered += 1;
        }
    }
    let rate = covered as f64 / runs as f64;
    // Exact: the bound is conservative, so the rate is ≥ 0.95 up to ±3σ of 2000 runs.
    assert!(
        rate >= 0.95 - 3.0 * (0.95f64 * 0.05 / 2000.0).sqrt(),
        "{rate}"
    );
}
