"""A Foxglove WebSocket client, speaking the protocol the Foxglove app speaks (foxglove.sdk.v1,
the ws-protocol's v1 framing): connects to the server at argv[1], subscribes to each topic
named after argv[2] (TOPIC or TOPIC=COUNT) as the server advertises it, and decodes every
message it receives with mcap_ros2's decoder built from the schema advertised for its channel,
as the app builds its own. Prints one JSON line {topic, schemaName, log_time, value} per
message, until it has argv[2] (or the topic's COUNT) of every topic, or exits 1 after 60 s
saying which it is short of."""
import asyncio
import json
import struct
import sys

import websockets
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from ros_types import plain_mcap

MESSAGE_DATA = 0x01


async def listen(url, wanted, got):
    subscribed, decoders = {}, {}
    factory = DecoderFactory()
    async with websockets.connect(url, subprotocols=['foxglove.sdk.v1'], max_size=None) as ws:
        while any(got[topic] < n for topic, n in wanted.items()):
            frame = await ws.recv()
            if isinstance(frame, str):
                message = json.loads(frame)
                if message['op'] != 'advertise':
                    continue
                ours = [c for c in message['channels'] if c['topic'] in got]
                for channel in ours:
                    subscribed[len(subscribed) + 1] = channel
                requests = [{'id': i, 'channelId': c['id']} for i, c in subscribed.items() if c in ours]
                if requests:
                    await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': requests}))
                continue
            if frame[0] != MESSAGE_DATA:
                continue
            subscription, log_time = struct.unpack_from('<IQ', frame, 1)
            channel = subscribed[subscription]
            if subscription not in decoders:
                schema = Schema(id=channel['id'], name=channel['schemaName'],
                                encoding=channel['schemaEncoding'], data=channel['schema'].encode())
                decoders[subscription] = factory.decoder_for(channel['encoding'], schema)
            topic = channel['topic']
            if got[topic] < wanted[topic]:
                got[topic] += 1
                value = plain_mcap(decoders[subscription](frame[13:]))
                print(json.dumps({'topic': topic, 'schemaName': channel['schemaName'],
                                  'log_time': log_time, 'value': value}), flush=True)
    return got


async def main():
    url, count = sys.argv[1], int(sys.argv[2])
    wanted = {}
    for spec in sys.argv[3:]:
        topic, _, n = spec.partition('=')
        wanted[topic] = int(n) if n else count
    got = {topic: 0 for topic in wanted}
    try:
        await asyncio.wait_for(listen(url, wanted, got), 60)
    except asyncio.TimeoutError:
        sys.exit(f'within 60 s, of {wanted} only {got}')


asyncio.run(main())
