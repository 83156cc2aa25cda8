"""A host that flew the FMU with an unusable aero database exits cleanly (no abort at exit).

pythonfmu 0.7.0's interpreter finaliser can read freed memory (docs/interop.md);
it aborted hosts at exit when the slave raised. Ten fresh interpreters, each
fmpy.simulate_fmu with a database the FMU refuses, must all exit 0.
"""

import os
import subprocess
import sys

PROGRAM = """
import sys
from fmpy import simulate_fmu
result = simulate_fmu(sys.argv[1], start_values={"aero_database": sys.argv[2]})
print(len(result))
"""


def test_simulate_fmu_with_a_bad_database_never_aborts_the_host(fmu_path, tmp_path):
    database = tmp_path / "unusable.json"
    database.write_text('{"format": "not an aero database"}')
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    runs = [subprocess.Popen([sys.executable, "-c", PROGRAM, str(fmu_path), str(database)], cwd=tmp_path,
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for _ in range(10)]
    outcomes = [(run.wait(120), run.communicate()) for run in runs]
    assert [code for code, _ in outcomes] == [0] * 10, [err[-500:] for _, (_, err) in outcomes]
    assert all(out.strip() for _, (out, _) in outcomes)        # the run finished, refused, not crashed
