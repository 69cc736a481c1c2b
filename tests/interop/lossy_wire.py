"""A lossy, slow wire between two network namespaces, as `tc qdisc add ... netem loss 5% delay
20ms` makes one (this machine's kernel is built without sch_netem, so the wire is a program).

  lossy_wire.py TUN_A TUN_B --loss 0.05 --delay 0.02 [--seed N]

Makes the tun devices TUN_A and TUN_B in its own namespace and prints {"ready": true}; the test
then moves each into a namespace of its own and gives it an address. Every IP packet one side
sends comes out of the other `delay` seconds later, in order, unless dropped (each with
probability `loss`, independently, as netem's loss). On SIGTERM prints what it passed and dropped
each way, {"a_to_b": [passed, dropped], "b_to_a": [...]}, and exits.
"""
import argparse
import collections
import fcntl
import json
import os
import random
import select
import signal
import struct
import sys
import time

TUNSETIFF = 0x400454CA
IFF_TUN, IFF_NO_PI = 0x0001, 0x1000


def tun(name):
    fd = os.open('/dev/net/tun', os.O_RDWR)
    fcntl.ioctl(fd, TUNSETIFF, struct.pack('16sH', name.encode(), IFF_TUN | IFF_NO_PI))
    return fd


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('tun_a')
    parser.add_argument('tun_b')
    parser.add_argument('--loss', type=float, required=True)
    parser.add_argument('--delay', type=float, required=True)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    a, b = tun(args.tun_a), tun(args.tun_b)
    other = {a: b, b: a}
    counts = {a: [0, 0], b: [0, 0]}
    # The delay is the same for every packet: a queue per direction stays in sending order.
    queues = {a: collections.deque(), b: collections.deque()}
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(True))
    print(json.dumps({'ready': True}), flush=True)
    while not stopping:
        now = time.monotonic()
        for fd, queue in queues.items():
            while queue and queue[0][0] <= now:
                try:
                    os.write(other[fd], queue.popleft()[1])
                except OSError:
                    pass  # the far side is not up yet, or gone: the packet is lost
        due = [q[0][0] for q in queues.values() if q]
        timeout = max(0.0, min(due) - now) if due else 0.1
        try:
            readable, _, _ = select.select([a, b], [], [], timeout)
        except InterruptedError:
            continue
        for fd in readable:
            packet = os.read(fd, 65536)
            if rng.random() < args.loss:
                counts[fd][1] += 1
            else:
                counts[fd][0] += 1
                queues[fd].append((time.monotonic() + args.delay, packet))
    print(json.dumps({'a_to_b': counts[a], 'b_to_a': counts[b]}), file=sys.stderr, flush=True)


if __name__ == '__main__':
    main()
