//! Terminal tables and CSV for the command line: plain text from results, formatting only.

use super::format::{cluster_roots, root_plain};
use super::tables::MarginColumn;
use crate::analysis::Cx;
use crate::analysis::DesignSummary;
use crate::margins::Margins;
use crate::sim::step::StepFigures;
use crate::sim::{Layout, Point, PointSink, Samples, TimeResponse};
use crate::tune::{TuneOutcome, TuneStatus};

/// The `bauv analyze` table of a design point.
pub fn design_table(s: &DesignSummary) -> String {
    let mut o = String::new();
    let mut line = |l: String| {
        o.push_str(&l);
        o.push('\n');
    };
    line(format!(
        "design point   f = {} Hz, d_cg = {} m, n_s = {}, T* = {:.6} s",
        s.freq, s.d_cg, s.n_s, s.sample_period_s
    ));
    line(String::new());
    line(
        "discrete model x[k+1] = A_d x[k] + B_d β_k + d   (x = v [m/s], r [rad/s], ψ [rad])".into(),
    );
    for i in 0..3 {
        let a = s.discrete.a[i];
        line(format!(
            "  A_d │ {:>11.6} {:>11.6} {:>11.6} │   B_d {:>11.6}   d {:>11.6}",
            a[0], a[1], a[2], s.discrete.b[i], s.discrete.d[i]
        ));
    }
    line(String::new());
    line("pulse transfer function G(z) = C (zI − A_d)⁻¹ B_d".into());
    for z in &s.zeros {
        line(format!(
            "  zero  {:<28} |z| = {:.6}  {}, {}",
            plain(&[Cx { re: z.re, im: z.im }]).join(", "),
            z.modulus,
            z.location.describe(),
            z.kind.describe()
        ));
    }
    for p in cluster_roots(&s.poles) {
        line(format!(
            "  pole  {:<28} |z| = {:.6}",
            root_plain(&p),
            p.value.re.hypot(p.value.im)
        ));
    }
    line(format!(
        "  {}",
        match s.phase_verdict.as_str() {
            "undecided" => "undecided: a zero lies within its error bound of the unit circle",
            "minimum_phase" => "minimum phase: every zero lies inside the unit circle",
            _ => "nonminimum phase: a zero lies on or outside the unit circle",
        }
    ));
    line(String::new());
    let l = &s.lqr;
    line(format!(
        "LQR with integral action   Q = diag({}, {}, {}, {}), μ = {}",
        l.q[0], l.q[1], l.q[2], l.q[3], l.mu
    ));
    match (&l.gain, &l.reason) {
        (Some(k), _) => {
            line(format!(
                "  K = [{:.6}, {:.6}, {:.6}, {:.6}]   (β = −K x_a, β in rad)",
                k[0], k[1], k[2], k[3]
            ));
            for p in cluster_roots(&l.closed_loop_poles) {
                line(format!(
                    "  closed-loop pole  {:<28} |z| = {:.6}",
                    root_plain(&p),
                    p.value.re.hypot(p.value.im)
                ));
            }
            if let Some(res) = l.riccati_residual {
                line(format!("  Riccati residual (relative) {res:.2e}"));
            }
        }
        (None, reason) => line(format!("  {}", reason.as_deref().unwrap_or(&l.status))),
    }
    line(String::new());
    let inv = &s.inverse;
    line("inverse controller".into());
    match (&inv.c_a, &inv.reason) {
        (Some(c), _) => {
            let removed = plain(&inv.removed_zeros);
            line(format!(
                "  removed zeros: {}",
                if removed.is_empty() {
                    "none (C_a = C)".to_string()
                } else {
                    removed.join(", ")
                }
            ));
            line(format!("  C_a = [{:.6}, {:.6}, {:.6}]", c[0], c[1], c[2]));
            line(format!(
                "  relative degree {}, tracking polynomial {:?}",
                inv.relative_degree.unwrap_or(0),
                inv.tracking
            ));
        }
        (None, reason) => line(format!("  {}", reason.as_deref().unwrap_or(&inv.status))),
    }
    line(String::new());
    line(
        "loop margins, each loop broken at the fin input β (negative feedback, 0 < ω ≤ π/T*; \
         phase margin at the gain crossover, gain margins at the phase crossovers)"
            .into(),
    );
    let loops = [
        (
            "LQR loop        L(z) = K_a (zI − A_a)⁻¹ B_a",
            s.margins.as_ref(),
            "no stabilizing LQR design",
        ),
        (
            "inverse loop    L(z) = K (zI − A_d)⁻¹ B_d (the state-feedback part of the inverse law)",
            s.inverse.margins.as_ref(),
            "no inverse design",
        ),
    ];
    for (name, m, none) in loops {
        line(format!("  {name}"));
        match m {
            Some(m) => {
                for l in margin_lines(m, std::f64::consts::PI / s.sample_period_s) {
                    line(format!("    {l}"));
                }
            }
            None => line(format!("    {none}")),
        }
    }
    o
}

/// A gain factor with its value in dB.
fn factor_db(g: f64) -> String {
    format!("{g:.4} ({:+.2} dB)", 20.0 * g.log10())
}

/// A value at a frequency (marked when it is the Nyquist frequency π/T*), or "none".
fn at(v: Option<String>, w: Option<f64>, nyquist: f64) -> String {
    match (v, w) {
        (Some(v), Some(w)) if (w - nyquist).abs() <= 1e-9 * nyquist => {
            format!("{v} at {w:.4} rad/s (π/T*)")
        }
        (Some(v), Some(w)) => format!("{v} at {w:.4} rad/s"),
        (Some(v), None) => v,
        _ => "none".into(),
    }
}

/// Four decimals, or four significant digits below 10⁻³.
fn small(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-3 {
        format!("{x:.3e}")
    } else {
        format!("{x:.4}")
    }
}

/// The lines of the margins table of one loop; `nyquist` = π/T* \[rad/s\].
pub(crate) fn margin_lines(m: &Margins, nyquist: f64) -> Vec<String> {
    let at = |v: Option<String>, w: Option<f64>| at(v, w, nyquist);
    let mut v = vec![if m.closed_loop_stable {
        format!(
            "{} stable (every root of D + N inside the unit circle)",
            MarginColumn::ClosedLoop.label()
        )
    } else {
        format!(
            "{} unstable at gain 1: the margins below do not apply",
            MarginColumn::ClosedLoop.label()
        )
    }];
    if let Some(why) = m.unavailable {
        v.push(format!("{why}"));
        return v;
    }
    let label = |c: MarginColumn| format!("{:<21}", c.label());
    v.push(format!(
        "{}{}",
        label(MarginColumn::Phase),
        at(
            m.phase_margin_deg.map(|p| format!("{p:.2}°")),
            m.gain_crossover_rad_s
        )
    ));
    v.push(format!(
        "{}{}",
        label(MarginColumn::GainLower),
        at(
            m.gain_margin_lower.map(factor_db),
            m.phase_crossover_lower_rad_s
        )
    ));
    v.push(format!(
        "{}{}",
        label(MarginColumn::GainUpper),
        at(
            m.gain_margin_upper.map(factor_db),
            m.phase_crossover_upper_rad_s
        )
    ));
    if let Some(searched) = m.delay_margin_searched_s {
        let t = std::f64::consts::PI / nyquist;
        v.push(match m.delay_margin_s {
            Some(d) => format!(
                "{}{} s = {} samples (the bias applied that late inside the fin \
                 stroke destabilizes the sampled loop)",
                label(MarginColumn::Delay),
                small(d),
                small(d / t)
            ),
            None => format!(
                "{}none up to {searched:.4} s (no actuator delay searched \
                 destabilizes the sampled loop)",
                label(MarginColumn::Delay)
            ),
        });
    }
    v.push(format!(
        "{:<21}{}",
        format!("{} PM/ω_c", MarginColumn::Delay.label()),
        match (m.pm_over_crossover_s, m.pm_over_crossover_samples) {
            (Some(s), Some(k)) => at(
                Some(format!("{s:.4} s = {k:.4} samples")),
                m.pm_over_crossover_rad_s
            ),
            _ => "none".into(),
        }
    ));
    v.push(format!(
        "{}{}: gain {:.4} to {}, phase ±{:.2}°",
        label(MarginColumn::Disk),
        at(
            Some(format!("{:.4}", m.disk_margin)),
            Some(m.disk_margin_rad_s)
        ),
        m.disk_gain_range.0,
        m.disk_gain_range
            .1
            .map_or("unbounded".to_string(), |g| format!("{g:.4}")),
        m.disk_phase_margin_deg
    ));
    v.push(format!(
        "{}{}",
        label(MarginColumn::SensitivityPeak),
        at(
            Some(factor_db(m.sensitivity_peak)),
            Some(m.sensitivity_peak_rad_s)
        )
    ));
    v.push(format!(
        "{}{}",
        label(MarginColumn::ComplementaryPeak),
        at(
            Some(factor_db(m.complementary_sensitivity_peak)),
            Some(m.complementary_sensitivity_peak_rad_s)
        )
    ));
    v
}

/// A time response as CSV (`t_s, psi_deg, beta_deg, f_y_n, m_z_nm, v_mps, r_degps`, plus
/// `y_a_deg, y_r_deg` for a tracking controller, `beta_cmd_deg` with a servo lag (then
/// `beta_deg` is the lagged fin bias and `f_y_n, m_z_nm` the fins' forcing with it) and
/// `y_d_n, n_d_nm` with a disturbance), one row per output point.
pub fn response_csv(r: &TimeResponse) -> String {
    let mut out = Vec::new();
    // Writing into memory cannot fail.
    let _ = write_response_csv(r, &mut out);
    String::from_utf8(out).unwrap_or_default()
}

/// Writes [`response_csv`]'s text row by row, so a long simulation is never held as text.
pub fn write_response_csv(r: &TimeResponse, w: &mut dyn std::io::Write) -> std::io::Result<()> {
    let mut rows = CsvRows::new(w);
    r.replay(&mut rows);
    rows.finish()
}

/// The CSV of [`write_response_csv`] written point by point, as a [`PointSink`]: a run of any
/// length is written without being held. The header is written with the first point (the
/// estimate columns appear when the run's first sample carries an estimate); the first write
/// error stops the writing and is returned by [`CsvRows::finish`].
pub struct CsvRows<'a> {
    w: &'a mut dyn std::io::Write,
    period: f64,
    /// The sample whose estimate is held at the current point.
    k: usize,
    started: bool,
    error: Option<std::io::Error>,
}

impl<'a> CsvRows<'a> {
    /// Rows to `w`.
    pub fn new(w: &'a mut dyn std::io::Write) -> Self {
        CsvRows {
            w,
            period: 0.0,
            k: 0,
            started: false,
            error: None,
        }
    }

    /// The first write error, if any.
    pub fn finish(self) -> std::io::Result<()> {
        self.error.map_or(Ok(()), Err)
    }

    fn header(&mut self, p: &Point, samples: &Samples) -> std::io::Result<()> {
        let mut head = String::from("t_s,psi_deg,beta_deg,f_y_n,m_z_nm,v_mps,r_degps");
        if p.y_a.is_some() {
            head.push_str(",y_a_deg,y_r_deg");
        }
        if p.beta_command.is_some() {
            head.push_str(",beta_cmd_deg");
        }
        if p.disturbance.is_some() {
            head.push_str(",y_d_n,n_d_nm");
        }
        if samples.estimate.is_some() {
            head.push_str(",v_hat_mps,r_hat_degps,psi_hat_deg");
        }
        writeln!(self.w, "{head}")
    }

    fn row(&mut self, p: &Point, samples: &Samples) -> std::io::Result<()> {
        let w = &mut *self.w;
        write!(
            w,
            "{:.6},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9}",
            p.t,
            p.x[2].to_degrees(),
            p.beta.to_degrees(),
            p.f_y,
            p.m_z,
            p.x[0],
            p.x[1].to_degrees()
        )?;
        if let (Some(ya), Some(yr)) = (p.y_a, p.y_r) {
            write!(w, ",{:.9},{:.9}", ya.to_degrees(), yr.to_degrees())?;
        }
        if let Some(b) = p.beta_command {
            write!(w, ",{:.9}", b.to_degrees())?;
        }
        if let Some((y, n)) = p.disturbance {
            write!(w, ",{y:.9},{n:.9}")?;
        }
        if let Some(e) = &samples.estimate {
            // The estimate of a sample is held until the next sample, as the bias is.
            let near = 1e-9 * self.period;
            while self.k + 1 < samples.t.len() && samples.t[self.k + 1] <= p.t + near {
                self.k += 1;
            }
            match (e.v.get(self.k), e.r.get(self.k), e.psi.get(self.k)) {
                (Some(v), Some(rr), Some(ps)) => {
                    write!(w, ",{:.9},{:.9},{:.9}", v, rr.to_degrees(), ps.to_degrees())?
                }
                _ => write!(w, ",,,")?,
            }
        }
        writeln!(w)
    }
}

impl PointSink for CsvRows<'_> {
    fn start(&mut self, layout: &Layout) {
        self.period = layout.period;
    }

    fn point(&mut self, p: &Point, samples: &Samples) {
        if self.error.is_some() {
            return;
        }
        let mut written = Ok(());
        if !self.started {
            self.started = true;
            written = self.header(p, samples);
        }
        if let Err(e) = written.and_then(|_| self.row(p, samples)) {
            self.error = Some(e);
        }
    }
}

/// The estimator part of `bauv simulate`'s summary: what was measured, the filter's form,
/// the closed loop's spectral radius and the largest estimation errors at the samples.
pub fn estimate_summary(
    s: &crate::sim::Samples,
    d: &crate::control::lqg::LqgDesign,
    fb: &crate::feedback::FeedbackSpec,
) -> String {
    let (mut ev, mut er, mut ep) = (0.0f64, 0.0f64, 0.0f64);
    if let Some(e) = &s.estimate {
        for k in 0..e.v.len().min(s.v.len()) {
            ev = ev.max((e.v[k] - s.v[k]).abs());
            er = er.max((e.r[k] - s.r[k]).abs());
            ep = ep.max((e.psi[k] - s.psi[k]).abs());
        }
    }
    format!(
        "\nestimator: measures {}, {} form, closed-loop ρ {:.6}; largest error at the samples |v − v̂| {:.3e} m/s, |r − r̂| {:.3e}°/s, |ψ − ψ̂| {:.3e}°",
        fb.measurement.name(),
        fb.form.name(),
        d.spectral_radius(),
        ev,
        er.to_degrees(),
        ep.to_degrees()
    )
}

/// The `bauv tune` table of an outcome.
pub fn tune_table(o: &TuneOutcome) -> String {
    let mut s = String::new();
    let status = super::tables::tune_status_words(o.status);
    s.push_str(&format!("status         {status}\n"));
    s.push_str(&format!(
        "weights        q = ({:.6e}, {:.6e}, {:.6e}, {:.6e}), μ = {}\n",
        o.q[0], o.q[1], o.q[2], o.q[3], o.mu
    ));
    if let Some(q) = o.q_matrix {
        s.push_str("family         full Q (the diagonal above is its diagonal)\n");
        for row in q {
            s.push_str(&format!(
                "               ({:.6e}, {:.6e}, {:.6e}, {:.6e})\n",
                row[0], row[1], row[2], row[3]
            ));
        }
    }
    if let Some(k) = o.gain {
        s.push_str(&format!(
            "gain           K = ({:.6}, {:.6}, {:.6}, {:.6})\n",
            k[0], k[1], k[2], k[3]
        ));
    }
    if let Some(f) = &o.feedback {
        s.push_str(&format!(
            "estimator      the law on the Kalman estimate ({} form) from {}; estimator poles within {:.6}; the poles, radius and margins are of the loop with the filter in it\n",
            f.form.name(),
            f.measurement.name(),
            f.estimator_spectral_radius
        ));
    }
    let poles = plain(&o.closed_loop_poles);
    s.push_str(&format!("poles          {}\n", poles.join(", ")));
    s.push_str("spec                 required     achieved  met\n");
    for (name, c) in o.specs.entries() {
        s.push_str(&format!(
            "{name:<20} {:>8.4} {:>12} {}\n",
            c.required,
            c.achieved
                .map_or("never".to_string(), |a| format!("{a:.4}")),
            if c.met { "yes" } else { "no" }
        ));
    }
    if o.status == TuneStatus::NotMet {
        s.push_str("spec            distance  LP nearest achievable\n");
        for (name, c) in o.specs.entries() {
            let lp = o
                .nearest_achievable
                .iter()
                .find(|b| b.spec == name)
                .and_then(|b| b.nearest_achievable)
                .map_or("-".to_string(), |v| format!("{v:.4}"));
            s.push_str(&format!("{name:<15} {:>+8.4}  {lp:>10}\n", c.violation));
        }
    }
    s
}

/// The table of `bauv tune --robust`: both designs side by side, nominally and on the
/// validation sample, with each probability's one-sided lower bound.
pub fn robust_tune_table(o: &crate::tune::RobustTuneOutcome) -> String {
    use crate::tune::RobustTuneStatus;
    let mut s = String::new();
    let v = &o.validation;
    let status = match o.status {
        RobustTuneStatus::Met => "nominal specs met",
        RobustTuneStatus::NotCertified => "nominal specs met; required probability not certified",
        RobustTuneStatus::NominalNotMet => "nominal specs not met",
    };
    s.push_str(&format!("status         {status}\n"));
    s.push_str(&format!("objective      {}", o.objective.name()));
    if let Some(p) = o.min_probability {
        s.push_str(&format!(" ≥ {p}"));
    }
    s.push('\n');
    let w = |q: [f64; 4], mu: f64| {
        format!(
            "q = ({:.4e}, {:.4e}, {:.4e}, {:.4e}), μ = {mu}",
            q[0], q[1], q[2], q[3]
        )
    };
    if let Some(f) = &o.nominal.feedback {
        s.push_str(&format!(
            "estimator      both designs on the Kalman estimate ({} form) from {}, the filter designed on the nominal model; margins and radii of the loop with the filter in it\n",
            f.form.name(),
            f.measurement.name()
        ));
    }
    s.push_str(&format!("robust         {}\n", w(o.robust.q, o.robust.mu)));
    s.push_str(&format!(
        "nominal        {}\n",
        w(o.nominal.q, o.nominal.mu)
    ));
    s.push_str(&format!(
        "scenarios      {} → {} over {} round{} ({}); analysis {} samples per round\n",
        o.scenarios.initial,
        o.scenarios.last,
        o.scenarios.rounds.len(),
        if o.scenarios.rounds.len() == 1 {
            ""
        } else {
            "s"
        },
        o.scenarios.rule,
        o.scenarios.analysis_samples
    ));
    s.push_str("nominal model        robust      nominal\n");
    for (name, c) in o.robust.specs.entries() {
        let other = o
            .nominal
            .specs
            .entries()
            .into_iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, c)| c.achieved);
        let cell = |a: Option<f64>| a.map_or("never".to_string(), |a| format!("{a:.4}"));
        s.push_str(&format!(
            "{name:<20} {:>7} {:>12}\n",
            cell(c.achieved),
            cell(other)
        ));
    }
    let margin = |o: &TuneOutcome| {
        o.margins
            .and_then(|m| m.phase_margin_deg)
            .map_or("-".to_string(), |p| format!("{p:.2}°"))
    };
    s.push_str(&format!(
        "phase margin         {:>7} {:>12}\n",
        margin(&o.robust),
        margin(&o.nominal)
    ));
    s.push_str(&format!(
        "validation ({} samples, seed {}; fraction [one-sided {} % lower bound])\n",
        v.samples,
        v.seed,
        v.confidence * 100.0
    ));
    let p = |c: &crate::robust::stats::Certified| format!("{:.4} [{:.4}]", c.fraction, c.lower);
    s.push_str(&format!(
        "{:<20} {:>17} {:>17}\n",
        "P(stable)",
        p(&v.robust.stable),
        p(&v.nominal.stable)
    ));
    for (r, n) in v.robust.specs.iter().zip(&v.nominal.specs) {
        s.push_str(&format!(
            "{:<20} {:>17} {:>17}\n",
            format!("P({})", r.spec.figure.name()),
            p(&r.holds),
            p(&n.holds)
        ));
    }
    s.push_str(&format!(
        "{:<20} {:>17} {:>17}\n",
        "P(all specs)",
        p(&v.robust.joint),
        p(&v.nominal.joint)
    ));
    if let Some(w) = v.robust.worst.first() {
        s.push_str(&format!(
            "worst validation sample of the robust design: #{} (normalized violation {:.4})\n",
            w.index, w.violation
        ));
    }
    s
}

/// The one-line summary of a set-point step (`bauv simulate --csv` prints it).
pub fn step_summary(m: &StepFigures) -> String {
    let settle = m
        .settling_time
        .map_or("not settled within the horizon".to_string(), |t| {
            format!("{t:.3} s")
        });
    format!(
        "optimal: settling (±2%, intersample) {settle}, max |β| {:.3}°, wrong-way swing {:.3}°, overshoot {:.3}°, ripple {:.4}° p-p",
        m.max_abs_bias_deg, m.wrong_way_deg, m.overshoot_deg, m.ripple_deg
    )
}

/// The `bauv robust` table of a Monte Carlo summary.
pub fn robust_table(s: &crate::robust::RobustSummary) -> String {
    let mut o = String::new();
    let mut line = |l: String| {
        o.push_str(&l);
        o.push('\n');
    };
    let names: Vec<&str> = s.params.iter().map(|p| p.name()).collect();
    line(format!(
        "design point   f = {} Hz, d_cg = {} m, n_s = {}; K = [{:.6}, {:.6}, {:.6}, {:.6}] designed on the nominal model",
        s.freq, s.d_cg, s.n_s, s.gain[0], s.gain[1], s.gain[2], s.gain[3]
    ));
    if let Some(f) = &s.feedback {
        line(format!(
            "estimator      the law on the Kalman estimate ({} form) from {}, the filter designed on the nominal model (estimator poles within {:.6}); the spectral radius is of the 7-state loop",
            f.form.name(),
            f.measurement.name(),
            f.estimator_spectral_radius
        ));
    }
    line(format!(
        "samples        {} (seed {}), uncertain: {}; {} redraws to stay physical",
        s.samples,
        s.seed,
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        },
        s.redraws
    ));
    line(format!(
        "stable         {:.4}  (95 % Wilson interval {:.4} to {:.4}; {} of {})",
        s.stable_fraction, s.stable_ci95[0], s.stable_ci95[1], s.stable_count, s.samples
    ));
    line(format!(
        "nonmin. phase  {:.4}  (95 % Wilson interval {:.4} to {:.4})",
        s.nonminimum_phase_fraction, s.nonminimum_phase_ci95[0], s.nonminimum_phase_ci95[1]
    ));
    line(String::new());
    line(format!(
        "{:<24} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8}",
        "figure", "nominal", "5 %", "50 %", "95 %", "max", "count"
    ));
    let cell = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.4}"));
    for row in super::tables::quantile_rows(s) {
        let x = row.quantiles;
        line(format!(
            "{:<24} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8}",
            row.label,
            cell(row.nominal),
            cell(x.p5),
            cell(x.p50),
            cell(x.p95),
            cell(x.max),
            x.count
        ));
    }
    line(format!(
        "(step figures and margins over the stable samples; {} stable samples did not settle within the run)",
        s.not_settled
    ));
    if !s.specs.is_empty() {
        line(String::new());
        line("spec                            P(holds)   95 % interval".into());
        for sp in &s.specs {
            let f = sp.spec.figure;
            line(format!(
                "{:<20} {} {:<8} {:>8.4}   {:.4} to {:.4}",
                f.name(),
                if f.is_lower_bound() { "≥" } else { "≤" },
                sp.spec.bound,
                sp.holds.fraction,
                sp.holds.ci95[0],
                sp.holds.ci95[1]
            ));
        }
        if let Some(all) = &s.all_specs {
            line(format!(
                "{:<31} {:>8.4}   {:.4} to {:.4}",
                "all specs at once", all.fraction, all.ci95[0], all.ci95[1]
            ));
        }
    }
    let params = |e: &crate::robust::montecarlo::Extreme| {
        e.parameters
            .iter()
            .map(|p| format!("{} = {:.6} (δ {:+.4})", p.param.name(), p.value, p.delta))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if let Some(w) = &s.worst {
        line(String::new());
        line(format!(
            "worst sample   #{}: spectral radius {:.6}; {}",
            w.index.unwrap_or(0),
            w.figures.spectral_radius,
            params(w)
        ));
    }
    if let Some(w) = &s.worst_found {
        line(format!(
            "worst found    spectral radius {:.6} after {} evaluations from samples {:?} (a search, not a bound); {}",
            w.point.figures.spectral_radius,
            w.evaluations,
            w.starts,
            params(&w.point)
        ));
    }
    if !s.sensitivity.is_empty() {
        line(String::new());
        line(
            "sensitivity    Spearman ρ_s of δ with the stability margin 1 − spectral radius".into(),
        );
        for x in &s.sensitivity {
            line(format!("  {:<10} {:+.4}", x.param.name(), x.spearman));
        }
    }
    o
}

/// The terminal summary of a robust atlas (`bauv robust-atlas` without `--json`).
pub fn robust_atlas_table(a: &crate::robust::atlas::RobustAtlas) -> String {
    let span = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!("{lo:.3} to {hi:.3}")
    };
    let points = a.freq.len() * a.d_cg.len();
    let stable: Vec<f64> = a.stable.iter().flatten().flatten().copied().collect();
    let nmp: Vec<f64> = a.nonminimum_phase.iter().flatten().copied().collect();
    let count = |v: &[f64], p: &dyn Fn(f64) -> bool| v.iter().filter(|x| p(**x)).count();
    let mut o = String::new();
    let mut line = |l: String| {
        o.push_str(&l);
        o.push('\n');
    };
    line(format!(
        "grid           {} frequencies ({} Hz) × {} fin positions ({} m) at n_s = {}; {} samples per point",
        a.freq.len(),
        span(&a.freq),
        a.d_cg.len(),
        span(&a.d_cg),
        a.n_s,
        a.samples
    ));
    line(format!(
        "designs        {} of {points} points have a nominal LQR design",
        points - a.no_design
    ));
    line(format!(
        "P(stable)      1 at {}, at least 0.95 at {}, below 0.5 at {} of those points",
        count(&stable, &|x| x == 1.0),
        count(&stable, &|x| x >= 0.95),
        count(&stable, &|x| x < 0.5)
    ));
    line(format!(
        "P(nonmin. ph.) 0 at {}, 1 at {}, between at {} of {points} points",
        count(&nmp, &|x| x == 0.0),
        count(&nmp, &|x| x == 1.0),
        count(&nmp, &|x| x > 0.0 && x < 1.0)
    ));
    line("(--json for the probabilities at every point)".to_string());
    o
}

/// Computed roots for terminal tables, one entry per distinct root with its multiplicity.
fn plain(v: &[Cx]) -> Vec<String> {
    cluster_roots(v).iter().map(root_plain).collect()
}

/// The output-feedback block of `bauv analyze --measure psi|psi,r`, printed after the design
/// table; `nyquist` = π/T* \[rad/s\].
pub fn feedback_table(s: &crate::feedback::FeedbackSummary, nyquist: f64) -> String {
    let mut o = String::new();
    let mut line = |l: String| {
        o.push_str(&l);
        o.push('\n');
    };
    let channels = if s.measurement == "psi" {
        "y = ψ"
    } else {
        "y = (ψ, r)"
    };
    line(String::new());
    line(format!(
        "output feedback   measured {channels} ({}), {} estimator, LQR gain K_a on the estimate",
        s.measurement, s.form
    ));
    let n = &s.noise;
    line(format!(
        "  noise   heading σ = {}°, quantization {}°{}; process: sway force {} N, yaw moment {} N·m RMS held over T*",
        n.heading_noise_deg,
        n.quantization_deg,
        if s.measurement == "psi" {
            String::new()
        } else {
            format!(", gyro σ = {}°/s", n.gyro_noise_degps)
        },
        n.sway_force_n,
        n.yaw_moment_nm
    ));
    let row = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:>12.6}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    match (&s.estimator, &s.lqg) {
        (Some(e), Some(l)) => {
            line("  Kalman filter (dual DARE): predictor gain L, innovation gain M, prior error covariance P".into());
            for i in 0..3 {
                let p = e.error_covariance[i];
                line(format!(
                    "    L │{} │   M │{} │   P │{} │",
                    row(&e.gain_l[i]),
                    row(&e.gain_m[i]),
                    row(&p)
                ));
            }
            for p in cluster_roots(&e.poles) {
                line(format!(
                    "    estimator pole  {:<28} |z| = {:.6}",
                    root_plain(&p),
                    p.value.re.hypot(p.value.im)
                ));
            }
            line(format!(
                "    Riccati residual (relative) {:.2e}",
                e.riccati_residual
            ));
            line("  LQG closed loop (separation: the LQR poles and the estimator poles)".into());
            for p in cluster_roots(&l.closed_loop_poles) {
                line(format!(
                    "    closed-loop pole  {:<28} |z| = {:.6}",
                    root_plain(&p),
                    p.value.re.hypot(p.value.im)
                ));
            }
            line(format!(
                "    separation check: largest pole distance to the union {:.2e}, determinant identity residual {:.2e}",
                l.separation_error, l.separation_residual
            ));
            line("  loop margins, broken at the fin input β".into());
            line("    LQG loop        L(z) = K_L (zI − A_L)⁻¹ B_L (plant, estimator and integral state)".into());
            for m in margin_lines(&l.margins, nyquist) {
                line(format!("      {m}"));
            }
            line("    full-state loop L(z) = K_a (zI − A_a)⁻¹ B_a (as above)".into());
            for m in margin_lines(&l.full_state_margins, nyquist) {
                line(format!("      {m}"));
            }
        }
        _ => line(format!("  {}", s.reason.as_deref().unwrap_or(&s.status))),
    }
    if let Some(r) = &s.recovery {
        line("  loop transfer recovery: fictitious input noise q B_d B_dᵀ added to G W Gᵀ".into());
        line(format!(
            "    {:>10}  {:>9}  {:>9}  {:>9}  {:>8}  {:>10}  estimator poles |z|",
            "q", "phase °", "GM lower", "GM upper", "disk α", "loop gap"
        ));
        let opt = |v: Option<f64>, p: usize| v.map_or("none".to_string(), |x| format!("{x:.p$}"));
        for p in &r.points {
            match (&p.margins, &p.reason) {
                (Some(m), _) => line(format!(
                    "    {:>10}  {:>9}  {:>9}  {:>9}  {:>8.4}  {:>10}  {}",
                    format!("{:e}", p.q),
                    opt(m.phase_margin_deg, 2),
                    opt(m.gain_margin_lower, 4),
                    opt(m.gain_margin_upper, 4),
                    m.disk_margin,
                    opt(p.loop_gap, 4),
                    p.estimator_poles
                        .iter()
                        .map(|z| format!("{:.4}", z.re.hypot(z.im)))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
                (None, reason) => line(format!(
                    "    {:>10}  {}",
                    format!("{:e}", p.q),
                    reason.as_deref().unwrap_or("no filter")
                )),
            }
        }
        if let Some(f) = r.disk_margin_recovered {
            line(format!(
                "    disk margin at the largest q: {:.1} % of the full-state loop's",
                100.0 * f
            ));
        }
        if r.blocking_zeros.is_empty() {
            line("    no zero of the measured transfer lies outside the unit circle: nothing stops the recovery".into());
        } else {
            line(format!(
                "    stopped by the zeros outside the unit circle {}: the estimator poles tend to {} (zeros inside, mirror images 1/z̄ of those outside)",
                plain(&r.blocking_zeros).join(", "),
                r.limit_poles
                    .as_deref()
                    .map_or("—".to_string(), |p| plain(p).join(", "))
            ));
        }
    }
    o
}
