//! The claims table: the paper's Sec. 6 and 7 statements as rows, in the paper's order, with
//! the cases they name and the constants of their tests (see the parent module for the policy).

use super::{CaseKey, Cause, Claim, DerivedNote, Kind, Metric, Quantity, Signal, Test, Window};
use crate::kinds::paper::ControllerKind;
use ControllerKind::{Inverse, Optimal};

const fn key(controller: ControllerKind, freq: f64, d_cg: f64) -> CaseKey {
    CaseKey {
        controller,
        freq,
        d_cg,
        n_s: 4,
    }
}

const O80: CaseKey = key(Optimal, 8.0, 0.0);
const O815: CaseKey = key(Optimal, 8.0, 0.15);
const O60: CaseKey = key(Optimal, 6.0, 0.0);
const O615: CaseKey = key(Optimal, 6.0, 0.15);
const I80: CaseKey = key(Inverse, 8.0, 0.0);
const I815: CaseKey = key(Inverse, 8.0, 0.15);
const I60: CaseKey = key(Inverse, 6.0, 0.0);
const I615: CaseKey = key(Inverse, 6.0, 0.15);
/// 8 Hz, d_cg = 0 switched every eight fin periods (T* = 1 s, slower than 6 Hz's 2/3 s): the
/// counterfactual that tests "slower switching gives larger ripple".
pub const O80_SLOW: CaseKey = CaseKey {
    controller: Optimal,
    freq: 8.0,
    d_cg: 0.0,
    n_s: 8,
};

/// 8 Hz, d_cg = 0 switched every two fin periods (T* = 0.25 s): the other side of the n_s = 4
/// compromise.
pub const O80_FAST: CaseKey = CaseKey {
    controller: Optimal,
    freq: 8.0,
    d_cg: 0.0,
    n_s: 2,
};

/// Cases the claims need beyond the paper's eight, with their simulated time \[s\].
pub const PROBES: &[(CaseKey, f64)] = &[(O80_SLOW, 20.0), (O80_FAST, 20.0)];

const fn value(metric: Metric, window: Window, case: CaseKey) -> Quantity {
    Quantity::Value {
        metric,
        window,
        case,
    }
}

const fn ratio(metric: Metric, window: Window, case: CaseKey, against: CaseKey) -> Quantity {
    Quantity::Ratio {
        metric,
        window,
        case,
        against,
    }
}

const fn row(
    id: &'static str,
    case: &'static str,
    statement: &'static str,
    quantity: Quantity,
    test: Test,
) -> Claim {
    Claim {
        id,
        case,
        statement,
        aspect: "",
        kind: Kind::Statement,
        quantity,
        test,
        note: "",
        derived_note: None,
        cause: None,
    }
}

impl Claim {
    const fn kind(mut self, kind: Kind) -> Self {
        self.kind = kind;
        self
    }
    const fn note(mut self, note: &'static str) -> Self {
        self.note = note;
        self
    }
    const fn derived(mut self, note: DerivedNote) -> Self {
        self.derived_note = Some(note);
        self
    }
    const fn aspect(mut self, aspect: &'static str) -> Self {
        self.aspect = aspect;
        self
    }
    const fn cause(mut self, cause: Cause) -> Self {
        self.cause = Some(cause);
        self
    }
}

/// The paper offers its weights as a working design without a robustness check; these rows
/// judge that against conventional bounds at the fin input.
const ROBUST: &str = "the paper's weights give a usable, robust regulator (implied)";
const ROBUST_NOTE: &str = "Judged against the conventional bounds phase margin > 30° and |S| peak < 2 (6 dB) of the LQR loop broken at the fin input β.";

const C1: &str = "Case 1 (optimal, 8 Hz, d_cg = 0)";
const C1B: &str = "Case 1 (optimal, 8 Hz, d_cg = 0.15 m, fins forward)";
const C2: &str = "Case 2 (optimal, 6 Hz, d_cg = 0)";
const C2B: &str = "Case 2 (optimal, 6 Hz, d_cg = 0.15 m, fins forward)";
const C3: &str = "Case 3 (inverse, 8 Hz, d_cg = 0)";
const C3B: &str = "Case 3 (inverse, 8 Hz, d_cg = 0.15 m, fins forward)";
const C4: &str = "Case 4 (inverse, 6 Hz, d_cg = 0)";
const C4B: &str = "Case 4 (inverse, 6 Hz, d_cg = 0.15 m, fins forward)";
const CC: &str = "Sec. 7 (Conclusion)";
const SECS6: &str = "Secs. 6.1–6.2";

const fn printed(value: f64, decimals: u32) -> Test {
    Test::Printed { value, decimals }
}
const fn below(bound: f64) -> Test {
    Test::Below { bound }
}
const fn above(bound: f64) -> Test {
    Test::Above { bound }
}

use Metric::*;
use Test::{Larger, Similar};
use Window::{
    Design, First, FirstInterval, FromSample, Last, LastReferencePeriod, Run, SecondHalf,
    SecondInterval,
};

/// 2 % of the 15° set point: the band of "reached", "attained" and "controlled" \[deg\].
const BAND_DEG: f64 = 0.3;
/// "Sufficiently close" to the heading commands: 10 % of the 15° reference amplitude \[deg\].
const CLOSE_DEG: f64 = 1.5;
/// "Extremely good" tracking: 5 % of the 15° reference amplitude \[deg\].
const EXTREMELY_GOOD_DEG: f64 = 0.75;
/// "Approximate" tracking: 20 % of the 15° reference amplitude \[deg\].
const APPROXIMATE_DEG: f64 = 3.0;

const ZERO_NOTE_8HZ: &str = "The paper's 8 Hz zeros are not reproduced by its published Fourier vectors (see the zeros section).";
const BIAS_LIMIT_NOTE: &str = "The 3° is the Conclusion's \"overall\" bias, checked in every case.";
const RIPPLE_NOTE: &str = "The steady-state ripple is the fin-period oscillation of the heading under a constant β, which integrates the fin forcing twice: it scales as 1/f² and does not depend on how often β switches.";
const HOLD_NOTE: &str = "Judged on the distance of ψ(t) from the line through the samples: the intersample motion that depends on how long each bias is held.";
const MEANS_NOTE: &str = "Judged on the fin-period means of the continuous signal, which remove the fin oscillation without aliasing it (sampling at T* would alias it to a constant).";
const COMPROMISE: &str = "n_s = 4 is an appropriate compromise between minimizing transients and intersample oscillations";
const CG_BETTER: &str = "fins at the cg perform better than fins forward";
const KEPT_REASON_8: &str = "(reason) the performance deteriorates because the zero dynamics (kept zero −0.75) are less stable than with d_cg = 0";
const KEPT_REASON_6: &str = "(reason) the controller for d_cg = 0 performs better for the reasons of Case 3 (the zero dynamics)";

/// The claims checked, in the paper's order.
pub const CLAIMS: &[Claim] = &[
    // Case 1, d_cg = 0 (Fig. 6).
    row("C1.1", C1, "G(z) has a stable zero at 0.0965", value(NearestZero { target: 0.0965 }, Design, O80), printed(0.0965, 4)).note(ZERO_NOTE_8HZ).cause(Cause::PrintedZeros),
    row("C1.2", C1, "G(z) has an unstable zero at −1.5548", value(NearestZero { target: -1.5548 }, Design, O80), printed(-1.5548, 4)).note(ZERO_NOTE_8HZ).cause(Cause::PrintedZeros),
    row("C1.3", C1, "as such G(z) is minimum phase", value(MaxZeroModulus, Design, O80), below(1.0)).note("A zero outside the unit disk makes G(z) nonminimum phase by the usual definition."),
    row("C1.4", C1, "heading reaches the set point in about 5 s", value(SettlingTime, Run, O80), printed(5.0, 0)),
    row("C1.5", C1, "bias angle below 3°", value(MaxBias, Run, O80), below(3.0)),
    row("C1.6", C1, "in steady state the fin force and moment show bounded periodic oscillations", value(PeriodVariation { signal: Signal::Force }, Last(5.0), O80), below(0.01)).aspect("the force"),
    row("C1.7", C1, "in steady state the fin force and moment show bounded periodic oscillations", value(PeriodVariation { signal: Signal::Moment }, Last(5.0), O80), below(0.01)).aspect("the moment"),
    row("C1.8", C1, "intersample oscillation of tiny amplitude", value(Ripple, Last(5.0), O80), below(0.5)),
    row("C1.9", C1, "in the terminal phase the samples equal ψ*", value(SampleSetpointError, Last(5.0), O80), below(1e-3)),
    row("C1.10", C1, "(not stated) the intersample heading averages ψ*", value(IntersampleMeanOffset, Last(5.0), O80), below(0.05)).kind(Kind::Decomposition).note("Integral action corrects the sampled heading only; the intersample mean may sit off ψ*."),
    row("C1.11", C1, "(not stated) first sample, β₀ = 0: the heading moves from rest", value(FirstSampleHeading, FirstInterval, O80), above(0.0)).kind(Kind::Decomposition).note("ψ[1] = C·d is set by the zero-bias fin forcing alone: no controller acts before the first sample."),
    row("C1.12", C1, COMPROMISE, ratio(SettlingTime, Run, O80_FAST, O80), Test::Smaller).aspect("switching every 2 fin periods shortens the transient"),
    row("C1.13", C1, COMPROMISE, ratio(Intersample, FromSample(2), O80_FAST, O80), Larger).aspect("at the cost of larger intersample oscillations").note(HOLD_NOTE).derived(DerivedNote::SwitchingTradeOff),
    row("C1.14", C1, COMPROMISE, ratio(Intersample, FromSample(2), O80_SLOW, O80), Test::Smaller).aspect("switching every 8 fin periods reduces the intersample oscillations").note(HOLD_NOTE),
    row("C1.15", C1, COMPROMISE, ratio(SettlingTime, Run, O80_SLOW, O80), Larger).aspect("at the cost of a longer transient"),
    // Case 1, d_cg = 0.15 m (Fig. 7).
    row("C1B.1", C1B, "zeros at 1.48 and −0.75", value(NearestZero { target: 1.48 }, Design, O815), printed(1.48, 2)).aspect("1.48").note(ZERO_NOTE_8HZ).cause(Cause::PrintedZeros),
    row("C1B.2", C1B, "zeros at 1.48 and −0.75", value(NearestZero { target: -0.75 }, Design, O815), printed(-0.75, 2)).aspect("−0.75").note(ZERO_NOTE_8HZ).cause(Cause::PrintedZeros),
    row("C1B.3", C1B, "transient not as good, settling time larger than with d_cg = 0", ratio(SettlingTime, Run, O815, O80), Larger),
    row("C1B.4", C1B, "initially the heading swings in the wrong direction", value(WrongWay, Run, O815), above(0.1)),
    row("C1B.5", C1B, "(not stated) first interval, β₀ = 0: the fin forcing from rest turns the vehicle the wrong way", value(FirstSampleHeading, FirstInterval, O815), below(0.0)).kind(Kind::Decomposition).note("ψ[1] = C·d with β₀ = 0 for any controller, fixed by the fin forcing from rest."),
    row("C1B.6", C1B, "(not stated) the first bias the controller applies turns the heading towards ψ*: the wrong-way swing is carried over from the uncontrolled first interval", value(FirstBiasEffect, SecondInterval, O815), above(0.0)).kind(Kind::Decomposition).note("C·B_d·β₁ is the heading change the first applied bias causes over its interval, signed towards ψ*."),
    row("C1B.7", C1B, "the target heading is attained in the steady state", value(SampleSetpointError, Last(5.0), O815), below(BAND_DEG)),
    row("C1B.8", C1B, "the stable zero (0.0965 for d_cg = 0) has moved to a less stable position (−0.75)", ratio(MinZeroModulus, Design, O815, O80), Larger),
    // Case 2, d_cg = 0 (Fig. 8).
    row("C2.1", C2, "zeros at −1.6813 and 0.0331", value(NearestZero { target: -1.6813 }, Design, O60), printed(-1.6813, 4)).aspect("−1.6813"),
    row("C2.2", C2, "zeros at −1.6813 and 0.0331", value(NearestZero { target: 0.0331 }, Design, O60), printed(0.0331, 4)).aspect("0.0331"),
    row("C2.3", C2, "yaw angle control is accomplished", value(SampleSetpointError, Last(5.0), O60), below(BAND_DEG)),
    row("C2.4", C2, "intersample oscillations larger than in Fig. 6", ratio(Ripple, Last(5.0), O60, O80), Larger),
    row("C2.5", C2, "(reason) because the bias switches after a longer period", ratio(Intersample, FromSample(2), O80_SLOW, O80), Larger).aspect("the oscillation about the line through the samples").kind(Kind::Reason).note(HOLD_NOTE),
    row("C2.6", C2, "(reason) because the bias switches after a longer period", ratio(Ripple, Last(5.0), O80_SLOW, O80), Larger).aspect("the steady-state ripple").kind(Kind::Reason).note(RIPPLE_NOTE),
    row("C2.7", C2, "convergence time almost the same as at 8 Hz", ratio(SettlingTime, Run, O60, O80), Similar),
    row("C2.8", C2, "larger maximum bias than at 8 Hz", ratio(MaxBias, Run, O60, O80), Larger),
    row("C2.9", C2, "sway force less than 60 N", value(FinForce, Run, O60), below(60.0)).note("Per fin; the fin pair's F_y is twice this."),
    row("C2.10", C2, "moment less than 1 N·m", value(FinMoment, Run, O60), below(1.0)).note("Per fin."),
    // Case 2, d_cg = 0.15 m (Fig. 9).
    row("C2B.1", C2B, "zeros at 1.7138 and −0.7058", value(NearestZero { target: 1.7138 }, Design, O615), printed(1.7138, 4)).aspect("1.7138"),
    row("C2B.2", C2B, "zeros at 1.7138 and −0.7058", value(NearestZero { target: -0.7058 }, Design, O615), printed(-0.7058, 4)).aspect("−0.7058"),
    row("C2B.3", C2B, "the zeros have moved away from the origin compared to d_cg = 0", ratio(MinZeroModulus, Design, O615, O60), Larger).aspect("the stable zero"),
    row("C2B.4", C2B, "the zeros have moved away from the origin compared to d_cg = 0", ratio(MaxZeroModulus, Design, O615, O60), Larger).aspect("the unstable zero"),
    row("C2B.5", C2B, "the heading angle is controlled", value(SampleSetpointError, Last(5.0), O615), below(BAND_DEG)).aspect("at the samples"),
    row("C2B.6", C2B, "the heading angle is controlled", value(SettlingTime, Run, O615), below(20.0)).aspect("settles within the 20 s run"),
    row("C2B.7", C2B, "the intersample oscillations have increased (against d_cg = 0)", ratio(Intersample, FromSample(2), O615, O60), Larger),
    // Case 3, d_cg = 0 (Fig. 10).
    row("C3.1", C3, "the modified output equals the reference at all sample instants", value(SampleTrackingError, FromSample(0), I80), below(1e-6)).note("y_a[1] = C_a·d is fixed by the forcing from rest (β₀ cannot act on y_a, C_a B_d = 0)."),
    row("C3.2", C3, "the modified output equals the reference at the samples from the relative degree on", value(SampleTrackingError, FromSample(2), I80), below(1e-6)),
    row("C3.3", C3, "maximum bias about 3°", value(MaxBias, Run, I80), printed(3.0, 0)),
    row("C3.4", C3, "lateral force below 40 N", value(FinForce, Run, I80), below(40.0)).note("Per fin; the fin pair's F_y is twice this."),
    row("C3.5", C3, "moment below 0.4 N·m", value(FinMoment, Run, I80), below(0.4)).note("Per fin."),
    row("C3.6", C3, "lateral velocity is sinusoidal", value(SwaySinusoidR2, LastReferencePeriod, I80), above(0.99)).note(MEANS_NOTE),
    row("C3.7", C3, "yaw rate is sinusoidal", value(YawRateSinusoidR2, LastReferencePeriod, I80), above(0.99)).note(MEANS_NOTE),
    row("C3.8", C3, "smooth heading angle trajectory control is achieved", value(Intersample, FromSample(2), I80), below(BAND_DEG)).note("Threshold: 2 % of the 15° amplitude, the band of the set-point statements, on the distance of ψ(t) from the line through the samples."),
    row("C3.9", C3, "for d_cg = 0 the tracking performance is extremely good", value(HeadingTrackingError, FromSample(2), I80), below(EXTREMELY_GOOD_DEG)).note("Threshold: 5 % of the 15° amplitude, from the relative degree on (before it, the heading is the forcing from rest)."),
    // Case 3, d_cg = 0.15 m (Fig. 11).
    row("C3B.1", C3B, "larger tracking error than with d_cg = 0", ratio(HeadingTrackingError, Run, I815, I80), Larger),
    row("C3B.2", C3B, "the heading is rough and the error large in the initial period (only)", value(TrackingErrorShare, SecondHalf, I815), below(0.5)).note("The error over the second half of the run against the whole run's: below one half, it is confined to the initial period.").cause(Cause::ModifiedOutputGap),
    row("C3B.3", C3B, KEPT_REASON_8, ratio(KeptZeroModulus, Design, I815, I80), Larger).aspect("the kept zero lies farther from the origin").kind(Kind::Reason),
    row("C3B.4", C3B, KEPT_REASON_8, value(KeptZeroModeShare, First(5.0), I815), above(0.9)).aspect("the initial roughness of β is the kept zero's mode").kind(Kind::Reason).note("β[k] over the first 5 s is fitted by a quadratic trend with and without the kept zero's mode z^k; the share is how much of what the trend leaves the mode explains."),
    row("C3B.5", C3B, KEPT_REASON_8, value(TrackingErrorShare, SecondHalf, I815), below(0.01)).aspect("the larger error is that transient, gone by the second half").kind(Kind::Reason).derived(DerivedNote::KeptZeroDynamics).cause(Cause::ModifiedOutputGap),
    // Case 4 (Figs. 12, 13).
    row("C4.1", C4, "intersample oscillations comparatively large (against 8 Hz)", ratio(Intersample, FromSample(2), I60, I80), Larger),
    row("C4.2", C4, "bias angle below 3°", value(MaxBias, Run, I60), below(3.0)),
    row("C4B.1", C4B, "larger intersample oscillations (against d_cg = 0)", ratio(Intersample, FromSample(2), I615, I60), Larger),
    row("C4B.2", C4B, "the controller for d_cg = 0 performs better", ratio(HeadingTrackingError, Run, I615, I60), Larger),
    row("C4B.3", C4B, KEPT_REASON_6, ratio(KeptZeroModulus, Design, I615, I60), Larger).aspect("the kept zero lies farther from the origin").kind(Kind::Reason),
    row("C4B.4", C4B, KEPT_REASON_6, value(KeptZeroModeShare, First(5.0), I615), above(0.9)).aspect("the initial roughness of β is the kept zero's mode").kind(Kind::Reason).note("As in C3B.4."),
    row("C4B.5", C4B, KEPT_REASON_6, value(TrackingErrorShare, SecondHalf, I615), below(0.01)).aspect("the larger error is that transient, gone by the second half").kind(Kind::Reason).derived(DerivedNote::KeptZeroDynamics).cause(Cause::ModifiedOutputGap),
    row("C4B.6", C4B, "approximate yaw angle tracking is accomplished", value(HeadingTrackingError, SecondHalf, I615), below(APPROXIMATE_DEG)).note("Threshold: 20 % of the 15° amplitude (twice \"sufficiently close\"), after the initial period.").cause(Cause::ModifiedOutputGap),
    // Conclusion.
    row("C7.1", CC, "modified output and actual yaw sufficiently close to the heading commands", value(HeadingTrackingError, Run, I80), below(CLOSE_DEG)).aspect("inverse, 8 Hz, d_cg = 0").note("Threshold: 10 % of the 15° amplitude."),
    row("C7.2", CC, "modified output and actual yaw sufficiently close to the heading commands", value(HeadingTrackingError, Run, I815), below(CLOSE_DEG)).aspect("inverse, 8 Hz, d_cg = 0.15 m").note("Threshold: 10 % of the 15° amplitude.").cause(Cause::ModifiedOutputGap),
    row("C7.3", CC, "modified output and actual yaw sufficiently close to the heading commands", value(HeadingTrackingError, Run, I60), below(CLOSE_DEG)).aspect("inverse, 6 Hz, d_cg = 0").note("Threshold: 10 % of the 15° amplitude."),
    row("C7.4", CC, "modified output and actual yaw sufficiently close to the heading commands", value(HeadingTrackingError, Run, I615), below(CLOSE_DEG)).aspect("inverse, 6 Hz, d_cg = 0.15 m").note("Threshold: 10 % of the 15° amplitude.").cause(Cause::ModifiedOutputGap),
    row("C7.5", CC, "modified output and actual yaw sufficiently close to each other", value(ModifiedOutputGap, Run, I815), below(CLOSE_DEG)).note("Threshold: 10 % of the 15° amplitude.").cause(Cause::ModifiedOutputGap),
    row("C7.6", CC, "overall changes in the bias below 3°", value(MaxBias, Run, O80), below(3.0)).aspect("optimal, 8 Hz, d_cg = 0").note(BIAS_LIMIT_NOTE).cause(Cause::NearUnreachable),
    row("C7.7", CC, "overall changes in the bias below 3°", value(MaxBias, Run, O815), below(3.0)).aspect("optimal, 8 Hz, d_cg = 0.15 m").note(BIAS_LIMIT_NOTE).cause(Cause::NearUnreachable),
    row("C7.8", CC, "overall changes in the bias below 3°", value(MaxBias, Run, O60), below(3.0)).aspect("optimal, 6 Hz, d_cg = 0").note(BIAS_LIMIT_NOTE).cause(Cause::NearUnreachable),
    row("C7.9", CC, "overall changes in the bias below 3°", value(MaxBias, Run, O615), below(3.0)).aspect("optimal, 6 Hz, d_cg = 0.15 m").note(BIAS_LIMIT_NOTE).cause(Cause::NearUnreachable),
    row("C7.10", CC, "overall changes in the bias below 3°", value(MaxBias, Run, I80), below(3.0)).aspect("inverse, 8 Hz, d_cg = 0").note(BIAS_LIMIT_NOTE).cause(Cause::NearUnreachable),
    row("C7.11", CC, "overall changes in the bias below 3°", value(MaxBias, Run, I815), below(3.0)).aspect("inverse, 8 Hz, d_cg = 0.15 m").note(BIAS_LIMIT_NOTE).cause(Cause::NearUnreachable),
    row("C7.12", CC, "overall changes in the bias below 3°", value(MaxBias, Run, I60), below(3.0)).aspect("inverse, 6 Hz, d_cg = 0").note(BIAS_LIMIT_NOTE).cause(Cause::NearUnreachable),
    row("C7.13", CC, "overall changes in the bias below 3°", value(MaxBias, Run, I615), below(3.0)).aspect("inverse, 6 Hz, d_cg = 0.15 m").note(BIAS_LIMIT_NOTE).cause(Cause::NearUnreachable),
    row("C7.14", CC, "performance improves with the fin frequency", ratio(Intersample, FromSample(2), O60, O80), Larger).aspect("optimal: smaller intersample oscillation at 8 Hz"),
    row("C7.15", CC, "performance improves with the fin frequency", ratio(Intersample, FromSample(2), I60, I80), Larger).aspect("inverse: smaller intersample oscillation at 8 Hz"),
    row("C7.16", CC, "performance improves with the fin frequency", ratio(MaxBias, Run, O60, O80), Larger).aspect("optimal: smaller bias at 8 Hz"),
    row("C7.17", CC, "performance improves with the fin frequency", ratio(MaxBias, Run, I60, I80), Larger).aspect("inverse: smaller bias at 8 Hz"),
    row("C7.18", CC, "performance improves with the fin frequency", ratio(HeadingTrackingError, Run, I60, I80), Larger).aspect("inverse: smaller tracking error at 8 Hz"),
    row("C7.19", CC, "performance improves with the fin frequency", ratio(DiskMargin, Design, O80, O60), Larger).aspect("optimal: larger disk margin at 8 Hz"),
    row("C7.20", CC, "performance improves with the fin frequency", ratio(DiskMargin, Design, I80, I60), Larger).aspect("inverse: larger disk margin at 8 Hz"),
    row("M.1", C1, ROBUST, value(PhaseMargin, Design, O80), above(30.0)).aspect("phase margin").kind(Kind::Implied).note(ROBUST_NOTE),
    row("M.2", C1, ROBUST, value(SensitivityPeak, Design, O80), below(2.0)).aspect("|S| peak").kind(Kind::Implied).note(ROBUST_NOTE),
    row("M.3", C2, ROBUST, value(PhaseMargin, Design, O60), above(30.0)).aspect("phase margin").kind(Kind::Implied).note(ROBUST_NOTE),
    row("M.4", C2, ROBUST, value(SensitivityPeak, Design, O60), below(2.0)).aspect("|S| peak").kind(Kind::Implied).note(ROBUST_NOTE),
    // Secs. 6.1–6.2: "better" on every criterion the sections use.
    row("C6.1", SECS6, CG_BETTER, ratio(MaxBias, Run, O815, O80), Larger).aspect("optimal, 8 Hz: smaller bias"),
    row("C6.2", SECS6, CG_BETTER, ratio(SettlingTime, Run, O815, O80), Larger).aspect("optimal, 8 Hz: shorter settling"),
    row("C6.3", SECS6, CG_BETTER, ratio(Intersample, FromSample(2), O815, O80), Larger).aspect("optimal, 8 Hz: smaller intersample oscillation"),
    row("C6.4", SECS6, CG_BETTER, ratio(MaxBias, Run, O615, O60), Larger).aspect("optimal, 6 Hz: smaller bias"),
    row("C6.5", SECS6, CG_BETTER, ratio(SettlingTime, Run, O615, O60), Larger).aspect("optimal, 6 Hz: shorter settling"),
    row("C6.6", SECS6, CG_BETTER, ratio(Intersample, FromSample(2), O615, O60), Larger).aspect("optimal, 6 Hz: smaller intersample oscillation"),
    row("C6.7", SECS6, CG_BETTER, ratio(MaxBias, Run, I815, I80), Larger).aspect("inverse, 8 Hz: smaller bias"),
    row("C6.8", SECS6, CG_BETTER, ratio(HeadingTrackingError, Run, I815, I80), Larger).aspect("inverse, 8 Hz: smaller tracking error"),
    row("C6.9", SECS6, CG_BETTER, ratio(Intersample, FromSample(2), I815, I80), Larger).aspect("inverse, 8 Hz: smaller intersample oscillation"),
    row("C6.10", SECS6, CG_BETTER, ratio(MaxBias, Run, I615, I60), Larger).aspect("inverse, 6 Hz: smaller bias"),
    row("C6.11", SECS6, CG_BETTER, ratio(HeadingTrackingError, Run, I615, I60), Larger).aspect("inverse, 6 Hz: smaller tracking error"),
    row("C6.12", SECS6, CG_BETTER, ratio(Intersample, FromSample(2), I615, I60), Larger).aspect("inverse, 6 Hz: smaller intersample oscillation"),
];
