"""A Foxglove WebSocket server of recorded topics, as ``foxglove_bridge`` serves a ROS graph
(no rclpy import).

One channel per topic with the bag's own schema (``ros2msg``, rosbag2's text layout) and
the CDR bytes as they were recorded, so Foxglove decodes live exactly what it decodes from
the MCAP. The server advertises the ``time`` capability and sends simulated time
(``/clock``): Foxglove plots against it. It binds to 127.0.0.1 only.

The server is foxglove-sdk's (Rust, its own threads): logging a message copies its bytes
into the server's per-client queues and returns; with no client connected it drops them.
Its WebSocket subprotocol is ``foxglove.sdk.v1`` only (foxglove-sdk 0.30); a
``@foxglove/ws-protocol`` client must offer it beside ``foxglove.websocket.v1``
(docs/design.md §12).
"""

from __future__ import annotations

LIVE_HOST = '127.0.0.1'
DEFAULT_LIVE_PORT = 8765            # foxglove_bridge's default
DRAIN_S = 0.5


def free_port() -> int:
    """A port on 127.0.0.1 that is free now (for a client that must know it before the
    server starts; live_port 0 lets the server choose and says which)."""
    import socket
    with socket.socket() as probe:
        probe.bind((LIVE_HOST, 0))
        return probe.getsockname()[1]


class LiveError(RuntimeError):
    """The server could not start (the port is taken, foxglove-sdk is missing): one line."""


class LiveServer:
    """``add_topic`` then ``log`` each message; ``clock`` advances the advertised time."""

    def __init__(self, port: int = DEFAULT_LIVE_PORT, topics=(), name: str = 'rlv_sil',
                 schema_of=None, listener=None):
        """``topics``: (name, type name[, schema text]) advertised from the first connection
        (a channel added while a client connects can miss its advertisement)."""
        try:
            import foxglove
            from foxglove.websocket import Capability
        except ImportError as error:
            raise LiveError(f'live view needs foxglove-sdk (requirements.txt): {error}') from None
        from rlv_recording.message_definitions import ros2msg_schema
        self._foxglove = foxglove
        self._schema_of = schema_of or ros2msg_schema
        self.context = foxglove.Context()
        self.channels: dict[str, object] = {}
        for topic in topics:
            self.add_topic(*topic)
        try:
            self.server = foxglove.start_server(
                name=name, host=LIVE_HOST, port=port, context=self.context,
                capabilities=[Capability.Time], supported_encodings=['cdr'],
                server_listener=listener)
        except Exception as error:   # foxglove-sdk raises its own error types from Rust
            raise LiveError(f'live view: cannot serve on {LIVE_HOST}:{port}: {error}') from None
        self.port = self.server.port
        self.latest_time_ns: int | None = None

    @property
    def url(self) -> str:
        return f'ws://{LIVE_HOST}:{self.port}'

    def add_topic(self, name: str, type_name: str, schema_text: str | None = None) -> None:
        """A channel for ``name``; ``schema_text`` defaults to the installed definition."""
        if name in self.channels:
            return
        text = schema_text if schema_text is not None else self._schema_of(type_name)
        schema = self._foxglove.Schema(name=type_name, encoding='ros2msg',
                                       data=text.encode('utf-8'))
        self.channels[name] = self._foxglove.Channel(name, schema=schema, message_encoding='cdr',
                                                     context=self.context)

    def log(self, name: str, data: bytes, log_time_ns: int) -> None:
        self.channels[name].log(bytes(data), log_time=int(log_time_ns))

    def clock(self, time_ns: int) -> None:
        """Simulated time now (a ``time`` message to every client)."""
        if time_ns != self.latest_time_ns:
            self.latest_time_ns = time_ns
            self.server.broadcast_time(int(time_ns))

    def close(self) -> None:
        """Stop serving; the clients' queues get ``DRAIN_S`` to empty first (the server
        drops what it has not sent when it stops)."""
        import time
        time.sleep(DRAIN_S)
        for channel in self.channels.values():
            channel.close()
        self.server.stop()


class Subscribers:
    """foxglove-sdk's ServerListener (the callbacks a server with the Time capability
    makes): ``ready`` is set once a client subscribed to all ``channels`` topics, or
    ``SUBSCRIBE_GRACE_S`` after the first subscription."""

    def __init__(self, channels: int):
        import threading
        self.channels = channels
        self.ready = threading.Event()
        self.subscribed: dict[int, set] = {}
        self.timer = None

    def on_subscribe(self, client, channel) -> None:
        import threading
        topics = self.subscribed.setdefault(client.id, set())
        topics.add(channel.topic)
        if len(topics) >= self.channels:
            self.ready.set()
        elif self.timer is None:
            self.timer = threading.Timer(SUBSCRIBE_GRACE_S, self.ready.set)
            self.timer.daemon = True
            self.timer.start()

    def on_unsubscribe(self, client, channel) -> None:
        pass                        # the pace, once started, does not wait for anyone


SUBSCRIBE_GRACE_S = 1.0


def serve_recording(recording, port: int = DEFAULT_LIVE_PORT, rate: float = 1.0,
                    loop: bool = False, on_start=None, clock=None, sleep=None) -> int:
    """Serve a ``rlv_recording.playback.Recording`` at its recorded pace (``Pace``): each
    message at its log time, which is also the advertised time. The pace starts when the
    first client has subscribed (``Subscribers``), so the viewer sees the run from its
    start. Returns the messages served (a loop ends with Ctrl-C)."""
    import time

    from rlv_recording.playback import Pace
    clock = clock or time.monotonic
    sleep = sleep or time.sleep
    subscribers = Subscribers(len(recording.types))
    live = LiveServer(port, name='rlv_sil replay', listener=subscribers, topics=[
        (topic, type_name, recording.schemas[type_name])
        for topic, type_name in recording.types.items()])
    if on_start is not None:
        on_start(live.url)
    pace = Pace(recording.messages, rate, loop)
    served = 0
    try:
        while not subscribers.ready.wait(0.1):
            pass                    # interruptible: Ctrl-C lands between the waits
        while True:
            due, wait_s = pace.due(clock())
            for message in due:
                live.log(message.topic, message.data, message.log_time_ns)
                live.clock(message.log_time_ns)
                served += 1
            if wait_s < 0:
                return served
            sleep(min(wait_s, 0.05))
    finally:
        live.close()
