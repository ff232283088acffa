"""Type stubs of the bauv package (see __init__.py for the docstrings with units)."""

import os
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_PathLike = Union[str, os.PathLike[str]]
_Axis = Union[str, Sequence[float], npt.NDArray[np.float64]]
_Pairs = Union[None, str, Mapping[str, float]]

class Results:
    """The results of a study file, from run_study: every number its report shows."""

    @property
    def name(self) -> str: ...
    @property
    def study(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...

def analyze(
    freq: float = 8.0,
    dcg: float = 0.0,
    ns: int = 4,
    q: Optional[Sequence[float]] = (1000.0, 1000.0, 1000.0, 1000.0),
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
) -> Dict[str, Any]: ...
def simulate(
    controller: str = "optimal",
    freq: float = 8.0,
    dcg: float = 0.0,
    ns: int = 4,
    q: Optional[Sequence[float]] = (1000.0, 1000.0, 1000.0, 1000.0),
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
) -> Dict[str, npt.NDArray[np.float64]]: ...
def sweep(
    freq: _Axis = "2:12:200",
    dcg: _Axis = "-0.3:0.3:200",
    ns: Union[str, Sequence[int]] = "1,2,4,8",
    q: Optional[Sequence[float]] = (1000.0, 1000.0, 1000.0, 1000.0),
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
) -> Dict[str, npt.NDArray[Any]]: ...
def robust(
    freq: float = 8.0,
    dcg: float = 0.0,
    ns: int = 4,
    q: Optional[Sequence[float]] = (1000.0, 1000.0, 1000.0, 1000.0),
    mu: Optional[float] = 1.5,
    *,
    uniform: _Pairs = None,
    normal: _Pairs = None,
    samples: int = 1000,
    seed: int = 1,
    spec: _Pairs = None,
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
) -> Dict[str, Any]: ...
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
) -> Dict[str, Any]: ...
def run_study(path: _PathLike) -> Results: ...
def write_report(results: Results, out: _PathLike) -> Path: ...
def statespace(result: Mapping[str, Any]) -> Tuple[Any, npt.NDArray[np.float64]]: ...
