"""A third-party structural FMU for the cross-checks: the linear roll model
I phi'' + c phi' + k phi = M0 + Q_fluid, written with PythonFMU.

Each step is propagated exactly for the input held over the step (closed form of the
under-damped oscillator), so the FMU does not depend on any integrator of slosh.
Build it with `python -m pythonfmu build -f LinearRollPy.py`.
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class LinearRollPy(Fmi2Slave):
    author = "slosh test suite"
    description = "linear roll spring-damper, exact step for a held moment"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.inertia = 26.9
        self.damping = 0.326
        self.stiffness = 286.452
        self.moment = 0.0
        self.phi_start = 0.1
        self.Q_fluid = 0.0
        self.phi = 0.0
        self.phi_dot = 0.0
        self.phi_ddot = 0.0
        for name in ("inertia", "damping", "stiffness", "moment", "phi_start"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("Q_fluid", causality=Fmi2Causality.input))
        for name in ("phi", "phi_dot", "phi_ddot"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))

    def _acc(self):
        return (self.moment + self.Q_fluid - self.damping * self.phi_dot - self.stiffness * self.phi) / self.inertia

    def enter_initialization_mode(self):
        # The outputs are calculated in initialisation mode already (the master reads
        # them there to initialise the liquid); they are recalculated at its exit with
        # the inputs set since.
        self.exit_initialization_mode()

    def exit_initialization_mode(self):
        self.phi = self.phi_start
        self.phi_dot = 0.0
        self.phi_ddot = self._acc()

    def do_step(self, current_time, step_size):
        i, c, k = self.inertia, self.damping, self.stiffness
        w2 = k / i
        s = c / (2.0 * i)
        wd = math.sqrt(w2 - s * s)
        x_eq = (self.moment + self.Q_fluid) / k
        y0 = self.phi - x_eq
        v0 = self.phi_dot
        e = math.exp(-s * step_size)
        cs, sn = math.cos(wd * step_size), math.sin(wd * step_size)
        self.phi = x_eq + e * (y0 * cs + (v0 + s * y0) / wd * sn)
        self.phi_dot = e * (v0 * cs - (s * v0 + w2 * y0) / wd * sn)
        self.phi_ddot = self._acc()
        return True
