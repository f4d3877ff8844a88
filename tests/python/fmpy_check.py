"""fmpy side of the FMU cross-checks, driven by tests/integration/fmu_fmpy.rs.

    fmpy_check.py validate FMU                      -> JSON list of problems
    fmpy_check.py simulate FMU OUT.csv STOP STEP [--start name=value]... [--input CSV --mode ramp|held]
    fmpy_check.py rollback FMU                      -> JSON summary of the rollback checks
    fmpy_check.py conformance FMU OTHER_FMU         -> JSON of what the FMU answered to misuse

`conformance` drives a liquid FMU (FMI 2.0 or 3.0) with fmpy's low-level slave: its
default experiment; a stop time of 0.01 s, stepped to it in 0.002 s steps and then one
step past it; a serialised state with one byte flipped; a NaN input derivative (FMI
2.0); a call on an instance freed with the raw free function (the library stays
loaded); a call with an instance of OTHER_FMU (another library in the same process).
Every message the FMU logs is recorded, by call.

`simulate` writes every communication point with the values in full precision (repr).
With `--input` (columns t_s, Q_fluid) the moment is fed as an fmpy input signal:
  held: the samples as given; fmpy sets Q(t_k) before the step from t_k and holds it.
  ramp: fmpy's FMU2Slave is stepped directly: before the step from t_k it sets Q(t_k)
        and, with fmi2SetRealInputDerivatives, the slope (Q(t_k+1) - Q(t_k)) / h of the
        segment after t_k, which is what the native staggered scheme feeds the
        structure. (fmpy 0.3.32's simulate_fmu cannot do this: with
        set_input_derivatives it fails on a fixed nine-element derivative buffer, and
        at a sample time it would take the slope of the segment *before* t_k.) Times
        are t_k = k h and steps h, as in the native master.
"""
import json
import struct
import sys

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu


def validate(path):
    print(json.dumps([str(p) for p in validate_fmu(path)]))


def simulate(args):
    path, out, stop, step = args[0], args[1], float(args[2]), float(args[3])
    start, inp, mode = {}, None, "held"
    i = 4
    while i < len(args):
        if args[i] == "--start":
            k, v = args[i + 1].split("=")
            start[k] = float(v)
            i += 2
        elif args[i] == "--input":
            inp = args[i + 1]
            i += 2
        elif args[i] == "--mode":
            mode = args[i + 1]
            i += 2
        else:
            raise SystemExit(f"unknown argument {args[i]}")
    md = read_model_description(path)
    # Numbers only (a Reference FMU such as Feedthrough has String and Binary outputs too).
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type not in ("String", "Binary", "Clock")]
    signal = None
    if inp is not None and mode == "ramp":
        return simulate_ramp(path, md, out, stop, step, start, inp, outputs)
    if inp is not None:
        data = np.genfromtxt(inp, delimiter=",", names=True)
        t, q = data["t_s"], data["Q_fluid"]
        signal = np.array(list(zip(t, q)), dtype=[("time", np.float64), ("Q_fluid", np.float64)])
    r = simulate_fmu(
        path,
        start_time=0.0,
        stop_time=stop,
        step_size=step,
        output_interval=step,
        start_values=start,
        input=signal,
        output=outputs,
        validate=True,
    )
    with open(out, "w") as f:
        f.write(",".join(["time"] + outputs) + "\n")
        for row in r:
            f.write(",".join(repr(float(row[n])) for n in ["time"] + outputs) + "\n")


def simulate_ramp(path, md, out, stop, step, start, inp, outputs):
    data = np.genfromtxt(inp, delimiter=",", names=True)
    q = [float(x) for x in data["Q_fluid"]]
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ramp")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    for k, v in start.items():
        fmu.setReal([vr[k]], [v])
    fmu.enterInitializationMode()
    fmu.setReal([vr["Q_fluid"]], [q[0]])
    fmu.exitInitializationMode()
    ovr = [vr[n] for n in outputs]
    n_steps = int(round(stop / step))
    rows = [[0.0] + fmu.getReal(ovr)]
    for k in range(n_steps):
        t = k * step
        fmu.setReal([vr["Q_fluid"]], [q[k]])
        fmu.setRealInputDerivatives([vr["Q_fluid"]], [1], [(q[k + 1] - q[k]) / step])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        rows.append([(k + 1) * step] + fmu.getReal(ovr))
    fmu.terminate()
    fmu.freeInstance()
    with open(out, "w") as f:
        f.write(",".join(["time"] + outputs) + "\n")
        for row in rows:
            f.write(",".join(repr(float(x)) for x in row) + "\n")


def bits(x):
    return struct.pack("<d", x)


class Fmi3AsFmi2:
    """fmpy's FMU3Slave under the FMI 2.0 method names that rollback() uses."""

    def __init__(self, fmu):
        self.fmu = fmu

    def __getattr__(self, name):
        return getattr(self.fmu, name)

    def getReal(self, vr):
        return self.fmu.getFloat64(vr)

    def setReal(self, vr, values):
        self.fmu.setFloat64(vr, values)

    def getFMUstate(self):
        return self.fmu.getFMUState()

    def setFMUstate(self, state):
        self.fmu.setFMUState(state)

    def freeFMUstate(self, state):
        self.fmu.freeFMUState(state)

    def serializeFMUstate(self, state):
        return self.fmu.serializeFMUState(state)

    def deSerializeFMUstate(self, blob):
        return self.fmu.deserializeFMUState(blob)


def rollback(path):
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [vr[n] for n in ("phi", "phi_dot", "phi_ddot", "xi", "xi_dot")]
    q = vr["Q_fluid"]
    unzipdir = extract(path)
    if md.fmiVersion == "3.0":
        fmu = Fmi3AsFmi2(FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                                   modelIdentifier=md.coSimulation.modelIdentifier, instanceName="rollback"))
        fmu.instantiate()
        fmu.enterInitializationMode(startTime=0.0)
    else:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="rollback")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    h = 1e-3
    t = 0.0
    n = 0
    checks = 0
    mismatches = []
    transitions = []
    differs_with_other_input = 0

    def outputs():
        return fmu.getReal(outs)

    def same(a, b):
        return all(bits(x) == bits(y) for x, y in zip(a, b))

    prev_dot = 0.0
    q_of = lambda k: 3.0 * np.sin(2.1 * k * h)
    while n < 6000:
        qk = float(q_of(n))
        fmu.setReal([q], [qk])
        state = fmu.getFMUstate()
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        first = outputs()
        # a transition: the rate leaves zero (stick -> slip) or changes sign / stops (slip -> stick or reversal)
        transition = (prev_dot == 0.0) != (first[1] == 0.0) or (prev_dot * first[1] < 0.0)
        if transition or n % 250 == 0:
            # repeat the step from the saved state, same input
            fmu.setFMUstate(state)
            fmu.setReal([q], [qk])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            second = outputs()
            # through a serialised copy
            blob = fmu.serializeFMUstate(state)
            copy = fmu.deSerializeFMUstate(blob)
            # advance a few steps away, then come back
            fmu.doStep(currentCommunicationPoint=t + h, communicationStepSize=h)
            fmu.setFMUstate(copy)
            fmu.setReal([q], [qk])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            third = outputs()
            # the same state with another input must give other numbers
            fmu.setFMUstate(state)
            fmu.setReal([q], [qk + 50.0])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            if not same(outputs(), first):
                differs_with_other_input += 1
            fmu.freeFMUstate(copy)
            # back to the first result for the run to go on
            fmu.setFMUstate(state)
            fmu.setReal([q], [qk])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            fourth = outputs()
            checks += 1
            for label, other in (("repeat", second), ("deserialised", third), ("resumed", fourth)):
                if not same(first, other):
                    mismatches.append({"t": t, "check": label, "first": first, "other": other})
            if transition:
                transitions.append({"t": t, "phi_dot_before": prev_dot, "phi_dot_after": first[1]})
        fmu.freeFMUstate(state)
        prev_dot = first[1]
        t = (n + 1) * h
        n += 1
    fmu.terminate()
    fmu.freeInstance()
    print(json.dumps({"checks": checks, "mismatches": mismatches, "transitions": transitions[:50],
                      "n_transitions": len(transitions), "differs_with_other_input": differs_with_other_input,
                      "blob_bytes": len(blob)}))


def conformance(path, other_path):
    from ctypes import c_void_p
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.fmi3 import fmi3LogMessageCallback

    md = read_model_description(path)
    v3 = md.fmiVersion == "3.0"
    vr = {v.name: v.valueReference for v in md.modelVariables}
    log = []
    labels = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]

    def log2(env, name, status, category, message):
        log.append(f"[{labels[status]}] {message.decode('utf-8').replace('%%', '%')}")

    def log3(env, status, category, message):
        log.append(f"[{labels[status]}] {message.decode('utf-8')}")

    def slave(p, name):
        m = read_model_description(p)
        cls = FMU3Slave if m.fmiVersion == "3.0" else FMU2Slave
        fmu = cls(guid=m.guid, unzipDirectory=extract(p), modelIdentifier=m.coSimulation.modelIdentifier, instanceName=name)
        if m.fmiVersion == "3.0":
            fmu.instantiate(loggingOn=True, logMessage=log3)
        else:
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(log2)
            fmu._keep_callbacks = cb
            fmu.instantiate(callbacks=cb, loggingOn=True)
        return fmu

    def call(label, f):
        """Runs f; returns (status, messages logged during the call)."""
        del log[:]
        try:
            f()
            status = "ok"
        except FMICallException as e:
            status = "error" if ("status 3" in str(e) or "status 4" in str(e)) else str(e)
        return {"call": label, "status": status, "messages": list(log)}

    def get(fmu, names):
        ids = [vr[n] for n in names]
        return fmu.getFloat64(ids) if v3 else fmu.getReal(ids)

    def set_(fmu, names, values):
        ids = [vr[n] for n in names]
        return fmu.setFloat64(ids, values) if v3 else fmu.setReal(ids, values)

    de = md.defaultExperiment
    out = {"fmi": md.fmiVersion, "default_experiment": [float(de.startTime), float(de.stopTime), float(de.stepSize)]}
    fmu = slave(path, "conformance")
    h, stop = 0.002, 0.01
    if v3:
        fmu.enterInitializationMode(startTime=0.0, stopTime=stop)
    else:
        fmu.setupExperiment(startTime=0.0, stopTime=stop)
        fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    calls = []
    for k in range(5):
        set_(fmu, ["phi", "phi_dot", "phi_ddot"], [0.05 * (k + 1), 0.1, 0.0])
        r = call(f"doStep from {k * h}", lambda: fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h))
        calls.append(r)
    out["steps_to_stop"] = [c["status"] for c in calls]
    out["ok_logged_by_a_step"] = any(m.startswith("[OK]") for m in calls[0]["messages"])
    out["past_stop"] = call("doStep past stopTime", lambda: fmu.doStep(currentCommunicationPoint=5 * h, communicationStepSize=h))
    out["q_at_stop"] = get(fmu, ["Q_fluid"])[0]

    # A serialised state, once as written and once with one byte flipped.
    if v3:
        state = fmu.getFMUState()
        blob = fmu.serializeFMUState(state)
    else:
        state = fmu.getFMUstate()
        blob = fmu.serializeFMUstate(state)
    flipped = bytearray(blob)
    flipped[len(flipped) // 2] ^= 0xFF
    flipped = bytes(flipped)

    def restore(b):
        s2 = fmu.deserializeFMUState(b) if v3 else fmu.deSerializeFMUstate(b)
        if v3:
            fmu.setFMUState(s2)
        else:
            fmu.setFMUstate(s2)

    out["intact_state"] = call("deserialise the state as written", lambda: restore(blob))
    out["flipped_state"] = call("deserialise the state with a byte flipped", lambda: restore(flipped))
    out["q_after_flipped"] = get(fmu, ["Q_fluid"])[0]
    if not v3:
        out["nan_derivative"] = call("setRealInputDerivatives(phi, NaN)", lambda: fmu.setRealInputDerivatives([vr["phi"]], [1], [float("nan")]))

    # Another library's instance, in the same process.
    other = slave(other_path, "other")
    foreign = c_void_p(other.component) if not isinstance(other.component, c_void_p) else other.component
    if v3:
        out["foreign_instance"] = call("fmi3DoStep on another FMU's instance", lambda: fmu.fmi3DoStep(foreign, 0.0, h, True, None, None, None, None))
    else:
        out["foreign_instance"] = call("fmi2DoStep on another FMU's instance", lambda: fmu.fmi2DoStep(foreign, 0.0, h, 1))

    # A freed instance: the raw free function, the library stays loaded.
    dangling = fmu.component
    if v3:
        fmu.fmi3FreeInstance(dangling)
        out["freed_instance"] = call("fmi3DoStep on a freed instance", lambda: fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h))
        out["freed_get"] = call("fmi3GetFloat64 on a freed instance", lambda: get(fmu, ["Q_fluid"]))
        fmu.fmi3FreeInstance(dangling)
    else:
        fmu.fmi2FreeInstance(dangling)
        out["freed_instance"] = call("fmi2DoStep on a freed instance", lambda: fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h))
        out["freed_get"] = call("fmi2GetReal on a freed instance", lambda: get(fmu, ["Q_fluid"]))
        fmu.fmi2FreeInstance(dangling)
    out["survived"] = True
    print(json.dumps(out))


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "validate":
        validate(sys.argv[2])
    elif cmd == "simulate":
        simulate(sys.argv[2:])
    elif cmd == "rollback":
        rollback(sys.argv[2])
    elif cmd == "conformance":
        conformance(sys.argv[2], sys.argv[3])
    else:
        raise SystemExit(f"unknown command {cmd}")
