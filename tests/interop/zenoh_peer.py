"""An rmw_zenoh peer in Python (eclipse-zenoh), written from rmw_zenoh's wire format, not from
our Rust side: samples on `<domain>/<topic>/<DDS type>/<RIHS01 hash>` (the hash from rosbags),
CDR by rosbags, the 33-byte attachment `<q q B 16s>` (sequence, source time, 16, GID), the
graph as liveliness tokens under `@ros2_lv/<domain>/`.

  zenoh_peer.py listen ENDPOINT DOMAIN TOPIC TYPE COUNT [--latched]
      prints {"tokens": [...]} once a publisher's token is on the topic, then one
      {"value", "sequence", "time", "gid"} line per sample, COUNT in all
  zenoh_peer.py talk ENDPOINT DOMAIN TOPIC TYPE COUNT VALUE_JSON [--latched]
      announces a node and a publisher, waits for a subscription on the topic, puts COUNT
      samples, prints {"gid", "sent"}; latched, it puts first and then waits for the late
      subscription, which asks its cache

  zenoh_peer.py call ENDPOINT DOMAIN SERVICE SRVTYPE REQUEST_JSON
      waits for the service's server token, calls it once as rmw_zenoh's client does (a query
      on `<domain>/<service>/<pkg>::srv::dds_::<Name>_/<hash>`, the hash computed here from the
      .srv text), prints {"token", "response"}

ENDPOINT is the router's (tcp/127.0.0.1:7447)."""
import hashlib
import json
import struct
import sys
import time

import zenoh
import zenoh.ext

from ros_types import build, plain, register_service, typestore

mode, endpoint, domain, topic, typename = sys.argv[1:6]
domain, latched = int(domain), '--latched' in sys.argv
store = typestore()
package, kind, name = typename.split('/')
dds_type = f'{package}::{kind}::dds_::{name}_'
if kind == 'srv':
    register_service(store, typename)
type_hash = store.hash_rihs01(typename)
data_key = f'{domain}/{topic.strip("/")}/{dds_type}'
qos = ':1:,1:,:,:,,' if latched else '::,10:,:,:,,'

config = zenoh.Config.from_json5(json.dumps({
    'mode': 'peer', 'connect': {'endpoints': [endpoint]}, 'listen': {'endpoints': ['tcp/127.0.0.1:0']},
    'scouting': {'multicast': {'enabled': False}},
    # As rmw_zenoh's session config: advanced publishers order their cache by time stamps.
    'timestamping': {'enabled': {'router': True, 'peer': True, 'client': False}},
}))
session = zenoh.open(config)
zid = str(session.zid())
mangled = topic.replace('/', '%')


def tokens():
    return [str(reply.ok.key_expr) for reply in session.liveliness().get(f'@ros2_lv/{domain}/**', timeout=2) if reply.ok]


def wait_for(kind):
    deadline = time.time() + 20
    while time.time() < deadline:
        found = tokens()
        if any(t.split('/')[5] == kind and len(t.split('/')) > 9 and t.split('/')[9] == mangled for t in found):
            return found
        time.sleep(0.1)
    sys.exit(f'no {kind} token on {topic} in 20 s: {tokens()}')


if mode == 'listen':
    count = int(sys.argv[6])
    # The subscriber before its token, as rmw_zenoh declares them: a publisher that sees the
    # token may put at once, and the router must know where to route it by then.
    history = zenoh.ext.HistoryConfig(detect_late_publishers=True) if latched else None
    subscriber = zenoh.ext.declare_advanced_subscriber(session, f'{data_key}/*', history=history)
    node = session.liveliness().declare_token(f'@ros2_lv/{domain}/{zid}/0/0/NN/%/%/zenoh_listener')
    subscription = session.liveliness().declare_token(
        f'@ros2_lv/{domain}/{zid}/0/1/MS/%/%/zenoh_listener/{mangled}/{dds_type}/{type_hash}/{qos}')
    print(json.dumps({'tokens': wait_for('MP')}), flush=True)
    deadline = time.time() + 30
    for received in range(count):
        # Bounded, so that a lost sample fails the test instead of hanging it.
        while (sample := subscriber.try_recv()) is None:
            if time.time() > deadline:
                sys.exit(f'{received} of {count} samples on {topic} in 30 s')
            time.sleep(0.002)
        attachment = bytes(sample.attachment.to_bytes())
        if len(attachment) != 33 or attachment[16] != 16:
            sys.exit(f'attachment of {len(attachment)} bytes: {attachment.hex()}')
        sequence, stamp, _, gid = struct.unpack('<qqB16s', attachment)
        value = plain(store.deserialize_cdr(bytes(sample.payload.to_bytes()), typename))
        print(json.dumps({'key': str(sample.key_expr), 'value': value, 'sequence': sequence, 'time': stamp, 'gid': gid.hex()}), flush=True)
elif mode == 'talk':
    count = int(sys.argv[6])
    value = json.loads(sys.argv[7])
    node = session.liveliness().declare_token(f'@ros2_lv/{domain}/{zid}/0/0/NN/%/%/zenoh_talker')
    token_key = f'@ros2_lv/{domain}/{zid}/0/1/MP/%/%/zenoh_talker/{mangled}/{dds_type}/{type_hash}/{qos}'
    publication = session.liveliness().declare_token(token_key)
    gid = hashlib.sha256(token_key.encode()).digest()[:16]
    cache = zenoh.ext.CacheConfig(max_samples=1) if latched else None
    publisher = zenoh.ext.declare_advanced_publisher(
        session, f'{data_key}/{type_hash}', cache=cache, publisher_detection=latched,
        congestion_control=zenoh.CongestionControl.BLOCK)
    if not latched:
        wait_for('MS')
    payload = bytes(store.serialize_cdr(build(store, typename, value), typename))
    for sequence in range(1, count + 1):
        publisher.put(payload, attachment=struct.pack('<qqB16s', sequence, time.time_ns(), 16, gid))
        time.sleep(0.02)
    print(json.dumps({'gid': gid.hex(), 'sent': count}), flush=True)
    if latched:
        wait_for('MS')  # the late subscriber, which then asks the cache
    time.sleep(2)
elif mode == 'call':
    request = json.loads(sys.argv[6])
    node = session.liveliness().declare_token(f'@ros2_lv/{domain}/{zid}/0/0/NN/%/%/zenoh_caller')
    server = next(t for t in wait_for('SS') if t.split('/')[5] == 'SS' and t.split('/')[9] == mangled)
    gid = hashlib.sha256(f'zenoh_caller{zid}'.encode()).digest()[:16]
    payload = bytes(store.serialize_cdr(build(store, f'{typename}_Request', request), f'{typename}_Request'))
    replies = list(session.get(f'{data_key}/{type_hash}', payload=payload, timeout=10,
                               attachment=struct.pack('<qqB16s', 1, time.time_ns(), 16, gid)))
    if len(replies) != 1 or not replies[0].ok:
        sys.exit(f'{len(replies)} replies to a call of {data_key}/{type_hash}; the server token is {server}')
    reply = replies[0].ok
    sequence, _, _, echoed = struct.unpack('<qqB16s', bytes(reply.attachment.to_bytes()))
    if (sequence, echoed) != (1, gid):
        sys.exit(f'the reply is for call {sequence} of {echoed.hex()}, not call 1 of {gid.hex()}')
    response = plain(store.deserialize_cdr(bytes(reply.payload.to_bytes()), f'{typename}_Response'))
    print(json.dumps({'token': server, 'response': response}), flush=True)
session.close()
