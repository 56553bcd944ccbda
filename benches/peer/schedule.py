#!/usr/bin/env python3
"""Print a `bogieval fixture --profile` speed schedule for a campaign of a given length.

The same kind of run as make_mcap.py: stretches at 20-137 km/h (20 km/h stands for a station
approach: below the 30 km/h floor, so it yields no sequence) joined by ramps of about
0.4 m/s^2, cycled until the length is reached. Format: `START-END:SPEED` (hold) and
`START-END:V0>V1` (ramp), times in whole seconds from 0, speeds in km/h.
"""

import argparse
import math

# (speed km/h, hold s), cycled.
STRETCHES = ((40, 160), (60, 200), (117, 240), (137, 200), (117, 180), (80, 160),
             (20, 60), (100, 200), (137, 240), (120, 180), (60, 160))
RAMP_KMH_PER_S = 0.4 * 3.6


def schedule(duration_s):
    segs, t, v, k = [], 0, None, 0
    while t < duration_s:
        speed, hold = STRETCHES[k % len(STRETCHES)]
        k += 1
        if v is not None and speed != v:
            ramp = math.ceil(abs(speed - v) / RAMP_KMH_PER_S)
            end = min(t + ramp, duration_s)
            if end < t + ramp:  # the run ends mid-ramp: stop at the speed reached
                speed = v + (speed - v) * (end - t) / ramp
                segs.append(f"{t}-{end}:{v:g}>{speed:g}")
                return ",".join(segs)
            segs.append(f"{t}-{end}:{v:g}>{speed:g}")
            t = end
        end = min(t + hold, duration_s)
        if end > t:
            segs.append(f"{t}-{end}:{speed:g}")
        t, v = end, speed
    return ",".join(segs)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("duration_s", type=int, help="campaign length, whole s")
    args = p.parse_args()
    if args.duration_s <= 0:
        p.error("duration_s must be positive")
    print(schedule(args.duration_s))


if __name__ == "__main__":
    main()
