#!/usr/bin/env python3
"""MuJoCo reference benchmark for the hexcpg hexapod.

Builds the same hexapod as the rapier simulator as an in-memory MJCF model: the geometry,
masses, motor gains and time step are the simulator's defaults, read from the Rust
``EpisodeConfig`` (``hexcpg._core.default_config_json()``: body 0.50 x 0.30 x 0.08 m, 8 kg; six
3-DoF legs with coxa 0.08 m / femur 0.20 m / tibia 0.28 m, spherical feet of radius 0.02;
position servos kp 300, kv 3, +-30 N m; armature 0.03; 1/240 s timestep). It walks the model
with an open-loop tripod gait of the Rust tripod's step (``_core.gait_params("tripod")``) and
measures single-threaded physics throughput.

MuJoCo is timed through its C rollout (``mujoco.rollout``) with the gait's controls computed
beforehand, so no Python runs in the timed part; hexcpg is timed in the same run by
``hexcpg bench --threads 1`` (CPG, IK, sensing and physics per step; its profile gives the
physics alone too). Both robots have the same contacts: feet and body meet the ground, the
tibias (capsules) meet obstacles only, of which this flat scene has none. The older figure, a
Python loop of ``mj_step`` with the targets computed per step, is kept in the JSON.

At equal accuracy (``--equal-accuracy docs/data/rate_settings.json``), each engine also runs at
its fastest setting that holds the walking checks: hexcpg at the cheapest setting of
scripts/rate_settings.py's grid that passes ``hexcpg walking``, MuJoCo at the lowest of
``--mujoco-rates`` where its walk passes the flat tripod check (the one check of the battery
this model plays; its joints are exact, so it has no joint error), timed in ``--rounds``
interleaved rounds (simulated seconds per wall second; the median ratio is the figure).

Usage:
    .venv/bin/python scripts/mujoco_compare.py [--seconds 20] [--json] [--compare target/release/hexcpg]
        [--equal-accuracy docs/data/rate_settings.json --rounds 5]
"""

import argparse
import json
import math
import pathlib
import subprocess
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout as mujoco_rollout

from hexcpg import _core

# ---- geometry (m, kg): the simulator's defaults -------------------------------
_CFG = json.loads(_core.default_config_json())
_GEO = _CFG["geometry"]
BODY_SIZE = tuple(_GEO["body_size"])
BODY_MASS = _GEO["body_mass"]
SPAWN_Z = 0.22
COXA, FEMUR, TIBIA = (_GEO["leg"][k] for k in ("coxa", "femur", "tibia"))
FOOT_R = _GEO["foot_radius"]
LINK_MASS = _GEO["link_mass"]
ARMATURE = _GEO["link_inertia"]
KP, KV, FMAX = _GEO["kp"], _GEO["kd"], _GEO["max_torque"]
#: MuJoCo's model's step: 240 Hz, ``HexCPG-v0``'s physics rate (``SAME_RATE``; hexcpg's default is
#: lower, so the rate is named here, not read from the default config).
DT = 1.0 / 240.0

STANCE_OUT = _GEO["neutral_reach"]  # foot distance from the hip (coxa axis), horizontally
STANCE_DOWN = _GEO["stand_height"]  # foot centre below the hip plane

# name, hip x, hip y (leg order); right legs point along -y, left legs along +y
LEGS = [(name, hx, hy) for name, (hx, hy) in zip(("RF", "RM", "RH", "LH", "LM", "LF"), _GEO["hips"])]
TRIPOD_A = {"RF", "RH", "LM"}

DEFAULT_HEXCPG = pathlib.Path(__file__).resolve().parents[1] / "target" / "release" / "hexcpg"

# ---- gait: the tripod's step at the CPG's gait frequency -----------------------
_TRIPOD = _core.gait_params("tripod")
GAIT_HZ = _CFG["cpg"]["f_gait"]
STEP_A = float(_TRIPOD[0])  # fore/aft semi-axis of the foot ellipse
STEP_B = float(_TRIPOD[6])  # step height


def side(y):
    return 1.0 if y > 0 else -1.0


# Contact bits (MuJoCo collides a pair when contype & conaffinity match either way): the
# ground plane is bit 0, obstacles would be bit 1; feet and body meet both, the tibias only
# obstacles, as in the simulator (robot.geometry.leg_colliders = tibias).
GROUND_BIT, OBSTACLE_BIT = 1, 2
# The tibia's collision capsule: radius and gap to the foot's centre (robot.geometry.link_radius
# and robot.rs's TIBIA_CAPSULE_GAP).
LINK_R, TIBIA_GAP = 0.015, 0.05


def leg_xml(name, hx, hy):
    """One leg. Its frame is yawed so local +x points outward; the pitch
    hinges use axis -y so a positive angle raises the link."""
    yaw = 90 * side(hy)
    lk = f'mass="{LINK_MASS}" size="0.02" contype="0" conaffinity="0"'
    pitch = 'axis="0 -1 0"'
    both = GROUND_BIT | OBSTACLE_BIT
    return f"""
      <body name="{name}_coxa" pos="{hx} {hy} 0" euler="0 0 {yaw}">
        <joint name="{name}_yaw" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 {COXA} 0 0" {lk}/>
        <body name="{name}_femur" pos="{COXA} 0 0">
          <joint name="{name}_hip" {pitch}/>
          <geom type="capsule" fromto="0 0 0 {FEMUR} 0 0" {lk}/>
          <body name="{name}_tibia" pos="{FEMUR} 0 0">
            <joint name="{name}_knee" {pitch}/>
            <geom type="capsule" fromto="0 0 0 {TIBIA} 0 0" {lk}/>
            <geom name="{name}_shin" type="capsule" fromto="0 0 0 {TIBIA - TIBIA_GAP} 0 0"
                  size="{LINK_R}" mass="0" friction="0.5 0.005 0.0001"
                  contype="0" conaffinity="{OBSTACLE_BIT}"/>
            <geom name="{name}_foot" type="sphere" pos="{TIBIA} 0 0"
                  size="{FOOT_R}" mass="0.01" friction="1 0.005 0.0001"
                  contype="0" conaffinity="{both}"/>
          </body>
        </body>
      </body>"""


def build_mjcf(dt=None):
    dt = DT if dt is None else dt
    hx, hy, hz = (s / 2 for s in BODY_SIZE)
    legs = "".join(leg_xml(*leg) for leg in LEGS)
    acts = "".join(
        f'\n    <position joint="{n}_{j}" kp="{KP}" kv="{KV}" '
        f'forcelimited="true" forcerange="-{FMAX} {FMAX}"/>'
        for n, _, _ in LEGS for j in ("yaw", "hip", "knee"))
    return f"""
<mujoco model="hexcpg_hexapod">
  <option timestep="{dt}" integrator="implicitfast"/>
  <default><joint type="hinge" armature="{ARMATURE}"/></default>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" friction="1 0.005 0.0001"
          contype="{GROUND_BIT}" conaffinity="{GROUND_BIT}"/>
    <body name="body" pos="0 0 {SPAWN_Z}">
      <freejoint/>
      <geom type="box" size="{hx} {hy} {hz}" mass="{BODY_MASS}"
            contype="0" conaffinity="{GROUND_BIT | OBSTACLE_BIT}"/>{legs}
    </body>
  </worldbody>
  <actuator>{acts}
  </actuator>
</mujoco>"""


def leg_ik(fx, fy, fz, sy):
    """Foot position relative to the hip, in the body frame -> (yaw, hip, knee).
    Closed-form 2-link IK in the leg plane, knee up."""
    # body frame -> leg frame (local x outward); leg frame is yawed by sy*90deg
    lx, ly = sy * fy, -sy * fx
    yaw = math.atan2(ly, lx)
    r = math.hypot(lx, ly) - COXA
    d2 = r * r + fz * fz
    c = (d2 - FEMUR ** 2 - TIBIA ** 2) / (2 * FEMUR * TIBIA)
    bend = math.acos(max(-1.0, min(1.0, c)))          # |knee angle|
    hip = math.atan2(fz, r) + math.atan2(TIBIA * math.sin(bend),
                                         FEMUR + TIBIA * math.cos(bend))
    return yaw, hip, -bend


def gait_targets(t, out):
    """Tripod gait: the two tripods move in antiphase along an ellipse-ish
    path; stance sweeps the foot backwards, swing lifts it forwards."""
    for i, (name, _, hy) in enumerate(LEGS):
        th = 2 * math.pi * GAIT_HZ * t + (0.0 if name in TRIPOD_A else math.pi)
        fx = STEP_A * math.cos(th)
        fz = -STANCE_DOWN + max(0.0, -STEP_B * math.sin(th))
        out[3 * i:3 * i + 3] = leg_ik(fx, side(hy) * STANCE_OUT, fz, side(hy))
    return out


def standing(model):
    """MjData at the standing pose (the gait at t = 0 has every foot on the ground)."""
    data = mujoco.MjData(model)
    ctrl = gait_targets(0.0, np.zeros(model.nu))
    data.qpos[7:] = ctrl
    data.ctrl[:] = ctrl
    mujoco.mj_forward(model, data)
    return data


def walked(data, start_xy):
    """Distance figures of a run ending in `data`."""
    return {
        "distance_m": float(np.linalg.norm(data.qpos[:2] - start_xy)),
        "forward_m": float(data.qpos[0] - start_xy[0]),
        "final_body_z": float(data.qpos[2]),
    }


def run_rollout(seconds, repeats, rate_hz=None):
    """MuJoCo's C rollout of the whole walk at `rate_hz` (default the simulator's), the controls
    precomputed: steps/s of the fastest of `repeats` (nothing but MuJoCo's C code in the timed
    call), and the walk's fall figures over every step (lowest body height, largest tilt)."""
    dt = DT if rate_hz is None else 1.0 / rate_hz
    model = mujoco.MjModel.from_xml_string(build_mjcf(dt))
    data = standing(model)
    start_xy = data.qpos[:2].copy()
    steps = int(round(seconds / dt))
    control = np.zeros((1, steps, model.nu))
    buf = np.zeros(model.nu)
    for k in range(steps):
        control[0, k] = gait_targets(k * dt, buf)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros((1, mujoco.mj_stateSize(model, spec)))
    mujoco.mj_getState(model, data, state0[0], spec)
    states = np.zeros((1, steps, state0.shape[1]))
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        mujoco_rollout.rollout(model, data, state0, control, state=states)
        best = min(best, time.perf_counter() - t0)
    mujoco.mj_setState(model, data, states[0, -1], spec)
    qpos = states[0, :, 1:1 + model.nq]  # the state's layout: time, then qpos
    w, x, y, z = (qpos[:, 3 + i] for i in range(4))
    tilt = np.degrees(np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0)))  # body z from vertical
    return {"rollout_steps_per_s": steps / best, "rate_hz": 1.0 / dt, "sim_seconds_per_wall_second": seconds / best,
            "min_body_z": float(qpos[:, 2].min()), "max_tilt_deg": float(tilt.max()),
            "lateral_m": float(data.qpos[1] - start_xy[1]), **walked(data, start_xy)}


# The flat tripod check of the walking battery (`hexcpg walking`'s
# tripod_walks_straight_on_flat_ground: 20 s, no fall, >= 4 m, lateral drift within 0.75 m), the
# one check of the battery this MuJoCo model plays (its own open-loop tripod on flat ground). A
# fall: the body tilted beyond the episode's fall_tilt_deg or down on the ground.
FALL_TILT_DEG = _CFG["fall_tilt_deg"]
BODY_DOWN_Z = BODY_SIZE[2] / 2 + 0.01


def flat_tripod_check(r):
    fell = r["max_tilt_deg"] > FALL_TILT_DEG or r["min_body_z"] < BODY_DOWN_Z
    return {"fell": fell, "passed": (not fell) and r["distance_m"] >= 4.0 and abs(r["lateral_m"]) <= 0.75}


def hexcpg_bench(exe, seconds, repeats, setting=None):
    """`hexcpg bench --threads 1` at a physics setting {rate_hz, solver_iterations, ...}."""
    extra = []
    for k, v in (setting or {}).items():
        extra += [f"--{k.replace('_', '-')}", f"{v:g}" if isinstance(v, float) else str(v)]
    out = subprocess.run([exe, "bench", "--seconds", str(seconds), "--threads", "1", "--envs", "1",
                          "--repeats", str(repeats), "--json", *extra],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


#: The same-rate setting: MuJoCo's model steps at 240 Hz, ``HexCPG-v0``'s physics (240 Hz, 1
#: iteration of 4 PGS passes, 1 stabilization pass), named so because hexcpg's default changed.
SAME_RATE = {"rate_hz": 240.0, "solver_iterations": 1, "pgs_iterations": 4, "stabilization_iterations": 1}


def find_setting(rows, setting):
    """The row of `rows` (scripts/rate_settings.py's settings) with `setting`'s four fields, or None."""
    return next((r for r in rows if all(r[k] == setting[k] for k in SAME_RATE)), None)


def equal_accuracy(exe, settings_file, mujoco_rates, rounds, seconds, repeats, chosen=None):
    """Each engine at its fastest setting that holds the walking checks, interleaved rounds.

    hexcpg: the settings of `settings_file` (scripts/rate_settings.py's JSON: every setting's
    walking checks and instruction count) that pass the whole battery, the cheapest by
    instructions per simulated second, or `chosen` (a setting dict: the walking rates' choice,
    scripts/walking_rates.py); and 240 Hz 1 x 4 (``SAME_RATE``), for the same-rate ratio. MuJoCo: each of
    `mujoco_rates` checked once on the flat tripod check (its joints are exact, so the
    joint-error bound holds at every rate); its lowest passing rate is timed. Each round times
    hexcpg at the default and at its setting, MuJoCo at 240 Hz and at its rate, in turn."""
    rs = json.loads(pathlib.Path(settings_file).read_text())
    passing = [r for r in rs["settings"] if r["passed"]]
    if chosen is None:
        best = min(passing, key=lambda r: r["instructions_per_sim_second"])
    else:
        best = find_setting(rs["settings"], chosen)  # main() checked that it is there
    setting = {k: best[k] for k in SAME_RATE}
    # The same checks as MuJoCo's: the cheapest setting passing the flat tripod check and the bound.
    flat = rs.get("best_on_the_flat_check")
    flat_setting = {k: flat[k] for k in SAME_RATE} if flat else None
    checks = []
    for rate in sorted(mujoco_rates, reverse=True):
        r = run_rollout(seconds, 1, rate)
        checks.append({"rate_hz": rate, **flat_tripod_check(r), "distance_m": r["distance_m"],
                       "lateral_m": r["lateral_m"], "max_tilt_deg": r["max_tilt_deg"], "min_body_z": r["min_body_z"]})
    ok = [c["rate_hz"] for c in checks if c["passed"]]
    mj_rate = min(ok) if ok else DT ** -1
    out_rounds = []
    for i in range(rounds):
        hd = hexcpg_bench(exe, seconds, repeats, SAME_RATE)
        hb = hexcpg_bench(exe, seconds, repeats, setting)
        hf = hexcpg_bench(exe, seconds, repeats, flat_setting) if flat_setting else None
        m240 = run_rollout(seconds, repeats)
        mlow = run_rollout(seconds, repeats, mj_rate)
        row = {"hexcpg_default_sim_s_per_wall_s": hd["real_time_factor"],
               "hexcpg_best_sim_s_per_wall_s": hb["real_time_factor"],
               "mujoco_default_sim_s_per_wall_s": m240["sim_seconds_per_wall_second"],
               "mujoco_lowest_rate_sim_s_per_wall_s": mlow["sim_seconds_per_wall_second"]}
        row["same_rate_ratio"] = row["hexcpg_default_sim_s_per_wall_s"] / row["mujoco_default_sim_s_per_wall_s"]
        row["equal_accuracy_ratio"] = (row["hexcpg_best_sim_s_per_wall_s"]
                                       / row["mujoco_lowest_rate_sim_s_per_wall_s"])
        row["hexcpg_best_only_ratio"] = (row["hexcpg_best_sim_s_per_wall_s"]
                                         / row["mujoco_default_sim_s_per_wall_s"])
        if hf is not None:
            row["hexcpg_flat_check_sim_s_per_wall_s"] = hf["real_time_factor"]
            row["same_checks_ratio"] = (row["hexcpg_flat_check_sim_s_per_wall_s"]
                                        / row["mujoco_lowest_rate_sim_s_per_wall_s"])
        print(f"round {i + 1}: hexcpg {row['hexcpg_default_sim_s_per_wall_s']:.0f} / "
              f"{row['hexcpg_best_sim_s_per_wall_s']:.0f} sim s per wall s, MuJoCo "
              f"{row['mujoco_default_sim_s_per_wall_s']:.0f} / {row['mujoco_lowest_rate_sim_s_per_wall_s']:.0f}: "
              f"same rate {row['same_rate_ratio']:.2f}x, equal accuracy {row['equal_accuracy_ratio']:.2f}x"
              + (f", on MuJoCo's checks {row['same_checks_ratio']:.2f}x" if hf is not None else ""),
              file=sys.stderr, flush=True)
        out_rounds.append(row)
    med = {k: float(np.median([r[k] for r in out_rounds])) for k in out_rounds[0]}
    return {"hexcpg_flat_check_setting": flat_setting and {
                **flat_setting, "instructions_per_sim_second": flat["instructions_per_sim_second"]},
            "hexcpg_setting": {**setting, "worst_joint_error_mm": best["worst_joint_error_mm"],
                               "instructions_per_sim_second": best["instructions_per_sim_second"],
                               "default_instructions_per_sim_second": rs["settings"][0]["instructions_per_sim_second"]},
            "hexcpg_settings_file": str(settings_file), "mujoco_rate_checks": checks, "mujoco_rate_hz": mj_rate,
            "mujoco_check": "the flat tripod check (20 s, no fall, >= 4 m, lateral drift within 0.75 m) on its own tripod",
            "rounds": out_rounds, "median": med, "seconds": seconds, "repeats": repeats}


def run(seconds):
    """The older figure: a Python loop computing the targets and calling mj_step every step."""
    model = mujoco.MjModel.from_xml_string(build_mjcf())
    data = standing(model)
    ctrl = np.zeros(model.nu)
    start_xy = data.qpos[:2].copy()

    steps = int(round(seconds / DT))
    step_only = 0.0
    clock = time.perf_counter
    t0 = clock()
    for k in range(steps):
        data.ctrl[:] = gait_targets(k * DT, ctrl)
        ts = clock()
        mujoco.mj_step(model, data)
        step_only += clock() - ts
    wall = clock() - t0

    sim = steps * DT
    return {
        "engine": "mujoco",
        "mujoco_version": mujoco.__version__,
        "physics_steps_per_s": steps / wall,
        "mj_step_only_steps_per_s": steps / step_only,
        "real_time_factor": sim / wall,
        **walked(data, start_xy),
        "sim_seconds": sim,
        "physics_steps": steps,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0,
                    help="simulated seconds to run (default 20)")
    ap.add_argument("--json", action="store_true",
                    help="print one JSON object instead of a summary")
    ap.add_argument("--repeats", type=int, default=3,
                    help="runs; the fastest is reported (default 3)")
    ap.add_argument("--compare", metavar="HEXCPG", default=str(DEFAULT_HEXCPG),
                    help="the hexcpg binary whose `bench --threads 1` runs in the same run for "
                         "the ratio (default: target/release/hexcpg); 'none' for MuJoCo alone")
    ap.add_argument("--equal-accuracy", metavar="RATE_SETTINGS_JSON",
                    help="also compare each engine at its fastest setting that holds the walking checks "
                         "(scripts/rate_settings.py's JSON for hexcpg), in --rounds interleaved rounds")
    ap.add_argument("--hexcpg-setting", metavar="RATE:ITERATIONS:PGS:STABILIZATION",
                    help="hexcpg's setting at equal accuracy (default: the file's cheapest passing one; the walking "
                         "rates' choice, scripts/walking_rates.py, is the default physics)")
    ap.add_argument("--rounds", type=int, default=5, help="rounds of --equal-accuracy (default 5)")
    ap.add_argument("--mujoco-rates", default="240,200,160,120,100,80,60,50,40",
                    help="MuJoCo's rates checked by --equal-accuracy (Hz)")
    args = ap.parse_args()
    repeats = max(1, args.repeats)
    chosen = None
    if args.hexcpg_setting:
        sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
        from rate_sweep import parse_setting

        chosen = parse_setting(args.hexcpg_setting, "--hexcpg-setting")
        if not args.equal_accuracy:
            print("error: --hexcpg-setting needs --equal-accuracy (the settings file it is looked up in)", file=sys.stderr)
            sys.exit(2)
        listed = json.loads(pathlib.Path(args.equal_accuracy).read_text())["settings"]
        if find_setting(listed, chosen) is None:
            print(f"error: --hexcpg-setting {args.hexcpg_setting}: not among the settings of --equal-accuracy "
                  f"{args.equal_accuracy} (it needs that file's instruction count and joint error)", file=sys.stderr)
            sys.exit(2)
    runs = [run(args.seconds) for _ in range(repeats)]
    res = max(runs, key=lambda r: r["physics_steps_per_s"])
    res["mj_step_only_steps_per_s"] = max(r["mj_step_only_steps_per_s"] for r in runs)
    roll = run_rollout(args.seconds, repeats)
    res["rollout_steps_per_s"] = roll["rollout_steps_per_s"]
    res["rollout_distance_m"] = roll["distance_m"]
    if args.compare != "none":
        rap = hexcpg_bench(args.compare, args.seconds, repeats, SAME_RATE)
        res["rapier_physics_steps_per_s"] = rap["physics_steps_per_s"]
        res["rapier_over_mujoco"] = rap["physics_steps_per_s"] / res["physics_steps_per_s"]
        res["rapier_over_mj_step_only"] = rap["physics_steps_per_s"] / res["mj_step_only_steps_per_s"]
        res["rapier_over_rollout"] = rap["physics_steps_per_s"] / res["rollout_steps_per_s"]
        if "profile" in rap:
            # rapier's steps alone: the bench's physics time per simulated second.
            res["rapier_physics_only_steps_per_s"] = rap["rate_hz"] * 1e3 / rap["profile"]["physics_ms"]
            res["rapier_physics_only_over_rollout"] = (res["rapier_physics_only_steps_per_s"]
                                                       / res["rollout_steps_per_s"])
        res["rapier_distance_m"] = rap["distance_m"]
        if args.equal_accuracy:
            res["equal_accuracy"] = equal_accuracy(args.compare, args.equal_accuracy,
                                                   [float(r) for r in args.mujoco_rates.split(",")],
                                                   max(1, args.rounds), args.seconds, repeats, chosen)
    if args.json:
        print(json.dumps(res))
        return
    print(f"MuJoCo {res['mujoco_version']} hexapod, tripod gait, 1 thread, "
          f"{res['sim_seconds']:.1f} s ({res['physics_steps']} steps of {DT * 1000:.3f} ms)")
    print(f"  MuJoCo C rollout, controls precomputed  {res['rollout_steps_per_s']:8.0f} steps/s "
          f"(walked {res['rollout_distance_m']:.2f} m)")
    if "rapier_over_rollout" in res:
        print(f"  hexcpg bench, 1 thread                  {res['rapier_physics_steps_per_s']:8.0f} steps/s "
              f"(walked {res['rapier_distance_m']:.2f} m)")
        print(f"  ratio hexcpg / MuJoCo                   {res['rapier_over_rollout']:8.2f}x")
        if "rapier_physics_only_steps_per_s" in res:
            print(f"  hexcpg physics alone (bench profile)    "
                  f"{res['rapier_physics_only_steps_per_s']:8.0f} steps/s = "
                  f"{res['rapier_physics_only_over_rollout']:.2f}x MuJoCo's rollout")
    if "equal_accuracy" in res:
        ea = res["equal_accuracy"]
        hs = ea["hexcpg_setting"]
        print(f"  at equal accuracy (median of {len(ea['rounds'])} rounds): hexcpg at {hs['rate_hz']:g} Hz "
              f"({hs['solver_iterations']}x{hs['pgs_iterations']} PGS) "
              f"{ea['median']['hexcpg_best_sim_s_per_wall_s']:.0f} sim s per wall s, MuJoCo at "
              f"{ea['mujoco_rate_hz']:g} Hz {ea['median']['mujoco_lowest_rate_sim_s_per_wall_s']:.0f}: "
              f"{ea['median']['equal_accuracy_ratio']:.2f}x (same rate {ea['median']['same_rate_ratio']:.2f}x)")
    print(f"  older figure: Python loop of mj_step    {res['physics_steps_per_s']:8.0f} steps/s "
          f"(mj_step alone {res['mj_step_only_steps_per_s']:.0f})")


if __name__ == "__main__":
    main()
