"""Checks a `dexspace export --format mcap` file with Foxglove's own readers.

The file is read by `mcap` (records, summary, indexes) and its messages decoded by
`mcap-ros2-support` from the schemas embedded in the file; every message is compared
with files dexspace wrote independently of the MCAP path: the map's `export` CSV, the
plan CSVs and the trajectory CSV of `follow`. Every message's bytes must also equal
mcap-ros2-support's own CDR encoding of the decoded message (its `serialize_dynamic`,
which its `mcap_ros2.writer` uses), padding included.

    python mcap_check.py RUN.mcap CUBES.csv TRAJ.csv|- FRAME VOXEL fixed|fit PLAN.csv...

`fixed` expects the colour range 0..1, `fit` the map's smallest to largest D.

Prints `ok: ...` and exits 0, or raises.
"""

import csv
import io
import math
import sys
import zlib

from mcap.reader import make_reader
from mcap.records import Chunk, ChunkIndex, Footer, Message, MessageIndex
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory

# viridis(0) and viridis(1) of matplotlib's published table (_cm_listed.py, entries 0
# and 255): #440154 and #fde725.
VIRIDIS_LOW = (0x44 / 255, 0x01 / 255, 0x54 / 255)
VIRIDIS_HIGH = (0xFD / 255, 0xE7 / 255, 0x25 / 255)
NAMESPACE = "dexterity D "
CUBE_LIST, LINE_STRIP = 6, 4
TYPES = {
    "/dexspace/map": "visualization_msgs/msg/MarkerArray",
    "/dexspace/plans": "visualization_msgs/msg/MarkerArray",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/dexspace/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
}


def rows(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = [h.strip() for h in next(reader)]
        return header, [[float(v) for v in r] for r in reader if r]


def luminance(c):
    """Relative luminance (sRGB, BT.709), which viridis raises monotonically."""

    def lin(v):
        return v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4

    return 0.2126 * lin(c.r) + 0.7152 * lin(c.g) + 0.0722 * lin(c.b)


def same_colour(c, want):
    return all(abs(a - b) < 1e-6 for a, b in zip(c, want))


def check_map(msg, cubes_csv, frame, voxel, fit):
    header, cubes = rows(cubes_csv)
    assert header == ["x", "y", "z", "D"], header
    assert len(msg.markers) == 1, len(msg.markers)
    m = msg.markers[0]
    assert m.type == CUBE_LIST and m.action == 0, (m.type, m.action)
    ds = [r[3] for r in cubes]
    low, high = (min(ds), max(ds)) if fit else (0.0, 1.0)
    assert m.ns.startswith(NAMESPACE), m.ns
    named = [float(v) for v in m.ns.removeprefix(NAMESPACE).split("..")]
    assert named == [low, high], (m.ns, low, high)
    assert m.header.frame_id == frame, (m.header.frame_id, frame)
    assert abs(m.scale.x - 0.9 * voxel) < 1e-12 and m.scale.x == m.scale.y == m.scale.z, m.scale
    assert (m.pose.orientation.w, m.pose.position.x) == (1.0, 0.0), m.pose
    assert len(m.points) == len(cubes) == len(m.colors), (len(m.points), len(cubes), len(m.colors))
    d_of = {tuple(r[:3]): r[3] for r in cubes}
    assert len(d_of) == len(cubes), "the CSV repeats a cube"
    got = [(p.x, p.y, p.z) for p in m.points]
    assert set(got) == set(d_of), "marker cubes differ from the CSV's"
    assert low in ds or not fit, "the fitted range starts at the smallest D"
    assert any(d == 0 for d in ds), "the test map should hold a D = 0 cube"
    # Colours: one colour per D, luminance non-decreasing in D, D = 0 at viridis' low end.
    by_d = sorted((d_of[p], luminance(c), (c.r, c.g, c.b, c.a)) for p, c in zip(got, m.colors))
    colour_of = {}
    for d, _, c in by_d:
        assert colour_of.setdefault(d, c) == c, f"D = {d} has two colours"
        assert c[3] == 1.0, c
    lums = [l for _, l, _ in by_d]
    assert all(a <= b + 1e-9 for a, b in zip(lums, lums[1:])), "colours not monotone in D"
    # The ends of the range take viridis' ends (D at or below low: the low end).
    assert same_colour(colour_of[min(ds)], VIRIDIS_LOW), colour_of[min(ds)]
    if high in colour_of:
        assert same_colour(colour_of[high], VIRIDIS_HIGH), colour_of[high]
    if len(colour_of) > 1:
        assert lums[-1] > lums[0], "every D has the same colour"
    return len(cubes)


def check_plans(msg, plan_paths, frame, voxel):
    assert len(msg.markers) == len(plan_paths), (len(msg.markers), plan_paths)
    for n, (m, path) in enumerate(zip(msg.markers, plan_paths)):
        _, plan = rows(path)
        assert m.type == LINE_STRIP and m.id == n, (m.type, m.id)
        assert m.header.frame_id == frame
        assert m.ns.startswith("plan "), m.ns
        assert abs(m.scale.x - 0.1 * voxel) < 1e-12, m.scale
        assert [(p.x, p.y, p.z) for p in m.points] == [tuple(r[:3]) for r in plan], path
    colours = {(m.color.r, m.color.g, m.color.b) for m in msg.markers}
    assert len(colours) == len(msg.markers), "two plans share a colour"


def expected_joints(traj_csv):
    """Names (the CSV's joint columns, `(locked)` dropped), times, positions in rad."""
    header, table = rows(traj_csv)
    assert header[:8] == ["s", "t", "x", "y", "z", "alpha", "beta", "gamma"], header
    names = [h.removesuffix(" (locked)") for h in header[8:]]
    # Every joint of the test arm (paper-7r) is revolute: the CSV has degrees.
    return names, [r[1] for r in table], [[math.radians(v) for v in r[8:]] for r in table]


def close(a, b):
    return len(a) == len(b) and all(abs(x - y) <= 1e-12 * max(1.0, abs(y)) for x, y in zip(a, b))


def seconds(t):
    return t.sec + t.nanosec * 1e-9


def check_trajectory(states, trajectories, traj_csv):
    names, times, positions = expected_joints(traj_csv)
    assert len(states) == len(times), (len(states), len(times))
    for (log_time, s), t, q in zip(states, times, positions):
        assert list(s.name) == names, s.name
        assert close(list(s.position), q), (list(s.position), q)
        assert abs(seconds(s.header.stamp) - t) <= 1e-9, (s.header.stamp, t)
        assert log_time == s.header.stamp.sec * 10**9 + s.header.stamp.nanosec
        assert list(s.effort) == [] and s.header.frame_id == ""
    assert len(trajectories) == 1, len(trajectories)
    jt = trajectories[0]
    assert list(jt.joint_names) == names
    assert len(jt.points) == len(times)
    for p, t, q in zip(jt.points, times, positions):
        assert close(list(p.positions), q)
        assert abs(seconds(p.time_from_start) - t) <= 1e-9
    return len(states)


def check_indexes(path, summary):
    """Every chunk is in the summary's chunk index, every message index entry points at
    a message of its channel with its log time, and the CRCs check out (the stream
    reader validates the chunks' and the data section's; the footer's is recomputed)."""
    with open(path, "rb") as f:
        data = f.read()
    chunks, indexes = {}, []
    for record in StreamReader(io.BytesIO(data), emit_chunks=True, validate_crcs=True).records:
        if isinstance(record, Chunk):
            chunks[len(chunks)] = record
        elif isinstance(record, MessageIndex):
            indexes.append((len(chunks) - 1, record))
        elif isinstance(record, Footer):
            footer = record
    assert chunks, "the file has no chunk"
    assert len(summary.chunk_indexes) == len(chunks), (len(summary.chunk_indexes), len(chunks))
    for n, ci in enumerate(summary.chunk_indexes):
        assert isinstance(ci, ChunkIndex)
        assert data[ci.chunk_start_offset] == 0x06, "the chunk index points at a chunk"
        assert ci.uncompressed_size == len(chunks[n].data), (ci.uncompressed_size, len(chunks[n].data))
        for at in ci.message_index_offsets.values():
            assert data[at] == 0x07, "the message index offset points at a message index"
    entries = 0
    for n, mi in indexes:
        # The reader's own chunk parser gives the records in order; their offsets come
        # from each record's length field.
        by_offset, at = {}, 0
        for rec in breakup_chunk(chunks[n], validate_crc=True):
            by_offset[at] = rec
            length = int.from_bytes(chunks[n].data[at + 1 : at + 9], "little")
            at += 9 + length
        for log_time, off in mi.records:
            m = by_offset[off]
            assert isinstance(m, Message) and m.channel_id == mi.channel_id and m.log_time == log_time, (off, m)
            entries += 1
    assert entries == summary.statistics.message_count, (entries, summary.statistics.message_count)
    start = footer.summary_start
    assert zlib.crc32(data[start : len(data) - 8 - 4]) == footer.summary_crc, "the summary CRC"


def main():
    run, cubes_csv, traj_csv, frame, voxel, colour_range = sys.argv[1:7]
    plan_paths, voxel = sys.argv[7:], float(voxel)
    assert colour_range in ("fixed", "fit"), colour_range
    by_topic = {t: [] for t in TYPES}
    with open(run, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            assert channel.message_encoding == "cdr", channel
            assert schema.encoding == "ros2msg", schema.encoding
            assert TYPES[channel.topic] == schema.name, (channel.topic, schema.name)
        total = 0
        encoders = {}
        for schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=True):
            by_topic[channel.topic].append((message.log_time, msg))
            total += 1
            if schema.id not in encoders:
                encoders[schema.id] = serialize_dynamic(schema.name, schema.data.decode())[schema.name]
            again = bytes(encoders[schema.id](msg))
            assert again == message.data, f"{channel.topic}: bytes differ from mcap-ros2-support's encoding"
        assert total == summary.statistics.message_count, (total, summary.statistics.message_count)
    check_indexes(run, summary)
    [(t0, map_msg)] = by_topic["/dexspace/map"]
    assert t0 == 0
    cubes = check_map(map_msg, cubes_csv, frame, voxel, colour_range == "fit")
    if plan_paths:
        [(t0, plans_msg)] = by_topic["/dexspace/plans"]
        check_plans(plans_msg, plan_paths, frame, voxel)
    else:
        assert not by_topic["/dexspace/plans"]
    states = 0
    if traj_csv != "-":
        trajectories = [m for _, m in by_topic["/dexspace/joint_trajectory"]]
        states = check_trajectory(by_topic["/joint_states"], trajectories, traj_csv)
    else:
        assert not by_topic["/joint_states"] and not by_topic["/dexspace/joint_trajectory"]
    print(
        f"ok: {total} messages: {cubes} cubes, {len(plan_paths)} plans, {states} joint states,"
        f" frame {frame}, colour range {colour_range}"
    )


if __name__ == "__main__":
    main()
