"""FMU log messages reach the instance that logged them, whatever else the process holds.

fmpy formats an FMU's variadic log calls in one process-wide proxy that calls
the Python logger registered last; the master therefore registers one logger
for the process in a copy of that proxy of its own (orchestrator/fmi/fmi2_log.py)
and tells sessions apart by the componentEnvironment each passes at
instantiation.
"""

from orchestrator.fmi.master import FmuSession
from rv6dof.frames import STATE_NAMES


def test_each_session_hears_its_own_instances(native_fmu_path, fmu_path):
    with FmuSession(native_fmu_path) as first, FmuSession(native_fmu_path) as second, \
            FmuSession(fmu_path, ("candidate",)) as third:
        refused = first.instances["candidate"].run({"m": -1.0}, STATE_NAMES, 0.01, n_steps=5)
        fine = second.instances["candidate"].run({}, STATE_NAMES, 0.01, n_steps=5)
        other = third.instances["candidate"].run({"Ixx": -2.0}, STATE_NAMES, 0.01, n_steps=5)
    assert not refused.ok and "parameter m = -1.0 must be >=" in refused.message
    assert fine.ok and not [m for level, m in fine.log if level in ("error", "fatal")]
    assert not other.ok and "Ixx = -2.0" in other.message and "parameter m = -1.0" not in other.message
