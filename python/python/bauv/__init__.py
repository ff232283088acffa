"""Yaw control design and analysis for a biorobotic underwater vehicle (BAUV) steered by
a pair of flapping pectoral fins.

The fins flap at a fixed frequency f; their bias angle beta is the control input, held
over T* = n_s / f. Every function mirrors a command of the ``bauv`` command line, with the
same options (``--dcg`` is ``dcg``, ``--setpoint-deg`` is ``setpoint_deg``) and the same
defaults (the paper's: f = 8 Hz, d_cg = 0 m, n_s = 4, Q = 1000 I, mu = 1.5):

* :func:`analyze` -- one design point, as ``bauv analyze --json``, with numpy arrays;
* :func:`simulate` -- the closed loop on the continuous plant, as the columns of
  ``bauv simulate``'s CSV;
* :func:`sweep` -- the design-space sweep, as the columns of ``bauv sweep``'s CSV;
* :func:`robust` -- the Monte Carlo robustness, as ``bauv robust --json``;
* :func:`tune` -- LQR weights for step-response specs, as ``bauv tune --json``;
* :func:`run_study` and :func:`write_report` -- ``bauv report`` in two steps;
* :func:`statespace` -- an :func:`analyze` result as a python-control ``StateSpace``.

Invalid input raises ``ValueError`` and a computation without an answer (or a file that
cannot be written) raises ``RuntimeError``, each with the message the command line prints
after ``error:``. The computations release the GIL.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _bauv
from ._bauv import Results

__all__ = [
    "Results",
    "analyze",
    "robust",
    "run_study",
    "simulate",
    "statespace",
    "sweep",
    "tune",
    "write_report",
]

__version__: str = _bauv.__version__

_Q_DEFAULT = (1000.0, 1000.0, 1000.0, 1000.0)

# The members of an analyze result that hold complex numbers as {"re", "im"} objects.
_COMPLEX = {"poles", "closed_loop_poles", "removed_zeros", "kept_zeros"}


def _weights(q: Optional[Sequence[float]]) -> Tuple[float, float, float, float]:
    q = _Q_DEFAULT if q is None else tuple(float(x) for x in q)
    if len(q) != 4:
        text = ",".join(repr(x) for x in q)
        raise ValueError(
            f"invalid value '{text}' for `--q`: '{text}' has {len(q)} numbers, Q needs 4"
        )
    return q  # type: ignore[return-value]


def _numbers(v: Optional[Sequence[float]]) -> Optional[list]:
    return None if v is None else [float(x) for x in v]


def _design(freq, dcg, ns, q, mu, tracking=None) -> Dict[str, Any]:
    return {
        "freq": float(freq),
        "dcg": float(dcg),
        "ns": int(ns),
        "q": _weights(q),
        "mu": 1.5 if mu is None else float(mu),
        "tracking": _numbers(tracking),
    }


def _estimator(
    measure, estimator, sensor_noise_deg, sensor_quantization_deg, gyro_noise_degps,
    process_noise, ltr,
) -> Dict[str, Any]:
    return {
        "measure": measure,
        "estimator": estimator,
        "sensor_noise_deg": sensor_noise_deg,
        "sensor_quantization_deg": sensor_quantization_deg,
        "gyro_noise_degps": gyro_noise_degps,
        "process_noise": _numbers(process_noise),
        "ltr": _numbers(ltr),
    }


def _realism(
    max_bias_deg, rate_limit_deg, anti_windup, noise_deg, quantization_deg,
    rate_noise_degps, delay, servo_tau, current_y, current_n,
) -> Dict[str, Any]:
    opt = lambda v: None if v is None else float(v)  # noqa: E731
    return {
        "max_bias_deg": opt(max_bias_deg),
        "rate_limit_deg": opt(rate_limit_deg),
        "anti_windup": bool(anti_windup),
        "noise_deg": float(noise_deg),
        "quantization_deg": float(quantization_deg),
        "rate_noise_degps": float(rate_noise_degps),
        "delay": bool(delay),
        "servo_tau": opt(servo_tau),
        "current_y": float(current_y),
        "current_n": float(current_n),
    }


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _arrays(value: Any, key: Optional[str] = None) -> Any:
    """JSON data with its vectors and matrices as numpy arrays: a list of numbers is a 1-D
    float array, a list of equally long lists of numbers a 2-D array (row by row, as the
    JSON lists the rows), a list of {"re", "im"} objects a complex array."""
    if isinstance(value, dict):
        return {k: _arrays(v, k) for k, v in value.items()}
    if isinstance(value, list):
        if key in _COMPLEX and all(isinstance(z, dict) and set(z) == {"re", "im"} for z in value):
            return np.array([complex(z["re"], z["im"]) for z in value], dtype=complex)
        if all(_is_number(x) for x in value):
            return np.array(value, dtype=float)
        if (
            all(isinstance(r, list) and all(_is_number(x) for x in r) for r in value)
            and len({len(r) for r in value}) == 1
        ):
            return np.array(value, dtype=float)
        return [_arrays(x) for x in value]
    return value


def analyze(
    freq: float = 8.0,
    dcg: float = 0.0,
    ns: int = 4,
    q: Optional[Sequence[float]] = _Q_DEFAULT,
    mu: Optional[float] = 1.5,
    measure: Optional[str] = None,
    *,
    tracking: Optional[Sequence[float]] = None,
    estimator: Optional[str] = None,
    sensor_noise_deg: Optional[float] = None,
    sensor_quantization_deg: Optional[float] = None,
    gyro_noise_degps: Optional[float] = None,
    process_noise: Optional[Sequence[float]] = None,
    ltr: Optional[Sequence[float]] = None,
) -> Dict[str, Any]:
    """Analyse one design point, as ``bauv analyze --json``.

    Parameters
    ----------
    freq : fin flapping frequency f [Hz].
    dcg : fin position d_cg from the centre of gravity, positive forward [m].
    ns : fin periods per sample n_s (T* = n_s / f) [whole number >= 1].
    q : diagonal of the LQR state weight Q on (v, r, psi, x_I) [four non-negative numbers;
        None: the default 1000 each].
    mu : LQR weight on beta^2 [positive; None: the default 1.5].
    measure : ``"psi"``, ``"psi,r"`` or ``"full"`` (default: the whole state, the paper's
        LQR); with ``psi`` or ``psi,r`` the result has an ``estimator`` member.
    tracking : tracking-error polynomial p_{r-1}, ..., p_0 of the inverse controller
        (default deadbeat).
    estimator : ``"current"`` (x[k|k], default) or ``"predictor"`` (x[k|k-1]).
    sensor_noise_deg : heading sensor noise sigma_psi the filter assumes [deg; default 0.5].
    sensor_quantization_deg : heading quantization step the filter assumes [deg; default 0].
    gyro_noise_degps : gyro noise sigma_r with ``measure="psi,r"`` [deg/s; default 0.1].
    process_noise : RMS sway force and yaw moment held over each sample (Y, N)
        [N, N m; default (1, 0.1)].
    ltr : loop transfer recovery values q, each in [0, 1e12].

    Returns
    -------
    dict
        The members of ``bauv analyze --json`` (see the README), with every vector and
        matrix a numpy array: ``discrete["a"]`` is A_d (3x3, rows as in the JSON),
        ``discrete["b"]`` B_d (3,), ``discrete["d"]`` the drift d per sample (3,) [the state
        is (v [m/s], r [rad/s], psi [rad]), beta in rad], ``c`` the output row (3,),
        ``output_feedthrough`` D (0.0), ``numerator`` and ``denominator`` the coefficients of
        G(z) in descending powers of z, ``sample_period_s`` T* [s], ``lqr["gain"]`` K (4,)
        with beta = -K x_a, ``lqr["q"]`` (4,); ``poles``, ``lqr["closed_loop_poles"]``,
        ``inverse["removed_zeros"]`` and ``inverse["kept_zeros"]`` are complex arrays;
        ``zeros`` is a list of dicts (``re``, ``im``, ``modulus``, ``location``,
        ``error_bound``, ``kind``); ``margins`` and ``inverse["margins"]`` the loop margins
        broken at beta (frequencies in rad/s, phases in degrees, delays in s), or None;
        the estimator's matrices (with ``measure``) are 2-D arrays.
    """
    raw = _bauv.analyze(
        _design(freq, dcg, ns, q, mu, tracking),
        _estimator(measure, estimator, sensor_noise_deg, sensor_quantization_deg,
                   gyro_noise_degps, process_noise, ltr),
    )
    return _arrays(raw)


def simulate(
    controller: str = "optimal",
    freq: float = 8.0,
    dcg: float = 0.0,
    ns: int = 4,
    q: Optional[Sequence[float]] = _Q_DEFAULT,
    mu: Optional[float] = 1.5,
    *,
    tracking: Optional[Sequence[float]] = None,
    duration: float = 30.0,
    setpoint_deg: float = 15.0,
    amplitude_deg: float = 15.0,
    omega_r: float = 0.2,
    points_per_period: int = 50,
    noise_seed: int = 1,
    max_bias_deg: Optional[float] = None,
    rate_limit_deg: Optional[float] = None,
    anti_windup: bool = False,
    noise_deg: float = 0.0,
    quantization_deg: float = 0.0,
    rate_noise_degps: float = 0.0,
    delay: bool = False,
    servo_tau: Optional[float] = None,
    current_y: float = 0.0,
    current_n: float = 0.0,
    measure: Optional[str] = None,
    estimator: Optional[str] = None,
    sensor_noise_deg: Optional[float] = None,
    sensor_quantization_deg: Optional[float] = None,
    gyro_noise_degps: Optional[float] = None,
    process_noise: Optional[Sequence[float]] = None,
) -> Dict[str, np.ndarray]:
    """Simulate a loop on the continuous plant with its true intersample motion, as
    ``bauv simulate``.

    Parameters
    ----------
    controller : ``"optimal"`` (LQR with integral action to the set point) or ``"inverse"``
        (the inverse controller tracking d* sin(omega_r t)).
    freq, dcg, ns, q, mu, tracking : the design point, as in :func:`analyze`
        [Hz, m, whole number, -, -].
    duration : simulated time [s].
    setpoint_deg : heading set point psi* of the optimal controller [deg].
    amplitude_deg : amplitude d* of the inverse controller's reference [deg].
    omega_r : frequency of that reference [rad/s].
    points_per_period : output points per fin period [whole number >= 1].
    noise_seed : seed of the sensor noise.
    max_bias_deg : fin bias saturation |beta| <= B of the optimal controller [deg].
    rate_limit_deg : largest change of beta per switch [deg].
    anti_windup : conditional integration when a limit binds.
    noise_deg : heading sensor noise sigma [deg].
    quantization_deg : heading quantization step [deg].
    rate_noise_degps : gyro noise of the simulated sensor, with ``measure="psi,r"`` [deg/s].
    delay : one sample of computation delay.
    servo_tau : fin servo time constant tau [s].
    current_y : constant current sway force [N].
    current_n : constant current yaw moment [N m].
    measure, estimator, sensor_noise_deg, sensor_quantization_deg, gyro_noise_degps,
    process_noise : output feedback (the optimal law on a Kalman estimate), as in
        :func:`analyze`.

    Returns
    -------
    dict of 1-D float64 arrays, one per column of ``bauv simulate``'s CSV, at full precision
    (``pandas.DataFrame(result)`` takes them as they are): ``t_s`` [s], ``psi_deg`` [deg],
    ``beta_deg`` [deg], ``f_y_n`` [N], ``m_z_nm`` [N m], ``v_mps`` [m/s], ``r_degps``
    [deg/s]; with the inverse controller ``y_a_deg`` and ``y_r_deg`` [deg]; with a servo lag
    ``beta_cmd_deg`` [deg]; with a current ``y_d_n`` [N] and ``n_d_nm`` [N m]; with an
    estimator ``v_hat_mps``, ``r_hat_degps``, ``psi_hat_deg`` (each sample's estimate held
    until the next sample).
    """
    return _bauv.simulate(
        _design(freq, dcg, ns, q, mu, tracking),
        {
            "controller": controller,
            "duration": float(duration),
            "setpoint_deg": float(setpoint_deg),
            "amplitude_deg": float(amplitude_deg),
            "omega_r": float(omega_r),
            "points_per_period": int(points_per_period),
            "noise_seed": int(noise_seed),
        },
        _realism(max_bias_deg, rate_limit_deg, anti_windup, noise_deg, quantization_deg,
                 rate_noise_degps, delay, servo_tau, current_y, current_n),
        _estimator(measure, estimator, sensor_noise_deg, sensor_quantization_deg,
                   gyro_noise_degps, process_noise, None),
    )


Axis = Union[str, Sequence[float]]


def _axis(v: Any) -> Any:
    if isinstance(v, str):
        return v
    return [float(x) for x in np.atleast_1d(np.asarray(v, dtype=float))]


def sweep(
    freq: Axis = "2:12:200",
    dcg: Axis = "-0.3:0.3:200",
    ns: Union[str, Sequence[int]] = "1,2,4,8",
    q: Optional[Sequence[float]] = _Q_DEFAULT,
    mu: Optional[float] = 1.5,
    *,
    setpoint_deg: float = 15.0,
    duration: float = 30.0,
    points_per_period: int = 20,
    measure: Optional[str] = None,
    estimator: Optional[str] = None,
    sensor_noise_deg: Optional[float] = None,
    sensor_quantization_deg: Optional[float] = None,
    gyro_noise_degps: Optional[float] = None,
    process_noise: Optional[Sequence[float]] = None,
) -> Dict[str, np.ndarray]:
    """Sweep the design space, as ``bauv sweep`` (every point in grid order: frequency,
    then n_s, then d_cg).

    Parameters
    ----------
    freq : fin frequencies [Hz]: ``"start:stop:count"`` (inclusive), ``"a,b,c"`` or numbers.
    dcg : fin positions d_cg [m], the same way.
    ns : fin periods per sample: ``"1,2,4,8"`` or whole numbers.
    q, mu : the LQR weights, as in :func:`analyze`.
    setpoint_deg : set point of the step [deg].
    duration : simulated time of the step [s].
    points_per_period : intersample points per fin period for the step figures.
    measure, ... : an output-feedback design at every point, as in :func:`analyze`.

    Returns
    -------
    dict of 1-D numpy arrays, one per column of ``bauv sweep``'s CSV, in its order
    (``freq_hz``, ``d_cg_m``, ``n_s``, ``status``, ``max_zero_modulus``, ...,
    ``reason``): numbers as float64 (NaN where a value does not exist, e.g. the gain of a
    point without a stabilizing design), ``n_s`` as int64, and ``status``,
    ``nonminimum_phase``, ``offending_zero``, ``reason`` (and ``of_status``) as object
    arrays holding None where missing. ``pandas.DataFrame(result)`` takes it as it is.
    """
    raw = _bauv.sweep(
        {
            "freq": _axis(freq),
            "dcg": _axis(dcg),
            "ns": ns if isinstance(ns, str) else [int(n) for n in np.atleast_1d(ns)],
            "q": _weights(q),
            "mu": 1.5 if mu is None else float(mu),
            "setpoint_deg": float(setpoint_deg),
            "duration": float(duration),
            "points_per_period": int(points_per_period),
        },
        _estimator(measure, estimator, sensor_noise_deg, sensor_quantization_deg,
                   gyro_noise_degps, process_noise, None),
    )
    out = {}
    for name, column in raw.items():
        if isinstance(column, list):
            a = np.empty(len(column), dtype=object)
            a[:] = column
            column = a
        out[name] = column
    return out


def _pairs(v: Union[None, str, Mapping[str, float]]) -> Optional[str]:
    if v is None or isinstance(v, str):
        return v
    return ",".join(f"{k}={float(x)!r}" for k, x in v.items())


def robust(
    freq: float = 8.0,
    dcg: float = 0.0,
    ns: int = 4,
    q: Optional[Sequence[float]] = _Q_DEFAULT,
    mu: Optional[float] = 1.5,
    *,
    uniform: Union[None, str, Mapping[str, float]] = None,
    normal: Union[None, str, Mapping[str, float]] = None,
    samples: int = 1000,
    seed: int = 1,
    spec: Union[None, str, Mapping[str, float]] = None,
    setpoint_deg: float = 15.0,
    duration: float = 30.0,
    points_per_period: int = 20,
    max_bias_deg: Optional[float] = None,
    rate_limit_deg: Optional[float] = None,
    anti_windup: bool = False,
    noise_deg: float = 0.0,
    quantization_deg: float = 0.0,
    rate_noise_degps: float = 0.0,
    delay: bool = False,
    servo_tau: Optional[float] = None,
    current_y: float = 0.0,
    current_n: float = 0.0,
    measure: Optional[str] = None,
    estimator: Optional[str] = None,
    sensor_noise_deg: Optional[float] = None,
    sensor_quantization_deg: Optional[float] = None,
    gyro_noise_degps: Optional[float] = None,
    process_noise: Optional[Sequence[float]] = None,
) -> Dict[str, Any]:
    """Monte Carlo robustness of one design point, as ``bauv robust --json``.

    Parameters
    ----------
    freq, dcg, ns, q, mu : the nominal design point, as in :func:`analyze`.
    uniform : uniform uncertainties, ``{"y_v": 0.1, "n_r": 0.1}`` or ``"y_v=0.1,n_r=0.1"``:
        relative half-widths (below 1), in metres for ``d_cg``. Names: u, mass, iz, xg,
        y_vdot, y_rdot, y_v, y_r, n_vdot, n_rdot, n_v, n_r, f_c, f_b, m_c, m_b, d_cg.
    normal : normal uncertainties the same way: relative sigma (at most 0.3), truncated at
        3 sigma.
    samples : number of samples [at most 1e6].
    seed : seed of the sample streams.
    spec : specs whose probability is estimated, ``{"settling_s": 6}`` or
        ``"settling_s=6"``: upper bounds on spectral_radius, settling_s [s],
        max_bias_deg [deg], wrong_way_deg [deg], ripple_deg [deg], gain_margin_lower;
        lower bounds on gain_margin_upper, phase_margin_deg [deg], delay_margin_s [s],
        disk_margin.
    setpoint_deg, duration, points_per_period : the step [deg, s, whole number].
    max_bias_deg, ... current_n : actuator, sensor and plant effects, as in
        :func:`simulate`.
    measure, ... : output feedback, as in :func:`analyze`.

    Returns
    -------
    dict
        The object of ``bauv robust --json``: the nominal figures, the stability and spec
        probabilities with their intervals, quantiles of every figure, the worst samples.
    """
    return _bauv.robust(
        _design(freq, dcg, ns, q, mu),
        {
            "uniform": _pairs(uniform),
            "normal": _pairs(normal),
            "samples": int(samples),
            "seed": int(seed),
            "spec": _pairs(spec),
            "setpoint_deg": float(setpoint_deg),
            "duration": float(duration),
            "points_per_period": int(points_per_period),
        },
        _realism(max_bias_deg, rate_limit_deg, anti_windup, noise_deg, quantization_deg,
                 rate_noise_degps, delay, servo_tau, current_y, current_n),
        _estimator(measure, estimator, sensor_noise_deg, sensor_quantization_deg,
                   gyro_noise_degps, process_noise, None),
    )


def tune(
    freq: float = 8.0,
    dcg: float = 0.0,
    ns: int = 4,
    *,
    max_bias_deg: Optional[float] = None,
    settle_s: Optional[float] = None,
    max_undershoot_deg: Optional[float] = None,
    pole_radius: Optional[float] = None,
    min_phase_margin_deg: Optional[float] = None,
    min_disk_margin: Optional[float] = None,
    step_deg: float = 15.0,
    duration: Optional[float] = None,
    points_per_period: Optional[int] = None,
    family: str = "diagonal",
    measure: Optional[str] = None,
    estimator: Optional[str] = None,
    sensor_noise_deg: Optional[float] = None,
    sensor_quantization_deg: Optional[float] = None,
    gyro_noise_degps: Optional[float] = None,
    process_noise: Optional[Sequence[float]] = None,
) -> Dict[str, Any]:
    """Find LQR weights that meet step-response specs, as ``bauv tune --json``.

    Parameters
    ----------
    freq, dcg, ns : the design point [Hz, m, whole number].
    max_bias_deg : largest |beta| allowed [deg].
    settle_s : settle within +-2 % of the step by this time, on the intersample heading [s].
    max_undershoot_deg : largest heading swing opposite to the step [deg].
    pole_radius : largest closed-loop pole modulus [below 1].
    min_phase_margin_deg : smallest phase margin of the LQR loop broken at beta [deg].
    min_disk_margin : smallest symmetric disk margin alpha of that loop [0 < alpha < 2].
    step_deg : heading step [deg].
    duration : simulated time over which the specs are judged [s; default 30].
    points_per_period : intersample points per fin period [default 20].
    family : ``"diagonal"`` Q, or ``"full"`` (also a full positive definite Q).
    measure, ... : tune the law on a Kalman estimate, as in :func:`analyze`.

    At least one spec must be given.

    Returns
    -------
    dict
        The object of ``bauv tune --json`` (``status``: ``met`` or why not, the weights
        found, each spec's achieved value and verdict). Where a spec is not met (the
        command line then exits with status 1) the dict also has ``diagnosis``, the command
        line's error message; no exception is raised for it.
    """
    return _bauv.tune(
        {
            "freq": float(freq),
            "dcg": float(dcg),
            "ns": int(ns),
            "max_bias_deg": max_bias_deg,
            "settle_s": settle_s,
            "max_undershoot_deg": max_undershoot_deg,
            "pole_radius": pole_radius,
            "min_phase_margin_deg": min_phase_margin_deg,
            "min_disk_margin": min_disk_margin,
            "step_deg": float(step_deg),
            "duration": None if duration is None else float(duration),
            "points_per_period": None if points_per_period is None else int(points_per_period),
            "family": family,
        },
        _estimator(measure, estimator, sensor_noise_deg, sensor_quantization_deg,
                   gyro_noise_degps, process_noise, None),
    )


PathLike = Union[str, "os.PathLike[str]"]


def run_study(path: PathLike) -> Results:
    """Run a study file (JSON; see studies/README.md), as the computing half of
    ``bauv report``.

    Returns
    -------
    Results
        An opaque object holding every number the study's report shows: ``.name`` (the
        study's name), ``.study`` (the file) and ``.to_dict()`` (the results as a dict, the
        shape of the report's results.json). Pass it to :func:`write_report`.
    """
    return _bauv.run_study(os.fspath(path))


def write_report(results: Results, out: PathLike) -> Path:
    """Write the HTML report of ``results`` (from :func:`run_study`) into the folder
    ``out``, as the rendering half of ``bauv report --out OUT``: index.html, one SVG and
    one JSON per figure, results.json. An earlier report there is replaced as a whole; a
    folder bauv did not write is refused (``ValueError``).

    Returns
    -------
    pathlib.Path
        The report's index.html.
    """
    index, _figures = _bauv.write_report(results, os.fspath(out))
    return Path(index)


def statespace(result: Mapping[str, Any]):
    """The discrete design model of an :func:`analyze` result as a python-control
    ``StateSpace``, and its drift.

    The model is x[k+1] = A_d x[k] + B_d beta_k + d, psi[k] = c x[k] + D beta_k, sampled
    at T* (``result["sample_period_s"]``), with the state x = (v [m/s], r [rad/s],
    psi [rad]) and the input beta [rad]. ``StateSpace(A_d, B_d, c, D, dt=T*)`` holds the
    linear part; the drift d (the per-sample effect of the fin forcing at zero bias) is an
    affine term that ``StateSpace`` cannot hold, so it is returned beside it: the heading
    of the true model is the linear system's response plus that of d entering as a
    constant input on the state.

    Needs the ``control`` package (python-control), imported only here.

    Returns
    -------
    (control.StateSpace, numpy.ndarray)
        The system (states ``v``, ``r``, ``psi``; input ``beta``; output ``psi``) and d,
        shape (3,).
    """
    import control  # optional: only this function needs python-control

    disc = result["discrete"]
    a = np.asarray(disc["a"], dtype=float).reshape(3, 3)
    b = np.asarray(disc["b"], dtype=float).reshape(3, 1)
    c = np.asarray(result["c"], dtype=float).reshape(1, 3)
    d = np.array([[float(result["output_feedthrough"])]])
    sys = control.ss(
        a, b, c, d, float(result["sample_period_s"]),
        states=["v", "r", "psi"], inputs=["beta"], outputs=["psi"],
    )
    return sys, np.array(disc["d"], dtype=float).reshape(3)
