"""Write the shipped drive comparison, ``scenarios/compare-drives/*.toml`` (issue 12).

Every case is the calibrated paper winder of ``scenarios/film-stack.toml`` (10 m PET at
500 m/min, half diameter, 0.5 mm film stack, one bump per revolution) with the same 10 Hz
force on the contact roll, for 3 s: the linear drive at the two damping constants of Table 1
and a high one (40 000 N s/m), and the conventional drives (parameters and their reasoning in
docs/drive-comparison.md) with a
play of 0, 0.05, 0.2 and 0.5 mm at each of its places, at the two excitation levels of the
paper's Table 1 (1000 N and 6000 N); plus press-on cases (from rest, the play half open, the
force ramped from 0 to 3 kN). Run: ``.venv/bin/python tools/make_compare_drives.py``.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "film-stack.toml"
OUT = ROOT / "scenarios" / "compare-drives"

#: Conventional drives of a 3 kN, 10 m winder, per drive (two drives, 1.5 kN each).
DRIVES = {
    "pneumatic": {
        "type": '"pneumatic"',
        "moving_mass": "15.0",  # kg, piston, rod and lever per side
        "bore": "0.063",  # m, ISO 15552 cylinder: 1.5 kN at 4.8 bar gauge
        "rod": "0.020",
        "stroke": "0.1",
        "stroke_position": "0.05",
        "dead_volume_a": "5e-05",  # m^3, cylinder end and 1 m of 8 mm hose
        "dead_volume_b": "5e-05",
        "polytropic_index": "1.3",
        "regulator_time_constant": "0.05",  # s, proportional pressure regulator
        "regulator_conductance": "5e-08",  # m^3/(s Pa): fills chamber A in about 20 ms
        "damper_damping": "0.0",  # no separate damper cylinder
        "coulomb_friction": "60.0",  # N, lip seals, about 3 % of the cylinder's force
        "breakaway_friction": "90.0",
        "viscous_friction": "200.0",
    },
    "hydraulic": {
        "type": '"hydraulic"',
        "moving_mass": "12.0",
        "bore": "0.032",  # m: 1.5 kN at 18.7 bar
        "rod": "0.018",
        "stroke": "0.1",
        "stroke_position": "0.05",
        "dead_volume_a": "3e-05",
        "dead_volume_b": "3e-05",
        "bulk_modulus": "1.2e9",  # Pa, oil with hoses
        "valve_time_constant": "0.01",  # s, proportional pressure-reducing valve
        "valve_conductance": "1e-10",
        "leakage": "1e-13",
        "cylinder_damping": "2000.0",  # N s/m, throttled ports
        "coulomb_friction": "80.0",
        "breakaway_friction": "120.0",
        "viscous_friction": "300.0",
    },
    "spindle_spring": {
        "type": '"spindle_spring"',
        "moving_mass": "10.0",  # kg, nut, carriage and package
        "spring_rate": "200000.0",  # N/m, disc-spring package, 200 N/mm
        "spring_prestress": "1000.0",  # N: 2.5 mm of travel at 1.5 kN
        "spindle_time_constant": "0.02",
        "coulomb_friction": "50.0",
        "breakaway_friction": "80.0",
        "viscous_friction": "200.0",
    },
}
PLACES = {
    "pneumatic": ("drive_slider", "roll_bearing"),
    "hydraulic": ("drive_slider", "roll_bearing"),
    "spindle_spring": ("spindle_nut", "roll_bearing"),
}
BACKLASH_MM = (0.05, 0.2, 0.5)
LEVELS = (1000.0, 6000.0)  # N at 10 Hz: paper Table 1 a) and b)
SHORT = {
    "linear_motor": "linear",
    "pneumatic": "pneu",
    "hydraulic": "hydr",
    "spindle_spring": "spin",
}


def scenario(name: str, description: str, drive: dict[str, str], level: float, press_on=False):
    text = BASE.read_text()
    text = re.sub(r"^# film-stack:.*$", f"# {name}: {description}", text, count=1, flags=re.M)
    text = re.sub(r'^name = ".*"$', f'name = "{name}"', text, count=1, flags=re.M)
    text = re.sub(
        r'^description = ".*"$', f'description = "{description}"', text, count=1, flags=re.M
    )
    text = re.sub(
        r"^end = 3505\.0 .*$", "end = 3503.0                   # s", text, count=1, flags=re.M
    )
    text = text.replace("analysis_window = [3500.0, 3505.0]", "analysis_window = [3500.0, 3503.0]")
    text = re.sub(
        r"^every = 1 .*$", "every = 4                      # 2 kHz", text, count=1, flags=re.M
    )
    extra = ""
    for k, v in drive.items():  # a key the base file sets is replaced in place
        line = re.compile(rf"^{k} = .*$", re.M)
        if line.search(text):
            text = line.sub(f"{k} = {v}", text, count=1)
        else:
            extra += f"{k} = {v}\n"
    if press_on:
        text = text.replace("force_set = 3000.0 ", "force_set = 0.0    ", 1)
        text = text.replace("equilibrium = true ", "equilibrium = false", 1)
    text = text.replace("\n[initial]", f"{extra}\n[initial]", 1)
    text += (
        "\n[[excitation]]                 # the same 10 Hz force on the contact roll\n"
        'kind = "sine"\ntarget = "contact_roll"\n'
        f"amplitude = {level}\nfrequency = 10.0\nstart = 3500.0\n"
    )
    if press_on:
        text += (
            "\n[[schedule]]                   # press-on: 0 -> 3000 N, ramped\n"
            "time = 3500.0\nforce_set = 3000.0\n"
        )
    (OUT / f"{name}.toml").write_text(text)


def main() -> None:
    OUT.mkdir(exist_ok=True)
    for old in OUT.glob("*.toml"):
        old.unlink()
    for level in LEVELS:
        a = f"a{level / 1000:g}k"
        for b_l in (2500.0, 5000.0, 40000.0):
            scenario(
                f"{a}-linear-BL{b_l:g}",
                f"linear drive, B_L {b_l:g} N s/m, {level:g} N at 10 Hz + film stack",
                {"damping_constant": f"{b_l}"},
                level,
            )
        for kind, fields in DRIVES.items():
            s = SHORT[kind]
            scenario(
                f"{a}-{s}-0.00mm",
                f"{kind} drive without play, {level:g} N at 10 Hz + film stack",
                fields,
                level,
            )
            for place in PLACES[kind]:
                for mm in BACKLASH_MM:
                    scenario(
                        f"{a}-{s}-{place}-{mm:.2f}mm",
                        f"{kind} drive, {mm} mm play at {place}, {level:g} N at 10 Hz + film stack",
                        {**fields, "backlash": f"{mm / 1000:g}", "backlash_place": f'"{place}"'},
                        level,
                    )
        # The electronic damping constant does not act on a conventional drive.
        scenario(
            f"{a}-pneu-0.00mm-BL2500",
            f"pneumatic drive without play, B_L set to 2500 (it does not act), {level:g} N",
            {**DRIVES["pneumatic"], "damping_constant": "2500.0"},
            level,
        )
    for kind in ("linear_motor", *DRIVES):
        s = SHORT[kind]
        fields = DRIVES.get(kind, {})
        place = PLACES.get(kind, ("",))[0]
        for mm in (0.0, 0.5) if kind != "linear_motor" else (0.0,):
            drive = dict(fields)
            if mm:
                drive |= {"backlash": f"{mm / 1000:g}", "backlash_place": f'"{place}"'}
            scenario(
                f"presson-{s}-{mm:.2f}mm",
                f"press-on from rest, {kind}, {mm} mm play at {place or 'none'}, 1000 N at 10 Hz",
                drive,
                1000.0,
                press_on=True,
            )


if __name__ == "__main__":
    main()
