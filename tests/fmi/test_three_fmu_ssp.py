"""`trajmatch export-ssp` of the three-FMU system, flown by ecos, equals the fmpy master."""

import numpy as np
import pytest

from tests.fmi import thrust_ssp

TOLERANCE = 1e-9


@pytest.mark.hosts
def test_ecos_flies_the_exported_three_fmu_system_like_the_fmpy_master(ecos_api, tmp_path):
    archive = tmp_path / "thrust.ssp"
    thrust_ssp.export(archive)
    scenario, flight, n, target = thrust_ssp.flown_by_the_master()
    assert flight.ok
    result = thrust_ssp.drive("ecos-ssp", archive, scenario, n, tmp_path)
    expected = {"target": target.states, "candidate": flight.trajectories["candidate"].states,
                "motor": flight.trajectories["motor"].values}
    for component, values in expected.items():
        flown = np.array(result["outputs"][component])
        assert flown.shape == values.shape, component
        scale = np.maximum(np.max(np.abs(values), axis=0), 1e-300)
        assert np.max(np.abs(flown - values) / scale) <= TOLERANCE, component
