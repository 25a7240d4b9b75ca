"""The FMI 2.0 Co-Simulation FMUs, imported by FMPy (an independent importer)."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Warning
from fmpy.validation import validate_fmu

import contactroll
from contactroll.cli import main
from contactroll.fmu import export_fmu
from contactroll.scenario import set_point_at

KINDS = ("controller", "plant", "winder")


@pytest.fixture(scope="module")
def paper():
    """The paper winder, 3 s: the pressing-force ramp at 3500 s, the 10 Hz excitation from
    3502 s."""
    return contactroll.load_scenario("paper-winder").with_changes(
        {"time.end": 3503.0, "time.analysis_window": [3500.0, 3503.0]}
    )


@pytest.fixture(scope="module")
def fmus(paper, tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu")
    return {k: str(export_fmu(k, paper, out / f"{k}.fmu")) for k in KINDS}


@pytest.fixture(scope="module")
def native(paper):
    return contactroll.simulate(paper)


def test_fmpy_validates_every_fmu_without_problems(fmus):
    for kind, path in fmus.items():
        assert validate_fmu(path) == [], kind


def test_model_description_lists_the_variables_with_units(fmus):
    md = read_model_description(fmus["winder"])
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["delta"].unit == "m" and by_name["delta"].causality == "output"
    assert by_name["f_nip"].unit == "N"
    assert by_name["damping_constant"].unit == "N*s/m"
    assert by_name["damping_constant"].causality == "input"
    mass = by_name["plant.contact_roll_mass"]
    assert (mass.causality, mass.unit, float(mass.start)) == ("parameter", "kg", 1200.0)
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert (units["N*s/m"].kg, units["N*s/m"].s, units["N*s/m"].m) == (1, -1, 0)
    ctrl = read_model_description(fmus["controller"])
    assert not ctrl.coSimulation.canHandleVariableCommunicationStepSize
    assert float(ctrl.defaultExperiment.stepSize) == 125e-6
    names = {v.name for v in ctrl.modelVariables}
    assert {"position", "force_set", "force_command", "speed_act", "drive_error"} <= names
    assert "plant.contact_roll_mass" not in names, "the controller has only drive parameters"


def test_winder_fmu_gives_contactrolls_own_delta_and_nip_force(fmus, native):
    res = simulate_fmu(fmus["winder"], output_interval=125e-6, output=["delta", "f_nip"])
    n = len(native.t)
    np.testing.assert_allclose(res["time"][:n], native.t, rtol=0, atol=1e-9)
    for name in ("delta", "f_nip"):
        ours = np.asarray(native.columns[name])
        worst = np.max(np.abs(res[name][:n] - ours))
        assert worst <= 1e-6 * np.ptp(ours), f"{name}: {worst} of {np.ptp(ours)}"


def _slave(path, name):
    md = read_model_description(path)
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(path),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def cosimulate(fmus, scenario, jacobi=False, commands=None):
    """The controller and plant FMUs connected at the controller's sample time. Gauss-Seidel
    (``jacobi=False``): the controller steps first and the plant gets its command for the same
    step, as in the native sampled loop. Jacobi: both step from the other's last outputs, the
    plant a communication step late. ``commands``: sample -> command input raised (a rising
    edge) before that sample's step. Returns delta and f_nip at the sample instants and the
    controller's drive_state of each sample."""
    cfg = scenario.to_core_config()
    t0, ts = cfg["time"]["start"], cfg["time"]["sample_time"]
    n = round((cfg["time"]["end"] - t0) / ts)
    share = 1.0 / cfg["drive"]["count"]
    (ctrl, cv), (plant, pv) = _slave(fmus["controller"], "c"), _slave(fmus["plant"], "p")
    for fmu in (ctrl, plant):
        fmu.instantiate()
        fmu.setupExperiment(startTime=t0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    rows = np.empty((n + 1, 3))
    command = plant.getReal([pv["force_command"]])[0]
    commands = commands or {}
    for k in range(n):
        t = t0 + k * ts
        out = plant.getReal([pv["delta"], pv["f_nip"], pv["x_act"]])
        rows[k, :2] = out[:2]
        if k in commands:
            ctrl.setBoolean([cv[commands[k]]], [False])
            ctrl.setBoolean([cv[commands[k]]], [True])
        ctrl.setReal(
            [cv["position"], cv["force_set"], cv["damping_constant"]],
            [
                out[2],
                set_point_at(cfg, "force_set", t) * share,
                set_point_at(cfg, "damping_constant", t) * share,
            ],
        )
        ctrl.setBoolean([cv["damping_enabled"]], [set_point_at(cfg, "damping_enabled", t)])
        ctrl.doStep(t, ts)
        new_command = ctrl.getReal([cv["force_command"]])[0]
        # The state of this sample, as recorded natively (after the controllers stepped).
        rows[k, 2] = ctrl.getInteger([cv["drive_state"]])[0]
        plant.setReal([pv["force_command"]], [command if jacobi else new_command])
        command = new_command
        plant.doStep(t, ts)
    rows[n] = *plant.getReal([pv["delta"], pv["f_nip"]]), math.nan
    for fmu in (ctrl, plant):
        fmu.terminate()
        fmu.freeInstance()
    return rows


def test_controller_and_plant_fmus_cosimulated_reproduce_the_native_run(fmus, paper, native):
    # Gauss-Seidel at the sample time is the native sampled loop: the same bits. Jacobi adds
    # one sample of delay to the loop (on top of the drive's own computation delay): 0.35 %
    # of the peak-to-peak on the paper winder (docs/embed.md), bounded here at 1 %.
    n = len(native.t)
    for jacobi, bound in ((False, 0.0), (True, 0.01)):
        rows = cosimulate(fmus, paper, jacobi=jacobi)
        for j, name in enumerate(("delta", "f_nip")):
            ours = np.asarray(native.columns[name])
            worst = np.max(np.abs(rows[:n, j] - ours))
            assert worst <= bound * np.ptp(ours), f"jacobi={jacobi} {name}: {worst}"


def test_a_bad_parameter_through_fmi_is_refused_with_an_error_naming_it(fmus):
    for bad, shown in ((-1200.0, "-1200"), (math.nan, "NaN")):
        log = []

        def logger(c, name, status, category, message, log=log):
            log.append((status, message.decode()))

        with pytest.raises(Exception, match="fmi2SetReal"):
            simulate_fmu(
                fmus["plant"], start_values={"plant.contact_roll_mass": bad}, logger=logger
            )
        errors = [m for s, m in log if s == 3]
        assert any(
            f"plant.contact_roll_mass = {shown} is outside the allowed range (0, inf) kg" in m
            for m in errors
        ), log


def test_the_controller_fmu_refuses_another_step_size_with_a_message(fmus):
    log = []
    with pytest.raises(Exception, match="fmi2DoStep"):
        simulate_fmu(
            fmus["controller"],
            output_interval=250e-6,
            stop_time=3500.01,
            logger=lambda c, name, status, cat, msg: log.append(msg.decode()),
        )
    assert any("steps at its sample time 0.000125 s only" in m for m in log), log


def test_export_fmu_command_writes_the_fmu_and_refuses_a_bad_kind(tmp_path, capsys):
    out = tmp_path / "w.fmu"
    assert main(["export-fmu", "winder", "--out", str(out), "paper-winder"]) == 0
    assert validate_fmu(str(out)) == []
    assert main(["export-fmu", "plant", "--out", str(out), "--fmi", "3"]) == 0
    assert read_model_description(str(out)).fmiVersion == "3.0"
    assert main(["export-fmu", "plant", "--out", str(out), "--fmi", "4"]) == 2
    assert main(["export-fmu", "motor", "--out", str(tmp_path / "m.fmu")]) == 2
    assert "kind: 'motor' is not one of controller, plant, winder" in capsys.readouterr().err
    assert not (tmp_path / "m.fmu").exists()


@pytest.fixture(scope="module")
def fmus3(paper, tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu3")
    return {k: str(export_fmu(k, paper, out / f"{k}.fmu", "3.0")) for k in KINDS}


def test_fmi3_fmus_validate_and_the_winder_gives_the_native_run(fmus3, native):
    for kind, path in fmus3.items():
        assert validate_fmu(path) == [], kind
    md = read_model_description(fmus3["winder"])
    assert md.fmiVersion == "3.0"
    assert {v.name: v.unit for v in md.modelVariables}["f_nip"] == "N"
    res = simulate_fmu(fmus3["winder"], output_interval=125e-6, output=["delta", "f_nip"])
    n = len(native.t)
    for name in ("delta", "f_nip"):
        ours = np.asarray(native.columns[name])
        assert np.max(np.abs(res[name][:n] - ours)) <= 1e-6 * np.ptp(ours), name


def test_fmi3_refuses_a_bad_parameter_with_a_logged_message(fmus3):
    log = []
    with pytest.raises(Exception, match="fmi3SetFloat64"):
        simulate_fmu(
            fmus3["plant"],
            start_values={"plant.contact_roll_mass": -1.0},
            logger=lambda *args: log.append(args[-1].decode()),
        )
    assert "plant.contact_roll_mass = -1 is outside the allowed range (0, inf) kg" in log


# -- the drive's state machine in the FMUs ---------------------------------------------------

APPROACH_AT = 3500.01  # s: the approach command (sample 80)


@pytest.fixture(scope="module")
def parked(paper):
    """The paper winder parked 2 mm off the mill roll, at standstill: an approach at 20 mm/s
    presses from about 0.2 s on."""
    return paper.with_changes(
        {
            "time.end": 3500.5,
            "time.analysis_window": [3500.0, 3500.5],
            "operation.initial_state": "standstill",
            "operation.park_position": 0.002,
            "operation.approach_position": -0.003,
            "operation.roll_change_position": 0.001,
            "operation.approach_speed": 0.02,
        }
    )


@pytest.fixture(scope="module")
def parked_fmus(parked, tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu-parked")
    return {k: str(export_fmu(k, parked, out / f"{k}.fmu")) for k in KINDS}


@pytest.fixture(scope="module")
def parked_native(parked):
    """The native run with the approach as a scripted [[command]]."""
    return contactroll.simulate(
        parked.with_changes({"command": [{"time": APPROACH_AT, "command": "approach"}]})
    )


def test_the_state_machine_shows_in_the_fmus_with_its_parameters(parked_fmus):
    for kind in ("controller", "winder"):
        md = read_model_description(parked_fmus[kind])
        by_name = {v.name: v for v in md.modelVariables}
        for name in ("enable", "disable", "approach", "retract", "roll_change", "acknowledge"):
            v = by_name[name]
            assert (v.causality, v.type, v.start) == ("input", "Boolean", "false"), (kind, name)
        for name in ("drive_state", "drive_fault", "drive_reaction", "commands_refused"):
            v = by_name[name]
            assert (v.causality, v.type) == ("output", "Integer"), (kind, name)
        # The operation table's parameters, with units, ranges and the scenario's values.
        park = by_name["operation.park_position"]
        assert (park.causality, park.unit, float(park.start)) == ("parameter", "m", 0.002)
        assert (float(park.min), float(park.max)) == (-1000.0, 1000.0)
        jerk = by_name["operation.max_jerk"]
        assert (jerk.unit, float(jerk.start), float(jerk.max)) == ("m/s^3", 5.0, 1e9)
        assert by_name["operation.velocity_gain"].unit == "N*s/m"
    ctrl = {v.name: v for v in read_model_description(parked_fmus["controller"]).modelVariables}
    assert ctrl["set_point_alive"].start == "true" and ctrl["position_ref"].unit == "m"


def test_an_approach_through_the_controller_fmus_input_presses_as_the_native_state_machine(
    parked_fmus, parked, parked_native
):
    # Gauss-Seidel at the sample time with the approach raised at the scripted command's
    # sample: the state sequence, delta and f_nip of the native run, bit for bit.
    cfg = parked.to_core_config()
    k = round((APPROACH_AT - cfg["time"]["start"]) / cfg["time"]["sample_time"])
    rows = cosimulate(parked_fmus, parked, commands={k: "approach"})
    n = len(parked_native.t)
    state = np.asarray(parked_native.columns["drive_state"])
    assert set(state) == {1.0, 2.0, 3.0}, "standstill, approach, pressing"
    np.testing.assert_array_equal(rows[:n, 2], state)
    for j, name in enumerate(("delta", "f_nip")):
        np.testing.assert_array_equal(rows[:n, j], parked_native.columns[name], err_msg=name)


def test_the_winder_fmus_approach_input_is_the_scripted_command(parked_fmus, parked_native):
    fmu, vr = _slave(parked_fmus["winder"], "w")
    fmu.instantiate()
    fmu.setupExperiment(startTime=3500.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    ts, n = 125e-6, len(parked_native.t)
    rows = np.empty((n, 2))
    for k in range(n):
        rows[k, 0] = fmu.getReal([vr["f_nip"]])[0]
        if k == 80:
            fmu.setBoolean([vr["approach"]], [True])
        fmu.doStep(3500.0 + k * ts, ts)
        # The state of sample k, stepped at the start of the step from t_k (the native run
        # records it at t_k).
        rows[k, 1] = fmu.getInteger([vr["drive_state"]])[0]
    fmu.terminate()
    fmu.freeInstance()
    np.testing.assert_array_equal(rows[:, 1], parked_native.columns["drive_state"])
    np.testing.assert_array_equal(rows[:, 0], parked_native.columns["f_nip"])


def test_a_refused_command_is_logged_as_a_warning_and_the_fmu_goes_on(fmus):
    # The paper winder presses from the start: Enable is refused there.
    for kind in ("controller", "winder"):
        log = []

        def logger(env, name, status, category, message, log=log):
            log.append((status, category.decode(), message.decode()))

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        fmu, vr = _slave(fmus[kind], kind)
        fmu.instantiate(callbacks=callbacks)
        fmu.setupExperiment(startTime=3500.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(3500.0, 125e-6)
        refs, on = (ctypes.c_uint * 1)(vr["enable"]), (ctypes.c_int * 1)(1)
        assert fmu.fmi2SetBoolean(fmu.component, refs, 1, on) == fmi2Warning, kind
        assert log == [
            (
                fmi2Warning,
                "logStatusWarning",
                "enable: command Enable refused in state Pressing (nothing changed; in Fault "
                "only Acknowledge and Disable are taken)",
            )
        ], kind
        assert fmu.getInteger([vr["commands_refused"], vr["drive_state"]]) == [1, 3], kind
        fmu.doStep(3500.0 + 125e-6, 125e-6)
        assert fmu.getInteger([vr["drive_state"]]) == [3], f"{kind}: still pressing"
        fmu.terminate()
        fmu.freeInstance()


def test_a_bad_state_machine_parameter_through_fmi_is_refused_naming_it(parked_fmus):
    # Outside its own range: refused when set; beyond park (a range over two parameters):
    # refused when the model is built, with the core's message.
    for start, function, shown in (
        ({"operation.max_jerk": 0.0}, "fmi2SetReal", "operation.max_jerk = 0 is outside"),
        (
            {"operation.approach_position": 0.01},
            "fmi2ExitInitializationMode",
            "operation.approach_position: 0.01 is outside the allowed range [-1000, "
            "park_position) m",
        ),
    ):
        log = []
        with pytest.raises(Exception, match=function):
            simulate_fmu(
                parked_fmus["controller"],
                start_values=start,
                stop_time=3500.001,
                logger=lambda c, name, status, cat, msg, log=log: log.append(msg.decode()),
            )
        assert any(shown in m for m in log), log
