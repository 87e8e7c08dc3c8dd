"""A Foxglove WebSocket client for the bench (``bench.sh --live``): it subscribes to every
channel a live view advertises and reads each message, as the Foxglove app does, so the
live view's cost is measured with someone watching. The tests use Foxglove's own client
(``@foxglove/ws-protocol``); this one only has to load the server.

    python -m rlv_experiments.live_client ws://127.0.0.1:PORT [--timeout S]

Retries until the server is up; prints ``{"messages": N, "time_events": N, "cpu_s": S}``
(S: its own CPU time) when the server closes the connection (the run ended) or the timeout
passed.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
import time

from tornado.websocket import websocket_connect

SUBPROTOCOLS = ['foxglove.sdk.v1', 'foxglove.websocket.v1']
MESSAGE_DATA, TIME = 1, 2               # binary opcodes of the Foxglove WebSocket protocol


async def watch(url: str, timeout_s: float) -> dict:
    deadline = time.monotonic() + timeout_s
    counts = {'messages': 0, 'time_events': 0, 'cpu_s': 0.0}
    while True:
        try:
            connection = await websocket_connect(url, subprotocols=SUBPROTOCOLS)
            break
        except OSError:
            if time.monotonic() > deadline:
                return counts
            await asyncio.sleep(0.1)
    next_id = 0
    while time.monotonic() < deadline:
        try:
            frame = await asyncio.wait_for(connection.read_message(),
                                           max(0.0, deadline - time.monotonic()))
        except asyncio.TimeoutError:
            break
        if frame is None:
            break                       # the server closed: the run ended
        if isinstance(frame, bytes):
            if frame[0] == MESSAGE_DATA:
                counts['messages'] += 1
            elif frame[0] == TIME:
                counts['time_events'] += 1
            continue
        message = json.loads(frame)
        if message.get('op') == 'advertise':
            subscriptions = []
            for channel in message['channels']:
                subscriptions.append({'id': next_id, 'channelId': channel['id']})
                next_id += 1
            connection.write_message(json.dumps({'op': 'subscribe',
                                                 'subscriptions': subscriptions}))
    connection.close()
    counts['cpu_s'] = time.process_time()
    return counts


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='python -m rlv_experiments.live_client',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('url')
    parser.add_argument('--timeout', type=float, default=600.0, metavar='S')
    args = parser.parse_args(argv)
    print(json.dumps(asyncio.run(watch(args.url, args.timeout))), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
