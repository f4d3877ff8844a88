"""Components written in Python for the tests (and docs/python.md's walk-through): the
SPHERIC roll equation and the rigid liquid, each the built-in model's arithmetic in the
same order, so that the runs agree with the built-in ones to rounding."""

import math

import slosh
from slosh import Variable

#: Bisection iterations that locate a stick/slip transition (as the built-in model).
LOCATE_ITERATIONS = 60
STICK, SLIP_POSITIVE, SLIP_NEGATIVE = 0, 1, -1


def _slip(towards):
    return SLIP_POSITIVE if towards >= 0.0 else SLIP_NEGATIVE


def rk4_step(f, t, y, h):
    """One classical RK4 step of y' = f(t, y) for a list y."""
    def axpy(y, k, a):
        return [y[i] + a * k[i] for i in range(len(y))]

    k1 = f(t, y)
    k2 = f(t + 0.5 * h, axpy(y, k1, 0.5 * h))
    k3 = f(t + 0.5 * h, axpy(y, k2, 0.5 * h))
    k4 = f(t + h, axpy(y, k3, h))
    return [y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(len(y))]


class SphericRollWithoutSave:
    """The SPHERIC Test 9 roll model (SPEC.md) in the structure slot:

    [I0 + m xi^2] phi'' + 2 m xi xi' phi' - g S_G sin(phi) + m g xi cos(phi) = Q_damp + Q_fluid,
    Q_damp = -K_df sign(phi') - B_phi phi', with true stick and slip of the dry friction,
    integrated by RK4 sub-steps of at most ``max_substep`` with the moment linear over the
    coupling step (it takes input derivatives). It cannot repeat a step (no save and
    restore): :class:`SphericRoll` can."""

    accepts_input_derivatives = True
    variables = [
        Variable("Q_fluid", "input", "N.m", "moment of the liquid on the tank about O"),
        Variable("phi", "output", "rad", "roll angle, counter-clockwise positive"),
        Variable("phi_dot", "output", "rad/s", "roll rate"),
        Variable("phi_ddot", "output", "rad/s2", "roll acceleration"),
        Variable("xi", "output", "m", "moving mass position along the rail"),
        Variable("xi_dot", "output", "m/s", "moving mass velocity"),
        Variable("work_fluid", "local", "J", "work of Q_fluid on the roll since the start"),
    ]

    def __init__(self, case):
        s = (slosh.load_case(case) if isinstance(case, str) else case)["structure"]
        p = s.get("params", {})
        self.i0, self.m, self.s_g = p.get("I0", 26.9), p.get("m", 4.978), p.get("S_G", -29.2)
        self.k_df, self.b_phi, self.g = p.get("K_df", 0.540), p.get("B_phi", 0.326), p.get("g", 9.81)
        self.max_substep = s.get("max_substep", 5e-4)
        self.motion = slosh.mass_motion(case)
        init = s.get("initial", {})
        self.t = 0.0
        self.phi = math.radians(init.get("phi_deg", 0.0))
        self.phi_dot = math.radians(init.get("phi_dot_deg_s", 0.0))
        self.work = 0.0
        self.mode = _slip(self.phi_dot) if self.phi_dot != 0.0 else self.mode_at_rest(0.0, 0.0)

    def moment_without_friction(self, t, phi, phi_dot, q):
        xi, xi_dot, _ = self.motion.at(t)
        return (-2.0 * self.m * xi * xi_dot * phi_dot + self.g * self.s_g * math.sin(phi)
                - self.m * self.g * xi * math.cos(phi) - self.b_phi * phi_dot + q)

    def inertia(self, xi):
        return self.i0 + self.m * xi * xi

    def acceleration(self, q):
        m = self.moment_without_friction(self.t, self.phi, self.phi_dot, q)
        xi = self.motion.at(self.t)[0]
        if self.mode == STICK:
            if abs(m) <= self.k_df:
                return 0.0
            return (m - self.k_df * math.copysign(1.0, m)) / self.inertia(xi)
        return (m - self.k_df * self.mode) / self.inertia(xi)

    def mode_at_rest(self, t, q):
        m = self.moment_without_friction(t, self.phi, 0.0, q)
        if self.k_df > 0.0 and abs(m) <= self.k_df:
            return STICK
        if self.k_df == 0.0 and m == 0.0:
            return SLIP_POSITIVE
        return _slip(m)

    def step(self, dt, q0, slope):
        t0 = self.t
        t_end = t0 + dt
        k_df = self.k_df
        t = t0
        y = [self.phi, self.phi_dot, self.work]
        mode = self.mode
        q_at = lambda tau: q0 + slope * tau  # noqa: E731
        n_left = max(math.ceil(dt / self.max_substep), 1)
        h = (t_end - t) / n_left
        events_here = 0
        while n_left > 0:
            t_next = t_end if n_left == 1 else t + h
            hh = t_next - t
            if mode == STICK:
                g = lambda tt: abs(self.moment_without_friction(tt, y[0], 0.0, q_at(tt - t0))) - k_df  # noqa: E731
                if g(t_next) <= 0.0:
                    t = t_next
                    n_left -= 1
                    continue
                a, b = t, t_next
                if g(a) > 0.0:
                    b = a
                else:
                    for _ in range(LOCATE_ITERATIONS):
                        mid = 0.5 * (a + b)
                        if mid <= a or mid >= b:
                            break
                        if g(mid) > 0.0:
                            b = mid
                        else:
                            a = mid
                t = b
                mode = _slip(self.moment_without_friction(t, y[0], 0.0, q_at(t - t0)))
            else:
                s = float(mode)

                def f(tt, yy, s=s):
                    qv = q_at(tt - t0)
                    m = self.moment_without_friction(tt, yy[0], yy[1], qv)
                    xi = self.motion.at(tt)[0]
                    return [yy[1], (m - k_df * s) / self.inertia(xi), qv * yy[1]]

                y1 = rk4_step(f, t, y, hh)
                if k_df == 0.0 or y1[1] * s > 0.0:
                    y = y1
                    t = t_next
                    n_left -= 1
                    events_here = 0
                    continue
                a, b = 0.0, hh
                for _ in range(LOCATE_ITERATIONS):
                    mid = 0.5 * (a + b)
                    if mid <= a or mid >= b:
                        break
                    if rk4_step(f, t, y, mid)[1] * s > 0.0:
                        a = mid
                    else:
                        b = mid
                y = rk4_step(f, t, y, b)
                y[1] = 0.0
                t += b
                m = self.moment_without_friction(t, y[0], 0.0, q_at(t - t0))
                mode = STICK if abs(m) <= k_df else _slip(m)
                events_here += 1
                if events_here > 1000:
                    raise RuntimeError(f"more than 1000 stick/slip transitions in one sub-step at t = {t} s")
            left = t_end - t
            if left <= 0.0:
                break
            n_left = max(math.ceil(left / self.max_substep), 1)
            h = left / n_left
        self.t, self.phi, self.phi_dot, self.work, self.mode = t_end, y[0], y[1], y[2], mode

    def outputs(self, q):
        xi, xi_dot, _ = self.motion.at(self.t)
        return {"phi": self.phi, "phi_dot": self.phi_dot, "phi_ddot": self.acceleration(q),
                "xi": xi, "xi_dot": xi_dot, "work_fluid": self.work}

    # The component protocol.
    def enter_initialization(self, t0):
        self.t = t0
        return self.outputs(0.0)

    def initialize(self, t0, inputs):
        self.t = t0
        return self.outputs(inputs["Q_fluid"])

    def do_step(self, t, dt, inputs, derivatives):
        self.t = t  # the master's clock
        q, slope = inputs["Q_fluid"], derivatives["Q_fluid"]
        self.step(dt, q, slope)
        return self.outputs(q + slope * dt)


class SphericRoll(SphericRollWithoutSave):
    """The SPHERIC Test 9 roll model, which can repeat a step (for implicit schemes)."""

    def save(self):
        return (self.t, self.phi, self.phi_dot, self.work, self.mode)

    def restore(self, state):
        self.t, self.phi, self.phi_dot, self.work, self.mode = state


class RigidLiquid:
    """The liquid frozen as a rigid body in the fluid slot:
    Q = -I_a phi'' + m g (y_c sin(phi) - x_c cos(phi)) from the kinematics at the step's end,
    held (no input derivatives)."""

    variables = [
        ("phi", "input", "rad"),
        ("phi_dot", "input", "rad/s"),
        ("phi_ddot", "input", "rad/s2"),
        ("Q_fluid", "output", "N.m", "moment of the liquid on the tank about O"),
    ]

    def __init__(self, added_inertia, mass, com_x, com_y, g=9.81):
        self.ia, self.mass, self.com_x, self.com_y, self.g = added_inertia, mass, com_x, com_y, g

    def moment(self, phi, phi_ddot):
        s, c = math.sin(phi), math.cos(phi)
        return -self.ia * phi_ddot + self.mass * self.g * (self.com_y * s - self.com_x * c)

    def initialize(self, t0, inputs):
        return {"Q_fluid": self.moment(inputs["phi"], inputs["phi_ddot"])}

    def do_step(self, t, dt, inputs, derivatives):
        return {"Q_fluid": self.moment(inputs["phi"], inputs["phi_ddot"])}

    # Its state is its output, which the adapter keeps: nothing of its own to save.
    def save(self):
        return None

    def restore(self, state):
        pass
