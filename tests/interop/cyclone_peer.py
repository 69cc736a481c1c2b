"""A Cyclone DDS peer for the interop tests, on ROS_DOMAIN_ID, discovering on loopback only.

  sub TOPIC=TYPE[@latched|@best_effort]... --count N --timeout S [--seconds S]
      subscribes (reliable; transient local with @latched; best effort, as rmw's sensor-data
      profile, with @best_effort) and prints one JSON line per sample:
      {topic, value}; image data is replaced by its SHA-256 ("data_sha256") and length, and with
      --save DIR also written there raw (the file named in "saved"). Exits after N samples per
      topic, or after --seconds whatever arrived.
  pub --timeout S
      reads JSON lines {topic, type, value[, latched]} on stdin (NaN and Infinity as Python's
      json reads them; a "data" of {"pattern": N} is N bytes 0, 1, ... 250, 0, 1, ...), latched
      topics transient local, waits until each topic has a matched
      reader, publishes them in order, and waits for acknowledgement before exiting.
"""
import argparse
import hashlib
import json
import os
import sys
import time

from summary import summarise
from ros_idl import BEST_EFFORT, LATCHED, RELIABLE, TYPES, CompressedImage, Image, build, domain_id, plain  # noqa: I001  (sets CYCLONEDDS_URI first)
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic


def dds_topic(participant, name, typename, qos=RELIABLE):
    return Topic(participant, 'rt' + name, TYPES[typename], qos=qos)


def subscribe(args):
    participant = DomainParticipant(domain_id())
    readers = {}
    for spec in args.topics:
        name, typename = spec.split('=')
        typename, _, durability = typename.partition('@')
        qos = {'latched': LATCHED, 'best_effort': BEST_EFFORT}.get(durability, RELIABLE)
        readers[name] = DataReader(participant, dds_topic(participant, name, typename, qos), qos=qos)
    print(json.dumps({'ready': True}), flush=True)
    got = {name: 0 for name in readers}
    deadline = time.monotonic() + (args.seconds or args.timeout)
    while time.monotonic() < deadline and (args.seconds or any(n < args.count for n in got.values())):
        idle = True
        for name, reader in readers.items():
            for sample in reader.take(N=100):
                idle = False
                if not hasattr(sample, '__annotations__') or type(sample).__name__ == 'InvalidSample':
                    continue
                value = plain(sample)
                if isinstance(sample, (Image, CompressedImage)):
                    data = bytes(sample.data)
                    value['data'] = {'data_sha256': hashlib.sha256(data).hexdigest(), 'len': len(data)}
                    if args.save:
                        stamp = sample.header.stamp
                        path = os.path.join(args.save, f'{name.strip("/").replace("/", "_")}_{stamp.sec}_{stamp.nanosec:09d}.raw')
                        with open(path, 'wb') as f:
                            f.write(data)
                        value['saved'] = path
                value = summarise(value)
                got[name] += 1
                print(json.dumps({'topic': name, 'value': value}), flush=True)
        if idle:
            time.sleep(0.002)
    return 0 if args.seconds or all(n >= args.count for n in got.values()) else 3


def publish(args):
    participant = DomainParticipant(domain_id())
    messages = [json.loads(line) for line in sys.stdin if line.strip()]
    writers = {}
    for m in messages:
        if m['topic'] not in writers:
            qos = LATCHED if m.get('latched') else RELIABLE
            writers[m['topic']] = DataWriter(participant, dds_topic(participant, m['topic'], m['type'], qos), qos=qos)
    deadline = time.monotonic() + args.timeout
    while any(w.get_publication_matched_status().current_count == 0 for w in writers.values()):
        if time.monotonic() > deadline:
            print('no subscriber matched', file=sys.stderr)
            return 2
        time.sleep(0.01)
    time.sleep(0.3)
    for m in messages:
        value = m['value']
        if isinstance(value.get('data'), dict):
            # {"pattern": N}: N bytes counting 0 to 250 over and over, too many for JSON.
            n = value['data']['pattern']
            value = dict(value, data=(bytes(range(251)) * (n // 251 + 1))[:n])
        writers[m['topic']].write(build(TYPES[m['type']], value))
        time.sleep(0.005)
    for w in writers.values():
        w.wait_for_acks(duration(seconds=5))
    time.sleep(0.5)
    return 0


from cyclonedds.util import duration  # noqa: E402

parser = argparse.ArgumentParser()
sub = parser.add_subparsers(dest='mode', required=True)
s = sub.add_parser('sub')
s.add_argument('topics', nargs='+')
s.add_argument('--count', type=int, default=1)
s.add_argument('--timeout', type=float, default=30)
s.add_argument('--seconds', type=float)
s.add_argument('--save', help='folder to write image data into')
p = sub.add_parser('pub')
p.add_argument('--timeout', type=float, default=30)
args = parser.parse_args()
sys.exit(subscribe(args) if args.mode == 'sub' else publish(args))
