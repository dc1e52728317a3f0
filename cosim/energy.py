"""Where the fuel's energy goes in a run: fuel energy -> engine losses, accessories, converter,
transmission, final drives, brakes, tyre slip, wheel friction, rolling resistance, drag, kinetic
and potential energy, and, co-simulated, what the couplings between the FMUs created or
destroyed.

Every FMU of the project integrates the powers of its own losses, stores and shafts into
energy outputs (J since t = 0, modelica/HMMWV/Sensors/EnergyMeter.mo): EngineTC the fuel energy,
the engine's loss (fuel power less brake power), the accessories, the converter, the turbine
shaft's work and the crank inertia's kinetic energy; the gearboxes the work at their input and
output shafts; Vehicle the propeller shaft's work, its losses, the work against the road load
and the kinetic energy of body and axles; the whole-vehicle FMUs the same terms in one model.
`recording(system, fmu_dir)` adds these outputs to the signals a run records, where the
system's FMUs have them.  `breakdown(result)` turns the recorded values into the terms and the
balance: the fuel energy less every term, which the physics makes zero; what is left is the
integrators' error (the kinetic energy is the state's 1/2 J w^2, not an integral of its
power).

At a power bond of a co-simulation each FMU integrates its shaft power with the other FMU's
value held over the macro step, so the work the engine gives the turbine shaft and the work
the transmission receives differ: that difference is the coupling's energy error (Sadjina et
al., 2017), measured here exactly from both FMUs' own integrals, where cosim/plausibility.py
estimates it from the sampled signals.
"""
from __future__ import annotations

import dataclasses
import os

from fmpy import read_model_description

# The closure the physics gives (tests/test_energy.py checks every cycle run against it).
CLOSURE_LIMIT = 1e-6         # of the fuel energy
PREFIX = "energy."           # of the recorded signals (kept out of the runs' CSV files)

# {FMU stem: {what: variable}} of the project's FMUs
_ENGINE = {"fuel": "E_fuel", "engine": "E_engine_loss", "accessories": "E_accessories",
           "converter": "E_converter", "turbine": "E_turbine", "kinetic_engine": "E_kinetic"}
_GEARBOX = {"transmission_in": "E_in", "transmission_out": "E_out"}
_VEHICLE = {"prop": "E_prop", "final": "E_final", "brakes": "E_brake", "slip": "E_slip",
            "wheel": "E_wheel", "rolling": "E_roll", "drag": "E_drag", "potential": "E_grade",
            "kinetic_vehicle": "E_kinetic"}
_WHOLE = {"fuel": "E_fuel", "brake_work": "E_engine", "accessories": "E_accessories",
          "fluid": "E_converter", "clutch": "E_clutch", "gears": "E_gears", "final": "E_final",
          "brakes": "E_brake", "slip": "E_slip", "wheel": "E_wheel", "rolling": "E_roll",
          "drag": "E_drag", "potential": "E_grade", "kinetic": "E_kinetic"}
OUTPUTS = {"EngineTC": _ENGINE, "ATGearbox": _GEARBOX, "AT4Gearbox": _GEARBOX, "CVT": _GEARBOX,
           "Vehicle": _VEHICLE, "VehicleAT": _WHOLE, "VehicleAT4": _WHOLE, "VehicleCVT": _WHOLE}

# The terms of the breakdown, in the order of the power's way from the tank to the road
TERMS = [("engine", "engine losses (combustion and friction)"),
         ("accessories", "accessories (fan, alternator, steering pump)"),
         ("converter", "torque converter (fluid and lock-up clutch)"),
         ("coupling_engine", "coupling engine -> transmission"),
         ("transmission", "transmission"),
         ("coupling_transmission", "coupling transmission -> vehicle"),
         ("final_drives", "final drives"),
         ("brakes", "brakes"),
         ("tyre_slip", "tyre slip"),
         ("wheel_friction", "wheel friction"),
         ("rolling", "rolling resistance"),
         ("drag", "aerodynamic drag"),
         ("kinetic", "kinetic energy (change)"),
         ("potential", "potential energy (change)")]
LABELS = dict(TERMS)


def _stem(source) -> str | None:
    name = os.path.basename(str(source))
    return name[:-4] if name.endswith(".fmu") else name


def recording(system, fmu_dir: str):
    """The system with the energy outputs of its FMUs added to its recorded signals (named
    PREFIX + instance + '.' + what), where every instance is one of the project's FMUs (by its
    file name) and its model description has them; else the system unchanged (no breakdown:
    an FMU swapped in, an archive, an FMU built before the energy outputs)."""
    if system.archive or system.map:
        return system
    added = {}
    for instance, source in system.instances:
        outputs = OUTPUTS.get(_stem(source))
        if outputs is None:
            return system
        path = source if (os.path.isabs(source) or str(source).endswith(".fmu")) \
            else os.path.join(fmu_dir, source + ".fmu")
        try:
            names = {v.name for v in read_model_description(path).modelVariables}
        except Exception:     # a missing or unreadable FMU: the master says why when it runs
            return system
        if not set(outputs.values()) <= names:
            return system
        added.update({f"{PREFIX}{instance}.{what}": f"{instance}.{variable}"
                      for what, variable in outputs.items()})
    return dataclasses.replace(system, signals=dict(system.signals, **added))


def _changes(result) -> dict:
    """{instance.what: value at the end less value at the start} of the recorded energies."""
    return {name[len(PREFIX):]: float(values[-1] - values[0])
            for name, values in result.items() if name.startswith(PREFIX)}


# The FMUs' roles in the breakdown, by the energies they record (their instance names are the
# system's own: "gearbox" in ours, anything in a user's system file)
_ROLES = {frozenset(_ENGINE): "engine", frozenset(_GEARBOX): "gearbox",
          frozenset(_VEHICLE): "vehicle", frozenset(_WHOLE): "whole"}


def _roles(e: dict) -> dict | None:
    """{role: {what: J}} of the changes {instance.what: J}, each instance's role found from the
    energies it recorded: one whole-vehicle FMU, or one engine, one gearbox and one vehicle;
    None for any other set of instances (no breakdown)."""
    by_instance = {}
    for key, value in e.items():
        instance, what = key.split(".", 1)
        by_instance.setdefault(instance, {})[what] = value
    roles = {}
    for whats in by_instance.values():
        role = _ROLES.get(frozenset(whats))
        if role is None or role in roles:
            return None
        roles[role] = whats
    return roles if set(roles) in ({"whole"}, {"engine", "gearbox", "vehicle"}) else None


def breakdown(result: dict) -> dict | None:
    """{"fuel_J", "terms": {term: J}, "residual_J", "closure"} of a run recorded with
    `recording`'s signals (None without them, or with those of other instances than one
    whole-vehicle FMU or one engine, one gearbox and one vehicle, whatever their names).
    closure = residual / fuel energy: fuel energy less all terms, which the conservation of
    energy makes zero."""
    roles = _roles(_changes(result))
    if roles is None:
        return None
    if "whole" in roles:        # one whole-vehicle FMU
        w = roles["whole"]
        terms = {"engine": w["fuel"] - w["brake_work"], "accessories": w["accessories"],
                 "converter": w["fluid"] + w["clutch"], "coupling_engine": 0.0,
                 "transmission": w["gears"] - w["final"], "coupling_transmission": 0.0,
                 "final_drives": w["final"], "kinetic": w["kinetic"]}
        fuel = w["fuel"]
        road = w
    else:
        engine, box, road = roles["engine"], roles["gearbox"], roles["vehicle"]
        fuel = engine["fuel"]
        terms = {"engine": engine["engine"], "accessories": engine["accessories"],
                 "converter": engine["converter"],
                 "coupling_engine": engine["turbine"] - box["transmission_in"],
                 "transmission": box["transmission_in"] - box["transmission_out"],
                 "coupling_transmission": box["transmission_out"] - road["prop"],
                 "final_drives": road["final"],
                 "kinetic": engine["kinetic_engine"] + road["kinetic_vehicle"]}
    terms.update({"brakes": road["brakes"], "tyre_slip": road["slip"],
                  "wheel_friction": road["wheel"], "rolling": road["rolling"],
                  "drag": road["drag"], "potential": road["potential"]})
    terms = {key: terms[key] for key, _ in TERMS}
    residual = fuel - sum(terms.values())
    return {"fuel_J": fuel, "terms": terms, "residual_J": residual,
            "closure": abs(residual) / fuel if fuel > 0 else None}


def markdown(breakdowns: dict) -> str:
    """The breakdowns {run: breakdown()} side by side: MJ and the share of the fuel energy."""
    runs = {k: b for k, b in breakdowns.items() if b}
    if not runs:
        return ""
    lines = ["| where the fuel's energy goes | " + " | ".join(f"{r} [MJ] | {r} [%]" for r in runs)
             + " |", "|---|" + "---|---|" * len(runs)]

    def row(label, values):
        return f"| {label} | " + " | ".join(values) + " |"
    lines.append(row("fuel energy", [f"{b['fuel_J'] / 1e6:.3f} | 100" for b in runs.values()]))
    for key, label in TERMS:
        lines.append(row(label, [f"{b['terms'][key] / 1e6:.3f} | {100 * b['terms'][key] / b['fuel_J']:.2f}"
                                 for b in runs.values()]))
    lines.append(row("not accounted for (fuel less all terms; of the fuel energy)",
                     [f"{b['residual_J'] / 1e6:.2e} | {b['closure']:.1e}" for b in runs.values()]))
    return "\n".join(lines) + "\n"


def plot(breakdowns: dict, path: str, title: str) -> None:
    """A stacked bar per run {label: breakdown()}: the terms as shares of the fuel energy."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .results import atomic_write
    runs = {k: b for k, b in breakdowns.items() if b}
    fig, ax = plt.subplots(figsize=(2.2 + 1.4 * len(runs), 6.0))
    colors = plt.get_cmap("tab20").colors
    bottoms = [0.0] * len(runs)
    for k, (key, label) in enumerate(TERMS):
        shares = [100 * b["terms"][key] / b["fuel_J"] for b in runs.values()]
        if not any(abs(s) > 0.05 for s in shares):
            continue
        ax.bar(list(runs), shares, bottom=bottoms, color=colors[k % len(colors)], label=label,
               width=0.6)
        bottoms = [b + s for b, s in zip(bottoms, shares)]
    ax.set_ylabel("share of the fuel energy [%]")
    ax.set_ylim(0, 100)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    with atomic_write(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)
