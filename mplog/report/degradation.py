"""Degradation estimates: how the robot really responds to its commands, from the log alone.

The model is a differential drive with what a degraded skid steer changes in it. The robot's own
controller turns each command into left and right wheel speeds with the nominal kinematics; a side
delivers at most ``cap`` rad/s of them (a weak or current-limited motor: the hinge); each side rolls
on an effective radius ``k`` (a soft tyre rolls on a smaller one); and the yaw comes from the rim
speeds' difference over an effective track ``B`` (wheel scrub makes a skid steer's larger than its
wheel separation). Observed forward speed and yaw rate are then

    v = (kL sat(wL, cL) + kR sat(wR, cR)) / 2,        w = (kR sat(wR, cR) - kL sat(wL, cL)) / B,

both passed through the observation filter (``mplog.report.response``). The fit is a robust
(soft L1) least squares over kL, kR, 1/B and the caps of the sides that saturate; it gives the ratio
of effective wheel radii left to right and the effective track scale B / b (UMBmark's E_d and E_b,
here from ordinary driving instead of a square test), the speed gain (kL + kR) / 2r, and per side
the largest wheel speed achieved and whether the response saturates (observed speed flat while the
command rises). Uncertainties are from a block bootstrap over one-second windows (motion primitives):
neighbouring samples share a filter window and are not independent, whole windows are.

Motion on slopes is left out: on a ramp gravity and the incline (the plane sees a climb shortened by
its cosine) change the response, so a robot slowed by a slope would pass for a weak motor. Given the
base's pitch along the trajectory (``mplog extract`` follows the ground), samples whose filter window
sees more than ``max_pitch`` are not used, and the seconds left out are said (``sloped_seconds``).

Nothing here reads the ground truth or the wheel encoders: a degraded robot's encoders may lie.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from mplog.errors import InputError
from mplog.geometry import FloatArray
from mplog.report.response import Response, ResponseConfig, observe
from mplog.robot import Robot
from mplog.timeseries import Commands, Trajectory

SIDES = ("left", "right")


@dataclass(frozen=True)
class DegradationConfig:
    response: ResponseConfig = field(default_factory=ResponseConfig)
    robust_scale: float = 0.03
    """m/s; residuals beyond this count linearly (soft L1), so a bump into a wall or a slipping start
    does not drag the fit."""
    lags: tuple[float, float, float] = (-1.0, 1.0, 0.01)
    """Seconds: the command-to-motion lags searched (from, to, step). Wide on purpose: besides the response's
    own short delay a log's clocks may disagree, a pose may be stamped at a scan's
    start or end, and a measured twist standing in for the commands may be filtered (the real Husky bag in
    the tests: its odometry's twist lags its pose by about 0.5 s)."""
    saturation_margin: float = 0.1
    """A side counts as commanded past its cap where the command exceeds the cap by this fraction."""
    min_saturated_seconds: float = 2.0
    """A side saturates if it was commanded past its fitted cap (by the margin) for at least this long."""
    bootstrap: int = 200
    """Bootstrap replicates for the uncertainties."""
    min_moving_seconds: float = 10.0
    """Below this much commanded motion (on level ground) the estimates are refused."""
    max_pitch: float = np.radians(2.0)
    """Radians; samples seeing a steeper pitch of the base are on a slope and are left out."""


@dataclass(frozen=True)
class Estimate:
    """A value with its bootstrap standard deviation and 95% interval."""

    value: float
    std: float
    low: float
    high: float

    @classmethod
    def from_samples(cls, value: float, samples: FloatArray) -> Estimate:
        samples = np.asarray(samples, dtype=float)
        low, high = np.percentile(samples, [2.5, 97.5]) if samples.size else (np.nan, np.nan)
        return cls(float(value), float(np.std(samples)) if samples.size else np.nan, float(low), float(high))

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class SideResponse:
    """How one side (both its wheels) responds to its commanded wheel speed."""

    side: str
    max_commanded: float
    """rad/s, the largest commanded wheel speed (as filtered)."""
    saturated: bool
    """Whether the response goes flat while the command rises."""
    cap: Estimate | None
    """rad/s, the speed where it goes flat (None where it does not)."""
    seconds_past_cap: float
    """Seconds commanded past the fitted cap (by the margin); the evidence for ``saturated``."""
    uncapped_to: float
    """rad/s up to which the log rules out a cap: the side was commanded past this plus the saturation margin
    for the saturation's minimum time, so a cap below it would have been found (and one above would not)."""
    effective_radius: Estimate
    """m, the radius the side rolls on."""

    @property
    def top_speed(self) -> float:
        """rad/s, the largest wheel speed the side achieves: its cap, or (not saturating) the largest it was
        commanded and followed, a lower bound."""
        return self.cap.value if self.cap is not None else self.max_commanded

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["top_speed"] = self.top_speed
        d["cap"] = None if self.cap is None else self.cap.to_dict()
        d["effective_radius"] = self.effective_radius.to_dict()
        return d


@dataclass(frozen=True)
class Degradation:
    """The estimated response of one log's robot, with what it was estimated from."""

    left: SideResponse
    right: SideResponse
    radius_ratio: Estimate
    """Effective wheel radius left over right (1 = equal)."""
    track_scale: Estimate
    """Effective track over the nominal track width (a skid steer's scrub makes it above 1)."""
    speed_gain: Estimate
    """Mean effective wheel radius over the nominal: forward speed achieved per speed commanded, below any cap."""
    lag: Estimate
    """Seconds from a command to the motion it produces (as seen in the trajectory's clock)."""
    samples: int
    moving_seconds: float
    """Seconds of the log in which the robot was commanded to move."""
    distance: float
    """m commanded (forward or back, along arcs too): what the radius ratio and the speed gain rest on. Arcs
    inform both as well as straight runs do (``mplog bench verdict`` judges short teleop logs that are mostly
    arcs)."""
    turn_angle: float
    """rad, the commanded yaw integrated (turns either way add): what the track scale rests on."""
    residual_rms: tuple[float, float]
    """RMS of the fit's residuals: forward speed (m/s), yaw rate (rad/s)."""
    nominal_radius: float
    nominal_track: float
    sloped_seconds: float = 0.0
    """Seconds of commanded motion left out because the base was on a slope."""

    def side(self, name: str) -> SideResponse:
        return self.left if name == "left" else self.right

    def to_dict(self) -> dict[str, Any]:
        return {
            "left": self.left.to_dict(),
            "right": self.right.to_dict(),
            "radius_ratio": self.radius_ratio.to_dict(),
            "track_scale": self.track_scale.to_dict(),
            "speed_gain": self.speed_gain.to_dict(),
            "lag": self.lag.to_dict(),
            "samples": self.samples,
            "moving_seconds": self.moving_seconds,
            "distance": self.distance,
            "turn_angle": self.turn_angle,
            "residual_rms": {"v": self.residual_rms[0], "w": self.residual_rms[1]},
            "nominal": {"wheel_radius": self.nominal_radius, "track_width": self.nominal_track},
            "sloped_seconds": self.sloped_seconds,
        }


@dataclass
class Fit:
    """The fitted model on one response: parameters and what they predict, for figures and checks."""

    response: Response
    robot: Robot
    radii: tuple[float, float]
    inverse_track: float
    caps: tuple[float, float]
    """rad/s; infinite for a side that does not saturate."""
    used: np.ndarray
    """Samples the fit used (valid observations)."""

    def achieved_wheels(self) -> FloatArray:
        """Per sample, each side's ground speed over the nominal wheel radius (N, 2, rad/s): the wheel speed a
        healthy wheel would need for the motion the observed twist implies under the fitted track. A soft tyre
        shows here (its side falls short), where its encoder would not."""
        half = 0.5 / self.inverse_track
        r = self.response
        rims = np.stack([r.v_obs - r.w_obs * half, r.v_obs + r.w_obs * half], axis=-1)
        return rims / self.robot.wheel_radius

    def achieved_curve(self, commanded: FloatArray, side: int) -> FloatArray:
        """The fitted response in ``achieved_wheels``' terms: the achieved speed for commanded wheel speeds."""
        cap = self.caps[side]
        return np.clip(commanded, -cap, cap) * self.radii[side] / self.robot.wheel_radius

    def commanded_wheels(self) -> FloatArray:
        """Per sample, the commanded wheel speeds (N, 2, rad/s) as filtered."""
        return self.response.commanded_wheels()

    def predicted_wheels(self) -> FloatArray:
        """Per sample, the wheel speeds (N, 2, rad/s) the model says the sides delivered."""
        return _features(self.response, np.asarray(self.caps))

    def predicted_twist(self) -> FloatArray:
        """Per sample, v (m/s) and w (rad/s) the model predicts."""
        rims = self.predicted_wheels() * np.asarray(self.radii)
        return np.stack([0.5 * (rims[:, 0] + rims[:, 1]), (rims[:, 1] - rims[:, 0]) * self.inverse_track], axis=-1)


def estimate_degradation(
    trajectory: Trajectory,
    commands: Commands,
    robot: Robot,
    config: DegradationConfig | None = None,
    seed: int = 0,
    presmoothed: float = 0.0,
    pitch: FloatArray | None = None,
) -> tuple[Degradation, Fit]:
    """The degradation estimates of one log (its trajectory and its commands), and the fit behind them.

    ``presmoothed``: seconds of the local quadratic fit the trajectory has been through (``observe``).
    ``pitch``: the base's pitch (rad) at the trajectory's poses, to leave out motion on slopes; None for level.
    """
    config = config or DegradationConfig()
    response = observe(trajectory, commands, robot, 0.0, config.response, presmoothed)
    moving = response.valid & (np.abs(response.commanded_wheels()).max(axis=1) > 0.2)
    sloped_seconds = 0.0
    if pitch is not None:
        sloped = _on_slope(response, trajectory, pitch, config.max_pitch)
        sloped_seconds = float((moving & sloped).sum() * response.sample_step)
        response = replace(response, valid=response.valid & ~sloped)
        moving &= ~sloped
    moving_seconds = float(moving.sum() * response.sample_step)
    if moving_seconds < config.min_moving_seconds:
        slopes = f" ({sloped_seconds:.1f} s more on slopes are left out)" if sloped_seconds else ""
        raise InputError(
            f"the log has {moving_seconds:.2f} s of commanded motion with poses{slopes}; the estimates need at "
            f"least {config.min_moving_seconds:g} s (a longer log, or one where the robot drives on level ground)"
        )
    response, _ = _lag_search(response, commands, robot, config, _linear_start(response, robot), (False, False))
    params, caps_free = _fit(response, robot, config)
    response, _ = _lag_search(response, commands, robot, config, params, caps_free)
    params, caps_free = _fit(response, robot, config)
    _, lag_costs = _lag_search(response, commands, robot, config, params, caps_free)
    fit = _as_fit(response, robot, params, caps_free)
    replicates = _bootstrap(response, robot, config, params, caps_free, lag_costs, seed)
    return replace(_summarise(fit, replicates, caps_free, config, moving_seconds), sloped_seconds=sloped_seconds), fit


def _on_slope(response: Response, trajectory: Trajectory, pitch: FloatArray, max_pitch: float) -> np.ndarray:
    """Samples (N,) whose filter window sees the base pitched by more than ``max_pitch``."""
    steep = (np.abs(np.interp(response.t, trajectory.t, np.asarray(pitch, dtype=float))) > max_pitch).astype(float)
    reach = (len(response._coeffs) - 1) // 2
    return np.convolve(steep, np.ones(2 * reach + 1), mode="same") > 0


# --- the model ---------------------------------------------------------------------------------


def _features(response: Response, caps: FloatArray) -> FloatArray:
    """Commanded wheel speeds through each side's saturation, then the filter (N, 2)."""
    return response.filtered(np.clip(response.fine_wheels, -caps, caps))


class _Problem:
    """Robust least squares over kL, kR, 1/B and the free caps, on the valid samples with given weights."""

    def __init__(self, response: Response, robot: Robot, caps_free: tuple[bool, bool], weights: FloatArray) -> None:
        self.response = response
        self.used = response.valid
        self.v = response.v_obs[self.used]
        self.w = response.w_obs[self.used]
        self.scale = 0.5 * robot.track_width
        """Yaw-rate residuals times half the track: metres per second, like the speed residuals."""
        self.caps_free = caps_free
        self.root_w = np.sqrt(np.tile(weights[self.used], 2))

    def caps(self, p: FloatArray) -> FloatArray:
        caps = [np.inf, np.inf]
        i = 3
        for side in range(2):
            if self.caps_free[side]:
                caps[side] = p[i]
                i += 1
        return np.array(caps)

    def residuals(self, p: FloatArray) -> FloatArray:
        f = _features(self.response, self.caps(p))[self.used]
        rims = f * p[:2]
        rv = self.v - 0.5 * (rims[:, 0] + rims[:, 1])
        rw = (self.w - p[2] * (rims[:, 1] - rims[:, 0])) * self.scale
        return np.concatenate([rv, rw]) * self.root_w

    def jacobian(self, p: FloatArray) -> FloatArray:
        caps = self.caps(p)
        wheels = self.response.fine_wheels
        f = _features(self.response, caps)[self.used]
        kl, kr, g = p[:3]
        n = f.shape[0]
        jac = np.zeros((2 * n, len(p)))
        jac[:n, 0], jac[:n, 1] = -0.5 * f[:, 0], -0.5 * f[:, 1]
        jac[n:, 0], jac[n:, 1] = g * f[:, 0] * self.scale, -g * f[:, 1] * self.scale
        jac[n:, 2] = -(kr * f[:, 1] - kl * f[:, 0]) * self.scale
        i = 3
        for side in range(2):
            if not self.caps_free[side]:
                continue
            # d sat(x, c) / dc is sign(x) where |x| > c.
            past = np.sign(wheels[:, side]) * (np.abs(wheels[:, side]) > caps[side])
            d = self.response.filtered(past)[self.used]
            k = (kl, kr)[side]
            jac[:n, i] = -0.5 * k * d
            jac[n:, i] = (g * k * d if side == 0 else -g * k * d) * self.scale
            i += 1
        return jac * self.root_w[:, None]

    def sample_costs(self, p: FloatArray, robust_scale: float) -> FloatArray:
        """The soft L1 cost of each used sample (its speed and yaw-rate residuals together)."""
        z = (self.residuals(p) / robust_scale) ** 2
        rho = 2.0 * (np.sqrt(1.0 + z) - 1.0)
        n = rho.size // 2
        return rho[:n] + rho[n:]

    def cost(self, p: FloatArray, robust_scale: float) -> float:
        return float(np.sum(self.sample_costs(p, robust_scale)))

    def solve(self, p0: FloatArray, robust_scale: float, max_nfev: int | None = None) -> FloatArray:
        lower = [0.2 * p0[0], 0.2 * p0[1], 0.05 * p0[2]] + [0.1] * (len(p0) - 3)
        upper = [5.0 * p0[0], 5.0 * p0[1], 20.0 * p0[2]] + [np.inf] * (len(p0) - 3)
        p0 = np.clip(p0, np.array(lower) + 1e-12, np.array(upper) - 1e-12)
        result = least_squares(
            self.residuals,
            p0,
            jac=self.jacobian,
            bounds=(lower, upper),
            loss="soft_l1",
            f_scale=robust_scale,
            x_scale="jac",
            max_nfev=max_nfev,
        )
        return result.x


def _linear_start(response: Response, robot: Robot) -> FloatArray:
    """kL, kR, 1/B without caps, by ordinary least squares: where the robust fit starts."""
    used = response.valid
    f = response.commanded_wheels()[used]
    v, w = response.v_obs[used], response.w_obs[used]
    (a_l, a_r), *_ = np.linalg.lstsq(0.5 * f, v, rcond=None)
    (d_l, d_r), *_ = np.linalg.lstsq(np.stack([-f[:, 0], f[:, 1]], axis=-1), w, rcond=None)
    kl = a_l if a_l > 0 else robot.wheel_radius
    kr = a_r if a_r > 0 else robot.wheel_radius
    g = 0.5 * (d_l / kl + d_r / kr)
    return np.array([kl, kr, g if g > 0 else 1.0 / robot.track_width])


def _lag_grid(config: DegradationConfig) -> FloatArray:
    lo, hi, step = config.lags
    return np.round(np.arange(lo, hi + 0.5 * step, step), 9)


def _lag_search(
    response: Response,
    commands: Commands,
    robot: Robot,
    config: DegradationConfig,
    params: FloatArray,
    caps_free: tuple[bool, bool],
) -> tuple[Response, FloatArray]:
    """The response shifted by the lag at which the model (``params``, caps on ``caps_free``) fits best, and the
    cost of every searched lag in every bootstrap window (lags, windows), for the lag's own uncertainty."""
    lags = _lag_grid(config)
    _, window = np.unique(response.block[response.valid], return_inverse=True)
    weights = np.ones(len(response.t))
    costs = np.empty((len(lags), int(window.max()) + 1))
    for i, lag in enumerate(lags):
        shifted = response.with_lag(commands, robot, float(lag))
        costs[i] = np.bincount(
            window, _Problem(shifted, robot, caps_free, weights).sample_costs(params, config.robust_scale)
        )
    best = float(lags[int(np.argmin(costs.sum(axis=1)))])
    return response.with_lag(commands, robot, best), costs


def _fit(response: Response, robot: Robot, config: DegradationConfig) -> tuple[FloatArray, tuple[bool, bool]]:
    """The fitted parameters, and which sides have a cap (they saturate)."""
    weights = np.ones(len(response.t))
    start = _linear_start(response, robot)
    commanded = np.abs(response.fine_wheels).max(axis=0)
    # Where the hinge starts matters (below the cap its slope is zero): take each side's best on a grid.
    both = _Problem(response, robot, (True, True), weights)
    caps0 = []
    for side in range(2):
        grid = np.arange(1.0, max(commanded[side], 1.0) + 0.25, 0.25)
        trial = [np.concatenate([start, [c if s == side else np.inf for s in range(2)]]) for c in grid]
        costs = [both.cost(p, config.robust_scale) for p in trial]
        caps0.append(float(grid[int(np.argmin(costs))]))
    p = both.solve(np.concatenate([start, caps0]), config.robust_scale)
    left_free, right_free = (
        _seconds_past(response, side, p[3 + side], config) >= config.min_saturated_seconds for side in range(2)
    )
    caps_free = (left_free, right_free)
    if caps_free == (True, True):
        return p, caps_free
    kept = np.concatenate([p[:3], [p[3 + s] for s in range(2) if caps_free[s]]])
    return _Problem(response, robot, caps_free, weights).solve(kept, config.robust_scale), caps_free


def _seconds_past(response: Response, side: int, cap: float, config: DegradationConfig) -> float:
    """Seconds in which ``side`` was commanded past ``cap`` by the margin (valid samples)."""
    commanded = np.abs(response.commanded_wheels()[:, side])
    past = response.valid & (commanded > cap * (1.0 + config.saturation_margin))
    return float(past.sum() * response.sample_step)


def _sustained(response: Response, side: int, seconds: float) -> float:
    """rad/s, the speed ``side`` was commanded past for ``seconds`` in all (valid samples)."""
    commanded = np.sort(np.abs(response.commanded_wheels()[response.valid, side]))[::-1]
    k = int(np.ceil(seconds / response.sample_step)) - 1
    return float(commanded[k]) if 0 <= k < commanded.size else 0.0


def _as_fit(response: Response, robot: Robot, params: FloatArray, caps_free: tuple[bool, bool]) -> Fit:
    caps = _Problem(response, robot, caps_free, np.ones(len(response.t))).caps(params)
    return Fit(response, robot, (float(params[0]), float(params[1])), float(params[2]), tuple(caps), response.valid)


def _bootstrap(
    response: Response,
    robot: Robot,
    config: DegradationConfig,
    params: FloatArray,
    caps_free: tuple[bool, bool],
    lag_costs: FloatArray,
    seed: int,
) -> FloatArray:
    """Replicates (B, len(params) + 1) refitted on resampled one-second windows: the parameters, then the lag
    (the best of the searched lags for the resampled windows, the other parameters held)."""
    lags = _lag_grid(config)
    rng = np.random.default_rng(seed)
    blocks = np.unique(response.block[response.valid])
    out = []
    for _ in range(config.bootstrap):
        drawn = rng.choice(blocks, size=blocks.size, replace=True)
        counts = np.bincount(np.searchsorted(blocks, drawn), minlength=blocks.size)
        weights = np.zeros(len(response.t))
        inside = response.valid
        weights[inside] = counts[np.searchsorted(blocks, response.block[inside])]
        p = _Problem(response, robot, caps_free, weights).solve(params, config.robust_scale, max_nfev=20)
        out.append(np.append(p, lags[int(np.argmin(lag_costs @ counts))]))
    return np.array(out)


def _summarise(
    fit: Fit, replicates: FloatArray, caps_free: tuple[bool, bool], config: DegradationConfig, moving_seconds: float
) -> Degradation:
    robot, response = fit.robot, fit.response
    kl, kr, g = fit.radii[0], fit.radii[1], fit.inverse_track
    rep_kl, rep_kr, rep_g = replicates[:, 0], replicates[:, 1], replicates[:, 2]
    commanded = np.abs(fit.commanded_wheels()[fit.used]).max(axis=0)
    sides = []
    column = 3
    for s, name in enumerate(SIDES):
        cap = None
        if caps_free[s]:
            cap = Estimate.from_samples(fit.caps[s], replicates[:, column])
            column += 1
        sides.append(
            SideResponse(
                side=name,
                max_commanded=float(commanded[s]),
                saturated=caps_free[s],
                cap=cap,
                seconds_past_cap=_seconds_past(response, s, fit.caps[s], config) if caps_free[s] else 0.0,
                uncapped_to=_sustained(response, s, config.min_saturated_seconds) / (1.0 + config.saturation_margin),
                effective_radius=Estimate.from_samples(fit.radii[s], replicates[:, s]),
            )
        )
    twist = response.commanded_twist(robot)[fit.used]
    residual = fit.predicted_twist()[fit.used] - np.stack([response.v_obs, response.w_obs], axis=-1)[fit.used]
    r, b = robot.wheel_radius, robot.track_width
    return Degradation(
        left=sides[0],
        right=sides[1],
        radius_ratio=Estimate.from_samples(kl / kr, rep_kl / rep_kr),
        track_scale=Estimate.from_samples(1.0 / (g * b), 1.0 / (rep_g * b)),
        speed_gain=Estimate.from_samples(0.5 * (kl + kr) / r, 0.5 * (rep_kl + rep_kr) / r),
        lag=Estimate.from_samples(response.lag, replicates[:, -1]),
        samples=int(fit.used.sum()),
        moving_seconds=moving_seconds,
        distance=float(np.abs(twist[:, 0]).sum() * response.sample_step),
        turn_angle=float(np.abs(twist[:, 1]).sum() * response.sample_step),
        residual_rms=(float(np.sqrt(np.mean(residual[:, 0] ** 2))), float(np.sqrt(np.mean(residual[:, 1] ** 2)))),
        nominal_radius=r,
        nominal_track=b,
    )
