"""The one recording every test file of this folder is made from, read for the generators.

`source.mcap` is bogieval's own layout (`bogieval fixture --seed 7 --profile 0-50:117`): four
acceleration topics `/accel/{axle1,axle2,frame1,frame2}` of JSON blocks
`{"t0_ns", "rate_hz", "values"}` in m/s^2, and `/gps/speed` messages `{"speed_kmh"}` at 1 Hz
whose log time is the fix time.
"""
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "source.mcap")
RATE = 2048
ACCEL = ["axle1", "axle2", "frame1", "frame2"]


def read_blocks(path=SOURCE):
    """({channel: [(t0_ns, [values])] in time order}, [(log_time_ns, speed_kmh)]) of the
    recording at `path`. The blocks are checked to be contiguous at RATE from t = 0 (as the
    fixture writes them), so joining them gives every sample once."""
    from mcap.reader import make_reader

    blocks = {c: [] for c in ACCEL}
    speed = []
    with open(path, "rb") as f:
        for _schema, channel, msg in make_reader(f).iter_messages(log_time_order=True):
            data = json.loads(msg.data)
            name = channel.topic.rsplit("/", 1)[-1]
            if channel.topic.startswith("/accel/") and name in blocks:
                assert data["rate_hz"] == RATE, (channel.topic, data["rate_hz"])
                blocks[name].append((data["t0_ns"], data["values"]))
            elif channel.topic == "/gps/speed":
                speed.append((msg.log_time, data["speed_kmh"]))
    for name, b in blocks.items():
        b.sort(key=lambda x: x[0])
        n = 0
        for t0, values in b:
            assert t0 == round(n * 1e9 / RATE), (name, t0, n)
            n += len(values)
    return blocks, speed


def samples(blocks):
    """Every sample of one channel's blocks, in order."""
    return [v for _, values in blocks for v in values]
