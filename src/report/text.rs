//! Terminal tables and CSV for the command line: plain text from results, formatting only.

use super::format::cx_plain;
use crate::analysis::DesignSummary;
use crate::sim::TimeResponse;
use crate::sim::step::StepFigures;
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
            cx_plain(z.re, z.im),
            z.modulus,
            z.location.describe(),
            z.kind.describe()
        ));
    }
    for p in &s.poles {
        line(format!(
            "  pole  {:<28} |z| = {:.6}",
            cx_plain(p.re, p.im),
            p.re.hypot(p.im)
        ));
    }
    line(format!(
        "  {}",
        if s.nonminimum_phase {
            "nonminimum phase: a zero lies on or outside the unit circle"
        } else {
            "minimum phase: every zero lies inside the unit circle"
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
            for p in &l.closed_loop_poles {
                line(format!(
                    "  closed-loop pole  {:<28} |z| = {:.6}",
                    cx_plain(p.re, p.im),
                    p.re.hypot(p.im)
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
            let removed: Vec<_> = inv
                .removed_zeros
                .iter()
                .map(|z| cx_plain(z.re, z.im))
                .collect();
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
    o
}

/// A time response as CSV (`t_s, psi_deg, beta_deg, f_y_n, m_z_nm, v_mps, r_degps`, plus
/// `y_a_deg, y_r_deg` for a tracking controller), one row per output point.
pub fn response_csv(r: &TimeResponse) -> String {
    use std::fmt::Write as _;
    let tracking = r.y_a.is_some();
    let mut s = String::from("t_s,psi_deg,beta_deg,f_y_n,m_z_nm,v_mps,r_degps");
    if tracking {
        s.push_str(",y_a_deg,y_r_deg");
    }
    s.push('\n');
    for i in 0..r.t.len() {
        let _ = write!(
            s,
            "{:.6},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9}",
            r.t[i],
            r.psi[i].to_degrees(),
            r.beta[i].to_degrees(),
            r.f_y[i],
            r.m_z[i],
            r.v[i],
            r.r[i].to_degrees()
        );
        if let (Some(ya), Some(yr)) = (&r.y_a, &r.y_r) {
            let _ = write!(s, ",{:.9},{:.9}", ya[i].to_degrees(), yr[i].to_degrees());
        }
        s.push('\n');
    }
    s
}

/// The `bauv tune` table of an outcome.
pub fn tune_table(o: &TuneOutcome) -> String {
    let mut s = String::new();
    let status = match o.status {
        TuneStatus::Met => "all specs met",
        TuneStatus::NotMet => "specs not met",
        TuneStatus::Infeasible => "infeasible",
        TuneStatus::NoStabilizingDesign => "no stabilizing design",
    };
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
    let poles: Vec<String> = o
        .closed_loop_poles
        .iter()
        .map(|z| cx_plain(z.re, z.im))
        .collect();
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
