"""ThrustLaw: FMI 2.0 co-simulation slave of the trajmatch thrust augmentation law.

Thin: the law and its checks are `rv6dof.thrust_law`, packed beside this
script under resources/. The output `thrust` follows the inputs at once
(direct feedthrough: a host reads it after setting a_ref, F_Ax_aero and mass
and before stepping the vehicle).

Bad input never raises: a bad parameter (thrust_max < 0, an unknown mode) or
input (non-finite, mass <= 0) is logged with error status naming it and its
value; the command is then 0 N and every later doStep returns False (fmi2Discard).
A doStep of a bad size or away from the instance's time is refused (False) as
the vehicle's (rv6dof.communication), and the native twin's layer, refuse it.
"""

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

from rv6dof.communication import communication_point_problem, step_size_problem
from rv6dof.thrust_law import VARIABLES, input_problems, parameter_problems, thrust_command

_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output}
_VARIABILITY = {"parameter": Fmi2Variability.fixed, "input": Fmi2Variability.continuous,
                "output": Fmi2Variability.continuous}


class ThrustLaw(Fmi2Slave):
    author = "trajmatch developers"
    description = ("Thrust augmentation law: thrust = clamp(mass a_ref - F_Ax_aero, 0, thrust_max), "
                   "matching the reference's axial specific force (drag compensation)")
    license = "MIT"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=15.5, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for variable in VARIABLES:
            setattr(self, variable.name, variable.default)
            options = dict(causality=_CAUSALITY[variable.causality],
                           variability=_VARIABILITY[variable.causality], description=variable.description)
            if variable.name == "thrust":
                self.register_variable(Real("thrust", getter=self._command, initial=Fmi2Initial.calculated, **options))
            elif variable.kind == "Real":
                self.register_variable(Real(variable.name, **options))
            else:
                self.register_variable(String(variable.name, **options))
        self._stopped: str | None = "not initialised"
        self._clock = 0.0  # where the next doStep starts (s): the start time, then each step's end

    def _error(self, message: str) -> None:
        self.log(f"{self.instance_name}: {message}", Fmi2Status.error)

    def _inputs(self):
        return float(self.a_ref), float(self.F_Ax_aero), float(self.mass)

    def _command(self) -> float:
        """The thrust for the current inputs (0 N while anything is wrong)."""
        if self._stopped is not None or input_problems(*self._inputs()):
            return 0.0
        return thrust_command(str(self.mode), float(self.thrust_max), *self._inputs())

    def exit_initialization_mode(self):
        problems = parameter_problems(str(self.mode), float(self.thrust_max))
        for problem in problems:
            self._error(problem)
        self._stopped = "; ".join(problems) or None

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._clock = start_time  # a bad one is named by the first doStep

    def do_step(self, current_time, step_size):
        """False (fmi2Discard) on bad arguments (rv6dof.communication, as the native layer) or inputs."""
        problem = step_size_problem(step_size) or communication_point_problem(current_time, self._clock)
        if problem:
            self._error(problem)
            return False
        if self._stopped is None:
            problems = input_problems(*self._inputs())
            if problems:
                self._stopped = f"stopped at t = {current_time!r} s: {'; '.join(problems)}"
                self._error(self._stopped)
                return False
            self._clock = current_time + step_size
            return True
        self._error(f"refusing to step at t = {current_time!r} s: {self._stopped}")
        return False
