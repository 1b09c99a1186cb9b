"""What a recording's size is made of: messages and raw bytes per topic, and the file's size without the camera
topics (the rest re-written with the same zstd chunks), to state the size per robot-minute and what each part adds.

    python benchmarks/recording_size.py run.mcap
"""

from __future__ import annotations

import io
import sys
from collections import Counter
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer


def main(path: Path) -> None:
    count, raw = Counter(), Counter()
    rest = io.BytesIO()
    writer = Writer(rest, compression=CompressionType.ZSTD)
    writer.start(profile="ros2", library="agritwin recording_size")
    schemas, channels = {}, {}
    first = last = None
    with path.open("rb") as fh:
        for schema, channel, msg in make_reader(fh).iter_messages():
            count[channel.topic] += 1
            raw[channel.topic] += len(msg.data)
            first = msg.log_time if first is None else min(first, msg.log_time)
            last = msg.log_time if last is None else max(last, msg.log_time)
            if "/camera/" in channel.topic:
                continue
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(channel.topic, channel.message_encoding,
                                                               schemas[schema.id])
            writer.add_message(channels[channel.id], msg.log_time, msg.data, msg.publish_time)
    writer.finish()
    robots = {t.split("/")[1] for t in count if t.endswith("/pose_truth")}
    span_s = (last - first) * 1e-9 if first is not None else 0.0
    size = path.stat().st_size
    print(f"{'topic':<36} {'messages':>9} {'raw kB':>10}")
    for topic in sorted(count):
        print(f"{topic:<36} {count[topic]:>9} {raw[topic] / 1e3:>10.1f}")
    print(f"file {size / 1e6:.2f} MB over {span_s:.1f} s, {len(robots)} robot(s); without the camera topics "
          f"{len(rest.getvalue()) / 1e6:.3f} MB")
    if span_s > 0 and robots:
        per = 60.0 / span_s / len(robots)
        print(f"per robot-minute: {size / 1e6 * per:.1f} MB, of which {len(rest.getvalue()) / 1e6 * per:.2f} MB "
              f"is not camera frames")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: python benchmarks/recording_size.py RUN.mcap", file=sys.stderr)
        sys.exit(2)
    target = Path(sys.argv[1])
    if not target.is_file():
        print(f"recording_size: {target}: no such file", file=sys.stderr)
        sys.exit(2)
    try:
        main(target)
    except (McapError, ValueError, EOFError, KeyError) as exc:  # the mcap reader's complaints about a damaged file
        print(f"recording_size: {target}: not a readable MCAP file ({exc})", file=sys.stderr)
        sys.exit(2)
