//! Loop margins of the sampled loops, broken at the fin input β, checked against routes that
//! do not use the margins code: the state-space resolvent on a dense grid, closed-form
//! textbook loops, and closed-loop eigenvalues.
#![allow(non_snake_case)]

use crate::common;

use std::f64::consts::PI;

use crate::common::point;
use bauv::analysis::DesignSpec;
use bauv::control::lqr::{self, LqrWeights, augment};
use bauv::discretize::DiscreteModel;
use bauv::eig::eigenvalues;
use bauv::margins::{self, LoopTransfer, Margins};
use nalgebra::{Complex, DMatrix, Matrix4, RowVector4, Vector4};

type C64 = Complex<f64>;

/// The integral-augmented loop of the paper's LQR at (f, d_cg, n_s = 4).
struct Loop {
    model: DiscreteModel,
    A: Matrix4<f64>,
    B: Vector4<f64>,
    K: RowVector4<f64>,
}

fn paper_loop(freq: f64, d_cg: f64) -> Loop {
    let p = point(freq, d_cg, 4);
    with_weights(p.model, &LqrWeights::default())
}

fn with_weights(model: DiscreteModel, w: &LqrWeights) -> Loop {
    let design = lqr::design(&model, w).unwrap();
    let (A, B) = augment(&model);
    Loop {
        model,
        A,
        B,
        K: design.gain,
    }
}

impl Loop {
    fn transfer(&self) -> LoopTransfer {
        LoopTransfer::state_feedback(&self.A, &self.B, &self.K, self.model.period).unwrap()
    }

    /// L(e^{jθ}) = K (e^{jθ} I − A)⁻¹ B by a complex linear solve (no polynomials).
    fn resolvent(&self, theta: f64) -> C64 {
        let z = C64::from_polar(1.0, theta);
        let m = DMatrix::from_fn(4, 4, |i, j| {
            let d = if i == j { z } else { C64::new(0.0, 0.0) };
            d - C64::new(self.A[(i, j)], 0.0)
        });
        let b = DMatrix::from_fn(4, 1, |i, _| C64::new(self.B[i], 0.0));
        let x = m.lu().solve(&b).unwrap();
        (0..4).map(|i| x[i] * self.K[i]).sum()
    }

    /// L(e^{jθ}) from the closed-loop resolvent: S = 1 − K (e^{jθ}I − A + BK)⁻¹ B and
    /// L = 1/S − 1. Where A has entries of 10⁵ (a long sample) the open-loop resolvent loses
    /// the digits of 1 + L; the closed loop's matrix has its eigenvalues inside the circle.
    fn closed_resolvent(&self, theta: f64) -> C64 {
        let z = C64::from_polar(1.0, theta);
        let acl = self.A - self.B * self.K;
        let m = DMatrix::from_fn(4, 4, |i, j| {
            let d = if i == j { z } else { C64::new(0.0, 0.0) };
            d - C64::new(acl[(i, j)], 0.0)
        });
        let b = DMatrix::from_fn(4, 1, |i, _| C64::new(self.B[i], 0.0));
        let x = m.lu().solve(&b).unwrap();
        let s = C64::new(1.0, 0.0) - (0..4).map(|i| x[i] * self.K[i]).sum::<C64>();
        1.0 / s - 1.0
    }

    /// Spectral radius and eigenvalues of A − g B K.
    fn closed_loop(&self, g: f64) -> (f64, Vec<C64>) {
        let a = self.A - self.B * self.K * g;
        let e = eigenvalues(&DMatrix::from_column_slice(4, 4, a.as_slice())).unwrap();
        (e[0].norm(), e)
    }

    /// Eigenvalues of the loop with m whole samples of input delay, gain g: the state is
    /// (x_a, β_{k−1}, …, β_{k−m}), β_k = −g K x_a.
    fn delayed(&self, g: f64, m: usize) -> Vec<C64> {
        let n = 4 + m;
        let mut a = DMatrix::zeros(n, n);
        for i in 0..4 {
            for j in 0..4 {
                a[(i, j)] = self.A[(i, j)];
            }
            a[(i, n - 1)] = self.B[i]; // the oldest bias drives the plant
        }
        for j in 0..4 {
            a[(4, j)] = -g * self.K[j];
        }
        for i in 5..n {
            a[(i, i - 1)] = 1.0;
        }
        eigenvalues(&a).unwrap()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Refines a root of f in [a, b] (opposite signs) by bisection to 1e-14.
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (f(m) < 0.0) == (fa < 0.0) {
            a = m;
        } else {
            b = m;
        }
        if b - a < 1e-14 {
            break;
        }
    }
    0.5 * (a + b)
}

/// Golden-section maximum of f on [a, b].
fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let (c, d) = (b - r * (b - a), a + r * (b - a));
        if f(c) > f(d) {
            b = d;
        } else {
            a = c;
        }
        if b - a < 1e-13 {
            break;
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

/// Margins found on a dense grid of θ = ωT* (20 000 points over (0, π]) of the resolvent and
/// refined by bisection or golden section: an independent route to every margin.
struct GridMargins {
    pm_deg: f64,
    wc: f64,
    dm_s: f64,
    gm_lower: Option<(f64, f64)>,
    gm_upper: Option<(f64, f64)>,
    s_peak: f64,
    t_peak: f64,
    disk: f64,
}

fn grid_margins(l: &Loop) -> GridMargins {
    grid_margins_of(l.model.period, &|x| l.resolvent(x))
}

/// As [`grid_margins`] for any evaluation of L(e^{jθ}).
fn grid_margins_of(t: f64, resolvent: &dyn Fn(f64) -> C64) -> GridMargins {
    struct R<'a>(&'a dyn Fn(f64) -> C64);
    impl R<'_> {
        fn resolvent(&self, x: f64) -> C64 {
            (self.0)(x)
        }
    }
    let l = R(resolvent);
    let n = 20_000;
    let th: Vec<f64> = (1..=n).map(|i| PI * i as f64 / n as f64).collect();
    let mag = |x: f64| l.resolvent(x).norm() - 1.0;
    let im = |x: f64| l.resolvent(x).im;
    let (mut pm, mut wc, mut dm) = (f64::INFINITY, 0.0, f64::INFINITY);
    let mut lower: Option<(f64, f64)> = None;
    let mut upper: Option<(f64, f64)> = None;
    for w in th.windows(2) {
        if mag(w[0]) * mag(w[1]) < 0.0 {
            let x = bisect(mag, w[0], w[1]);
            let phi = (PI + l.resolvent(x).arg()).rem_euclid(2.0 * PI);
            let phi = if phi > PI { phi - 2.0 * PI } else { phi };
            if phi.abs() < pm.abs() {
                pm = phi;
                wc = x / t;
            }
            let lag = if phi >= 0.0 { phi } else { phi + 2.0 * PI };
            dm = dm.min(lag / x * t);
        }
        if im(w[0]) * im(w[1]) < 0.0 {
            let x = bisect(im, w[0], w[1]);
            let v = l.resolvent(x);
            if v.re < 0.0 {
                let g = 1.0 / v.norm();
                if g < 1.0 && lower.is_none_or(|(f, _)| g > f) {
                    lower = Some((g, x / t));
                }
                if g > 1.0 && upper.is_none_or(|(f, _)| g < f) {
                    upper = Some((g, x / t));
                }
            }
        }
    }
    let v = l.resolvent(PI);
    if v.re < 0.0 {
        let g = 1.0 / v.norm();
        if g > 1.0 && upper.is_none_or(|(f, _)| g < f) {
            upper = Some((g, PI / t));
        }
    }
    let peak = |f: &dyn Fn(C64) -> f64| {
        let vals: Vec<f64> = th.iter().map(|&x| f(l.resolvent(x))).collect();
        let i = (0..n).max_by(|&a, &b| vals[a].total_cmp(&vals[b])).unwrap();
        let (a, b) = (th[i.saturating_sub(1)], th[(i + 1).min(n - 1)]);
        golden_max(|x| f(l.resolvent(x)), a, b).1.max(vals[i])
    };
    GridMargins {
        pm_deg: pm.to_degrees(),
        wc,
        dm_s: dm,
        gm_lower: lower,
        gm_upper: upper,
        s_peak: peak(&|v| 1.0 / (1.0 + v).norm()),
        t_peak: peak(&|v| (v / (1.0 + v)).norm()),
        disk: 1.0 / peak(&|v| ((1.0 - v) / (2.0 * (1.0 + v))).norm()),
    }
}

const CASES: [(f64, f64); 4] = [(8.0, 0.0), (8.0, 0.15), (6.0, 0.0), (6.0, 0.15)];

#[test]
fn transfer_agrees_with_the_state_space_resolvent() {
    for (f, d) in CASES {
        let l = paper_loop(f, d);
        let tf = l.transfer();
        let fr =
            margins::frequency_response(&tf, &margins::log_grid(1e-3, tf.nyquist_rad_s(), 400));
        for (i, &w) in fr.omega_rad_s.iter().enumerate() {
            let want = l.resolvent(w * l.model.period);
            let got = C64::new(fr.re[i], fr.im[i]);
            // The polynomial form loses digits near the double pole at z = 1 (the heading and
            // the integral state), relative error about ε/(ωT*)².
            let th = w * l.model.period;
            let tol = 1e-11 + 1e-14 / (th * th);
            let err = (got - want).norm() / want.norm();
            assert!(err < tol, "{f} Hz {d}: ω {w}: {err:e}");
            assert!(rel(fr.magnitude[i], want.norm()) < tol);
            assert!(rel(fr.sensitivity[i], 1.0 / (1.0 + want).norm()) < tol);
            assert!(
                rel(
                    fr.complementary_sensitivity[i],
                    (want / (1.0 + want)).norm()
                ) < tol
            );
            // Unwrapped phase: the wrapped angle plus whole turns, continuous along the grid.
            let turns = (fr.phase_deg[i] - want.arg().to_degrees()) / 360.0;
            assert!((turns - turns.round()).abs() < 1e-9);
            if i > 0 {
                assert!((fr.phase_deg[i] - fr.phase_deg[i - 1]).abs() < 90.0);
            }
        }
        // 1 + L = det(zI − A + BK)/det(zI − A): D + N has the closed-loop poles as roots.
        let (_, poles) = l.closed_loop(1.0);
        let cl = tf.closed_loop_polynomial();
        for p in poles {
            let v = bauv::poly::eval(&cl, p);
            assert!(v.norm() < 1e-10, "{f} Hz {d}: D + N at {p} = {v}");
        }
    }
}

#[test]
fn exact_margins_agree_with_a_dense_grid() {
    for (f, d) in CASES {
        let l = paper_loop(f, d);
        let m = margins::margins(&l.transfer());
        let g = grid_margins(&l);
        assert!(m.closed_loop_stable);
        let tag = format!("{f} Hz, d_cg {d}");
        assert!(
            (m.phase_margin_deg.unwrap() - g.pm_deg).abs() < 1e-9,
            "{tag}"
        );
        assert!(rel(m.gain_crossover_rad_s.unwrap(), g.wc) < 1e-10, "{tag}");
        assert!(rel(m.pm_over_crossover_s.unwrap(), g.dm_s) < 1e-9, "{tag}");
        let (gl, wl) = g.gm_lower.unwrap();
        assert!(rel(m.gain_margin_lower.unwrap(), gl) < 1e-9, "{tag}");
        assert!(
            rel(m.phase_crossover_lower_rad_s.unwrap(), wl) < 1e-10,
            "{tag}"
        );
        let (gu, wu) = g.gm_upper.unwrap();
        assert!(rel(m.gain_margin_upper.unwrap(), gu) < 1e-9, "{tag}");
        assert!(
            rel(m.phase_crossover_upper_rad_s.unwrap(), wu) < 1e-10,
            "{tag}"
        );
        // Peaks: the exact ones are maxima, never below what the grid found.
        assert!(rel(m.sensitivity_peak, g.s_peak) < 1e-9, "{tag}");
        assert!(
            rel(m.complementary_sensitivity_peak, g.t_peak) < 1e-9,
            "{tag}"
        );
        assert!(rel(m.disk_margin, g.disk) < 1e-9, "{tag}");
        // Their frequencies: the resolvent there gives the peak value.
        let t = l.model.period;
        let s_at = 1.0 / (1.0 + l.resolvent(m.sensitivity_peak_rad_s * t)).norm();
        assert!(rel(s_at, m.sensitivity_peak) < 1e-12, "{tag}");
        let v = l.resolvent(m.complementary_sensitivity_peak_rad_s * t);
        assert!(rel((v / (1.0 + v)).norm(), m.complementary_sensitivity_peak) < 1e-12);
    }
}

#[test]
fn magnitude_at_the_phase_crossover_is_the_inverse_gain_margin() {
    for (f, d) in CASES {
        let l = paper_loop(f, d);
        let m = margins::margins(&l.transfer());
        let t = l.model.period;
        for (gm, w) in [
            (m.gain_margin_lower, m.phase_crossover_lower_rad_s),
            (m.gain_margin_upper, m.phase_crossover_upper_rad_s),
        ] {
            let v = l.resolvent(w.unwrap() * t);
            assert!(v.re < 0.0);
            assert!(v.im.abs() < 1e-11 * v.norm(), "{f} Hz {d}: L = {v}");
            assert!((v.norm() * gm.unwrap() - 1.0).abs() < 1e-11, "{f} Hz {d}");
        }
        // |L| = 1 at the gain crossover and ∠L = −180° + PM there.
        let v = l.resolvent(m.gain_crossover_rad_s.unwrap() * t);
        assert!((v.norm() - 1.0).abs() < 1e-12);
        let want = C64::from_polar(1.0, m.phase_margin_deg.unwrap().to_radians() + PI);
        assert!((v - want).norm() < 1e-10);
    }
}

#[test]
fn the_gain_margin_factors_put_a_closed_loop_pole_on_the_unit_circle() {
    for (f, d) in CASES {
        let l = paper_loop(f, d);
        let m = margins::margins(&l.transfer());
        let t = l.model.period;
        let (r1, _) = l.closed_loop(1.0);
        assert!(r1 < 1.0);
        for (gm, w, inside, outside) in [
            (
                m.gain_margin_lower,
                m.phase_crossover_lower_rad_s,
                1.01,
                0.99,
            ),
            (
                m.gain_margin_upper,
                m.phase_crossover_upper_rad_s,
                0.99,
                1.01,
            ),
        ] {
            let (gm, w) = (gm.unwrap(), w.unwrap());
            let (r, poles) = l.closed_loop(gm);
            assert!((r - 1.0).abs() < 1e-9, "{f} Hz {d}: ρ = {r} at g = {gm}");
            let z = C64::from_polar(1.0, w * t);
            let near = poles
                .iter()
                .map(|p| (p - z).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(near < 1e-6, "{f} Hz {d}: no pole at e^(jωT), {poles:?}");
            // The nearest boundary: stable just inside the margin, unstable just beyond.
            assert!(l.closed_loop(gm * inside).0 < 1.0);
            assert!(l.closed_loop(gm * outside).0 > 1.0);
        }
    }
}

#[test]
fn a_delay_of_the_delay_margin_makes_the_sampled_loop_marginal() {
    // A slow design whose loop tolerates more than one sample: scale its gain until the
    // delay margin is exactly one sample; with z⁻¹ in the loop a pole is then on the circle
    // at the delay crossover.
    let model = point(8.0, 0.0, 4).model;
    let w = LqrWeights {
        q: [1e-7, 1e-7, 1e-4, 1e-7],
        mu: 1.0,
    };
    let mut l = with_weights(model, &w);
    let base = l.K;
    let dm = |g: f64| {
        let lg = Loop { K: base * g, ..l };
        margins::margins(&lg.transfer())
            .pm_over_crossover_samples
            .unwrap()
            - 1.0
    };
    assert!(dm(1.0) > 0.2, "the slow design tolerates over one sample");
    let g = bisect(dm, 1.0, 2.0);
    l.K = base * g;
    let m = margins::margins(&l.transfer());
    assert!((m.pm_over_crossover_samples.unwrap() - 1.0).abs() < 1e-9);
    assert!(rel(m.pm_over_crossover_s.unwrap(), model.period) < 1e-9);
    let poles = l.delayed(1.0, 1);
    assert!(
        (poles[0].norm() - 1.0).abs() < 1e-9,
        "ρ = {}",
        poles[0].norm()
    );
    let z = C64::from_polar(1.0, m.pm_over_crossover_rad_s.unwrap() * model.period);
    let near = poles
        .iter()
        .map(|p| (p - z).norm())
        .fold(f64::INFINITY, f64::min);
    assert!(near < 1e-6);
    // A little less gain tolerates the sample, a little more does not.
    assert!(l.delayed(0.99, 1)[0].norm() < 1.0);
    assert!(l.delayed(1.01, 1)[0].norm() > 1.0);

    // The frequency-domain identity on the paper's loops: e^{−jω_c τ} L(e^{jω_c T*}) = −1.
    for (f, d) in CASES {
        let l = paper_loop(f, d);
        let m = margins::margins(&l.transfer());
        let wc = m.pm_over_crossover_rad_s.unwrap();
        let v = l.resolvent(wc * l.model.period)
            * C64::from_polar(1.0, -wc * m.pm_over_crossover_s.unwrap());
        assert!((v + 1.0).norm() < 1e-10, "{f} Hz {d}: {v}");
        // Less than a sample: one whole sample of delay destabilizes the paper's loops.
        assert!(m.pm_over_crossover_samples.unwrap() < 1.0);
        assert!(l.delayed(1.0, 1)[0].norm() > 1.0);
    }
}

fn textbook(num: &[f64], den: &[f64], t: f64) -> Margins {
    margins::margins(&LoopTransfer::new(num, den, t).unwrap())
}

#[test]
fn integrator_loops() {
    // L = k/(z − 1): closed-loop pole 1 − k. |L| = 1 at θ_c = 2 asin(k/2), where
    // ∠L = −90° − θ_c/2, so PM = 90° − θ_c/2 and the delay margin is PM/θ_c samples;
    // L(−1) = −k/2 gives the upper gain margin 2/k at ω = π/T*.
    let t = 0.1;
    for k in [0.5, 1.0, 2.0 * (PI / 10.0).sin(), 1.5] {
        let m = textbook(&[k], &[1.0, -1.0], t);
        let th = 2.0 * (k / 2.0).asin();
        let pm = PI / 2.0 - th / 2.0;
        assert!(m.closed_loop_stable);
        assert!(
            (m.phase_margin_deg.unwrap() - pm.to_degrees()).abs() < 1e-10,
            "k {k}"
        );
        assert!(rel(m.gain_crossover_rad_s.unwrap(), th / t) < 1e-12);
        assert!(rel(m.pm_over_crossover_samples.unwrap(), pm / th) < 1e-12);
        assert!(rel(m.gain_margin_upper.unwrap(), 2.0 / k) < 1e-12);
        assert!(rel(m.phase_crossover_upper_rad_s.unwrap(), PI / t) < 1e-15);
        assert_eq!(m.gain_margin_lower, None);
        // S = (z − 1)/(z − 1 + k): |S| peaks at z = −1.
        assert!(rel(m.sensitivity_peak, 2.0 / (2.0 - k)) < 1e-12);
        assert!(rel(m.sensitivity_peak_rad_s, PI / t) < 1e-15);
        // S − ½ = (z − 1 − k/2 ... ) peaks at z = −1 too: |S(−1) − ½| = (2 + k)/(2(2 − k)).
        let alpha = 2.0 * (2.0 - k) / (2.0 + k);
        assert!(rel(m.disk_margin, alpha) < 1e-12, "k {k}");
        let h = alpha / 2.0;
        assert!(rel(m.disk_gain_range.0, (1.0 - h) / (1.0 + h)) < 1e-12);
        assert!(rel(m.disk_gain_range.1.unwrap(), (1.0 + h) / (1.0 - h)) < 1e-12);
        assert!(rel(m.disk_phase_margin_deg, (2.0 * h.atan()).to_degrees()) < 1e-12);
    }
    // k = 1: one sample of delay, L = 1/(z(z − 1)), closed loop z² − z + 1: poles e^{±jπ/3}.
    let m = textbook(&[1.0], &[1.0, -1.0], t);
    assert!((m.pm_over_crossover_samples.unwrap() - 1.0).abs() < 1e-12);
    assert!((m.phase_margin_deg.unwrap() - 60.0).abs() < 1e-10);
    for p in bauv::poly::roots(&[1.0, -1.0, 1.0]) {
        assert!((p.norm() - 1.0).abs() < 1e-12 && (p.arg().abs() - PI / 3.0).abs() < 1e-12);
    }
    // k = 2 sin(π/10): two samples, θ_c = π/5; z²(z − 1) + k has a root at e^{jπ/5}.
    let k = 2.0 * (PI / 10.0).sin();
    let m = textbook(&[k], &[1.0, -1.0], t);
    assert!((m.pm_over_crossover_samples.unwrap() - 2.0).abs() < 1e-12);
    let v = bauv::poly::eval(&[1.0, -1.0, 0.0, k], C64::from_polar(1.0, PI / 5.0));
    assert!(v.norm() < 1e-12);
    // k = 0.5: |T| = 0.5/|z − 0.5| peaks at the limit ω → 0 (|T| → 1), reported at 0.
    let m = textbook(&[0.5], &[1.0, -1.0], t);
    assert!(rel(m.complementary_sensitivity_peak, 1.0) < 1e-12);
    assert_eq!(m.complementary_sensitivity_peak_rad_s, 0.0);
}

#[test]
fn open_loop_unstable_first_order_loop() {
    // L = 1.5/(z − 1.5): closed-loop pole 1.5 − 1.5 g, stable for 1/3 < g < 5/3, the ends at
    // z = 1 (ω = 0) and z = −1 (ω = π/T*). |L| = 1 at cos θ = 1/3.
    let t = 0.25;
    let m = textbook(&[1.5], &[1.0, -1.5], t);
    assert!(m.closed_loop_stable);
    assert!(rel(m.gain_margin_lower.unwrap(), 1.0 / 3.0) < 1e-12);
    assert_eq!(m.phase_crossover_lower_rad_s, Some(0.0));
    assert!(rel(m.gain_margin_upper.unwrap(), 5.0 / 3.0) < 1e-12);
    assert!(rel(m.phase_crossover_upper_rad_s.unwrap(), PI / t) < 1e-15);
    let th = (1.0f64 / 3.0).acos();
    let pm = th.sin().atan2(1.5 - th.cos());
    assert!((m.phase_margin_deg.unwrap() - pm.to_degrees()).abs() < 1e-10);
    assert!(rel(m.gain_crossover_rad_s.unwrap(), th / t) < 1e-12);
    assert!(rel(m.pm_over_crossover_s.unwrap(), pm / th * t) < 1e-12);
    // S = (z − 1.5)/z: |S| = |z − 1.5|, largest at z = −1.
    assert!(rel(m.sensitivity_peak, 2.5) < 1e-12);
    // An unstable closed loop is flagged and has no disk margin.
    let m = textbook(&[0.2], &[1.0, -1.5], t);
    assert!(!m.closed_loop_stable);
    assert_eq!(m.disk_margin, 0.0);
}

#[test]
fn pure_delay_loop() {
    // L = k z⁻²: no gain crossover; L = −k at θ = π/2, so the upper gain margin is 1/k there
    // and no lower one (any smaller gain is stable). S peaks at 1/(1 − k), T at k/(1 − k), and
    // the disk margin is 2(1 − k)/(1 + k) with the gain range [k, 1/k].
    let (t, k) = (0.5, 0.4);
    let m = textbook(&[k], &[1.0, 0.0, 0.0], t);
    assert!(m.closed_loop_stable);
    assert_eq!(m.phase_margin_deg, None);
    assert_eq!(m.gain_crossover_rad_s, None);
    assert_eq!(m.pm_over_crossover_s, None);
    assert_eq!(m.pm_over_crossover_samples, None);
    assert_eq!(m.gain_margin_lower, None);
    assert!(rel(m.gain_margin_upper.unwrap(), 1.0 / k) < 1e-12);
    assert!(rel(m.phase_crossover_upper_rad_s.unwrap(), PI / 2.0 / t) < 1e-12);
    assert!(rel(m.sensitivity_peak, 1.0 / (1.0 - k)) < 1e-12);
    assert!(rel(m.sensitivity_peak_rad_s, PI / 2.0 / t) < 1e-12);
    assert!(rel(m.complementary_sensitivity_peak, k / (1.0 - k)) < 1e-12);
    assert!(rel(m.disk_margin, 2.0 * (1.0 - k) / (1.0 + k)) < 1e-12);
    assert!(rel(m.disk_gain_range.0, k) < 1e-12);
    assert!(rel(m.disk_gain_range.1.unwrap(), 1.0 / k) < 1e-12);
    assert!(rel(m.disk_margin_rad_s, PI / 2.0 / t) < 1e-12);
}

#[test]
fn paper_lqr_is_fragile_at_8_hz() {
    // The paper's weights at 8 Hz, d_cg = 0, n_s = 4 (the crate's defaults).
    let spec = DesignSpec::default();
    let p = spec.analyze().unwrap();
    let m = p.lqr_margins().unwrap();
    assert!(m.closed_loop_stable);
    let near = |x: f64, want: f64| rel(x, want) < 1e-5;
    assert!(near(m.phase_margin_deg.unwrap(), 18.5837), "{m:?}");
    assert!(m.phase_margin_deg.unwrap() < 20.0);
    assert!(near(m.gain_crossover_rad_s.unwrap(), 3.39905));
    assert!(near(m.gain_margin_lower.unwrap(), 0.534373));
    assert!(near(m.phase_crossover_lower_rad_s.unwrap(), 1.51089));
    assert!(near(m.gain_margin_upper.unwrap(), 1.30972));
    assert!(near(m.phase_crossover_upper_rad_s.unwrap(), 4.0 * PI / 2.0));
    assert!(near(m.pm_over_crossover_s.unwrap(), 0.0954231));
    assert!(near(m.pm_over_crossover_samples.unwrap(), 0.190846));
    assert!(near(m.disk_margin, 0.268191));
    assert!(near(m.disk_phase_margin_deg, 15.2751));
    assert!(near(m.sensitivity_peak, 4.22868));
    assert!(m.sensitivity_peak > 4.0);
    assert!(near(m.complementary_sensitivity_peak, 3.22868));
    // Every peak is at the Nyquist frequency π/T* = 2π rad/s, where L is real and negative:
    // the disk's gain range then ends at the upper gain margin.
    for w in [
        m.sensitivity_peak_rad_s,
        m.complementary_sensitivity_peak_rad_s,
        m.disk_margin_rad_s,
    ] {
        assert!(rel(w, 2.0 * PI) < 1e-12);
    }
    assert!(rel(m.disk_gain_range.1.unwrap(), m.gain_margin_upper.unwrap()) < 1e-10);
}

#[test]
fn design_summary_carries_both_loops_margins() {
    let spec = DesignSpec::default();
    let p = spec.analyze().unwrap();
    let mut s = p.summary(&spec.weights);
    assert_eq!(s.margins.unwrap().delay_margin_searched_s, None);
    p.add_sampled_delay_margins(&mut s, &spec.plant().unwrap(), &spec.fins);
    let json = serde_json::to_value(&s).unwrap();
    let m = &json["margins"];
    for field in [
        "phase_margin_deg",
        "gain_crossover_rad_s",
        "gain_margin_lower",
        "gain_margin_upper",
        "pm_over_crossover_s",
        "delay_margin_s",
        "pm_over_crossover_samples",
        "phase_crossover_lower_rad_s",
        "phase_crossover_upper_rad_s",
        "disk_margin",
        "disk_phase_margin_deg",
        "sensitivity_peak",
        "sensitivity_peak_rad_s",
        "complementary_sensitivity_peak",
        "complementary_sensitivity_peak_rad_s",
    ] {
        assert!(m[field].is_number(), "margins.{field} = {}", m[field]);
    }
    assert!((m["phase_margin_deg"].as_f64().unwrap() - 18.5837).abs() < 1e-3);
    // The headline delay margin is the sampled-data one (0.0822 s at 8 Hz), PM/ω_c apart.
    assert!((m["delay_margin_s"].as_f64().unwrap() - 0.0822).abs() < 5e-5);
    assert!((m["pm_over_crossover_s"].as_f64().unwrap() - 0.0954).abs() < 5e-5);
    assert_eq!(
        m["delay_margin_s"].as_f64(),
        s.sampled_delay_margin.unwrap().delay_s
    );
    let range = m["disk_gain_range"].as_array().unwrap();
    assert_eq!(range.len(), 2);
    assert!(range[0].as_f64().unwrap() < 1.0 && range[1].as_f64().unwrap() > 1.0);
    // Round trip.
    let back: Margins = serde_json::from_value(m.clone()).unwrap();
    assert_eq!(Some(back), s.margins);

    // The inverse controller's feedback loop, L = K (zI − A_d)⁻¹ B_d: its closed loop has the
    // tracking roots and the kept zeros as poles.
    let inv = p.inverse.as_ref().unwrap();
    let mi = s.inverse.margins.unwrap();
    assert!(mi.closed_loop_stable);
    assert!(json["inverse"]["margins"]["phase_margin_deg"].is_number());
    let K = inv.feedback_gain(&p.model);
    let l = margins::inverse_loop(inv, &p.model);
    let cl = l.closed_loop_polynomial();
    for z in inv.closed_loop_poles(&p.model) {
        assert!(bauv::poly::eval(&cl, z).norm() < 1e-9);
    }
    let a = p.model.A_d - p.model.B_d * K * mi.gain_margin_upper.unwrap();
    let e = eigenvalues(&DMatrix::from_column_slice(3, 3, a.as_slice())).unwrap();
    assert!((e[0].norm() - 1.0).abs() < 1e-9);

    // No stabilizing design: no margins.
    let bad = DesignSpec {
        weights: LqrWeights {
            q: [0.0; 4],
            mu: 1.0,
        },
        ..DesignSpec::default()
    };
    let pb = bad.analyze().unwrap();
    assert!(pb.lqr.is_err());
    assert!(pb.summary(&bad.weights).margins.is_none());
    assert!(pb.lqr_margins().is_none());
}

#[test]
fn loop_transfer_rejects_bad_input() {
    assert!(LoopTransfer::new(&[1.0], &[0.0, 0.0], 0.1).is_err());
    assert!(LoopTransfer::new(&[1.0, 0.0, 0.0], &[1.0, -1.0], 0.1).is_err());
    assert!(LoopTransfer::new(&[1.0], &[1.0, -1.0], 0.0).is_err());
    assert!(LoopTransfer::new(&[f64::NAN], &[1.0, -1.0], 0.1).is_err());
    assert!(LoopTransfer::new(&[1.0], &[1.0; 9], 0.1).is_err());
    // A non-monic denominator is normalized.
    let l = LoopTransfer::new(&[2.0], &[2.0, -1.0], 0.1).unwrap();
    assert_eq!(l.numerator(), &[1.0]);
    assert_eq!(l.denominator(), &[1.0, -0.5]);
}

#[test]
fn analyze_table_and_json_show_both_loops_margins() {
    // The table prints what the JSON holds, for each loop, at the paper's 8 Hz point.
    let o = common::bauv(&["analyze", "--json"]);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&common::stdout(&o)).unwrap();
    let (m, mi) = (&j["margins"], &j["inverse"]["margins"]);
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    assert!((f(m, "phase_margin_deg") - 18.5837).abs() < 1e-3);
    assert!((f(mi, "phase_margin_deg") - 12.4999).abs() < 1e-3);
    assert!((f(mi, "sensitivity_peak") - 6.78786).abs() < 1e-4);
    let o = common::bauv(&["analyze"]);
    let text = common::stdout(&o);
    let lines: Vec<&str> = text.lines().collect();
    let lqr = lines
        .iter()
        .position(|l| l.contains("LQR loop") && l.contains("K_a (zI − A_a)⁻¹ B_a"))
        .expect("the LQR loop is named");
    let inv = lines
        .iter()
        .position(|l| l.contains("inverse loop") && l.contains("K (zI − A_d)⁻¹ B_d"))
        .expect("the inverse loop is named");
    assert!(text.contains("broken at the fin input β"));
    let block = |from: usize, to: usize| lines[from..to].join("\n");
    let (a, b) = (block(lqr, inv), block(inv, lines.len()));
    for (want, inside) in [
        ("phase margin         18.58° at 3.3990 rad/s", &a),
        ("gain margin, lower   0.5344 (-5.44 dB) at 1.5109 rad/s", &a),
        (
            "gain margin, upper   1.3097 (+2.34 dB) at 6.2832 rad/s (π/T*)",
            &a,
        ),
        (
            "delay margin PM/ω_c  0.0954 s = 0.1908 samples at 3.3990 rad/s",
            &a,
        ),
        (
            "disk margin α        0.2682 at 6.2832 rad/s (π/T*): gain 0.7635 to 1.3097, phase ±15.28°",
            &a,
        ),
        ("|S| peak             4.2287 (+12.52 dB)", &a),
        ("|T| peak             3.2287 (+10.18 dB)", &a),
        ("phase margin         12.50° at 4.1283 rad/s", &b),
        ("|S| peak             6.7879 (+16.63 dB)", &b),
        ("delay margin PM/ω_c  0.0528 s = 0.1057 samples", &b),
    ] {
        assert!(inside.contains(want), "{want:?} not in\n{inside}");
    }
    // Without a stabilizing design the LQR loop says so.
    let o = common::bauv(&["analyze", "--q", "0,0,0,0"]);
    let text = common::stdout(&o);
    assert!(text.contains("no stabilizing LQR design"), "{text}");
}

/// The margins of one loop against the dense grid of its closed-loop resolvent: every
/// crossover and margin to `tol` relative, and each peak attained at its reported frequency
/// and never below the grid's (so never optimistic), or the margins withheld.
fn check_against_the_closed_loop(l: &(Loop, lqr::LqrDesign), tag: &str, tol: f64) -> Margins {
    let (l, design) = l;
    let m = margins::of_lqr(design, &l.model);
    let (rho, _) = l.closed_loop(1.0);
    assert_eq!(m.closed_loop_stable, rho < 1.0, "{tag}: ρ = {rho}");
    if m.unavailable.is_some() {
        assert_eq!(m.disk_margin, 0.0);
        assert_eq!(m.pm_over_crossover_s, None);
        return m;
    }
    let t = l.model.period;
    let g = grid_margins_of(t, &|x| l.closed_resolvent(x));
    let close = |a: f64, b: f64| (a - b).abs() <= tol * b.abs().max(1e-12);
    assert!(
        (m.phase_margin_deg.unwrap() - g.pm_deg).abs() < tol * 180.0,
        "{tag}: PM {} vs {}",
        m.phase_margin_deg.unwrap(),
        g.pm_deg
    );
    assert!(close(m.gain_crossover_rad_s.unwrap(), g.wc), "{tag}: ω_c");
    assert!(
        close(m.pm_over_crossover_s.unwrap(), g.dm_s),
        "{tag}: delay {m:?} vs {}",
        g.dm_s
    );
    for (got, want, what) in [
        (m.gain_margin_lower, g.gm_lower, "lower"),
        (m.gain_margin_upper, g.gm_upper, "upper"),
    ] {
        match (got, want) {
            (Some(a), Some((b, _))) => assert!(close(a, b), "{tag}: {what} gain margin {a} vs {b}"),
            (None, None) => {}
            (a, b) => panic!("{tag}: {what} gain margin {a:?} vs {b:?}"),
        }
    }
    let s_at = |w: f64| 1.0 / (1.0 + l.closed_resolvent(w * t)).norm();
    let t_at = |w: f64| {
        let v = l.closed_resolvent(w * t);
        (v / (1.0 + v)).norm()
    };
    assert!(
        close(s_at(m.sensitivity_peak_rad_s), m.sensitivity_peak),
        "{tag}: |S| at its ω"
    );
    assert!(
        m.sensitivity_peak >= g.s_peak * (1.0 - 1e-9),
        "{tag}: |S| {} < grid {}",
        m.sensitivity_peak,
        g.s_peak
    );
    assert!(
        close(m.sensitivity_peak, g.s_peak),
        "{tag}: |S| {} vs grid {}",
        m.sensitivity_peak,
        g.s_peak
    );
    if m.complementary_sensitivity_peak_rad_s > 0.0 {
        assert!(
            close(
                t_at(m.complementary_sensitivity_peak_rad_s),
                m.complementary_sensitivity_peak
            ),
            "{tag}: |T| at its ω"
        );
    }
    assert!(
        m.complementary_sensitivity_peak >= g.t_peak * (1.0 - 1e-9),
        "{tag}: |T| {} < grid {}",
        m.complementary_sensitivity_peak,
        g.t_peak
    );
    assert!(
        m.disk_margin <= g.disk * (1.0 + 1e-9),
        "{tag}: disk {} > grid {}",
        m.disk_margin,
        g.disk
    );
    assert!(
        close(m.disk_margin, g.disk),
        "{tag}: disk {} vs grid {}",
        m.disk_margin,
        g.disk
    );
    m
}

/// A small seeded generator for reproducible random design points.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn log(&mut self, lo: f64, hi: f64) -> f64 {
        self.range(lo.ln(), hi.ln()).exp()
    }
}

fn design_loop(freq: f64, d_cg: f64, n_s: u32, w: &LqrWeights) -> Option<(Loop, lqr::LqrDesign)> {
    let spec = DesignSpec {
        freq,
        d_cg,
        n_s,
        weights: *w,
        ..DesignSpec::default()
    };
    let p = spec.analyze().ok()?;
    let design = p.lqr.ok()?;
    let (A, B) = augment(&p.model);
    let l = Loop {
        model: p.model,
        A,
        B,
        K: design.gain,
    };
    Some((l, design))
}

#[test]
fn margins_at_a_long_sample_are_the_loops() {
    // T* = 19.3 s: e^{AT*} has entries of 10⁵ and eigenvalues 3.5·10⁵, 1 and 6·10⁻¹⁰. The
    // values are those of a 60-digit evaluation of the loop.
    let l = design_loop(
        0.830197680877751,
        0.3339647186365339,
        16,
        &LqrWeights::default(),
    )
    .unwrap();
    let m = check_against_the_closed_loop(&l, "T* 19.3 s", 1e-6);
    assert!(m.closed_loop_stable && m.unavailable.is_none());
    assert!(
        (m.gain_margin_lower.unwrap() - 0.99999813).abs() < 5e-9,
        "{m:?}"
    );
    assert!((m.gain_margin_upper.unwrap() - 1.00000113).abs() < 5e-9);
    assert!((m.pm_over_crossover_s.unwrap() - 1.12e-5).abs() < 0.01e-5);
    assert!((m.disk_margin - 1.13e-6).abs() < 0.01e-6);
    assert!((m.sensitivity_peak - 8.85e5).abs() < 0.01e5);
}

#[test]
fn interior_extrema_at_low_frequency_are_found() {
    // Closed-loop poles 0.986 and 0.973 ± 0.019j next to z = 1: the disk margin and |T| peak
    // inside the band, at θ ≈ 0.04, which a polynomial in cos θ cannot resolve.
    let w = LqrWeights::new(
        [
            1.6553222452814418,
            51.4488242509709,
            0.0011579849056630232,
            0.004355105116937822,
        ],
        4670.634484965544,
    )
    .unwrap();
    let l = design_loop(7.336657031224886, 0.5729354961869636, 1, &w).unwrap();
    let m = check_against_the_closed_loop(&l, "7.34 Hz", 1e-8);
    assert!((m.disk_margin - 0.88076).abs() < 1e-5, "{m:?}");
    assert!((m.disk_margin_rad_s - 0.2935).abs() < 1e-4);
    assert!((m.complementary_sensitivity_peak - 1.6348).abs() < 1e-4);
    let w = LqrWeights::new(
        [
            32988.52718033103,
            32.4476470863126,
            0.9610489950127769,
            0.02155600518988397,
        ],
        89.92275356856564,
    )
    .unwrap();
    let l = design_loop(15.160136551000893, 0.12744589106289905, 2, &w).unwrap();
    let m = check_against_the_closed_loop(&l, "15.2 Hz", 1e-8);
    assert!(
        (m.complementary_sensitivity_peak - 1.20879).abs() < 1e-5,
        "{m:?}"
    );
    assert!((m.complementary_sensitivity_peak_rad_s - 0.268).abs() < 1e-3);
}

#[test]
fn margins_at_random_design_points_agree_with_the_closed_loop() {
    // Samples from 0.05 s to 20 s, fins from −0.6 to 0.6 m, weights over six decades.
    let mut r = Lcg(0x5eed_0022);
    let (mut checked, mut long, mut withheld) = (0, 0, 0);
    let mut tried = 0;
    let total: usize = std::env::var("BAUV_MARGIN_POINTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(48);
    while checked < total {
        tried += 1;
        assert!(tried < 1000, "only {checked} designs in {tried} tries");
        // A third of the points at long samples, where the coefficients of D and N are large.
        let wanted_long = checked % 3 == 0;
        let freq = if wanted_long {
            r.range(0.5, 1.5)
        } else {
            r.log(0.5, 16.0)
        };
        let t_star = if wanted_long {
            r.range(8.0, 20.0)
        } else {
            r.log(0.05, 8.0)
        };
        let n_s = ((t_star * freq).round() as u32).clamp(1, 16);
        let d_cg = r.range(-0.6, 0.6);
        let q = [
            r.log(1e-3, 1e3),
            r.log(1e-3, 1e3),
            r.log(1e-3, 1e3),
            r.log(1e-3, 1e3),
        ];
        let w = LqrWeights::new(q, r.log(1e-2, 1e3)).unwrap();
        let Some(l) = design_loop(freq, d_cg, n_s, &w) else {
            continue;
        };
        let tag = format!("f {freq} d_cg {d_cg} n_s {n_s} q {q:?} mu {}", w.mu);
        let m = check_against_the_closed_loop(&l, &tag, 1e-6);
        checked += 1;
        long += usize::from(l.0.model.period >= 8.0);
        withheld += usize::from(m.unavailable.is_some());
    }
    eprintln!("{checked} points, {long} long, {withheld} withheld");
    assert!(long >= 8, "{long} long samples");
    assert!(withheld <= 2, "{withheld} of {checked} withheld");
}

/// B_late(τ_f) = ∫₀^{τ_f} e^{A(T*−s)} B0 (F_b, M_b)(s) ds by composite Simpson on 4000
/// intervals, the fins' per-radian force and moment rows evaluated at each node (no
/// exponential of a block matrix, no recursion).
fn late_by_quadrature(spec: &DesignSpec, t: f64, tau_f: f64) -> nalgebra::Vector3<f64> {
    let plant = spec.plant().unwrap();
    let pair = spec.fins.pair(spec.d_cg);
    let w = 2.0 * PI * spec.freq;
    let phi = |s: f64| -> Vec<f64> {
        (0..pair.force_b.len())
            .map(|i| {
                if i == 0 {
                    1.0
                } else {
                    let k = i.div_ceil(2) as f64 * w * s;
                    if i % 2 == 1 { k.sin() } else { k.cos() }
                }
            })
            .collect()
    };
    let f = |s: f64| {
        let p = phi(s);
        let fy: f64 = pair.force_b.iter().zip(&p).map(|(a, b)| a * b).sum();
        let mz: f64 = pair.moment_b.iter().zip(&p).map(|(a, b)| a * b).sum();
        (plant.A * (t - s)).exp() * (plant.B0 * nalgebra::Vector2::new(fy, mz))
    };
    let n = 4000;
    let h = tau_f / n as f64;
    let mut acc = f(0.0) + f(tau_f);
    for i in 1..n {
        acc += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    acc * (h / 3.0)
}

/// Spectral radius of the LQR loop with an actuator delay τ_f < T*: state (x_a, β_{k−1}),
/// x[k+1] = A_a x − B_early K x + B_late β_{k−1}.
fn delayed_radius(l: &Loop, late: &nalgebra::Vector3<f64>) -> f64 {
    let b = l.model.B_d;
    let mut a = DMatrix::zeros(5, 5);
    for i in 0..4 {
        for j in 0..4 {
            a[(i, j)] = l.A[(i, j)];
        }
    }
    for i in 0..3 {
        for j in 0..4 {
            a[(i, j)] -= (b[i] - late[i]) * l.K[j];
        }
        a[(i, 4)] = late[i];
    }
    for j in 0..4 {
        a[(4, j)] = -l.K[j];
    }
    eigenvalues(&a).unwrap()[0].norm()
}

#[test]
fn the_sampled_delay_margin_is_where_the_delayed_loop_loses_stability() {
    for (f, d) in CASES {
        let spec = DesignSpec {
            freq: f,
            d_cg: d,
            ..DesignSpec::default()
        };
        let p = spec.analyze().unwrap();
        let design = p.lqr.clone().unwrap();
        let plant = spec.plant().unwrap();
        let ideal = margins::of_lqr(&design, &p.model);
        let sd = margins::DelayedLoop::lqr(&plant, &spec.fins, &p.model, &design)
            .margin(ideal.pm_over_crossover_samples)
            .unwrap();
        let tau = sd.delay_s.unwrap();
        let t = p.model.period;
        assert!(tau < t, "{f} Hz {d}: {tau}");
        assert!(rel(sd.delay_samples.unwrap(), tau / t) < 1e-15);
        let l = paper_loop(f, d);
        // Stable just short of the margin, unstable just beyond, by the independent route.
        let below = delayed_radius(&l, &late_by_quadrature(&spec, t, tau * (1.0 - 1e-5)));
        let above = delayed_radius(&l, &late_by_quadrature(&spec, t, tau * (1.0 + 1e-5)));
        assert!(
            below < 1.0 && above > 1.0,
            "{f} Hz {d}: τ {tau}: ρ {below} .. {above}"
        );
        let at = delayed_radius(&l, &late_by_quadrature(&spec, t, tau));
        assert!((at - 1.0).abs() < 1e-9, "{f} Hz {d}: ρ(τ) = {at}");
        // The crossing pole's frequency lies in the band.
        let wc = sd.crossover_rad_s.unwrap();
        assert!(wc > 0.0 && wc <= PI / t * (1.0 + 1e-12));
    }
    // At the paper's 8 Hz point the bias may come 0.0822 s late, not the 0.0954 s of PM/ω_c.
    let spec = DesignSpec::default();
    let p = spec.analyze().unwrap();
    let design = p.lqr.unwrap();
    let sd = margins::DelayedLoop::lqr(&spec.plant().unwrap(), &spec.fins, &p.model, &design)
        .margin(None)
        .unwrap();
    assert!((sd.delay_s.unwrap() - 0.0822).abs() < 5e-5, "{sd:?}");
    assert!(
        (margins::of_lqr(&design, &p.model)
            .pm_over_crossover_s
            .unwrap()
            - 0.0954)
            .abs()
            < 5e-5
    );
}

#[test]
fn a_whole_sample_of_sampled_delay_is_the_discrete_delay() {
    // The slow design of the test above tolerates more than a sample: its sampled-data
    // margin lies past T*, where the loop with one whole sample of delay (z⁻¹) is stable.
    let spec = DesignSpec {
        weights: LqrWeights {
            q: [1e-7, 1e-7, 1e-4, 1e-7],
            mu: 1.0,
        },
        ..DesignSpec::default()
    };
    let p = spec.analyze().unwrap();
    let design = p.lqr.clone().unwrap();
    let l = with_weights(p.model, &spec.weights);
    assert!(l.delayed(1.0, 1)[0].norm() < 1.0);
    let sd = margins::DelayedLoop::lqr(&spec.plant().unwrap(), &spec.fins, &p.model, &design)
        .margin(None)
        .unwrap();
    assert!(sd.delay_samples.unwrap() > 1.0, "{sd:?}");
    // The inverse loop at 8 Hz: the same definition on the third-order loop.
    let inv = p.inverse.unwrap();
    let si = margins::DelayedLoop::inverse(&spec.plant().unwrap(), &spec.fins, &p.model, &inv)
        .margin(margins::of_inverse(&inv, &p.model).pm_over_crossover_samples)
        .unwrap();
    assert!(
        si.delay_s.unwrap() > 0.0 && si.delay_s.unwrap() < p.model.period,
        "{si:?}"
    );
}

/// The growth over `samples` samples of the sampled LQR loop with the bias applied `tau`
/// late (0 < τ < T*), by RK4 on the continuous plant ẋ = A x + B0 P_b φ(t) β(t) (the loop's
/// linear part: the zero-bias forcing and the set point drop out of the difference of two
/// runs), β switching from β_{k−1} to β_k = −K (x(kT*), x_I[k]) at kT* + τ, and
/// x_I[k+1] = x_I[k] − ψ(kT*): ‖state‖ over the last tenth of the run against the first.
fn delayed_growth(spec: &DesignSpec, gain: &RowVector4<f64>, tau: f64, samples: usize) -> f64 {
    let plant = spec.plant().unwrap();
    let pair = spec.fins.pair(spec.d_cg);
    let t = spec.n_s as f64 / spec.freq;
    let omega = 2.0 * PI * spec.freq;
    let g = |s: f64| {
        // B0 P_b φ(s): the fin pair's force and moment per radian of bias.
        let (mut f, mut m) = (0.0, 0.0);
        for i in 0..pair.force_b.len() {
            let k = i.div_ceil(2) as f64 * omega * s;
            let p = if i == 0 {
                1.0
            } else if i % 2 == 1 {
                k.sin()
            } else {
                k.cos()
            };
            f += pair.force_b[i] * p;
            m += pair.moment_b[i] * p;
        }
        plant.B0 * nalgebra::Vector2::new(f, m)
    };
    let rhs = |x: &nalgebra::Vector3<f64>, s: f64, beta: f64| plant.A * x + g(s) * beta;
    let run = |from: f64, to: f64, x: &mut nalgebra::Vector3<f64>, beta: f64| {
        let n = (((to - from) / t) * 4000.0).ceil().max(1.0) as usize;
        let h = (to - from) / n as f64;
        for i in 0..n {
            let s = from + i as f64 * h;
            let k1 = rhs(x, s, beta);
            let k2 = rhs(&(*x + k1 * (h / 2.0)), s + h / 2.0, beta);
            let k3 = rhs(&(*x + k2 * (h / 2.0)), s + h / 2.0, beta);
            let k4 = rhs(&(*x + k3 * h), s + h, beta);
            *x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
    };
    let (mut x, mut xi, mut old) = (nalgebra::Vector3::new(0.01, 0.0, 0.02), 0.0, 0.0);
    let mut norms = Vec::with_capacity(samples);
    for _ in 0..samples {
        let beta = -(gain[0] * x[0] + gain[1] * x[1] + gain[2] * x[2] + gain[3] * xi);
        norms.push((x.norm_squared() + xi * xi + beta * beta).sqrt());
        let psi = x[2];
        run(0.0, tau, &mut x, old);
        run(tau, t, &mut x, beta);
        xi -= psi;
        old = beta;
    }
    let tenth = samples / 10;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    mean(&norms[samples - tenth..]) / mean(&norms[..tenth])
}

#[test]
fn the_sampled_delay_margin_agrees_with_a_simulation_of_the_delayed_loop() {
    // The paper's point (0.0822 s) and the fins-forward point at 6 Hz: 4 % short of the
    // margin the simulated loop decays, 4 % beyond it grows.
    for (f, d) in [(8.0, 0.0), (6.0, 0.15)] {
        let spec = DesignSpec {
            freq: f,
            d_cg: d,
            ..DesignSpec::default()
        };
        let p = spec.analyze().unwrap();
        let design = p.lqr.clone().unwrap();
        let m = margins::of_lqr_sampled(&design, &p.model, &spec.plant().unwrap(), &spec.fins);
        let tau = m.delay_margin_s.unwrap();
        assert!(tau < p.model.period, "{f} Hz: {tau}");
        let below = delayed_growth(&spec, &design.gain, 0.96 * tau, 600);
        let above = delayed_growth(&spec, &design.gain, 1.04 * tau, 600);
        assert!(
            below < 0.5 && above > 2.0,
            "{f} Hz, τ = {tau}: {below} .. {above}"
        );
    }
}

/// The sampled-data delay margin by the characteristic polynomial against the eigenvalues:
/// ρ just below 1 short of the returned τ and just above beyond it, by the direct route
/// ([`margins::DelayedLoop::spectral_radius`]), the crossing frequency that of the largest
/// pole there; and the same τ as the reference scan with ρ by eigenvalues at every step, or
/// an earlier one where that scan's 64 steps per sample (a few per fin period at large n_s)
/// stepped over a short excursion of ρ above 1.
#[test]
fn the_sampled_delay_margin_by_the_polynomial_matches_the_eigenvalues() {
    let (mut compared, mut earlier) = (0, 0);
    for freq in [2.0, 5.0, 8.0, 12.5] {
        for d_cg in [-0.4, 0.0, 0.3] {
            for n_s in [1, 3, 8, 12, 16] {
                let spec = DesignSpec {
                    freq,
                    d_cg,
                    n_s,
                    ..DesignSpec::default()
                };
                let p = spec.analyze().unwrap();
                let plant = spec.plant().unwrap();
                let (m, fins) = (&p.model, &spec.fins);
                let mut loops = Vec::new();
                if let Ok(d) = &p.lqr {
                    let ideal = margins::of_lqr(d, m).pm_over_crossover_samples;
                    loops.push(("LQR", margins::DelayedLoop::lqr(&plant, fins, m, d), ideal));
                }
                if let Ok(d) = &p.inverse {
                    let ideal = margins::of_inverse(d, m).pm_over_crossover_samples;
                    loops.push((
                        "inverse",
                        margins::DelayedLoop::inverse(&plant, fins, m, d),
                        ideal,
                    ));
                }
                let fb = bauv::feedback::FeedbackSpec::default();
                if let Ok(Ok(g)) = bauv::feedback::design(&spec, &p, &fb) {
                    let (a, _, k) = bauv::control::lqg::loop_matrices(m, &g.gain, &g.kalman);
                    let ideal = g.margins().pm_over_crossover_samples;
                    let l = margins::DelayedLoop::of_loop(&plant, fins, m, &a, &k);
                    loops.push(("LQG", l, ideal));
                }
                for (tag, l, ideal) in &loops {
                    let at = format!("{tag} {freq} Hz, d_cg {d_cg}, n_s {n_s}");
                    let new = l.margin(*ideal).unwrap();
                    let old = l.margin_by_eigenvalues(*ideal).unwrap();
                    let t = m.period;
                    let tol = 1e-12 * t.max(1.0);
                    let Some(tau) = new.delay_s else {
                        assert_eq!(old.delay_s, None, "{at}");
                        assert_eq!(new.searched_s, old.searched_s, "{at}");
                        continue;
                    };
                    compared += 1;
                    let below = l.spectral_radius(tau * (1.0 - 1e-7)).unwrap().0;
                    let (above, arg) = l.spectral_radius(tau * (1.0 + 1e-7)).unwrap();
                    assert!(
                        below < 1.0 && above > 1.0,
                        "{at}: τ {tau}: ρ {below} .. {above}"
                    );
                    let wc = new.crossover_rad_s.unwrap();
                    assert!(rel(wc, arg / t) < 1e-5, "{at}: ω {wc} vs {}", arg / t);
                    let old_tau = old.delay_s.unwrap();
                    if (tau - old_tau).abs() <= 2.0 * tol + 1e-10 * old_tau {
                        let ow = old.crossover_rad_s.unwrap();
                        assert!(rel(wc, ow) < 1e-8, "{at}: ω {wc} vs {ow}");
                    } else {
                        // An earlier crossing the coarser scan missed: ρ is back below 1
                        // somewhere between, and above 1 at the old τ.
                        assert!(tau < old_tau, "{at}: τ {tau} vs {old_tau}");
                        assert!(n_s >= 8, "{at}: τ {tau} vs {old_tau}");
                        earlier += 1;
                    }
                }
            }
        }
    }
    assert!(compared >= 150, "{compared}");
    assert!(earlier * 10 < compared, "{earlier} of {compared}");
}

#[test]
fn margins_are_withheld_when_the_coefficients_cannot_carry_them() {
    use bauv::margins::{MAX_MARGIN_UNCERTAINTY, Unavailable, margins};
    // D = z² − 10⁹ z, D + N = z² − ¼ (poles ±½): N = 10⁹ z − ¼. On the circle |D| ≈ 10⁹
    // and |D + N| ≈ 1, so D + N formed from D and N keeps about 10⁻⁵ of its value.
    let l = LoopTransfer::new(&[1e9, -0.25], &[1.0, -1e9, 0.0], 0.5).unwrap();
    let m = margins(&l);
    assert!(m.closed_loop_stable);
    let Some(Unavailable::Inaccurate { relative_error }) = m.unavailable else {
        panic!("{m:?}");
    };
    assert!(relative_error > MAX_MARGIN_UNCERTAINTY);
    assert_eq!(
        (m.disk_margin, m.pm_over_crossover_s, m.gain_margin_upper),
        (0.0, None, None)
    );
    assert_eq!(m.sensitivity_peak, f64::MAX);
    // The same closed loop with a well-scaled open loop: D = z² − 1.25 z, N = 1.25 z − ¼.
    let l = LoopTransfer::new(&[1.25, -0.25], &[1.0, -1.25, 0.0], 0.5).unwrap();
    assert_eq!(margins(&l).unavailable, None);
}

/// The tables of Re w^m and Im w^m / sin θ on the circle, read through the products they
/// build: P(w) = w³, Q = 1 gives P(w) Q(w̄) = w³.
#[test]
fn shifted_power_tables() {
    use bauv::margins::circle::products;
    // w = e^{jθ} − 1 = (−s, sin θ): Re w³ = −s³ + 3s sin²θ, Im w³ = sin θ (3s² − sin²θ).
    let (re_w3, im_w3) = products(&[0.0, 0.0, 0.0, 1.0], &[1.0, 0.0, 0.0, 0.0]);
    assert!(re_w3[4..].iter().chain(&im_w3[4..]).all(|&c| c == 0.0));
    for s in [0.1f64, 0.7, 1.3, 1.9] {
        let sin2 = s * (2.0 - s);
        let re: f64 = (0..4).map(|i| re_w3[i] * s.powi(i as i32)).sum();
        let im: f64 = (0..4).map(|i| im_w3[i] * s.powi(i as i32)).sum();
        assert!((re - (-s * s * s + 3.0 * s * sin2)).abs() < 1e-14);
        assert!((im - (3.0 * s * s - sin2)).abs() < 1e-14);
    }
}

#[test]
fn taylor_shift_moves_the_argument() {
    use bauv::margins::circle::taylor_shift;
    // p(x) = 1 + 2x + 3x²: p(x + 1) = 6 + 8x + 3x².
    let mut p = [1.0, 2.0, 3.0];
    taylor_shift(&mut p, 1.0);
    assert_eq!(p, [6.0, 8.0, 3.0]);
    taylor_shift(&mut p, -1.0);
    assert_eq!(p, [1.0, 2.0, 3.0]);
}

#[test]
fn real_roots_of_a_product() {
    use bauv::margins::CAP;
    use bauv::margins::roots::real_roots;
    // (x − 0.3)(x + 0.7)(x − 0.9)(x² + 1): three real roots in [−1, 1].
    let r = [
        Complex::new(0.3, 0.0),
        Complex::new(-0.7, 0.0),
        Complex::new(0.9, 0.0),
        Complex::new(0.0, 1.0),
        Complex::new(0.0, -1.0),
    ];
    let mut desc = bauv::poly::from_roots(&r);
    desc.reverse();
    let mut out = [0.0; CAP];
    let n = real_roots(&desc, -1.0, 1.0, &mut out);
    assert_eq!(n, 3);
    for (x, want) in out[..3].iter().zip([-0.7, 0.3, 0.9]) {
        assert!((x - want).abs() < 1e-15, "{x} vs {want}");
    }
}

#[test]
fn schur_cohn_agrees_with_roots() {
    use bauv::margins::roots::schur_stable;
    assert!(schur_stable(&[0.25, -1.0, 1.0])); // (z − ½)²
    assert!(!schur_stable(&[-1.1, 1.0])); // z − 1.1
    assert!(!schur_stable(&[1.0, 0.0, 1.0])); // z² + 1: on the circle
    assert!(
        schur_stable(&[0.5, 0.2, 0.1, 1.0]) == {
            let r = bauv::poly::roots(&[1.0, 0.1, 0.2, 0.5]);
            r.iter().all(|z| z.norm() < 1.0)
        }
    );
}

#[test]
fn the_margins_columns_label_the_page_and_the_terminal_alike() {
    // The page's header, from the committed paper report, and the lines of `bauv analyze`
    // name the same figures in the same order: the one definition both render.
    use bauv::report::tables::MARGIN_COLUMNS;
    let page = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/paper/index.html"),
    )
    .unwrap();
    let header: String = MARGIN_COLUMNS
        .iter()
        .map(|c| format!("<th>{c}</th>"))
        .collect();
    assert!(
        page.contains(&format!("<tr><th>case</th><th>loop</th>{header}</tr>")),
        "{header}"
    );
    let o = common::bauv(&["analyze"]);
    let text = common::stdout(&o);
    let lqr: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.contains("LQR loop"))
        .skip(1)
        .take_while(|l| !l.contains("inverse loop"))
        .map(str::trim_start)
        .collect();
    // Closed-loop stability first, then the figures in order (the delay column on two lines).
    let (last, figures) = MARGIN_COLUMNS.split_last().unwrap();
    assert!(lqr[0].starts_with(&format!("{last} stable")), "{lqr:?}");
    let mut labels: Vec<String> = figures.iter().map(|c| c.to_string()).collect();
    labels.insert(4, format!("{} PM/ω_c", MARGIN_COLUMNS[3]));
    assert_eq!(lqr.len(), labels.len() + 1, "{lqr:?}");
    for (line, label) in lqr[1..].iter().zip(&labels) {
        assert!(
            line.starts_with(&format!("{label:<21}")) && line.len() > 21,
            "{line:?} does not start with {label:?}"
        );
    }
}
