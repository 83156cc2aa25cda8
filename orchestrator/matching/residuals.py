"""What the run's figures and report show, computed: each weighted channel's share of J, its
SMM epsilon, and every run minus the reference on the common grid (residuals).

The figures (orchestrator.report) only draw these numbers. Shares follow
orchestrator.matching.metrics: J = sum_i J_i, J_i = W_i integral (x_i - x~_i)^2 dt.
"""

from dataclasses import dataclass, field

import numpy as np

from rv6dof.frames import STATE_NAMES


@dataclass(frozen=True)
class ChannelView:
    """One channel of several runs on the reference's grid, and each run minus the reference."""

    name: str
    times: np.ndarray = field(repr=False)
    values: dict = field(repr=False)        # run -> values (as long as the run got)
    residuals: dict = field(repr=False)     # run (not the reference) -> run - reference
    share: float | None = None              # J_i / J of the scored design (None: not a J channel)
    J: float | None = None                  # J_i of the scored design (SI, raw W)
    epsilon: float | None = None            # SMM epsilon_i of the scored design (fraction)


def by_channel(values) -> dict:
    """An 11-element per-channel sequence as {channel name: value} (STATE_NAMES order)."""
    values = list(values)
    if len(values) != len(STATE_NAMES):
        raise ValueError(f"{len(values)} channel values; expected {len(STATE_NAMES)}")
    return {name: float(v) for name, v in zip(STATE_NAMES, values, strict=True)}


def _view(name: str, times, columns: dict, reference: str, **scores) -> ChannelView:
    target = columns[reference]
    residuals = {run: values - target[:len(values)] for run, values in columns.items() if run != reference}
    return ChannelView(name, np.asarray(times), dict(columns), residuals, **scores)


def weighted_channel_views(times, runs: dict, weights, J_channels, epsilon_channels,
                           reference: str = "target") -> list[ChannelView]:
    """The channels with W_i > 0, largest share of J first.

    runs: run -> states (n, 11) in STATE_NAMES order; J_channels and epsilon_channels: the
    scored design's, as sequences or {name: value}."""
    J = dict(J_channels) if isinstance(J_channels, dict) else by_channel(J_channels)
    eps = dict(epsilon_channels) if isinstance(epsilon_channels, dict) else by_channel(epsilon_channels)
    views = []
    for name, share in shares_by_name(J, weights).items():
        i = STATE_NAMES.index(name)
        columns = {run: np.asarray(states)[:, i] for run, states in runs.items()}
        views.append(_view(name, times, columns, reference, share=share, J=J[name], epsilon=eps[name]))
    return views


def flight_views(times, columns: dict, reference: str = "target",
                 names=("altitude", "speed")) -> list[ChannelView]:
    """Derived channels (orchestrator.io.trajectories.flight_columns: altitude, speed) and
    their residuals; columns: run -> {channel: values}."""
    return [_view(name, times, {run: cols[name] for run, cols in columns.items()}, reference)
            for name in names]


def shares_by_name(J_channels: dict, weights) -> dict:
    """{weighted channel: J_i / J}, largest first (None when J is 0 or not finite: last, in
    STATE_NAMES order)."""
    weighted = [n for n, w in zip(STATE_NAMES, weights, strict=True) if w > 0]
    total = sum(J_channels[n] for n in weighted if np.isfinite(J_channels[n]))
    shares = {n: (J_channels[n] / total if total > 0 and np.isfinite(J_channels[n]) else None) for n in weighted}
    return dict(sorted(shares.items(), key=lambda kv: -(kv[1] if kv[1] is not None else -1.0)))


@dataclass(frozen=True)
class SampleView:
    """One channel of a file reference: the measured samples used (finite, inside the window),
    the fitted history on the grid and at those samples, and the residual in sigma units."""

    name: str
    unit: str                               # the FMU output's SI unit
    sigma: float                            # the channel's noise sigma (SI)
    times: np.ndarray = field(repr=False)   # the used samples' times (s)
    measured: np.ndarray = field(repr=False)
    fitted: np.ndarray = field(repr=False)  # the flown output interpolated to `times`
    grid_times: np.ndarray = field(repr=False)
    grid_values: np.ndarray = field(repr=False)

    @property
    def residual(self) -> np.ndarray:
        """(fitted - measured) / sigma: the channel's part of the file reference's residual."""
        return (self.fitted - self.measured) / self.sigma

    @property
    def chi_square(self) -> float:
        return float(np.sum(self.residual ** 2))


def sample_views(reference, trajectory, samples: np.ndarray, units: dict) -> list[SampleView]:
    """Every channel of a file reference (orchestrator.config.experiments.FileReference), in its
    order: `samples` the flown outputs at the file's times (matching.experiments.fitted_samples),
    `trajectory` the flight on the grid, units: output -> SI unit."""
    mask = reference.mask()
    views = []
    for j, channel in enumerate(reference.channels):
        used = mask[:, j]
        views.append(SampleView(channel.output, units.get(channel.output, ""), channel.sigma,
                                reference.times[used], reference.values[used, j], samples[used, j],
                                trajectory.times, trajectory.channel(channel.output)))
    return views
