# SPDX-License-Identifier: MIT
"""The cross-check scene of issue 9, one definition for both codes.

winnow reads it as experiment JSON (`python3 scene.py winnow STRAWS SEED` prints one), Yade's
script (yade_separation.py) imports it. Plain Python 3, no third-party module, so that it also
runs inside Yade's interpreter.

The scene: a 0.117 m square box with walls, a grating of 3 mm bars on a 13 mm pitch (10 mm
apertures, nine pitches across), straw of 6 segments of 10 mm, 250 kernels, shaken vertically.
Every contact is a linear spring k_n = 1e4 N/m (winnow's default linear_normal_stiffness_n_per_m)
with a tangential spring k_t = 2/7 k_n (winnow's default tangential_stiffness_ratio) and Coulomb
friction; the only dissipation is local non-viscous damping of coefficient LAMBDA (restitutions 1,
no straw-internal dashpots), which rebounds a contact with e = sqrt((1 - l)/(1 + l)) = 0.65.

`scene.py winnow STRAWS SEED restitution` prints the same scene under winnow's default
dissipation model instead (issue 9, "Which answer is right"): no local damping, the contact
dashpots with the default crop's restitution per pair (RESTITUTION) and its straw damping ratio.
"""
import json
import math
import sys

# ---- geometry ---------------------------------------------------------------------------------
BOX_L = 0.117            # m, box side (9 grating pitches: bars lie along both walls, as in winnow)
BOX_H = 0.15             # m, wall height (the fill stands ~35 mm, kernels fly ~2 cm)
APERTURE = 0.010         # m, clear opening between bars
BAR_W = 0.003            # m, bar width (winnow: square section; Yade: cylinder of this diameter)
PITCH = APERTURE + BAR_W

# ---- crop ---------------------------------------------------------------------------------------
STRAW_L = 0.06           # m
STRAW_SEGMENTS = 6       # l = 10 mm
STRAW_R = 0.002          # m, outer radius R
STRAW_WALL = 0.0003      # m, wall e
STRAW_ML = 4.0e-4        # kg/m, unit mass
# Bending modulus: 100x below winnow's wheat default (5e9 Pa), so that Yade's grid nodes, which
# rotate (rotary inertia of their piece of tube), are stable at dt = 1e-5 s: with 5e8 Pa Yade's
# GlobalStiffnessTimeStepper gives 5.8e-6 s for a free straw and the run blows up at 1e-5 s; with
# 5e7 Pa it gives 1.85e-5 s (yade_checks.py). The 60 mm straw is still stiff against its own
# weight (cantilever tip deflection w L^4 / 8 EI = 21 um) and against a kernel resting on it
# (48 EI / L^3 = 67 N/m: 7 um), not against a kernel's impact; both codes have the same E_b I.
STRAW_EB = 5.0e7         # Pa
STRAW_EE = 1.0e7         # Pa, axial (softened as winnow's small preset: it only bounds dt)
STRAW_G = STRAW_EB / 2.6  # Pa, torsion: isotropic, nu = 0.3 (Yade's bonds; winnow's since straw spin)
GRAIN_R = 0.002          # m
GRAIN_M = 4.5e-5         # kg (density 1343 kg/m^3)
KERNELS = 250

# ---- contacts and dissipation ----------------------------------------------------------------
KN = 1.0e4               # N/m, every pair
KT_RATIO = 2.0 / 7.0
FRICTION = {             # winnow's default crop frictions; Yade takes min(material, material),
    "grain_grain": 0.5,  # which reproduces the table with grain 0.5, straw 0.6, steel 0.4
    "grain_straw": 0.5,
    "grain_steel": 0.4,
    "straw_straw": 0.6,
    "straw_steel": 0.4,
}
LAMBDA = 0.4             # local damping coefficient
# The "restitution" model: winnow's default crop (experiment.hpp CropParameters, the presets)
RESTITUTION = {
    "grain_grain": 0.5,
    "grain_straw": 0.4,
    "grain_steel": 0.6,
    "straw_straw": 0.3,
    "straw_steel": 0.4,
}
STRAW_DAMPING_RATIO = 0.2
MODELS = ("local", "restitution")
BARS = ("square", "round")  # winnow's bar cross-section (settings.bar_shape); Yade's bars are round

# ---- sequence ------------------------------------------------------------------------------------
AMPLITUDE = 0.02         # m
FREQUENCY = 5.0          # Hz  (peak box acceleration A (2 pi f)^2 = 2.0 g, peak speed 0.63 m/s)
RAMP_PERIODS = 1.0       # raised-cosine amplitude ramp at the start of agitation
SETTLE_CAP = 2.0         # s, settling ends when KE per straw node < SETTLE_KE, or at this cap
                         # (0.5 s until session 24: 6 of winnow's 15 restitution beds reached it;
                         # they settle in 0.77-0.84 s. Every local and Yade run settles before
                         # 0.5 s, so for them the cap changes nothing)
SETTLE_KE = 1.0e-10      # J per body
AGITATION = 0.5          # s before the kernels are released (ramp included)
DURATION = 2.5           # s after release
SAMPLE = 0.01            # s
STOP_FRACTION = 0.99

DENSITIES = (15, 30, 60)  # straws in the box
SEEDS = (1, 2, 3)


def straw_area_density(straws):
    """kg/m^2 that makes winnow's body_count give exactly `straws` straws."""
    return straws * STRAW_L * STRAW_ML / (BOX_L * BOX_L)


def grain_area_density():
    return KERNELS * GRAIN_M / (BOX_L * BOX_L)


def box_motion(tau):
    """Box displacement, velocity and acceleration tau seconds after agitation starts:
    z = A r(tau) sin(w tau), r = (1 - cos(pi tau / T)) / 2 for tau < T = RAMP_PERIODS / f
    (winnow engine/src/box.cpp, config.hpp OscillationSettings)."""
    w = 2.0 * math.pi * FREQUENCY
    r, dr, ddr = 1.0, 0.0, 0.0
    if RAMP_PERIODS > 0.0:
        T = RAMP_PERIODS / FREQUENCY
        if tau <= 0.0:
            r = 0.0
        elif tau < T:
            k = math.pi / T
            r, dr, ddr = 0.5 * (1 - math.cos(k * tau)), 0.5 * k * math.sin(k * tau), 0.5 * k * k * math.cos(k * tau)
    s, c = math.sin(w * tau), math.cos(w * tau)
    z = AMPLITUDE * r * s
    v = AMPLITUDE * (dr * s + r * w * c)
    a = AMPLITUDE * (ddr * s + 2 * dr * w * c - r * w * w * s)
    return z, v, a


def winnow_config(straws, seed, model="local", bars="square"):
    """The winnow experiment JSON of one run under the dissipation model `model` (MODELS), with
    grating bars of cross-section `bars` (BARS)."""
    if model not in MODELS:
        raise ValueError("model %r: expected one of %s" % (model, ", ".join(MODELS)))
    if bars not in BARS:
        raise ValueError("bars %r: expected one of %s" % (bars, ", ".join(BARS)))
    f = FRICTION
    local = model == "local"
    e = {k: 1.0 if local else v for k, v in RESTITUTION.items()}
    crop = {
        "straw_length_m": STRAW_L, "straw_radius_m": STRAW_R, "straw_wall_m": STRAW_WALL,
        "straw_bending_modulus_pa": STRAW_EB, "straw_tensile_modulus_pa": STRAW_EE,
        "straw_shear_modulus_pa": STRAW_G, "straw_unit_mass_kg_per_m": STRAW_ML,
        "straw_damping_ratio": 0.0 if local else STRAW_DAMPING_RATIO, "straw_segments": STRAW_SEGMENTS,
        "grain_radius_m": GRAIN_R, "grain_mass_kg": GRAIN_M, "grain_radius_spread": "none",
        "grain_radius_spread_m": 0.0, "grain_rolling_friction": 0.0,
        "grain_grain_friction": f["grain_grain"], "grain_straw_friction": f["grain_straw"],
        "grain_steel_friction": f["grain_steel"], "straw_straw_friction": f["straw_straw"],
        "straw_steel_friction": f["straw_steel"],
        # Hertz moduli: unused by the linear law (and by its time-step rule)
        "grain_youngs_modulus_pa": 1.0e7, "straw_youngs_modulus_pa": 1.0e7, "steel_youngs_modulus_pa": 1.0e7,
        "grain_grain_restitution": e["grain_grain"], "grain_straw_restitution": e["grain_straw"],
        "grain_steel_restitution": e["grain_steel"], "straw_straw_restitution": e["straw_straw"],
        "straw_steel_restitution": e["straw_steel"],
    }
    settings = {
        "box_length_x_m": BOX_L, "box_length_y_m": BOX_L, "box_height_m": BOX_H, "lateral": "walls",
        "aperture_m": APERTURE, "bar_width_m": BAR_W, "bar_shape": bars,
        "amplitude_m": AMPLITUDE, "frequency_hz": FREQUENCY, "agitation_ramp_periods": RAMP_PERIODS,
        "straw_area_density_kg_per_m2": straw_area_density(straws),
        "grain_area_density_kg_per_m2": grain_area_density(),
        "settle_s": SETTLE_CAP, "settle_kinetic_energy_per_body_j": SETTLE_KE,
        "agitation_s": AGITATION, "duration_s": DURATION, "sample_interval_s": SAMPLE,
        "stop_fraction": STOP_FRACTION, "normal_model": "linear",
        "damping_model": model, "local_damping_coefficient": LAMBDA if local else 0.0,
        "fill_method": "layers",  # laid and settled, as Yade's side (not the tapped default)
        "dt_s": 0.0, "seed": seed, "threads": 1, "snapshot_times_s": [],
    }
    # "preset": fields that a later winnow adds take their defaults, so this file keeps running;
    # everything the cross-check depends on is set above. (k_n and k_t / k_n are not experiment
    # settings: the engine's defaults 1e4 N/m and 2/7 are the values KN and KT_RATIO above.)
    return {"preset": "default", "crop": crop, "settings": settings}


if __name__ == "__main__":
    if len(sys.argv) in (4, 5, 6) and sys.argv[1] == "winnow":
        model = sys.argv[4] if len(sys.argv) >= 5 else "local"
        bars = sys.argv[5] if len(sys.argv) == 6 else "square"
        print(json.dumps(winnow_config(int(sys.argv[2]), int(sys.argv[3]), model, bars), indent=2, sort_keys=True))
    else:
        sys.exit("usage: scene.py winnow STRAWS SEED [local|restitution [square|round]]   (prints the winnow experiment JSON)")
