"""Each free parameter's 95 % interval at a fit (docs/matching.md, "Intervals").

The linear interval, estimate +- 1.96 Cramer-Rao bounds, is the 95 % one only where chi-square
is quadratic over it. Two flights per parameter check that: at the ends of its linearised
profile path (orchestrator.matching.profile.linear_path_ends) a quadratic cost rises by 3.84.
A path that takes other parameters past their bounds is flown clipped at them, so its rise
shows whether they matter. Where the rise at either end is off by more than LINEAR_TOLERANCE,
or the interval reaches the parameter's own bound, the interval is the profile likelihood's
(profile_interval: the others refitted as the parameter steps out), which follows the cost's
own shape and is open where it reaches a bound (Bates and Watts, Nonlinear Regression Analysis,
Wiley 1988, ch. 6; Venzon and Moolgavkar, Applied Statistics 37, 1988; Klein and Morelli,
Aircraft System Identification, AIAA 2006, sec. 6.5). Also here: chi-square at a design and
--profile's grid (profile).
"""

import dataclasses
import math

import numpy as np

from ..config.scenario import Scenario
from ..matching.design_space import DesignSpace
from ..matching.experiments import ExperimentSet
from ..matching.information import cramer_rao
from ..matching.optimality import CHI_SQUARE_GAIN
from ..matching.optimize import Settings, optimise
from ..matching.profile import CHI_SQUARE_95, Z_95, interval, linear_holds, linear_path_ends, profile_grid
from .whitening import whitening

PROFILE_POINTS = 41
"""Grid points of a profile over the parameter's bound range (and the fit's value)."""


class ProfileUnavailable(ValueError):
    """No profile for this fit (the noise is not stated everywhere, or a flight failed)."""


def chi_square(scenario: Scenario, per_experiment: dict) -> float:
    """sum_e |B_e r_e|^2: the cost against the stated noise, or a file's sigmas at the noise
    relaxation's estimates (ProfileUnavailable where a component reference's sigma is the
    residual's own RMS, or a flight failed)."""
    total = 0.0
    for name, evaluation in per_experiment.items():
        if not evaluation.ok or evaluation.residual is None:
            raise ProfileUnavailable(f"experiment {name}: {evaluation.message}")
        B, noise = whitening(scenario, name, evaluation)
        if not scenario.experiment_named(name).from_file and \
                any(source == "estimated" for _sigma, source in noise.values()):
            raise ProfileUnavailable(f"experiment {name} states no noise (objective.noise): its cost is no "
                                     "chi-square")
        total += float(np.sum((B * evaluation.residual) ** 2))
    return total


PROFILE_BISECTIONS = 12
"""Each closed end is refined by this many bisections of its grid bracket (2^-12 of a grid step)."""


class ProfileStopped(Exception):
    """A stop request came while a profile was being found (raised before the next refit)."""


STOPPED_WHY = "a stop request came before its profile was found: the linear interval"
"""The why of an interval whose profile a stop request cut short."""


def _refitter(scenario: Scenario, experiments: ExperimentSet, space: DesignSpace, name: str, minimum: float,
              should_stop=None):
    """refit(value, start) -> (chi^2 - chi^2_min with `name` = value and the others refitted by the
    scenario's solver from `start`, to 0.01 chi-square of gain left, the refitted design); nan
    where it was not flown. ProfileStopped before a refit once should_stop() is true."""
    i = space.free.index(name)
    keep = [j for j in range(len(space.free)) if j != i]
    # a rise is wanted to about 0.04 chi-square (END_TOLERANCE): each refit ends at 0.01 of gain left
    settings = dataclasses.replace(Settings.of(scenario.optimization), polish_gain=CHI_SQUARE_GAIN)

    def refit(value: float, start: dict) -> tuple[float, dict]:
        if should_stop is not None and should_stop():
            raise ProfileStopped
        fixed = DesignSpace(tuple(space.free[j] for j in keep), space.lower[keep], space.upper_bounds[keep],
                            space.constraints, {**space.fixed, name: value})
        result = optimise(fixed, experiments, [("profile", {**start, name: value})], settings)
        if not math.isfinite(result.best.J):
            return math.nan, start
        refitted = {**result.best.design, name: value}
        return chi_square(scenario, experiments.each([refitted])[0]) - minimum, refitted
    return refit


def profile(scenario: Scenario, experiments: ExperimentSet, space: DesignSpace, design: dict, name: str,
            points: int = PROFILE_POINTS) -> dict:
    """The profile of `name` (orchestrator.matching.profile): fixed on a grid over its bounds,
    the others refitted by the scenario's solver, each from its neighbour's optimum outward from
    the fit; chi-square against the stated noise at each; each closed end of the 95 % interval
    then bisected between its grid neighbours (PROFILE_BISECTIONS refits)."""
    i = space.free.index(name)
    minimum = chi_square(scenario, experiments.each([design])[0])
    refit = _refitter(scenario, experiments, space, name, minimum)
    grid, centre = profile_grid(float(space.lower[i]), float(space.upper_bounds[i]), float(design[name]), points)
    rise, fitted = np.full(len(grid), np.nan), [dict(design) for _ in grid]
    rise[centre] = 0.0
    for order in (range(centre - 1, -1, -1), range(centre + 1, len(grid))):
        start = dict(design)
        for k in order:
            rise[k], fitted[k] = refit(float(grid[k]), start)
            if not math.isfinite(rise[k]):
                break                       # beyond: not flown (the rest of this side stays nan)
            start = fitted[k]
    coarse = interval(grid, rise, centre)
    ends = {}
    for side, step in (("lower", -1), ("upper", 1)):
        if coarse[f"{side}_open"]:
            continue
        outer = int(np.searchsorted(grid, coarse[side]) - (1 if step < 0 else 0))   # first grid point outside
        inner = outer - step
        a, ra, b, rb, start = grid[inner], rise[inner], grid[outer], rise[outer], fitted[inner]
        for _ in range(PROFILE_BISECTIONS):
            middle = (a + b) / 2
            rm, refitted = refit(float(middle), start)
            if math.isfinite(rm) and rm <= CHI_SQUARE_95:
                a, ra, start = middle, rm, refitted
            else:
                b, rb = middle, rm
        ends[side] = float(a + (CHI_SQUARE_95 - ra) / (rb - ra) * (b - a)) if math.isfinite(rb) else float(a)
    found = {**coarse, **ends}
    if not (found["lower_open"] or found["upper_open"]):
        found["half_width"] = (found["upper"] - found["lower"]) / 2
    return {"parameter": name, "value": float(design[name]), "chi_square_min": minimum, **found,
            "grid": grid.tolist(), "rise": rise.tolist(),
            "others": {p: [d[p] for d in fitted] for p in space.free if p != name}}


END_TOLERANCE = 0.01
"""A profile interval's end is found once sqrt(chi^2 rise) is within this of 1.96 (the rise within
about 0.04 of 3.84), or its bracket is narrower than this fraction of the first step."""
END_STEPS = 24
"""At most this many refits find one end of a profile interval."""


def profile_interval(scenario: Scenario, experiments: ExperimentSet, space: DesignSpace, design: dict, name: str,
                     step: float, should_stop=None) -> dict:
    """The 95 % profile-likelihood interval of `name` without a grid: each end found by stepping
    out from the fit (first `step`, SI, then as sqrt(rise) extrapolates to 1.96, at most 4x
    further) until chi^2 rises past 3.84 or the bound is reached (the end open there), then by
    regula falsi (Illinois) on sqrt(rise) - 1.96 in the bracket. Each refit starts from the
    others carried on from the last two refitted points (_extrapolated); one that cannot be
    flown halves the step out. About 4-8 refits an end where the grid takes 20-30."""
    i = space.free.index(name)
    minimum = chi_square(scenario, experiments.each([design])[0])
    refit = _refitter(scenario, experiments, space, name, minimum, should_stop)
    value, limits = float(design[name]), (float(space.lower[i]), float(space.upper_bounds[i]))
    found: dict = {}
    for side, sign, limit in (("lower", -1.0, limits[0]), ("upper", 1.0, limits[1])):
        inner, inner_gap, start, outer, outer_gap = value, -Z_95, dict(design), None, math.nan
        trace = (value, dict(design))                   # the point inside before `inner`: the others' trend
        distance, refits = min(step, abs(limit - value)), 0
        while outer is None and refits < END_STEPS and distance > 0:
            trial = value + sign * distance
            rise, refitted = refit(trial, _extrapolated(space, name, trace, (inner, start), trial))
            refits += 1
            if not math.isfinite(rise):                 # not flown from there: halve the step out
                distance = (distance + abs(inner - value)) / 2
                if distance - abs(inner - value) <= END_TOLERANCE * step:
                    break                               # beyond: not flown; the end is open at `inner`
                continue
            gap = math.sqrt(max(rise, 0.0)) - Z_95
            if gap > 0:
                outer, outer_gap = trial, gap
                break
            trace = (inner, start)
            inner, inner_gap, start = trial, gap, refitted
            if trial == limit:
                break
            grow = 4.0 if gap <= -Z_95 + 1e-12 else min(4.0, max(1.2, Z_95 / (gap + Z_95) * 1.05))
            distance = min(distance * grow, abs(limit - value))
        if outer is None:
            found[side], found[f"{side}_open"] = inner, True
            continue
        last, weights = "", [inner_gap, outer_gap]         # Illinois: a side kept twice has its weight halved
        while refits < END_STEPS and abs(outer - inner) > END_TOLERANCE * step and \
                min(-inner_gap, outer_gap) > END_TOLERANCE:
            trial = inner + (outer - inner) * -weights[0] / (weights[1] - weights[0])
            rise, refitted = refit(trial, start)
            refits += 1
            gap = math.sqrt(max(rise, 0.0)) - Z_95 if math.isfinite(rise) else math.inf
            if gap <= 0:
                inner, inner_gap, start = trial, gap, refitted
                weights = [gap, weights[1] / 2 if last == "inner" else weights[1]]
                last = "inner"
            else:
                outer, outer_gap = trial, gap
                weights = [weights[0] / 2 if last == "outer" else weights[0], gap]
                last = "outer"
        weight = -inner_gap / (outer_gap - inner_gap) if math.isfinite(outer_gap) else 0.0
        found[side], found[f"{side}_open"] = inner + (outer - inner) * weight, False
    return {"lower": found["lower"], "upper": found["upper"], "lower_open": found["lower_open"],
            "upper_open": found["upper_open"]}


def intervals(scenario: Scenario, experiments: ExperimentSet, space: DesignSpace, design: dict,
              fisher: np.ndarray, crlb: dict, mode: str = "auto", tell=None, should_stop=None) -> dict:
    """mode (optimization.intervals): the linear interval where it holds, else the profile's
    (auto); the linear one always; the profile's always. parameter -> its 95 % interval
    {"method": "linear" | "profile", lower, upper, lower_open, upper_open, "rise": chi-square's
    rise at the linear ends (auto), "why"}; {"unavailable": why} where the cost is no chi-square
    (a component reference without stated noise). fisher: F of every experiment (scaled
    parameters); crlb: parameter -> its bound (SI); tell(text): told once, before any flight.
    Once should_stop() is true no more refits start: the parameters still without a profile
    keep their linear interval, their why STOPPED_WHY."""
    try:
        minimum = chi_square(scenario, experiments.each([design])[0])
    except ProfileUnavailable as error:
        return {"unavailable": f"no intervals: {error}"}
    if tell is not None and mode != "linear":
        tell("the parameters' 95 % intervals")
    covariance = cramer_rao(fisher).covariance
    z = space.to_scaled(design)
    ends = {k: linear_path_ends(z, covariance, k) for k in range(len(space.free))
            if math.isfinite(covariance[k, k]) and covariance[k, k] > 0}
    # a path that takes only the others past their bounds is flown clipped there: the rise then
    # shows whether those bounds change the interval (the others no longer at their optimum)
    inside = {k: tuple(np.clip(p, 0.0, 1.0) for p in pair) for k, pair in ends.items()
              if all(0.0 <= p[k] <= 1.0 for p in pair)}
    rises = {}
    if mode == "auto" and inside:
        flown = experiments.each([space.to_design(p) for pair in inside.values() for p in pair])
        for j, k in enumerate(inside):
            rises[k] = [_rise(scenario, flown[2 * j + side], minimum) for side in (0, 1)]
    found = {}
    for k, name in enumerate(space.free):
        bound = crlb[name]
        linear = {"method": "linear", "lower": design[name] - Z_95 * bound, "upper": design[name] + Z_95 * bound,
                  "lower_open": False, "upper_open": False}
        if mode == "linear":
            found[name] = {**linear, "why": "optimization.intervals: linear"}
            continue
        clipped = _outside(space, k, ends[k]) if k in ends else ""
        if mode == "auto" and k in rises and linear_holds(rises[k]):
            found[name] = {**linear, "rise": rises[k],
                           "why": _risen(rises[k]) + (f" ({clipped}, flown at them)" if clipped else "")}
            continue
        why = ("optimization.intervals: profile" if mode == "profile"
               else clipped if k in ends
               else "the data do not see it (an infinite bound)")
        if k in rises:
            why = f"not quadratic ({_risen(rises[k])}" + (f"; {clipped}, flown at them)" if clipped else ")")
        if should_stop is not None and should_stop():
            found[name] = {**linear, "why": STOPPED_WHY}
            continue
        try:
            profiled = profile_interval(scenario, experiments, space, design, name,
                                        _first_step(bound, float(space.span[k])), should_stop)
        except ProfileUnavailable as error:
            found[name] = {**linear, "why": f"{why}; no profile: {error}"}
            continue
        except ProfileStopped:
            found[name] = {**linear, "why": STOPPED_WHY}
            continue
        found[name] = {"method": "profile", **profiled, **({"rise": rises[k]} if k in rises else {}), "why": why}
    return found


def _extrapolated(space: DesignSpace, name: str, before: tuple, inside: tuple, value: float) -> dict:
    """A refit's start at `name` = value: the others carried on linearly from the last two
    refitted points of the profile (value, design) pairs, clipped to their bounds; the last
    one's where both are at the same value (the first step)."""
    (a, design_a), (b, design_b) = before, inside
    if a == b:
        return dict(design_b)
    t = (value - b) / (b - a)
    start = dict(design_b)
    for j, other in enumerate(space.free):
        if other != name:
            moved = design_b[other] + t * (design_b[other] - design_a[other])
            start[other] = min(max(moved, float(space.lower[j])), float(space.upper_bounds[j]))
    return start


def _outside(space: DesignSpace, k: int, pair) -> str:
    """Which bounds parameter k's linear path crosses: its own, or the parameters it moves
    ("" where none)."""
    crossed = [space.free[j] for j in range(len(space.free))
               if any(p[j] < 0.0 or p[j] > 1.0 for p in pair)]
    if space.free[k] in crossed:
        return "its linear interval reaches its bound"
    if not crossed:
        return ""
    return f"its linear path takes {', '.join(crossed)} past {'its' if len(crossed) == 1 else 'their'} bounds"


def _first_step(bound: float, span: float) -> float:
    """A profile interval's first step out (SI): the linear bound, at most a quarter of the bound range."""
    return min(bound, span / 4) if math.isfinite(bound) and bound > 0 else span / 8


def _rise(scenario: Scenario, per_experiment: dict, minimum: float) -> float:
    """chi-square's rise over the minimum at one flown design (nan: a flight failed)."""
    try:
        return chi_square(scenario, per_experiment) - minimum
    except ProfileUnavailable:
        return math.nan


def _risen(rises) -> str:
    return (f"chi-square rises {rises[0]:.3g} and {rises[1]:.3g} at its linear ends, "
            f"{CHI_SQUARE_95:.2f} if quadratic")
