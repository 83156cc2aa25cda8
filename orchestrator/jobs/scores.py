"""A fit's judgement in result.json: its Cramer-Rao bounds and residual diagnostics, fit quality
(chi-square per degree of freedom) and outliers.
"""


import numpy as np

from ..config.experiments import FileReference
from ..config.scenario import Scenario


def cramer_rao_record(done) -> dict:
    """result.json's cramer_rao: the bounds (all experiments and each alone), or why there are none."""
    info = done.information
    if info is not None:
        return {"bounds": info.crlb, "correlation": info.correlation, "noise": info.noise,
                "trajectories": info.flights, **fit_diagnostics(info)}
    if done.information_problem:
        reason = done.information_problem
    elif done.result.status == "interrupted":
        reason = "no Cramer-Rao bounds: the fit was stopped first"
    else:
        failed = next((f"experiment {n}: {e.message}" for n, e in done.per_experiment.items() if not e.ok),
                      done.result.message)
        reason = f"no Cramer-Rao bounds: the fit's design could not be flown ({failed})"
    return {"unavailable": reason}


def outlier_record(scenario: Scenario, flown: dict, per_experiment: dict, run: str) -> dict:
    """result.json's outliers: each file reference's samples beyond OUTLIER_SIGMA at the design
    flown as `run` (matching.experiments.outliers); {} without a file reference or a flight."""
    from ..matching.experiments import fitted_samples, outliers

    found = {}
    for e in scenario.experiments:
        flight = flown.get(e.name, {}).get(run)
        if isinstance(e.reference, FileReference) and flight is not None and len(flight.times):
            samples = fitted_samples(e.reference, flight, per_experiment[e.name].design)
            found[e.name] = outliers(e.reference, samples)
    return {"outliers": found} if found else {}


def fit_diagnostics(info) -> dict:
    """cramer_rao's residual diagnostics (orchestrator.matching.diagnostics): the bounds corrected
    for coloured residuals (None without a file reference: a component reference's noise is the
    stated one, white), each experiment's channels' whiteness, the well-determined
    combinations (orchestrator.matching.combinations) and the whiteness warnings."""
    if info.diagnostics is None:
        return {}
    return {"corrected_bounds": info.corrected,
            "residual_diagnostics": {name: {c: d.to_dict() for c, d in channels.items()}
                                     for name, channels in info.diagnostics.items()},
            "combinations": info.combinations, "warnings": list(info.warnings)}


def fit_quality_record(scenario: Scenario, per_experiment: dict, parameters: int) -> dict | None:
    """Chi-square per degree of freedom of a fit whose every reference states its noise: a file's
    channel sigmas, or objective.noise for every weighted channel of a component reference
    (each experiment's residual whitened as for its Cramer-Rao bounds, studies.whitening,
    unweighted, summed; orchestrator.matching.fit_quality). None where a noise is not stated."""
    from ..matching.experiments import OUTLIER_SIGMA
    from ..matching.fit_quality import fit_quality
    from ..matching.loss import plain_residual
    from ..studies.whitening import whitening

    chi_square, samples, excluded, losses = 0.0, 0, 0, set()
    for name, evaluation in per_experiment.items():
        if not evaluation.ok or evaluation.residual is None:
            return None
        whiten, noise = whitening(scenario, name, evaluation)
        if any(source == "estimated" for _sigma, source in noise.values()):
            return None
        whitened = whiten * evaluation.residual
        reference = scenario.experiment_named(name).reference
        if isinstance(reference, FileReference) and reference.loss.robust:
            # a robust fit keeps its outliers in the data: judge it by the samples it fits
            plain = plain_residual(reference.loss, whitened)
            inside = np.abs(plain) <= OUTLIER_SIGMA
            whitened, excluded = plain[inside], excluded + int(np.count_nonzero(~inside))
            losses.add(f"{reference.loss.kind} ({reference.loss.scale:g} sigma)")
        chi_square += float(np.sum(whitened ** 2))
        samples += len(whitened)
    quality = fit_quality(chi_square, samples, parameters)
    if losses:
        quality.update(loss=", ".join(sorted(losses)), outliers_excluded=excluded, outlier_sigma=OUTLIER_SIGMA)
    return quality
