"""RV6DOF: FMI 2.0 co-simulation slave of the trajmatch six-DOF vehicle model.

Thin on purpose: it registers the variables of `rv6dof.interface`, hands the
parameter values to `rv6dof.assembly` and calls one `rv6dof.integrator.fly_step`
per doStep. The physics lives in the `rv6dof` package packed beside this
script under resources/.

Bad input never raises (pythonfmu turns an exception into fmi2Fatal): the
problem is logged with error status, naming the parameter and its value, and
every later doStep returns False (fmi2Discard).
"""

from pathlib import Path

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

from rv6dof.assembly import ModelInputError, assemble
from rv6dof.communication import communication_point_problem, step_size_problem
from rv6dof.integrator import fly_step, substep_problem
from rv6dof.interface import (
    INPUTS,
    OBSERVATION_OUTPUTS,
    REAL_PARAMETERS,
    STATE_OUTPUTS,
    VARIABLES,
    Variable,
    limit_problem,
    set_problem,
)
from rv6dof.observations import observe

_NAN = float("nan")
_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output}
THRUST = INPUTS[0]
_VARIABILITY = {"parameter": Fmi2Variability.fixed, "input": Fmi2Variability.continuous,
                "output": Fmi2Variability.continuous}


class RV6DOF(Fmi2Slave):
    author = "trajmatch developers"
    description = ("Six-DOF axisymmetric vehicle in the nonrolling frame: flat or round Earth or another body, "
                   "tabulated atmosphere (US 1976 default), tabulated aerodynamics, optional motor, fixed-step RK4")
    license = "MIT"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=15.5, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._real: list[float] = []
        self._vr: dict[str, int] = {}
        for variable in VARIABLES:
            self._register(variable)
        self._thrust_vr = self._vr["thrust"]
        self._first_observation = self._vr[OBSERVATION_OUTPUTS[0].name]
        first_state = self._vr[STATE_OUTPUTS[0].name]
        self._state_outputs = slice(first_state, first_state + len(STATE_OUTPUTS))
        self._model = None
        self._state: tuple[float, ...] = ()
        self._propellant = 0.0  # kg left in the motor at the published state
        self._max_step = 0.01
        self._stopped: str | None = "not initialised"
        self._time = 0.0  # of the published state (s)
        self._clock = 0.0  # where the next doStep starts (s): the start time, then each step's end
        self._observations_stale = False
        self._initialized = False  # initialisation has ended: the parameters are fixed
        self._terminated = False
        # The last getReal request and what serving it needs (a master asks the same each step).
        self._request: list[int] | None = None
        self._request_slice: slice | None = None
        self._request_observes = False
        self._request_unknown: int | None = None  # the request's first value reference that is no Real

    def _register(self, variable: Variable) -> None:
        """Register one interface variable; Reals live in one list indexed like their value reference."""
        options = dict(causality=_CAUSALITY[variable.causality],
                       variability=_VARIABILITY[variable.causality], description=variable.description)
        if variable.kind != "Real":
            setattr(self, variable.name, variable.default)
            kind = Boolean if variable.kind == "Boolean" else String
            self.register_variable(kind(variable.name, **options))
            return
        index = len(self._real)
        self._real.append(variable.default)
        self._vr[variable.name] = index
        values = self._real
        initial = Fmi2Initial.calculated if variable.causality == "output" else None   # no start

        def setter(value):
            values[index] = value
            if variable.causality == "input" and self._model is not None:
                self._observations_stale = True  # the derived outputs depend on the inputs

        self.register_variable(Real(variable.name, initial=initial, getter=lambda: values[index],
                                    setter=setter, **options))

    def get_real(self, vrs):
        """Fast path: derived outputs (altitude ... static_margin) are computed only when
        asked for; a request of consecutive value references is served as one slice."""
        if vrs != self._request:
            self._remember_request(vrs)
        if self._request_unknown is not None:   # logged, never raised (pythonfmu: an exception is Fatal)
            self._error(f"value reference {self._request_unknown} is not a Real variable")
            return [self._real[vr] if 0 <= vr < len(self._real) else _NAN for vr in vrs]
        if self._observations_stale and self._request_observes:
            self._publish_observations()
        if self._request_slice is not None:
            return self._real[self._request_slice]
        values = self._real
        return [values[vr] for vr in vrs]

    def _remember_request(self, vrs) -> None:
        """Note what serving `vrs` needs: the observations or not, and one slice if it can."""
        vrs = list(vrs)
        self._request = vrs
        self._request_unknown = next((vr for vr in vrs if not 0 <= vr < len(self._real)), None)
        self._request_observes = max(vrs, default=-1) >= self._first_observation
        first, end = (vrs[0], vrs[0] + len(vrs)) if vrs else (-1, -1)
        consecutive = first >= 0 and vrs == list(range(first, end))
        # A request beyond the Reals takes the list path, whose IndexError names the problem.
        self._request_slice = slice(first, end) if consecutive and end <= len(self._real) else None

    def _error(self, message: str) -> None:
        self.log(f"{self.instance_name}: {message}", Fmi2Status.error)

    def _refused(self, function: str, kind: str, vrs) -> int | None:
        """How many of vrs may be set (the native FMU stops at the first refused one); each
        refusal logged in the native FMU's words. pythonfmu has no fmi2Error for a setter
        (an exception is fmi2Fatal), so the call itself returns fmi2OK."""
        if self._terminated:
            self.log(f"{function}: not allowed in terminated", Fmi2Status.error)
            return 0
        for count, vr in enumerate(vrs):
            problem = set_problem(vr, kind, self._initialized)
            if problem:
                self._error(problem)
                return count
        return None

    def set_real(self, vrs, values):
        vrs = list(vrs)
        allowed = self._refused("fmi2SetReal", "Real", vrs)
        super().set_real(vrs[:allowed], list(values)[:allowed])

    def set_boolean(self, vrs, values):
        vrs = list(vrs)
        allowed = self._refused("fmi2SetBoolean", "Boolean", vrs)
        super().set_boolean(vrs[:allowed], list(values)[:allowed])

    def set_string(self, vrs, values):
        vrs = list(vrs)
        allowed = self._refused("fmi2SetString", "String", vrs)
        super().set_string(vrs[:allowed], list(values)[:allowed])

    def terminate(self):
        self._terminated = True

    def exit_initialization_mode(self):
        self._initialized = True
        values = {variable.name: self._real[self._vr[variable.name]] for variable in REAL_PARAMETERS}
        values.update(inverse_square_gravity=bool(self.inverse_square_gravity),
                      aero_database=str(self.aero_database or ""), earth=str(self.earth or "flat"),
                      atmosphere=str(self.atmosphere or ""))
        try:
            self._model, self._state = assemble(values, Path(self.resources or "."))
        except ModelInputError as error:
            for problem in error.problems:
                self._error(problem)
            self._stopped = "; ".join(error.problems)
            return
        self._stopped = None
        self._max_step = values["max_step"]
        propellant = self._model.propellant
        self._propellant = propellant.mass if propellant is not None else 0.0
        self._publish()

    def _publish(self) -> None:
        self._real[self._state_outputs] = self._state
        self._observations_stale = True

    def _publish_observations(self) -> None:
        observations = observe(self._state, self._model, self._real[self._thrust_vr], self._time,
                               self._propellant)
        start = self._first_observation
        self._real[start:start + len(observations)] = observations
        self._observations_stale = False

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._clock = start_time  # a bad one is named by the first doStep

    def do_step(self, current_time, step_size):
        """One fly_step; False (fmi2Discard) on any refusal: pythonfmu turns an exception into
        fmi2Fatal and has no fmi2Error for a doStep, so the native layer discards alike."""
        problem = step_size_problem(step_size) or communication_point_problem(current_time, self._clock)
        if problem:
            self._error(problem)
            return False
        if self._stopped is not None:
            self._error(f"refusing to step at t = {current_time!r} s: {self._stopped}")
            return False
        problem = substep_problem(step_size, self._max_step)
        if problem:  # refused, not stopped: shorter steps may follow
            self._error(f"fmi2DoStep: {problem}")
            return False
        thrust = self._real[self._thrust_vr]
        problem = limit_problem(THRUST, thrust)
        if problem is None:
            step = fly_step(self._state, self._propellant, step_size, self._max_step, self._model, thrust)
            if step.burnout is not None:
                self.log(f"{self.instance_name}: propellant burnt out at t = {current_time + step.burnout!r} s: "
                         "thrust cut (0 N from then on)", Fmi2Status.ok)
            problem = step.problem
            if problem is None:  # a failed step keeps the published state, whole
                self._state, self._propellant = step.state, step.propellant
        if problem:
            self._stopped = f"stopped at t = {current_time!r} s: {problem}"  # input or domain
            self._error(self._stopped)
            return False
        self._time = current_time + step_size
        self._clock = current_time + step_size
        self._publish()
        return True
