#!/usr/bin/env python3
"""Runs a peer DEM code (LIGGGHTS or LAMMPS) on a `peer_scene.json` sphere scene.

    run_peer.py --code liggghts|lammps --scene peer_scene.json --out DIR
                [--time-step-divisor K]
    run_peer.py --case dense --code liggghts|lammps --scene dense_scene.json --out DIR

The default case `settle` is the block of spheres settling on the floor; the
case `dense` is the settled pile in a cylinder, timed over `timed_steps`
after `warmup_steps` (see run_dense below and README.md).

Writes into DIR: the input deck (`<code>_settle.in`), the initial positions
(`<code>_initial.data`), the code's log (`log.<code>`), and
  final.csv    x_m,y_m,z_m,radius_m,vx_mps,vy_mps,vz_mps, one row per sphere
               still in the box at the end
  energy.csv   time_s,kinetic_j,potential_j every sample_steps steps
  result.json  code, version, wall_s, steps, spheres, sphere_steps_per_s, ...
Every output file is written under a temporary name and renamed; result.json
comes last, so it exists only when the run succeeded.

Exit codes: 0 ok, 2 bad arguments or scene, 3 the peer code is not
installed, 4 the peer code failed. Python 3 standard library only.
"""

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
INSTALL_HINT = "bash bench/peers/install-peers.sh"

CODES = {
    "liggghts": {"binary": "liggghts", "package": "liggghts",
                 "template": "liggghts_settle.in.template",
                 "dense_template": "liggghts_dense.in.template"},
    "lammps": {"binary": "lmp", "package": "lammps",
               "template": "lammps_settle.in.template",
               "dense_template": "lammps_dense.in.template"},
}

# LAMMPS 2022-01-06 `fix wall/gran granular hertz/material E e nu` computes the
# wall's effective modulus as E / (2 (1 - nu)) instead of E / (2 (1 - nu^2))
# (the pair style does it right); we pass E / (1 + nu) so the floor gets
# E* = E / (2 (1 - nu^2)). Measured with a sphere resting on the floor, see
# README.md.
LAMMPS_WALL_E_BUG = True

LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


class Fail(Exception):
    def __init__(self, code, msg):
        super().__init__(msg)
        self.code = code


def die(code, msg):
    raise Fail(code, msg)


# ---------------------------------------------------------------- scene ----

REQUIRED = ["spheres_m", "radius_m", "density_kg_per_m3", "youngs_modulus_pa",
            "poisson_ratio", "restitution", "friction",
            "tangential_viscosity_ns_per_m", "time_step_s", "steps",
            "sample_steps", "gravity_mps2", "box_min_m", "box_max_m"]


DENSE_REQUIRED = ["spheres_m", "radius_m", "density_kg_per_m3", "youngs_modulus_pa",
                  "poisson_ratio", "restitution", "friction", "time_step_s",
                  "warmup_steps", "timed_steps", "gravity_mps2", "box_min_m",
                  "box_max_m", "cylinder_radius_m"]


def load_scene(path, required=None):
    required = REQUIRED if required is None else required
    try:
        with open(path) as f:
            s = json.load(f)
    except (OSError, ValueError) as e:
        die(2, f"cannot read scene {path}: {e}")
    missing = [k for k in required if k not in s]
    if missing:
        die(2, f"scene {path} lacks {', '.join(missing)}")
    n = len(s["spheres_m"])
    if n == 0:
        die(2, "scene has no spheres")
    vel = s.get("velocities_mps")
    if vel is not None and len(vel) != n:
        die(2, f"velocities_mps has {len(vel)} entries, spheres_m {n}")
    if required is REQUIRED and (int(s["steps"]) < 1 or int(s["sample_steps"]) < 1):
        die(2, "steps and sample_steps must be >= 1")
    if required is DENSE_REQUIRED and (int(s["warmup_steps"]) < 1 or int(s["timed_steps"]) < 1):
        die(2, "warmup_steps and timed_steps must be >= 1")
    lo, hi = s["box_min_m"], s["box_max_m"]
    for i, p in enumerate(s["spheres_m"]):
        if not all(lo[d] < p[d] < hi[d] for d in range(3)):
            die(2, f"sphere {i} at {p} is outside the box")
    return s


# ----------------------------------------------------------- model maths ---

def tsuji_alpha(e):
    """LAMMPS' (and Tsuji et al.'s) fit alpha(e) for `damping tsuji`."""
    return (1.2728 - 4.2783 * e + 11.087 * e ** 2 - 22.348 * e ** 3
            + 27.467 * e ** 4 - 18.022 * e ** 5 + 4.8218 * e ** 6)


def tsuji_inverse(alpha):
    """The e in [0, 1] with tsuji_alpha(e) = alpha (alpha decreases with e)."""
    lo, hi = 0.0, 1.0
    if alpha >= tsuji_alpha(lo):
        return lo
    if alpha <= tsuji_alpha(hi):
        return hi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if tsuji_alpha(mid) > alpha:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def derived(s, calibrate=True):
    """Effective constants of our model and the peer parameters derived from them."""
    R = float(s["radius_m"])
    rho = float(s["density_kg_per_m3"])
    E = float(s["youngs_modulus_pa"])
    nu = float(s["poisson_ratio"])
    e = float(s["restitution"])
    kt = float(s.get("tangential_viscosity_ns_per_m", 0.0))
    g = math.sqrt(sum(float(c) ** 2 for c in s["gravity_mps2"]))
    m = rho * 4.0 / 3.0 * math.pi * R ** 3
    Estar = E / (2.0 * (1.0 - nu * nu))
    Gstar = E / (4.0 * (2.0 - nu) * (1.0 + nu))
    # Reference overlap: Hertz overlap that carries one sphere's weight
    # (standard gravity when the scene has none).
    w = m * (g if g > 0 else 9.81)
    out = {"mass_kg": m, "g": g, "Estar": Estar, "Gstar": Gstar}
    lne = math.log(e) if e > 0 else -1e300
    beta = lne / math.sqrt(lne * lne + math.pi ** 2)
    # LAMMPS damping tsuji: eta = alpha(e_in) sqrt(m* 4/3 E* a). Its alpha(e)
    # polynomial does not give e for a Hertz contact (e_in = 0.5 rebounds at
    # 0.616). A Hertz contact with that damping rebounds at exactly e when
    # alpha = sqrt(5) |beta(e)| (the form LIGGGHTS uses), so by default we pass
    # the e_in whose alpha(e_in) is that value.
    if calibrate:
        e_in = tsuji_inverse(math.sqrt(5.0) * abs(beta))
    else:
        e_in = e
    alpha = tsuji_alpha(e_in)
    out["lammps_e_in"] = e_in
    out["lammps_alpha"] = alpha
    for name, Rs, ms in (("pair", R / 2.0, m / 2.0), ("wall", R, m)):
        d = (w / (4.0 / 3.0 * Estar * math.sqrt(Rs))) ** (2.0 / 3.0)
        a = math.sqrt(Rs * d)
        eta_lammps = alpha * math.sqrt(ms * 4.0 / 3.0 * Estar * a)
        out[f"delta_ref_{name}"] = d
        out[f"xgt_{name}"] = kt / eta_lammps if eta_lammps > 0 else 0.0
        # LIGGGHTS hertz: gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*), S_t = 8 G* a
        out[f"liggghts_gammat_{name}"] = -2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(8.0 * Gstar * a * ms)
    return out


# ---------------------------------------------------------------- files ----

def atomic_write(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def fmt(x):
    return repr(float(x))


def write_data(path, s, title):
    lo, hi = s["box_min_m"], s["box_max_m"]
    d = 2.0 * float(s["radius_m"])
    rho = float(s["density_kg_per_m3"])
    pts = s["spheres_m"]
    lines = [f"{title}", "", f"{len(pts)} atoms", "1 atom types", ""]
    for k, ax in enumerate("xyz"):
        lines.append(f"{fmt(lo[k])} {fmt(hi[k])} {ax}lo {ax}hi")
    lines += ["", "Atoms", ""]
    for i, p in enumerate(pts):
        lines.append(f"{i + 1} 1 {fmt(d)} {fmt(rho)} {fmt(p[0])} {fmt(p[1])} {fmt(p[2])}")
    vel = s.get("velocities_mps")
    if vel is not None:
        lines += ["", "Velocities", ""]
        for i, v in enumerate(vel):
            lines.append(f"{i + 1} {fmt(v[0])} {fmt(v[1])} {fmt(v[2])} 0 0 0")
    atomic_write(path, "\n".join(lines) + "\n")


def make_deck(code, s, K, names, dv):
    with open(os.path.join(HERE, CODES[code]["template"])) as f:
        deck = f.read()
    R = float(s["radius_m"])
    dt = float(s["time_step_s"]) / K
    steps = int(s["steps"]) * K
    sample = int(s["sample_steps"]) * K
    gvec = [float(c) for c in s["gravity_mps2"]]
    g = dv["g"]
    if g > 0:
        gline = (f"fix             grav all gravity {fmt(g)} vector "
                 f"{fmt(gvec[0] / g)} {fmt(gvec[1] / g)} {fmt(gvec[2] / g)}")
    else:
        gline = "# no gravity in this scene"
    E = float(s["youngs_modulus_pa"])
    nu = float(s["poisson_ratio"])
    e_wall = E / (1.0 + nu) if LAMMPS_WALL_E_BUG else E
    sub = {
        "SCENE": names["scene"], "DATA": names["data"],
        "SKIN": fmt(0.2 * R), "BINSIZE": fmt(2.2 * R), "YOUNG": fmt(E), "YOUNG_WALL": fmt(e_wall),
        "POISSON": fmt(nu), "RESTITUTION": fmt(s["restitution"]),
        "RESTITUTION_IN": "%.10g" % dv["lammps_e_in"],
        "FRICTION": fmt(s["friction"]), "KT": fmt(s["tangential_viscosity_ns_per_m"]),
        "XGT_PAIR": "%.6g" % dv["xgt_pair"], "XGT_WALL": "%.6g" % dv["xgt_wall"],
        "FLOOR_Z": fmt(s["box_min_m"][2]), "DT": fmt(dt), "GRAVITY_LINE": gline,
        "G": fmt(g), "SAMPLE": str(sample), "ENERGY_RAW": names["energy_raw"],
        "THERMO": str(max(sample, steps // 20)), "STEPS": str(steps),
        "FINAL_DUMP": names["final_dump"],
    }
    for k, v in sub.items():
        deck = deck.replace(f"@{k}@", v)
    left = re.findall(r"@[A-Z_]+@", deck)
    if left:
        die(2, f"template {CODES[code]['template']} has unfilled {left}")
    return deck, dt, steps, sample


def contact_model(code, s, dv):
    skin = 0.2 * float(s["radius_m"])
    if code == "liggghts":
        return ("LIGGGHTS pair_style gran model hertz tangential no_history + fix wall/gran model hertz "
                "tangential no_history primitive zplane; property/global youngsModulus=%g poissonsRatio=%g "
                "coefficientRestitution=%g coefficientFriction=%g; normal damping gamma_n=-2 sqrt(5/6) beta(e) "
                "sqrt(S_n m*), S_n=2 E* a (rebounds a Hertz collision at e); tangential viscosity is LIGGGHTS' own "
                "gamma_t=-2 sqrt(5/6) beta sqrt(8 G* a m*) (%.3g N s/m pair, %.3g wall at the weight overlap) "
                "instead of %g, capped by mu F_n; nve/sphere; skin %.3g m, delay 0, binsize 2R+skin"
                % (float(s["youngs_modulus_pa"]), float(s["poisson_ratio"]), float(s["restitution"]),
                   float(s["friction"]), dv["liggghts_gammat_pair"], dv["liggghts_gammat_wall"],
                   float(s["tangential_viscosity_ns_per_m"]), skin))
    cal = ("e_in=%.4g chosen so alpha(e_in)=sqrt(5)|beta(e)|, which rebounds a Hertz collision at e=%g"
           % (dv["lammps_e_in"], float(s["restitution"])) if dv["lammps_e_in"] != float(s["restitution"])
           else "e_in=e uncalibrated (--raw-tsuji; rebound is not e)")
    return ("LAMMPS pair_style granular hertz/material %g %.4g %g damping tsuji tangential linear_nohistory "
            "%.4g %g + fix wall/gran granular (same, E passed as E/(1+nu) to undo the wall's E/(2(1-nu)), "
            "x_gamma_t %.4g) zplane; tsuji eta=alpha(e_in) sqrt(m* 4/3 E* a) with %s; tangential "
            "viscosity x_gamma_t*eta_n equals %g N s/m only at the weight overlap, capped by mu |F_n|; "
            "nve/sphere; skin %.3g m, delay 0, binsize 2R+skin"
            % (float(s["youngs_modulus_pa"]), dv["lammps_e_in"], float(s["poisson_ratio"]),
               dv["xgt_pair"], float(s["friction"]), dv["xgt_wall"], cal,
               float(s["tangential_viscosity_ns_per_m"]), skin))


# -------------------------------------------------------------- parsing ----

def read_last_dump_frame(path):
    with open(path) as f:
        lines = f.read().splitlines()
    starts = [i for i, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP")]
    if not starts:
        die(4, f"{path} holds no dump frame")
    fr = lines[starts[-1]:]
    step = int(fr[1])
    n = int(fr[3])
    hdr = next(i for i, l in enumerate(fr) if l.startswith("ITEM: ATOMS"))
    cols = fr[hdr].split()[2:]
    rows = [dict(zip(cols, l.split())) for l in fr[hdr + 1:hdr + 1 + n]]
    return step, rows


def read_energy(path, dt):
    out = []
    with open(path) as f:
        for l in f:
            p = l.split()
            if len(p) != 3 or not re.match(r"^-?\d", p[0]):
                continue
            out.append((int(float(p[0])), float(p[1]), float(p[2])))
    return [(st * dt, ke, pe) for st, ke, pe in out]


def code_version(code, log_text):
    first = log_text.splitlines()[0] if log_text else ""
    m = re.search(r"\((Version [^,]+)", first) if code == "liggghts" else re.search(r"LAMMPS \(([^)]+)\)", first)
    v = m.group(1) if m else first.strip()
    try:
        pkg = subprocess.run(["dpkg-query", "-W", "-f=${Version}", CODES[code]["package"]],
                             capture_output=True, text=True).stdout.strip()
    except OSError:
        pkg = ""
    return f"{v} (Debian {CODES[code]['package']} {pkg})" if pkg else v


def initial_energy(s, dv):
    m, g = dv["mass_kg"], dv["g"]
    vel = s.get("velocities_mps") or []
    ke = sum(0.5 * m * (v[0] ** 2 + v[1] ** 2 + v[2] ** 2) for v in vel)
    pe = sum(m * g * p[2] for p in s["spheres_m"])
    return ke, pe


# ----------------------------------------------------------- dense case ---

def dense_params(s, dv):
    """Deck numbers of the dense case from the scene (see README.md)."""
    E = float(s["youngs_modulus_pa"])
    nu = float(s["poisson_ratio"])
    # LAMMPS mindlin: F_t = k_t a xi with k_t = 8 G* (the same spring as
    # LIGGGHTS' and ours); its dashpot is x_gamma_t eta_n, and
    # sqrt(4 G* / E*) = sqrt(S_t / S_n) makes it LIGGGHTS' (and our) gamma_t.
    return {"kt": 8.0 * dv["Gstar"], "xgt": math.sqrt(4.0 * dv["Gstar"] / dv["Estar"]),
            "e_wall": E / (1.0 + nu) if LAMMPS_WALL_E_BUG else E}


def dense_contact_model(code, s, dv, dp):
    if code == "liggghts":
        return ("LIGGGHTS pair_style gran model hertz tangential history + fix wall/gran (same) primitive zplane and "
                "zcylinder R=%.6g; youngsModulus=%g poissonsRatio=%g coefficientRestitution=%g coefficientFriction=%g; "
                "gamma_n=-2 sqrt(5/6) beta(e) sqrt(2 E* a m*), history spring k_t=8 G* a (G*=%.4g Pa), "
                "gamma_t=-2 sqrt(5/6) beta sqrt(8 G* a m*), capped at mu F_n; nve/sphere; skin 0.2 R, binsize 2R+skin"
                % (float(s["cylinder_radius_m"]), float(s["youngs_modulus_pa"]), float(s["poisson_ratio"]),
                   float(s["restitution"]), float(s["friction"]), dv["Gstar"]))
    return ("LAMMPS pair_style granular hertz/material %g %.4g %g damping tsuji tangential mindlin %.6g %.4g %g + "
            "fix wall/gran granular (same, E passed as E/(1+nu)) zplane and zcylinder R=%.6g; e_in=%.4g so that "
            "alpha(e_in)=sqrt(5)|beta(e)| (rebounds at e=%g as LIGGGHTS); k_t=8 G*, x_gamma_t=sqrt(4 G*/E*) "
            "gives LIGGGHTS' gamma_t; capped at mu |F_n|; nve/sphere; skin 0.2 R, binsize 2R+skin"
            % (float(s["youngs_modulus_pa"]), dv["lammps_e_in"], float(s["poisson_ratio"]), dp["kt"], dp["xgt"],
               float(s["friction"]), float(s["cylinder_radius_m"]), dv["lammps_e_in"], float(s["restitution"])))


def write_positions_csv(path, rows, cols, header):
    lines = [header] + [",".join(repr(float(r[c])) for c in cols) for r in rows]
    atomic_write(path, "\n".join(lines) + "\n")


def run_dense(args):
    """The dense case: the deck reads the scene's settled pile (at rest, no
    contact history), dumps the positions it read at step 0, runs
    warmup_steps, then the timed warmup-free run of timed_steps, then dumps the
    final state (in a run 0, outside the timed loop)."""
    code = args.code
    binary = shutil.which(CODES[code]["binary"])
    if binary is None:
        die(3, f"{code}: '{CODES[code]['binary']}' is not installed (not on PATH); "
               f"install it with {INSTALL_HINT}")
    s = load_scene(args.scene, DENSE_REQUIRED)
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    result_path = os.path.join(out, "result.json")
    if os.path.exists(result_path):
        os.remove(result_path)
    names = {"scene": os.path.basename(args.scene), "data": f"{code}_initial.data",
             "deck": f"{code}_dense.in", "log": f"log.{code}",
             "initial_dump": f"{code}_initial.dump", "final_dump": f"{code}_final.dump"}
    for k in ("initial_dump", "final_dump", "log"):
        p = os.path.join(out, names[k])
        if os.path.exists(p):
            os.remove(p)
    dv = derived(s)
    dp = dense_params(s, dv)
    write_data(os.path.join(out, names["data"]), s, f"{s.get('name', 'dense pile')} for {code} (run_peer.py)")
    with open(os.path.join(HERE, CODES[code]["dense_template"])) as f:
        deck = f.read()
    R = float(s["radius_m"])
    W, T = int(s["warmup_steps"]), int(s["timed_steps"])
    g = dv["g"]
    gvec = [float(c) for c in s["gravity_mps2"]]
    gline = (f"fix             grav all gravity {fmt(g)} vector {fmt(gvec[0] / g)} {fmt(gvec[1] / g)} {fmt(gvec[2] / g)}"
             if g > 0 else "# no gravity in this scene")
    sub = {
        "SCENE": names["scene"], "DATA": names["data"], "SKIN": fmt(0.2 * R), "BINSIZE": fmt(2.2 * R),
        "YOUNG": fmt(s["youngs_modulus_pa"]), "YOUNG_WALL": fmt(dp["e_wall"]), "POISSON": fmt(s["poisson_ratio"]),
        "RESTITUTION": fmt(s["restitution"]), "RESTITUTION_IN": "%.10g" % dv["lammps_e_in"],
        "FRICTION": fmt(s["friction"]), "KT_MINDLIN": "%.10g" % dp["kt"], "XGT": "%.10g" % dp["xgt"],
        "CYL_R": fmt(s["cylinder_radius_m"]), "DT": fmt(s["time_step_s"]), "GRAVITY_LINE": gline,
        "WARMUP": str(W), "TIMED": str(T), "THERMO": str(W + T), "INITIAL_EVERY": str(10 * (W + T)),
        "INITIAL_DUMP": names["initial_dump"], "FINAL_DUMP": names["final_dump"],
    }
    for k, v in sub.items():
        deck = deck.replace(f"@{k}@", v)
    left = re.findall(r"@[A-Z_]+@", deck)
    if left:
        die(2, f"template {CODES[code]['dense_template']} has unfilled {left}")
    atomic_write(os.path.join(out, names["deck"]), deck)

    log_text, loops, elapsed = run_code(code, binary, out, names)
    # Three runs: the warm-up, the timed run, the run 0 that dumps the end state.
    if len(loops) != 3 or int(loops[0][2]) != W or int(loops[1][2]) != T:
        die(4, f"{code}: expected loops of {W}, {T} and 0 steps in {names['log']}, found "
               f"{[int(l[2]) for l in loops]}")
    wall_s, procs, nsteps, natoms = float(loops[1][0]), int(loops[1][1]), int(loops[1][2]), int(loops[1][3])
    if procs != 1:
        die(4, f"{code} ran on {procs} procs, expected 1")
    step0, initial = read_last_dump_frame(os.path.join(out, names["initial_dump"]))
    if step0 != 0 or len(initial) != len(s["spheres_m"]):
        die(4, f"{code}: initial dump is step {step0} with {len(initial)} spheres, expected step 0 "
               f"with {len(s['spheres_m'])}")
    write_positions_csv(os.path.join(out, "initial.csv"), initial, ("x", "y", "z"), "x_m,y_m,z_m")
    stepf, final = read_last_dump_frame(os.path.join(out, names["final_dump"]))
    if stepf != W + T:
        die(4, f"{code}: final dump is step {stepf}, expected {W + T}")
    write_positions_csv(os.path.join(out, "final.csv"), final, ("x", "y", "z", "vx", "vy", "vz"),
                        "x_m,y_m,z_m,vx_mps,vy_mps,vz_mps")
    result = timing_result(code, log_text, wall_s, nsteps, natoms, float(s["time_step_s"]),
                           dense_contact_model(code, s, dv, dp), names, len(s["spheres_m"]), len(final), elapsed)
    result.update({"case": "dense", "warmup_wall_s": float(loops[0][0]), "warmup_steps": W})
    atomic_write(result_path, json.dumps(result, indent=2) + "\n")
    return result


def timing_result(code, log_text, wall_s, nsteps, natoms, dt, model, names, initial, final, elapsed):
    """The result.json fields both cases share (app/bench_peers.h readPeerResult reads them)."""
    return {
        "code": code,
        "version": code_version(code, log_text),
        "wall_s": wall_s,
        "steps": nsteps,
        "spheres": natoms,
        "sphere_steps_per_s": nsteps * natoms / wall_s if wall_s > 0 else None,
        "threads": 1,
        "time_step_s": dt,
        "contact_model": model,
        "input": names["deck"],
        "log": names["log"],
        "initial_spheres": initial,
        "lost_spheres": initial - final,
        "process_wall_s": elapsed,
    }


def run_code(code, binary, out, names):
    """Runs the deck in `out` on 1 process, 1 thread; returns (log text,
    the log's "Loop time" lines as tuples, process wall time)."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [binary, "-in", names["deck"], "-log", names["log"], "-screen", "none"]
    if code == "lammps":
        cmd.append("-nocite")
    t0 = time.monotonic()
    proc = subprocess.run(cmd, cwd=out, env=env, capture_output=True, text=True)
    elapsed = time.monotonic() - t0
    log_path = os.path.join(out, names["log"])
    log_text = open(log_path, errors="replace").read() if os.path.exists(log_path) else ""
    loops = LOOP_RE.findall(log_text)
    if proc.returncode != 0 or not loops:
        tail = "\n".join((log_text + proc.stdout + proc.stderr).strip().splitlines()[-15:])
        die(4, f"{code} failed (exit {proc.returncode}) in {out}; last lines of its output:\n{tail}")
    return log_text, loops, elapsed


# ----------------------------------------------------------------- main ----

def run(args):
    code = args.code
    K = args.time_step_divisor
    if K < 1:
        die(2, "--time-step-divisor must be >= 1")
    binary = shutil.which(CODES[code]["binary"])
    if binary is None:
        die(3, f"{code}: '{CODES[code]['binary']}' is not installed (not on PATH); "
               f"install it with {INSTALL_HINT}")
    s = load_scene(args.scene)
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    result_path = os.path.join(out, "result.json")
    if os.path.exists(result_path):
        os.remove(result_path)  # never leave a stale result beside new files
    names = {"scene": os.path.basename(args.scene), "data": f"{code}_initial.data",
             "deck": f"{code}_settle.in", "log": f"log.{code}",
             "energy_raw": f"{code}_energy.txt", "final_dump": f"{code}_final.dump"}
    for k in ("energy_raw", "final_dump", "log"):
        p = os.path.join(out, names[k])
        if os.path.exists(p):
            os.remove(p)
    dv = derived(s, calibrate=not args.raw_tsuji)
    write_data(os.path.join(out, names["data"]), s, f"{s.get('name', 'scene')} for {code} (run_peer.py)")
    deck, dt, steps, sample = make_deck(code, s, K, names, dv)
    atomic_write(os.path.join(out, names["deck"]), deck)

    log_text, loops, elapsed = run_code(code, binary, out, names)
    wall_s, procs, nsteps, natoms = loops[-1]
    wall_s, nsteps, natoms = float(wall_s), int(nsteps), int(natoms)
    if int(procs) != 1 or nsteps != steps:
        die(4, f"{code} reports {nsteps} steps on {procs} procs, expected {steps} on 1")

    step, rows = read_last_dump_frame(os.path.join(out, names["final_dump"]))
    if step != steps:
        die(4, f"last dump frame is step {step}, expected {steps}")
    csv = ["x_m,y_m,z_m,radius_m,vx_mps,vy_mps,vz_mps"]
    for r in rows:
        csv.append(",".join(repr(float(r[c])) for c in ("x", "y", "z", "radius", "vx", "vy", "vz")))
    atomic_write(os.path.join(out, "final.csv"), "\n".join(csv) + "\n")

    energy = read_energy(os.path.join(out, names["energy_raw"]), dt)
    if not energy:
        die(4, f"{code} wrote no energy samples")
    if energy[0][0] > 0.0:
        # LIGGGHTS' fix print skips step 0; the initial state is the scene's.
        energy.insert(0, (0.0,) + initial_energy(s, dv))
    ecsv = ["time_s,kinetic_j,potential_j"] + [f"{t!r},{ke!r},{pe!r}" for t, ke, pe in energy]
    atomic_write(os.path.join(out, "energy.csv"), "\n".join(ecsv) + "\n")

    result = timing_result(code, log_text, wall_s, nsteps, natoms, dt, contact_model(code, s, dv), names,
                           len(s["spheres_m"]), len(rows), elapsed)
    result.update({"time_step_divisor": K, "sample_steps": sample})
    atomic_write(result_path, json.dumps(result, indent=2) + "\n")
    return result


def main(argv=None):
    ap = argparse.ArgumentParser(description="Run LIGGGHTS or LAMMPS on a peer_scene.json sphere scene.")
    ap.add_argument("--code", required=True, choices=sorted(CODES))
    ap.add_argument("--case", default="settle", choices=["settle", "dense"],
                    help="settle: the block of spheres (default); dense: the settled pile, timed after a warm-up")
    ap.add_argument("--scene", required=True, help="peer_scene.json")
    ap.add_argument("--out", required=True, help="output folder (created)")
    ap.add_argument("--time-step-divisor", type=int, default=1, metavar="K",
                    help="run with time_step_s/K for K*steps steps (energy still sampled at the same times)")
    ap.add_argument("--raw-tsuji", action="store_true",
                    help="lammps: pass the scene's restitution to damping tsuji as it is, "
                         "without the calibration that makes a Hertz collision rebound at e")
    args = ap.parse_args(argv)
    try:
        r = run_dense(args) if args.case == "dense" else run(args)
    except Fail as f:
        print(f"run_peer.py: {f}", file=sys.stderr)
        return f.code
    print(f"run_peer.py: {r['code']} {r['steps']} steps x {r['spheres']} spheres in {r['wall_s']:.3f} s "
          f"= {r['sphere_steps_per_s']:.4g} sphere-steps/s; lost {r['lost_spheres']}; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
