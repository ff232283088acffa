"""Tests of the Python bindings: every function with real values, cross-checks against
python-control on the same discrete model, and against the command line's output.

The command-line binary is ``$BAUV_CLI`` or, by default, ``target/release/bauv`` of the
repository (``cargo build --release``); the tests that compare with it fail without it.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import bauv

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parent / "data"


def cli_path() -> Path:
    path = Path(os.environ.get("BAUV_CLI", ROOT / "target" / "release" / "bauv"))
    assert path.is_file(), f"{path}: no bauv binary; run `cargo build --release` first"
    return path


def cli(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(cli_path()), *args], capture_output=True, text=True, check=check,
        stdin=subprocess.DEVNULL,
    )


def cli_error(*args: str) -> str:
    """The message the command line prints after `error: `."""
    p = cli(*args, check=False)
    assert p.returncode != 0, p
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), line
    return line[len("error: "):]


def same(py, js, path="") -> None:
    """`py` (a value of the bindings) equals `js` (the command line's JSON) member by
    member: arrays against nested lists element by element with their shape (row by row),
    complex arrays against lists of {"re", "im"}."""
    if isinstance(js, dict):
        assert isinstance(py, dict), path
        assert set(py) == set(js), (path, set(py) ^ set(js))
        for k in js:
            same(py[k], js[k], f"{path}.{k}")
    elif isinstance(py, np.ndarray):
        assert isinstance(js, list), path
        if np.iscomplexobj(py):
            assert py.shape == (len(js),), path
            for z, w in zip(py, js):
                assert z.real == pytest.approx(w["re"], rel=1e-12, abs=1e-300), path
                assert z.imag == pytest.approx(w["im"], rel=1e-12, abs=1e-300), path
        else:
            expected = np.array(js, dtype=float)
            assert py.shape == expected.shape, path
            np.testing.assert_allclose(py, expected, rtol=1e-12, atol=0, err_msg=path)
    elif isinstance(js, list):
        assert isinstance(py, list) and len(py) == len(js), path
        for i, (a, b) in enumerate(zip(py, js)):
            same(a, b, f"{path}[{i}]")
    elif isinstance(js, float) or isinstance(py, float):
        assert py == pytest.approx(js, rel=1e-12, abs=1e-300), path
    else:
        assert py == js, path


def augmented(result):
    """A_a, B_a, Q, R of the LQR with integral action as bauv builds them
    (src/control/lqr.rs): x_a = (v, r, psi, x_I), x_I[k+1] = psi* - c x[k] + x_I[k]."""
    a, b, c = result["discrete"]["a"], result["discrete"]["b"], result["c"]
    a_a = np.zeros((4, 4))
    a_a[:3, :3] = a
    a_a[3, :3] = -c
    a_a[3, 3] = 1.0
    b_a = np.r_[b, 0.0].reshape(4, 1)
    return a_a, b_a, np.diag(result["lqr"]["q"]), np.array([[result["lqr"]["mu"]]])


POINTS = [
    dict(freq=8.0, dcg=0.0, ns=4),
    dict(freq=6.0, dcg=0.15, ns=4),
    dict(freq=12.0, dcg=-0.2, ns=2, q=(1000, 10, 500, 100), mu=0.5),
]


def cli_design(p) -> list:
    args = ["--freq", str(p["freq"]), "--dcg", str(p["dcg"]), "--ns", str(p["ns"])]
    if "q" in p:
        args += ["--q", ",".join(str(x) for x in p["q"]), "--mu", str(p["mu"])]
    return args


# ------------------------------------------------------------------------------------------
# analyze


@pytest.mark.parametrize("point", POINTS)
def test_analyze_equals_the_command_line_json(point):
    result = bauv.analyze(**point)
    expected = json.loads(cli("analyze", *cli_design(point), "--json").stdout)
    same(result, expected)


def test_analyze_with_an_estimator_equals_the_command_line_json():
    result = bauv.analyze(6.0, 0.0, 4, measure="psi,r", process_noise=(2.0, 0.2), ltr=[0, 10])
    expected = json.loads(cli(
        "analyze", "--freq", "6", "--measure", "psi,r", "--process-noise", "2,0.2",
        "--ltr", "0,10", "--json",
    ).stdout)
    same(result, expected)
    est = result["estimator"]["estimator"]
    assert est["gain_l"].shape == (3, 2)
    assert est["error_covariance"].shape == (3, 3)
    np.testing.assert_allclose(est["error_covariance"], est["error_covariance"].T, rtol=1e-12)


def test_analyze_shapes_and_paper_values():
    r = bauv.analyze()
    assert r["format_version"] == "2"
    assert r["coefficient_order"] == "descending powers of z"
    assert r["sample_period_s"] == 0.5
    assert r["discrete"]["a"].shape == (3, 3)
    assert r["discrete"]["b"].shape == (3,)
    assert r["discrete"]["d"].shape == (3,)
    assert r["lqr"]["gain"].shape == (4,)
    np.testing.assert_array_equal(r["c"], [0.0, 0.0, 1.0])
    assert r["output_feedthrough"] == 0.0
    # The heading integrates the yaw rate: the last row of A_d is (., ., 1), its last
    # column (0, 0, 1) (a matrix read column by column would swap them).
    np.testing.assert_array_equal(r["discrete"]["a"][:, 2], [0.0, 0.0, 1.0])
    assert r["discrete"]["a"][2, 1] > 0.4
    # The 8 Hz zeros of the toolbox (the README: 0.1118 and -1.5197), nonminimum phase.
    zeros = sorted(z["re"] for z in r["zeros"])
    assert zeros == pytest.approx([-1.519740094117907, 0.1118035687423211], rel=1e-9)
    assert r["nonminimum_phase"] and r["phase_verdict"] == "nonminimum_phase"
    # The denominator is the characteristic polynomial of A_d, the numerator c adj(zI - A) b.
    np.testing.assert_allclose(r["denominator"], np.poly(r["discrete"]["a"]), rtol=1e-12)
    assert np.iscomplexobj(r["poles"]) and np.iscomplexobj(r["lqr"]["closed_loop_poles"])
    np.testing.assert_allclose(
        np.sort_complex(r["poles"]), np.sort_complex(np.linalg.eigvals(r["discrete"]["a"])),
        rtol=1e-12,
    )
    assert r["lqr"]["status"] == "stabilizing"
    assert r["lqr"]["spectral_radius"] == pytest.approx(0.6263107029694793, rel=1e-9)


def test_none_weights_are_the_defaults():
    a, b = bauv.analyze(q=None, mu=None), bauv.analyze(8, 0, 4, (1000,) * 4, 1.5)
    np.testing.assert_array_equal(a["lqr"]["gain"], b["lqr"]["gain"])
    np.testing.assert_array_equal(a["lqr"]["q"], [1000.0] * 4)
    with pytest.raises(ValueError, match="Q needs 4"):
        bauv.analyze(q=(1, 2, 3))


def test_the_model_advances_the_simulated_samples():
    """x[k+1] = A_d x[k] + B_d beta_k + d at the sample instants of the hybrid simulation
    (which integrates the continuous plant): A_d, B_d and d as analyze returns them."""
    r = bauv.analyze()
    s = bauv.simulate(duration=10, points_per_period=10)
    t_star = r["sample_period_s"]
    k = np.flatnonzero(np.isclose(np.mod(s["t_s"] + 1e-9, t_star), 1e-9, atol=1e-6))
    assert len(k) == 21
    x = np.column_stack([s["v_mps"], np.radians(s["r_degps"]), np.radians(s["psi_deg"])])[k]
    beta = np.radians(s["beta_deg"][k])
    a, b, d = r["discrete"]["a"], r["discrete"]["b"], r["discrete"]["d"]
    predicted = x[:-1] @ a.T + np.outer(beta[:-1], b) + d
    np.testing.assert_allclose(predicted, x[1:], rtol=0, atol=1e-9)


# ------------------------------------------------------------------------------------------
# python-control on the same discrete model


@pytest.mark.parametrize("point", POINTS)
def test_dlqr_on_the_augmented_model_gives_the_gain(point):
    control = pytest.importorskip("control")
    r = bauv.analyze(**point)
    k, _, _ = control.dlqr(*augmented(r))
    gain = r["lqr"]["gain"]
    assert np.max(np.abs(k.ravel() - gain)) <= 1e-9 * np.max(np.abs(gain))


@pytest.mark.parametrize("point", POINTS)
def test_stability_margins_of_the_loop_broken_at_beta(point):
    """python-control's gain and phase margins of L(z) = K_a (zI - A_a)^-1 B_a are bauv's
    lower gain margin and phase margin. bauv's are exact for the sampled loop; python-control
    finds its crossings on its own frequency evaluation, so they agree to a tolerance."""
    control = pytest.importorskip("control")
    r = bauv.analyze(**point)
    a_a, b_a, _, _ = augmented(r)
    loop = control.ss(a_a, b_a, r["lqr"]["gain"].reshape(1, 4), 0.0, r["sample_period_s"])
    gm, pm, _, wpc, wgc, _ = control.stability_margins(loop)
    m = r["margins"]
    assert m["closed_loop_stable"]
    assert gm == pytest.approx(m["gain_margin_lower"], rel=1e-6)
    assert wpc == pytest.approx(m["phase_crossover_lower_rad_s"], rel=1e-6)
    assert pm == pytest.approx(m["phase_margin_deg"], rel=1e-6)
    assert wgc == pytest.approx(m["gain_crossover_rad_s"], rel=1e-6)
    # The upper gain margin is the other real crossing of -1 (at the Nyquist frequency
    # here): L there is -1/gm_upper.
    w = m["phase_crossover_upper_rad_s"]
    l_w = complex(loop(np.exp(1j * w * r["sample_period_s"])))
    assert l_w.real == pytest.approx(-1.0 / m["gain_margin_upper"], rel=1e-9)
    assert abs(l_w.imag) <= 1e-9


def test_statespace_with_its_drift_reproduces_the_simulated_heading():
    control = pytest.importorskip("control")
    r = bauv.analyze()
    sys, d = bauv.statespace(r)
    assert isinstance(sys, control.StateSpace)
    assert sys.dt == r["sample_period_s"]
    np.testing.assert_array_equal(sys.A, r["discrete"]["a"])
    np.testing.assert_array_equal(sys.B[:, 0], r["discrete"]["b"])
    np.testing.assert_array_equal(sys.C[0], r["c"])
    np.testing.assert_array_equal(d, r["discrete"]["d"])
    # G(z) of the system is bauv's pulse transfer function.
    tf = control.ss2tf(sys)
    num = np.trim_zeros(np.asarray(tf.num[0][0], dtype=float), "f")
    np.testing.assert_allclose(num, r["numerator"], rtol=1e-9)
    np.testing.assert_allclose(np.asarray(tf.den[0][0], dtype=float), r["denominator"],
                               rtol=1e-9)
    # The drift enters as a constant input on the state: the heading of the hybrid
    # simulation at the samples is the response to (beta_k, 1).
    s = bauv.simulate(duration=8, points_per_period=4)
    step = 4 * 4  # points per sample: n_s fin periods of 4 points
    beta = np.radians(s["beta_deg"][::step])
    psi = np.radians(s["psi_deg"][::step])
    with_drift = control.ss(sys.A, np.column_stack([sys.B, d]), sys.C, [[0.0, 0.0]], sys.dt)
    resp = control.forced_response(with_drift, U=np.vstack([beta, np.ones_like(beta)]))
    np.testing.assert_allclose(np.ravel(resp.outputs), psi, rtol=0, atol=1e-9)


# ------------------------------------------------------------------------------------------
# simulate


def read_csv(text: str) -> dict:
    rows = list(csv.reader(io.StringIO(text)))
    return {name: np.array([float(r[i]) if r[i] else math.nan for r in rows[1:]])
            for i, name in enumerate(rows[0])}


@pytest.mark.parametrize("args,kwargs", [
    (["--duration", "5"], dict(duration=5)),
    (["--controller", "inverse", "--freq", "6", "--duration", "6", "--omega-r", "0.3"],
     dict(controller="inverse", freq=6, duration=6, omega_r=0.3)),
    (["--duration", "4", "--servo-tau", "0.1", "--current-y", "2", "--max-bias-deg", "5"],
     dict(duration=4, servo_tau=0.1, current_y=2, max_bias_deg=5)),
    (["--duration", "4", "--measure", "psi", "--noise-deg", "0.2"],
     dict(duration=4, measure="psi", noise_deg=0.2)),
])
def test_simulate_equals_the_command_line_csv(args, kwargs):
    result = bauv.simulate(**kwargs)
    expected = read_csv(cli("simulate", *args).stdout)
    assert list(result) == list(expected)
    for name, column in result.items():
        assert column.dtype == np.float64 and column.shape == expected[name].shape, name
        # The CSV has 9 decimals (6 for the time).
        np.testing.assert_allclose(column, expected[name], rtol=0, atol=2e-6, err_msg=name)


def test_simulate_reaches_the_set_point_and_makes_a_data_frame():
    result = bauv.simulate(setpoint_deg=10.0, duration=30)
    assert result["t_s"][0] == 0.0 and result["t_s"][-1] == pytest.approx(30.0)
    assert len(result["t_s"]) == 30 * 8 * 50 + 1
    assert result["psi_deg"][-1] == pytest.approx(10.0, abs=0.2)
    assert np.all(np.diff(result["t_s"]) > 0)
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame(result)
    assert list(df.columns) == list(result) and len(df) == len(result["t_s"])


def test_simulate_inverse_tracks_its_modified_output():
    result = bauv.simulate("inverse", duration=20)
    assert {"y_a_deg", "y_r_deg"} <= set(result)
    # Deadbeat tracking: y_a meets the reference at the samples after the relative degree.
    err = np.abs(result["y_a_deg"] - result["y_r_deg"])[-1]
    assert err < 1e-6


# ------------------------------------------------------------------------------------------
# sweep


def test_sweep_columns_equal_the_command_line_csv(tmp_path):
    out = tmp_path / "sweep.csv"
    cli("sweep", "--freq", "2:12:5", "--dcg", "-0.3:0.3:4", "--ns", "1,4", "--quiet",
        "--csv", str(out))
    rows = list(csv.reader(out.open()))
    header, rows = rows[0], rows[1:]
    result = bauv.sweep("2:12:5", "-0.3:0.3:4", [1, 4])
    assert list(result) == header
    for i, name in enumerate(header):
        column = result[name]
        assert isinstance(column, np.ndarray) and column.shape == (40,), name
        cells = [r[i] for r in rows]
        if column.dtype == object:
            expected = [None if c == "" else {"true": True, "false": False}.get(c, c)
                        for c in cells]
            assert list(column) == expected, name
        else:
            expected = np.array([float(c) if c else math.nan for c in cells])
            np.testing.assert_array_equal(column, expected, err_msg=name)
    assert result["n_s"].dtype == np.int64


def test_sweep_points_are_the_analyzed_design_points():
    result = bauv.sweep([6.0, 8.0], np.linspace(-0.2, 0.2, 3), "4")
    assert list(result["freq_hz"]) == [6, 6, 6, 8, 8, 8]
    for i in range(6):
        r = bauv.analyze(result["freq_hz"][i], result["d_cg_m"][i], int(result["n_s"][i]))
        gain = [result[f"k{j}"][i] for j in (1, 2, 3, 4)]
        np.testing.assert_allclose(gain, r["lqr"]["gain"], rtol=1e-12)
        assert result["max_zero_modulus"][i] == pytest.approx(r["zeros"][0]["modulus"])
        assert result["nonminimum_phase"][i] == r["nonminimum_phase"]
        assert result["status"][i] == "ok" and result["reason"][i] is None


# ------------------------------------------------------------------------------------------
# robust and tune


def test_robust_equals_the_command_line_json():
    result = bauv.robust(uniform={"y_v": 0.1, "n_r": 0.1}, samples=60, spec="settling_s=6")
    expected = json.loads(cli(
        "robust", "--uniform", "y_v=0.1,n_r=0.1", "--samples", "60", "--spec",
        "settling_s=6", "--json",
    ).stdout)
    same(result, expected)
    assert result["samples"] == 60 and result["params"] == ["y_v", "n_r"]
    assert 0.0 <= result["stable_fraction"] <= 1.0
    nominal = bauv.analyze()
    np.testing.assert_allclose(result["gain"], nominal["lqr"]["gain"], rtol=1e-12)


def test_tune_meets_its_specs_as_the_command_line():
    result = bauv.tune(8, 0, 4, settle_s=4, max_bias_deg=1.2)
    expected = json.loads(cli("tune", "--settle-s", "4", "--max-bias-deg", "1.2",
                              "--json").stdout)
    same(result, expected)
    assert result["status"] == "met" and "diagnosis" not in result
    r = bauv.analyze(q=result["q"], mu=result["mu"])
    s = bauv.simulate(q=result["q"], mu=result["mu"], points_per_period=20)
    assert np.max(np.abs(s["beta_deg"])) <= 1.2
    assert r["lqr"]["status"] == "stabilizing"


def test_tune_not_met_carries_the_command_line_message():
    result = bauv.tune(8, 0, 4, settle_s=0.5)
    assert result["status"] != "met"
    p = cli("tune", "--settle-s", "0.5", check=False)
    assert p.returncode == 1
    assert p.stderr.strip().splitlines()[-1] == "error: " + result["diagnosis"]


# ------------------------------------------------------------------------------------------
# studies and reports


def test_run_study_and_write_report_equal_bauv_report(tmp_path):
    study = DATA / "small-atlas.json"
    results = bauv.run_study(study)
    assert isinstance(results, bauv.Results)
    assert results.name == "small-atlas"
    as_dict = results.to_dict()
    assert as_dict["kind"] == "sweep"
    index = bauv.write_report(results, tmp_path / "py")
    assert index == tmp_path / "py" / "index.html" and index.is_file()
    cli("report", str(study), "--out", str(tmp_path / "cli"))
    py_files = sorted(p.name for p in (tmp_path / "py").iterdir())
    assert py_files == sorted(p.name for p in (tmp_path / "cli").iterdir())
    for name in py_files:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # The report is written again in place.
    assert bauv.write_report(results, tmp_path / "py") == index


def test_write_report_refuses_a_folder_it_did_not_write(tmp_path):
    results = bauv.run_study(DATA / "small-atlas.json")
    (tmp_path / "mine.txt").write_text("keep")
    with pytest.raises(ValueError) as e:
        bauv.write_report(results, tmp_path)
    assert str(e.value) == cli_error("report", str(DATA / "small-atlas.json"), "--out",
                                     str(tmp_path))
    assert (tmp_path / "mine.txt").read_text() == "keep"


def test_run_study_refuses_a_bad_study(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "title": "t", "kind": "sweep", "sweep": {"freq": 3}}')
    with pytest.raises(ValueError) as e:
        bauv.run_study(bad)
    assert str(e.value) == cli_error("report", str(bad), "--out", str(tmp_path / "out"))


# ------------------------------------------------------------------------------------------
# errors


@pytest.mark.parametrize("call,args", [
    (lambda: bauv.analyze(freq=1e6), ["analyze", "--freq", "1e6"]),
    (lambda: bauv.analyze(mu=1e-200), ["analyze", "--mu", "1e-200"]),
    (lambda: bauv.analyze(measure="foo"), ["analyze", "--measure", "foo"]),
    (lambda: bauv.analyze(sensor_noise_deg=1.0), ["analyze", "--sensor-noise-deg", "1"]),
    (lambda: bauv.sweep("2:12:x"), ["sweep", "--freq", "2:12:x", "--quiet"]),
    (lambda: bauv.sweep([0.05, 0.5], [0, 0.2], [8]),
     ["sweep", "--freq", "0.05,0.5", "--dcg", "0,0.2", "--ns", "8", "--quiet"]),
    (lambda: bauv.sweep(ns="1,0"), ["sweep", "--ns", "1,0", "--quiet"]),
    (lambda: bauv.robust(uniform="zz=0.1", samples=10),
     ["robust", "--uniform", "zz=0.1", "--samples", "10"]),
    (lambda: bauv.robust(spec="speed=3", samples=10),
     ["robust", "--spec", "speed=3", "--samples", "10"]),
    (lambda: bauv.tune(), ["tune"]),
    (lambda: bauv.tune(freq=10000, settle_s=6), ["tune", "--freq", "10000", "--settle-s", "6"]),
    (lambda: bauv.simulate(duration=1e6, freq=100), ["simulate", "--duration", "1e6",
                                                     "--freq", "100"]),
])
def test_invalid_input_is_a_value_error_with_the_command_line_message(call, args):
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == cli_error(*args)


def test_no_answer_is_a_runtime_error_with_the_command_line_message():
    with pytest.raises(RuntimeError) as e:
        bauv.simulate(q=(0, 0, 0, 0), duration=1)
    assert str(e.value) == cli_error("simulate", "--q", "0,0,0,0", "--duration", "1")
    assert str(e.value).startswith("optimal controller: no stabilizing solution")


def test_analyze_without_a_stabilizing_design_is_a_result():
    r = bauv.analyze(q=(0, 0, 0, 0))
    assert r["lqr"]["status"] == "no_stabilizing_solution" and "gain" not in r["lqr"]
    assert "not observable through Q" in r["lqr"]["reason"]
    assert r["margins"] is None


# ------------------------------------------------------------------------------------------
# the GIL


def test_long_work_releases_the_gil():
    """Python code runs in another thread while a sweep computes."""
    done = threading.Event()
    ticks = []

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())

    counter = threading.Thread(target=count)
    counter.start()
    try:
        started = time.perf_counter()
        bauv.sweep("2:12:30", "-0.3:0.3:30", "1,4")
        ended = time.perf_counter()
    finally:
        done.set()
        counter.join()
    during = [t for t in ticks if started < t < ended]
    assert ended - started > 0.05
    # Holding the GIL, the sweep would let the counter run only at its start and end.
    gaps = np.diff([started, *during, ended])
    assert len(during) > 1000 and gaps.max() < 0.5 * (ended - started)
