"""A PythonFMU that refuses every step from t = 0.5 s on (do_step returns False)."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class StopPy(Fmi2Slave):
    author = "slosh test suite"
    description = "refuses its steps from t = 0.5 s"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.phi = 0.0
        self.register_variable(Real("phi", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        return current_time < 0.5
