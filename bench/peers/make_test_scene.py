#!/usr/bin/env python3
"""Writes small peer_scene.json files for checking run_peer.py by hand.

    make_test_scene.py settle OUT.json [--n 2000] [--steps 5000] [--seed 1]
        spheres on a jittered cubic lattice (spacing 2.1 R) above the floor
    make_test_scene.py drop OUT.json [--speed 0.5] [--steps 400]
        one sphere just above the floor moving down at --speed, gravity 0
        (binary restitution check: the rebound speed should be e * speed)
    make_test_scene.py pair OUT.json [--speed 0.5] [--steps 400]
        two spheres meeting head-on along x at relative speed --speed, gravity
        0, far above the floor (sphere-sphere restitution check)
    make_test_scene.py rest OUT.json [--steps 20000]
        one sphere at rest just above the floor under gravity (its final
        overlap R - z gives the floor's effective modulus)
    make_test_scene.py slide OUT.json [--speed 0.05] [--steps 2000]
        one sphere resting on the floor sliding along x (friction check:
        it decelerates at mu g until it rolls at 5/7 of the speed)
"""

import argparse
import json
import math
import random

BASE = {
    "radius_m": 125e-6,
    "density_kg_per_m3": 2650,
    "youngs_modulus_pa": 1.0e6,
    "poisson_ratio": 0.3,
    "restitution": 0.5,
    "friction": 0.5,
    "tangential_viscosity_ns_per_m": 1e-3,
    "time_step_s": 1e-5,
    "sample_steps": 10,
    "gravity_mps2": [0, 0, -9.81],
    "box_min_m": [-0.02, -0.02, 0.0],
    "box_max_m": [0.02, 0.02, 0.03],
}


def settle(a):
    R = BASE["radius_m"]
    h = 2.1 * R
    side = math.ceil(a.n ** (1.0 / 3.0))
    rng = random.Random(a.seed)
    pts = []
    for k in range(side):
        for j in range(side):
            for i in range(side):
                if len(pts) == a.n:
                    break
                jit = [rng.uniform(-0.02, 0.02) * R for _ in range(3)]
                pts.append([(i - (side - 1) / 2) * h + jit[0],
                            (j - (side - 1) / 2) * h + jit[1],
                            1.2 * R + k * h + jit[2]])
    return dict(BASE, name="sphere-settle", spheres_m=pts, steps=a.steps)


def drop(a):
    R = BASE["radius_m"]
    return dict(BASE, name="sphere-drop", spheres_m=[[0.0, 0.0, 1.02 * R]],
                velocities_mps=[[0.0, 0.0, -a.speed]], gravity_mps2=[0, 0, 0],
                steps=a.steps, sample_steps=1)


def pair(a):
    R = BASE["radius_m"]
    z = 0.01
    return dict(BASE, name="sphere-pair", spheres_m=[[-1.02 * R, 0.0, z], [1.02 * R, 0.0, z]],
                velocities_mps=[[0.5 * a.speed, 0.0, 0.0], [-0.5 * a.speed, 0.0, 0.0]],
                gravity_mps2=[0, 0, 0], steps=a.steps, sample_steps=1)


def rest(a):
    R = BASE["radius_m"]
    return dict(BASE, name="sphere-rest", spheres_m=[[0.0, 0.0, 1.0005 * R]],
                steps=a.steps, sample_steps=100)


def slide(a):
    R = BASE["radius_m"]
    return dict(BASE, name="sphere-slide", spheres_m=[[0.0, 0.0, R * (1 - 1e-4)]],
                velocities_mps=[[a.speed, 0.0, 0.0]], steps=a.steps, sample_steps=1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("kind", choices=["settle", "drop", "pair", "rest", "slide"])
    ap.add_argument("out")
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--steps", type=int)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--speed", type=float)
    a = ap.parse_args()
    defaults = {"settle": (5000, None), "drop": (400, 0.5), "pair": (400, 0.5), "rest": (20000, None), "slide": (2000, 0.05)}
    if a.steps is None:
        a.steps = defaults[a.kind][0]
    if a.speed is None:
        a.speed = defaults[a.kind][1]
    scene = {"settle": settle, "drop": drop, "pair": pair, "rest": rest, "slide": slide}[a.kind](a)
    with open(a.out, "w") as f:
        json.dump(scene, f, indent=1)
        f.write("\n")
    print(f"make_test_scene.py: wrote {a.out} ({len(scene['spheres_m'])} spheres, {scene['steps']} steps)")


if __name__ == "__main__":
    main()
