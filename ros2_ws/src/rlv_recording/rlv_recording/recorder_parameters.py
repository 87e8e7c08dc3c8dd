"""The recorder node's parameter table (no rclpy import): what the node declares and what
the scenario resolves a run with (its ``live`` and ``live_port`` are scenario keys too;
docs/design.md §2, §9).
"""

from __future__ import annotations

from rlv_common import protocol
from rlv_common.params import ParameterSpec
from rlv_common.peer_parameters import PEER_PARAMETERS
from rlv_recording.bag_writer import COMPRESSIONS, DEFAULT_CHUNK_SIZE_BYTES
from rlv_recording.live import DEFAULT_LIVE_PORT

PARAMETERS = PEER_PARAMETERS + (
    ParameterSpec('output_dir', '', 'bag directory to create (must not exist); default '
                  'rlv_<UTC timestamp> in the working directory'),
    ParameterSpec('compression', 'none', "MCAP chunk compression ('none' as rosbag2's default)",
                  choices=tuple(COMPRESSIONS)),
    ParameterSpec('chunk_size_bytes', DEFAULT_CHUNK_SIZE_BYTES, 'MCAP chunk size (rosbag2: '
                  '768 KiB); a kill -9 loses at most the open chunk', minimum=1024,
                  maximum=64 * 1024 * 1024),
    ParameterSpec('ack_every_steps', 10, 'acknowledge progress to the plant every N steps',
                  minimum=1, maximum=protocol.CONTROL_LOOP_DEPTH // 4),
    # Batches: one wake of rclpy's single-threaded executor per read, not one per message
    # (~65 us a wake and callback, ~10 us a take; measured with 15 topics).
    ParameterSpec('poll_period_s', 0.01, 'wall time between the reads of the recorded '
                  'topics, s; the plant waits for the acknowledgements only beyond its '
                  'recorder_window_steps, so keep it under that many steps of wall time',
                  minimum=0.001, maximum=1.0),
    ParameterSpec('extra_topics', '', 'also record topics matching these comma-separated '
                  "glob patterns (e.g. '/rlv/*,/tf'); found by graph discovery every second"),
    ParameterSpec('finish_timeout_s', 10.0, 'wall time to wait for the last messages after '
                  'the plant reported the end', minimum=0.1, maximum=600.0),
    # Flow-controlled by the plant's window: the control loop may go first.
    ParameterSpec('live', False, 'also serve every recorded topic live to Foxglove (a '
                  'WebSocket server on 127.0.0.1, simulated time from /clock)'),
    ParameterSpec('live_port', DEFAULT_LIVE_PORT, "the live view's port (0: a free one, "
                  'written to the status file as live_url)', minimum=0, maximum=65535),
    ParameterSpec('niceness', 5, 'scheduling niceness the runner (scripts/sil.sh) starts this '
                  'process with; a recorder started by hand: use nice -n', minimum=0,
                  maximum=19),
)
