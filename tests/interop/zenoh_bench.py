"""eclipse-zenoh side of `a2v-bench zenoh`: image streams as rmw_zenoh carries them (CDR from
rosbags, the 33-byte attachment), through the router at ENDPOINT; reliable, blocking when
congested (as our reliable publishers).

  sub ENDPOINT --streams K --count N --timeout S   prints {"ready"}, then
      {"received": [...per stream], "latency_ns": [...], "span_s"}
  pub ENDPOINT --streams K --size W --rate R --count N
Latency is receive time minus header.stamp, read from the CDR (one host, one clock)."""
import argparse
import json
import struct
import time

import numpy as np
import zenoh

from ros_types import build, typestore

IMAGE = 'sensor_msgs::msg::dds_::Image_'


def session(endpoint):
    return zenoh.open(zenoh.Config.from_json5(json.dumps({
        'mode': 'peer', 'connect': {'endpoints': [endpoint]}, 'listen': {'endpoints': ['tcp/127.0.0.1:0']},
        'scouting': {'multicast': {'enabled': False}},
    })))


def key(k, type_hash='*'):
    return f'0/bench/image_{k}/{IMAGE}/{type_hash}'


def sub(args):
    s = session(args.endpoint)
    received, latency = [0] * args.streams, []
    times = []

    def on_sample(k):
        def take(sample):
            now = time.time_ns()
            sec, nsec = struct.unpack_from('<iI', bytes(sample.payload.to_bytes()[4:12]))
            received[k] += 1
            latency.append(now - (sec * 1_000_000_000 + nsec))
            times.append(now)
        return take

    subscribers = [s.declare_subscriber(key(k), on_sample(k)) for k in range(args.streams)]
    tokens = [s.liveliness().declare_token(f'@ros2_lv/0/{s.zid()}/0/{k + 1}/MS/%/%/bench_sub/%bench%image_{k}/{IMAGE}/x/::,10:,:,:,,')
              for k in range(args.streams)]
    print(json.dumps({'ready': True}), flush=True)
    deadline = time.monotonic() + args.timeout
    while time.monotonic() < deadline and sum(received) < args.streams * args.count:
        time.sleep(0.01)
    span = (times[-1] - times[0]) / 1e9 if times else 0.0
    print(json.dumps({'received': received, 'latency_ns': latency, 'span_s': span}), flush=True)
    del subscribers, tokens


def pub(args):
    s = session(args.endpoint)
    store = typestore()
    type_hash = store.hash_rihs01('sensor_msgs/msg/Image')
    data = np.frombuffer(bytes(i % 251 for i in range(args.size * args.size * 3)), dtype=np.uint8)
    image = build(store, 'sensor_msgs/msg/Image', {
        'header': {'stamp': {'sec': 0, 'nanosec': 0}, 'frame_id': 'bench'}, 'height': args.size,
        'width': args.size, 'encoding': 'rgb8', 'is_bigendian': 0, 'step': args.size * 3, 'data': data})
    payload = bytearray(store.serialize_cdr(image, 'sensor_msgs/msg/Image'))
    publishers = [s.declare_publisher(key(k, type_hash), congestion_control=zenoh.CongestionControl.BLOCK,
                                      reliability=zenoh.Reliability.RELIABLE) for k in range(args.streams)]
    deadline = time.monotonic() + 20
    while not all(p.matching_status for p in publishers):
        if time.monotonic() > deadline:
            raise SystemExit('no subscriber matched')
        time.sleep(0.01)
    time.sleep(0.5)
    gid = bytes(16)
    start = time.monotonic()
    for i in range(args.count):
        target = start + i / args.rate
        while time.monotonic() < target:
            time.sleep(min(0.001, max(0.0, target - time.monotonic())))
        for p in publishers:
            now = time.time_ns()
            struct.pack_into('<iI', payload, 4, now // 1_000_000_000, now % 1_000_000_000)
            p.put(bytes(payload), attachment=struct.pack('<qqB16s', i + 1, now, 16, gid))
    time.sleep(2)
    print(json.dumps({'sent_s': time.monotonic() - start}), flush=True)


parser = argparse.ArgumentParser()
modes = parser.add_subparsers(dest='mode', required=True)
for name in ('sub', 'pub'):
    m = modes.add_parser(name)
    m.add_argument('endpoint')
    m.add_argument('--streams', type=int, default=1)
    m.add_argument('--count', type=int, default=100)
    m.add_argument('--timeout', type=float, default=60)
    m.add_argument('--size', type=int, default=512)
    m.add_argument('--rate', type=float, default=30)
args = parser.parse_args()
sub(args) if args.mode == 'sub' else pub(args)
