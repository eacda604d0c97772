"""arm2-track: the vertical 2-link arm of seed 000 tracking a smooth joint reference with the
joint-space PD + gravity compensation law (the Spine 2 scenario)."""
from hil_lib import analysis, config

TARGETS = {
    "arm2-plant": "plant_sim/arm2_plant/arm2-plant",
    "arm2-firmware": "firmware/apps/arm2/arm2-firmware",
}

# The image's defaults, given explicitly: a --set of either key on this scenario is then refused
# before anything starts ("set twice"), instead of a contour law or task that the firmware would
# refuse only once the plant is up (arm2-contour-* runs those).
PD_GRAVITY = config.Controller(
    "pd-gravity",
    "joint-space PD with gravity compensation from the firmware's nominal model (controller.*)",
    firmware_sets=("controller.law=0", "task.kind=0"))


def _metrics(d):
    return analysis.arm2_track_metrics(d.fw, d.plant, d.plant_stats, d.scenario.settle_s)


def _g(v, fmt="%.3g"):
    return "-" if v is None else fmt % v


def _text(m):
    if not m.get("evaluated_cycles"):
        return ["metrics: %s" % m["note"]] if m.get("note") else []
    er, em, tr = m["tracking_error_rms_rad"], m["tracking_error_max_rad"], m["torque_rms_Nm"]
    return [
        "tracking error after %g s of RUN [mrad]: rms %s / %s (joint 1 / 2), overall %s; max "
        "%s / %s, overall %s" % (m["settle_s"], _g(1e3 * er["joint1"]), _g(1e3 * er["joint2"]),
                                 _g(1e3 * er["overall"]), _g(1e3 * em["joint1"]),
                                 _g(1e3 * em["joint2"]), _g(1e3 * em["overall"])),
        "torque rms [N m]: %s / %s;  final energy %s J" % (
            _g(tr["joint1"]), _g(tr["joint2"]), _g(m.get("energy_J_final"), "%.4g")),
    ]


def _plots(d, title):
    from hil_lib import plots
    return plots.arm2_plots(d.out_dir, d.fw, d.plant, d.scenario.settle_s, d.budget_us, title)


SCENARIOS = [
    config.Scenario(
        name="arm2-track",
        description="vertical 2-link arm (seed 000 parameters, Stribeck friction) starting at rest "
                    "hanging down, tracking a smooth periodic joint reference (task.*)",
        plant="arm2-plant",
        firmware="arm2-firmware",
        default_mode="lockstep",
        default_duration_s=5.0,
        controllers=(PD_GRAVITY,),
        settle_s=0.5,
        firmware_columns=tuple(analysis.FIRMWARE_COLUMNS),
        plant_columns=tuple(analysis.PLANT_COLUMNS),
        metrics=_metrics,
        metrics_text=_text,
        plots=_plots,
    ),
]
