"""Checks an exported controller FMU with FMPy against a recorded run (docs/fmu.md#the-test).

    python check_fmu.py CONTROLLER.fmu SAMPLES.csv

SAMPLES.csv (written by crates/fmu/tests/fmpy.rs) has one row per controller sample k of the
project's own run: the sample time, the measured positions x_m[i] and speeds v_m[i] that the
controller got, the command u[i] it sent and its estimate d_hat[i], every value as the 16 hex
digits of its IEEE 754 bits, so that nothing is lost in a decimal round trip.

1. fmpy.validation.validate_fmu finds no problem, and every variable's unit is declared.
2. Step by step through FMPy's FMU3Slave (a Gauss-Seidel master's order): at point k set the
   inputs, read u and d_hat, compare them with the run's bit for bit, doStep(t_k, T_s).
   Before setting the inputs of point k >= 1 the outputs are read once with the inputs of
   k - 1 still set (what simulate_fmu records); for outputs that the model structure declares
   independent of the inputs, that value must already be the run's.
3. fmpy.simulate_fmu with the measured signals as input: its recorded u equals the run's
   commands bit for bit (with a delay of one sample or more the command sent at t_k does not
   depend on the measurements of t_k); its recorded d_hat equals the outputs of step 2 read
   before the inputs were set (simulate_fmu records after doStep, before it applies the next
   inputs), and the run's at t_0.

Exit 0 when everything holds; 1 with the first mismatches otherwise.
"""

import struct
import sys
import time

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu


def f64(h):
    return struct.unpack(">d", bytes.fromhex(h))[0]


def bits(x):
    return struct.pack(">d", float(x)).hex()


def load(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [[f64(h) for h in line.strip().split(",")] for line in f if line.strip()]
    cols = {name: np.array([r[j] for r in rows]) for j, name in enumerate(header)}
    n = sum(1 for name in header if name.startswith("x_m["))
    return n, cols


def main(fmu_path, csv_path):
    failures = []

    def check(ok, message):
        if not ok:
            failures.append(message)

    n, run = load(csv_path)
    samples = len(run["t"])
    inputs = [f"x_m[{i}]" for i in range(1, n + 1)] + [f"v_m[{i}]" for i in range(1, n + 1)]
    outputs = [f"u[{i}]" for i in range(1, n + 1)] + [f"d_hat[{i}]" for i in range(1, n + 1)]

    # 1. Validation and units.
    t0 = time.time()
    problems = validate_fmu(fmu_path)
    for p in problems:
        failures.append(f"validate_fmu: {p}")
    md = read_model_description(fmu_path)
    units = {u.name for u in md.unitDefinitions}
    by_name = {v.name: v for v in md.modelVariables}
    for v in md.modelVariables:
        if v.unit is not None:
            check(v.unit in units, f"{v.name}: unit {v.unit!r} is not declared")
    for name in inputs + outputs:
        check(name in by_name, f"no variable {name}")
        if name in by_name:
            check(by_name[name].unit is not None, f"{name} has no unit")
    if failures:
        return report(failures)
    print(f"validate_fmu: no problem ({len(md.modelVariables)} variables, units "
          f"{sorted(units)}; {time.time() - t0:.2f} s)")

    h = float(md.defaultExperiment.stepSize)
    vr_in = [by_name[v].valueReference for v in inputs]
    vr_out = [by_name[v].valueReference for v in outputs]
    independent = set()
    for u in md.outputs:
        if u.dependencies is not None and len(u.dependencies) == 0:
            independent.add(u.variable.name)
    expected = np.stack([run[name] for name in outputs], axis=1)
    measured = np.stack([run[name] for name in inputs], axis=1)

    # 2. Step by step.
    t0 = time.time()
    unzipdir = extract(fmu_path)
    slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="check")
    log = []
    slave.instantiate(loggingOn=True,
                      logMessage=lambda env, status, category, message: log.append(message))
    slave.enterInitializationMode(startTime=0.0)
    slave.setFloat64(vr_in, list(measured[0]))
    slave.exitInitializationMode()
    stale = np.full_like(expected, np.nan)
    for k in range(samples):
        if k > 0:
            stale[k] = slave.getFloat64(vr_out)
            slave.setFloat64(vr_in, list(measured[k]))
        got = slave.getFloat64(vr_out)
        for j, name in enumerate(outputs):
            check(bits(got[j]) == bits(expected[k, j]),
                  f"step {k} (t = {run['t'][k]}): {name} = {got[j]!r}, the run sent {expected[k, j]!r}")
            if k > 0 and name in independent:
                check(bits(stale[k, j]) == bits(expected[k, j]),
                      f"step {k}: {name} read before the inputs were set = {stale[k, j]!r}, "
                      f"the run's {expected[k, j]!r} (declared independent of the inputs)")
        if len(failures) > 20:
            break
        slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    slave.terminate()
    slave.freeInstance()
    check(not any("Error" in str(m) for m in log), f"the FMU logged: {log[:3]}")
    if failures:
        return report(failures)
    print(f"FMU3Slave: {samples} samples (T_s = {h} s), {len(outputs)} outputs each, bit for bit "
          f"the run's; {len(independent)} outputs already right before the inputs were set "
          f"({time.time() - t0:.2f} s)")

    # 3. simulate_fmu with the measured signals as input.
    t0 = time.time()
    signals = np.zeros(samples, dtype=[("time", np.float64)] + [(v, np.float64) for v in inputs])
    signals["time"] = np.arange(samples) * h
    for j, name in enumerate(inputs):
        signals[name] = measured[:, j]
    res = simulate_fmu(fmu_path, start_time=0.0, stop_time=(samples - 1) * h, output_interval=h,
                       input=signals, output=outputs, fmi_type="CoSimulation")
    check(len(res) == samples, f"simulate_fmu recorded {len(res)} points, expected {samples}")
    for k in range(min(len(res), samples)):
        check(bits(res["time"][k]) == bits(k * h), f"simulate_fmu: time {res['time'][k]} at point {k}")
        for j, name in enumerate(outputs):
            want = expected[k, j] if k == 0 or name in independent else stale[k, j]
            check(bits(res[name][k]) == bits(want),
                  f"simulate_fmu point {k}: {name} = {res[name][k]!r}, expected {want!r}")
        if len(failures) > 20:
            break
    if failures:
        return report(failures)
    print(f"simulate_fmu: {len(res)} points; u bit for bit the run's commands, d_hat the "
          f"outputs before the next inputs ({time.time() - t0:.2f} s)")
    return 0


def report(failures):
    for f in failures[:20]:
        print(f"FAIL: {f}")
    print(f"{len(failures)} failure(s)")
    return 1


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
