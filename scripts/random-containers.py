#!/usr/bin/env python3
"""Writes container definitions of random shapes, for training a detector on shapes it has not
seen (scripts/train-models.sh, detector-lstm-ft4 and detector-lstm-ft5).

    scripts/random-containers.py --count 32 --seed 1 --out DIR

makes DIR/shape_0000/container.json ... : surfaces of revolution (resources/containers/README.md)
with a flat, filleted or round floor (or, with `--floors`, a dished one: a small flat disc in a
wide curved rise; or a well: a narrower well below a ledge, as the YCB mug's scan has), a
straight, flaring or bellied wall, and, for half of them, a handle. Each holds 380 to 800 ml, so
a pour of 250 ml from 400 never overflows it. The same seed gives the same files (Python's
Mersenne Twister). `decant-cli geometry export --container DIR/shape_0000` checks and meshes one.
"""
import argparse
import json
import math
import pathlib
import random

FLOORS = ("flat", "fillet", "round", "dished", "well")


def capacity_ml(inner):
    """Volume inside a profile of (height, radius) pairs: a stack of frustums."""
    total = 0.0
    for (h0, r0), (h1, r1) in zip(inner, inner[1:]):
        total += math.pi * (h1 - h0) * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0
    return total * 1e6


def quarter_ellipse(rise, r0, widening, degrees=(0, 20, 40, 60, 75, 90)):
    """(height, radius) points from (0, r0) up to (rise, r0 + widening), a quarter ellipse."""
    return [[rise * (1.0 - math.cos(a)), r0 + widening * math.sin(a)]
            for a in (math.radians(d) for d in degrees)]


def floor_points(kind, floor_r, depth, rng):
    """The profile's first points: the inside of the bottom and its rise into the wall."""
    if kind == "flat":
        return [[0.0, floor_r]]
    if kind == "dished":  # a flat disc, then a wide curved rise into the wall
        disc = rng.uniform(0.15, 0.6) * floor_r
        return quarter_ellipse(rng.uniform(0.12, 0.35) * depth, disc, floor_r - disc)
    if kind == "well":  # a narrower well, its wall near vertical, then a near-flat ledge
        disc = rng.uniform(0.45, 0.75) * floor_r
        well = rng.uniform(0.2, 0.5) * depth
        return [[0.0, disc], [well, disc * rng.uniform(1.0, 1.08)],
                [well + rng.uniform(0.001, 0.004), floor_r]]
    if kind == "fillet":  # a flat floor, then a quarter circle
        fillet = rng.uniform(0.004, min(0.014, 0.6 * floor_r, 0.3 * depth))
        return quarter_ellipse(fillet, floor_r - fillet, fillet, (0, 30, 60, 90))
    # round: a bowl-like floor, from the axis up to the wall
    return quarter_ellipse(rng.uniform(0.25, 0.55) * depth, 0.0, floor_r)


def wall_points(start, rim_r, depth, kind, rng):
    """The wall from the floor's last point to the rim, as six more points."""
    h0, r0 = start
    bulge = rng.uniform(0.04, 0.12) * rim_r if kind == "bellied" else 0.0
    points = []
    for k in range(1, 7):
        t = k / 6.0
        h = h0 + t * (depth - h0)
        if kind == "flaring":  # opens faster near the rim
            r = r0 + (rim_r - r0) * t * t
        else:
            r = r0 + (rim_r - r0) * t + bulge * math.sin(math.pi * t)
        points.append([h, r])
    return points


def random_shape(rng, floors):
    while True:
        rim_r = rng.uniform(0.032, 0.058)
        depth = rng.uniform(0.05, 0.115)
        floor = rng.choice(floors)
        wall = rng.choice(["straight", "flaring", "bellied"])
        floor_r = rim_r * rng.uniform(0.7, 1.02)
        inner = floor_points(floor, floor_r, depth, rng)
        inner += wall_points(inner[-1], rim_r, depth, wall, rng)
        ml = capacity_ml(inner)
        if not 380.0 <= ml <= 800.0:
            continue
        wall_m = rng.uniform(0.003, 0.007)
        bottom_m = rng.uniform(0.005, 0.012)
        profile = {
            "inner": [[round(h, 5), round(r, 5)] for h, r in inner],
            "wall_thickness_m": round(wall_m, 4),
            "bottom_thickness_m": round(bottom_m, 4),
            "segments": 96,
        }
        if rng.random() < 0.5:
            height = bottom_m + depth
            span = rng.uniform(0.45, 0.7) * depth
            profile["handle"] = {
                "centre_height_m": round(bottom_m + depth * rng.uniform(0.45, 0.55), 4),
                "span_m": round(span, 4),
                "reach_m": round(rng.uniform(0.022, 0.038), 4),
                "thickness_m": round(rng.uniform(0.009, 0.015), 4),
                "azimuth_deg": round(rng.uniform(0.0, 360.0), 1),
            }
            c = profile["handle"]["centre_height_m"]
            if c + span / 2 > height - 0.004 or c - span / 2 < bottom_m:
                del profile["handle"]
        return profile, floor, wall, ml


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=32)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--floors", default="flat,fillet,fillet,round",
                        help="the floors to draw from, equally (a name twice: twice as often); "
                             + ", ".join(FLOORS))
    args = parser.parse_args()
    floors = args.floors.split(",")
    if any(f not in FLOORS for f in floors):
        parser.error("--floors: expected a comma-separated list of " + ", ".join(FLOORS))
    rng = random.Random(args.seed)
    for i in range(args.count):
        profile, floor, wall, ml = random_shape(rng, floors)
        grey = rng.uniform(0.55, 0.95)
        definition = {
            "format": 1,
            "id": f"shape_{i:04d}",
            "name": f"Random shape {i} (seed {args.seed}): {floor} floor, {wall} wall, "
                    f"{'a handle, ' if 'handle' in profile else ''}{ml:.0f} ml",
            "role": "target",
            "colours": {"outer": [round(grey, 3)] * 3, "inner": [round(grey, 3)] * 3},
            "profile": profile,
        }
        folder = args.out / f"shape_{i:04d}"
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "container.json").write_text(json.dumps(definition, indent=2) + "\n")
        print(folder, definition["name"])


if __name__ == "__main__":
    main()
