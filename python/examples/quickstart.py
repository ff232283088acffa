"""bauv from Python: a design point, its python-control model, a simulation and a sweep.

Run it as a script (`python python/examples/quickstart.py`) or cell by cell in a notebook
(each `# %%` starts a cell). It needs numpy; python-control and pandas are used when
installed.
"""

# %% One design point: the paper's 8 Hz, fins at the centre of gravity, T* = 4 fin periods
import numpy as np

import bauv

point = bauv.analyze(freq=8.0, dcg=0.0, ns=4)
print(f"T* = {point['sample_period_s']} s")
print("A_d =\n", point["discrete"]["a"])
print("B_d =", point["discrete"]["b"], " drift d =", point["discrete"]["d"])
print("zeros of G(z):", [f"{z['re']:+.4f} ({z['location']})" for z in point["zeros"]])
print("LQR gain K =", point["lqr"]["gain"])
m = point["margins"]
print(f"margins at beta: phase {m['phase_margin_deg']:.1f} deg, "
      f"gain [{m['gain_margin_lower']:.3f}, {m['gain_margin_upper']:.3f}], "
      f"disk {m['disk_margin']:.3f}")

# %% The same model in python-control (the drift d is returned beside it)
try:
    import control
except ImportError:
    control = None
    print("python-control is not installed: skipping the StateSpace part")
if control is not None:
    sys, drift = bauv.statespace(point)
    print(sys)
    print("poles:", np.sort_complex(control.poles(sys)))
    print("zeros:", np.sort_complex(control.zeros(sys)))
    # The loop broken at the fin input, L(z) = K_a (zI - A_a)^-1 B_a, for python-control's
    # margins: the state is augmented with the integral of the heading error.
    a_a = np.block([[sys.A, np.zeros((3, 1))], [-sys.C, np.ones((1, 1))]])
    b_a = np.vstack([sys.B, [[0.0]]])
    loop = control.ss(a_a, b_a, point["lqr"]["gain"].reshape(1, 4), 0.0, sys.dt)
    gm, pm, *_ = control.stability_margins(loop)
    print(f"python-control: gain margin {gm:.4f}, phase margin {pm:.2f} deg")

# %% The set-point step of the optimal controller on the continuous plant
step = bauv.simulate("optimal", duration=20, setpoint_deg=15.0)
try:
    import pandas as pd
except ImportError:
    pd = None
if pd is not None:
    frame = pd.DataFrame(step)
    print(frame.describe().loc[["min", "max"], ["psi_deg", "beta_deg", "v_mps"]])
    settled = frame[(frame.psi_deg - 15.0).abs() > 0.3].t_s.max()
    print(f"heading last outside 15 deg +- 2 %: t = {settled:.2f} s")
else:
    print(f"final heading {step['psi_deg'][-1]:.3f} deg, "
          f"max |beta| {np.max(np.abs(step['beta_deg'])):.3f} deg")

# %% A small sweep: where the design model is nonminimum phase
grid = bauv.sweep(freq="4:12:5", dcg="-0.3:0.3:7", ns=[4])
for f in np.unique(grid["freq_hz"]):
    row = grid["freq_hz"] == f
    marks = "".join("N" if nmp else "." for nmp in grid["nonminimum_phase"][row])
    print(f"{f:5.1f} Hz  d_cg -0.3..0.3 m: {marks}")
print("largest zero modulus at 8 Hz:",
      np.round(grid["max_zero_modulus"][grid["freq_hz"] == 8.0], 3))
