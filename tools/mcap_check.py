#!/usr/bin/env python3
"""sortie's independent replay checker, built on the official `mcap` Python package.

It reads a replay without any of sortie's own code, so it catches what sortie's reader would
miss about sortie's writer:

- the file's top-level records: magic at both ends, every record length within the file,
  the attachment CRCs (computed here), and no CRC written as 0;
- with the `mcap` package's CRC validation on: every chunk's CRC and the data-section CRC;
- the summary (statistics, per-channel counts, chunk indexes) agrees with the messages;
- indexed reading (summary + message indexes) and linear reading see the same messages;
- every message on a `json` channel is UTF-8 JSON valid against its channel's JSON Schema,
  and, with --foxglove-schemas DIR, a channel whose schema is `foxglove.<Name>` also validates
  against Foxglove's published `DIR/foxglove.<Name>.json`;
- every message on a `protobuf` channel decodes with the `FileDescriptorSet` the file embeds
  (Google's `protobuf` package) and re-encodes to the same bytes (no unknown or duplicated
  fields); with --foxglove-schemas, an embedded `foxglove.<Name>` descriptor equals the one in
  Foxglove's published `foxglove-schemas-protobuf` package, message for message;
- `/sortie/state` agrees with `/tf`: the same positions and headings at the same times;
- in fleet-layout replays, every `/sortie/fleet` message's columns have one entry per UAV,
  and every `/fleet` point cloud is the fleet of the `/sortie/fleet` message at its time
  (positions rounded to float32, statuses equal);
- sortie's run metadata (`sortie.run` with a seed, `sortie.end`) and the embedded scenario.

Exit 0: every check passed; 1: a check failed (each failure printed); 2: unreadable.
"""

import argparse
import importlib
import io
import json
import math
import struct
import sys
import zlib
from collections import Counter
from pathlib import Path

import jsonschema
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import NonSeekingReader, SeekingReader
from mcap.stream_reader import StreamReader

MAGIC = b"\x89MCAP0\r\n"
OP_ATTACHMENT = 0x09
OP_FOOTER = 0x02


class Failures(list):
    def add(self, what):
        self.append(what)


def walk_records(data, failures):
    """Walks the top-level records by hand: lengths bounded by the file, attachment CRCs."""
    if not data.startswith(MAGIC) or not data.endswith(MAGIC):
        failures.add("magic bytes missing at the start or the end")
        return
    at, end = len(MAGIC), len(data) - len(MAGIC)
    while at < end:
        if at + 9 > end:
            failures.add(f"record header at byte {at} runs past the data")
            return
        opcode, length = data[at], struct.unpack_from("<Q", data, at + 1)[0]
        body_start = at + 9
        if length > end - body_start:
            failures.add(f"record 0x{opcode:02x} at byte {at} claims {length} bytes, more than the file holds")
            return
        body = data[body_start : body_start + length]
        if opcode == OP_ATTACHMENT:
            stored = struct.unpack_from("<I", body, len(body) - 4)[0]
            if stored == 0:
                failures.add(f"attachment at byte {at} has its CRC written as 0")
            elif zlib.crc32(body[:-4]) != stored:
                failures.add(f"attachment at byte {at}: CRC mismatch")
        if opcode == OP_FOOTER:
            check_summary_crc(data, body_start, body, failures)
        at = body_start + length
        if opcode == OP_FOOTER:
            break
    if at != end:
        failures.add(f"records end at byte {at}, the closing magic is at {end}")


def check_summary_crc(data, footer_body_start, body, failures):
    """The footer's CRC covers the summary section through the footer's second field."""
    if len(body) != 20:
        failures.add(f"footer is {len(body)} bytes, expected 20")
        return
    summary_start, _, stored = struct.unpack_from("<QQI", body)
    if summary_start == 0:
        failures.add("no summary section")
    elif stored == 0:
        failures.add("the summary CRC is written as 0")
    elif summary_start > footer_body_start or zlib.crc32(data[summary_start : footer_body_start + 16]) != stored:
        failures.add("summary section: CRC mismatch")


def linear_messages(data, failures):
    """Every record through the package's stream reader with CRC validation, and the
    messages a linear reader yields."""
    chunks = 0
    try:
        for record in StreamReader(io.BytesIO(data), validate_crcs=True, emit_chunks=True).records:
            name = type(record).__name__
            if name == "Chunk":
                chunks += 1
                if record.uncompressed_crc == 0:
                    failures.add("a chunk has its CRC written as 0")
            elif name == "DataEnd" and record.data_section_crc == 0:
                failures.add("the data-section CRC is written as 0")
    except Exception as e:  # the package raises several error types for corrupt input
        failures.add(f"linear read failed: {e}")
        return chunks, None
    try:
        reader = NonSeekingReader(io.BytesIO(data), validate_crcs=True)
        messages = [(c.topic, m.sequence, m.log_time, m.publish_time, bytes(m.data)) for _, c, m in reader.iter_messages()]
    except Exception as e:
        failures.add(f"linear message read failed: {e}")
        return chunks, None
    return chunks, messages


def check_summary(data, chunks, linear, failures):
    reader = SeekingReader(io.BytesIO(data), validate_crcs=True)
    summary = reader.get_summary()
    if summary is None:
        failures.add("no summary section")
        return reader, None
    stats = summary.statistics
    if stats is None:
        failures.add("the summary has no statistics record")
    elif linear is not None:
        if stats.message_count != len(linear):
            failures.add(f"statistics count {stats.message_count} messages, the file holds {len(linear)}")
        by_topic = Counter(topic for topic, *_ in linear)
        for channel_id, count in stats.channel_message_counts.items():
            topic = summary.channels[channel_id].topic
            if by_topic.get(topic, 0) != count:
                failures.add(f"statistics count {count} messages on {topic}, the file holds {by_topic.get(topic, 0)}")
        if linear and (stats.message_start_time, stats.message_end_time) != (
            min(m[2] for m in linear),
            max(m[2] for m in linear),
        ):
            failures.add("statistics message start/end times disagree with the messages")
        if stats.chunk_count != chunks:
            failures.add(f"statistics count {stats.chunk_count} chunks, the file holds {chunks}")
    if len(summary.chunk_indexes) != chunks:
        failures.add(f"{len(summary.chunk_indexes)} chunk indexes for {chunks} chunks")
    try:
        indexed = [(c.topic, m.sequence, m.log_time, m.publish_time, bytes(m.data)) for _, c, m in reader.iter_messages()]
    except Exception as e:
        failures.add(f"indexed read failed: {e}")
        return reader, summary
    if linear is not None and sorted(indexed) != sorted(linear):
        failures.add("indexed and linear reading see different messages")
    return reader, summary


def check_messages(summary, linear, published, failures):
    validators, bad = {}, Counter()
    for channel in summary.channels.values():
        schema = summary.schemas.get(channel.schema_id)
        if channel.message_encoding != "json" or schema is None:
            continue
        checks = []
        if schema.encoding != "jsonschema":
            failures.add(f"{channel.topic}: json channel with schema encoding {schema.encoding!r}")
            continue
        try:
            checks.append(("its own schema", jsonschema.Draft202012Validator(json.loads(schema.data))))
        except Exception as e:
            failures.add(f"{channel.topic}: schema {schema.name} is not valid JSON Schema: {e}")
        if published is not None and schema.name.startswith("foxglove."):
            path = published / f"{schema.name}.json"
            if not path.exists():
                failures.add(f"{channel.topic}: no published schema {path.name} to check {schema.name} against")
            else:
                checks.append((f"Foxglove's published {schema.name}", jsonschema.Draft202012Validator(json.loads(path.read_text()))))
        validators[channel.topic] = checks
    for topic, seq, log_time, _, payload in linear or []:
        if topic not in validators:
            continue
        try:
            value = json.loads(payload.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            bad[topic] += 1
            if bad[topic] <= 3:
                failures.add(f"{topic} message {seq} at {log_time} ns is not UTF-8 JSON: {e}")
            continue
        for what, validator in validators[topic]:
            error = jsonschema.exceptions.best_match(validator.iter_errors(value))
            if error is not None:
                bad[topic] += 1
                if bad[topic] <= 3:
                    failures.add(f"{topic} message {seq} at {log_time} ns fails {what}: {error.message}")
    for topic, n in bad.items():
        if n > 3:
            failures.add(f"{topic}: {n} invalid messages in all")


def protobuf_class(schema):
    """The message class a protobuf channel's embedded FileDescriptorSet defines."""
    files = list(descriptor_pb2.FileDescriptorSet.FromString(schema.data).file)
    pool, added = descriptor_pool.DescriptorPool(), set()
    while files:
        ready = [f for f in files if all(d in added for d in f.dependency)]
        if not ready:
            raise ValueError(f"files with unresolved imports: {[f.name for f in files]}")
        for f in ready:
            pool.Add(f)
            added.add(f.name)
            files.remove(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def published_mismatches(descriptor):
    """Where an embedded foxglove.* message differs from Foxglove's published package."""
    out, seen, todo = [], set(), [descriptor]
    while todo:
        d = todo.pop()
        if d.full_name in seen or not d.full_name.startswith("foxglove."):
            continue
        seen.add(d.full_name)
        name = d.full_name.removeprefix("foxglove.")
        try:
            ref = getattr(importlib.import_module(f"foxglove_schemas_protobuf.{name}_pb2"), name).DESCRIPTOR
        except (ImportError, AttributeError):
            out.append(f"{d.full_name} is not in foxglove-schemas-protobuf")
            continue
        mine, theirs = descriptor_pb2.DescriptorProto(), descriptor_pb2.DescriptorProto()
        d.CopyToProto(mine)
        ref.CopyToProto(theirs)
        for proto in (mine, theirs):  # json_name is derived from the name; compilers differ in writing it
            for f in proto.field:
                f.ClearField("json_name")
        if mine != theirs:
            out.append(f"{d.full_name} differs from Foxglove's published definition")
        todo.extend(f.message_type for f in d.fields if f.message_type is not None)
    return out


def check_protobuf_messages(summary, linear, published, failures):
    classes, bad, decoded = {}, Counter(), {}
    for channel in summary.channels.values():
        schema = summary.schemas.get(channel.schema_id)
        if channel.message_encoding != "protobuf" or schema is None:
            continue
        if schema.encoding != "protobuf":
            failures.add(f"{channel.topic}: protobuf channel with schema encoding {schema.encoding!r}")
            continue
        try:
            classes[channel.topic] = protobuf_class(schema)
        except Exception as e:
            failures.add(f"{channel.topic}: schema {schema.name} is not a usable FileDescriptorSet: {e}")
            continue
        if published is not None and schema.name.startswith("foxglove."):
            for m in published_mismatches(classes[channel.topic].DESCRIPTOR):
                failures.add(f"{channel.topic}: {m}")
    for topic, seq, log_time, _, payload in linear or []:
        if topic not in classes:
            continue
        try:
            msg = classes[topic].FromString(payload)
            if msg.SerializeToString(deterministic=True) != payload:
                raise ValueError("it does not re-encode to the same bytes (unknown or repeated fields)")
        except Exception as e:
            bad[topic] += 1
            if bad[topic] <= 3:
                failures.add(f"{topic} message {seq} at {log_time} ns does not decode with its schema: {e}")
            continue
        decoded.setdefault(topic, []).append((log_time, msg))
    for topic, n in bad.items():
        if n > 3:
            failures.add(f"{topic}: {n} undecodable messages in all")
    check_state_matches_tf(decoded, failures)
    check_fleet_view(decoded, failures)


def check_state_matches_tf(decoded, failures):
    """Two channels written by different code: a UAV's /sortie/state position and heading must
    be its /tf transform at the same time."""
    tf = {}
    for t, msg in decoded.get("/tf", []):
        for x in msg.transforms:
            tf[(t, x.child_frame_id)] = x
    wrong = 0
    for t, msg in decoded.get("/sortie/state", []):
        for u in msg.uavs:
            x = tf.get((t, f"uav/{u.id}"))
            half = u.heading / 2
            ok = (
                x is not None
                and (x.translation.x, x.translation.y) == (u.x, u.y)
                and abs(x.rotation.z - math.sin(half)) < 1e-12
                and abs(x.rotation.w - math.cos(half)) < 1e-12
            )
            if not ok:
                wrong += 1
                if wrong <= 3:
                    failures.add(f"/sortie/state at {t} ns: UAV {u.id} is not where /tf puts uav/{u.id}")
    if wrong > 3:
        failures.add(f"/sortie/state: {wrong} UAV states disagree with /tf in all")


FLEET_COLUMNS = ("x", "y", "heading", "speed", "turn_rate", "status")
# foxglove.PackedElementField numeric types this checker reads: FLOAT32, FLOAT64, UINT8.
POINT_FORMATS = {7: "<f", 8: "<d", 1: "<B"}


def check_fleet_view(decoded, failures):
    """Fleet layout: `/sortie/fleet` columns of equal length, and each `/fleet` point cloud the
    picture of the `/sortie/fleet` state at the same time."""
    fleet = {}
    for t, msg in decoded.get("/sortie/fleet", []):
        lengths = {name: len(getattr(msg, name)) for name in FLEET_COLUMNS}
        if any(n != len(msg.id) for n in lengths.values()):
            failures.add(f"/sortie/fleet at {t} ns: columns of different lengths {len(msg.id)} ids, {lengths}")
            continue
        fleet[t] = msg
    for t, cloud in decoded.get("/fleet", []):
        state = fleet.get(t)
        if state is None:
            failures.add(f"/fleet at {t} ns: no /sortie/fleet state at that time")
            continue
        fields = {f.name: f for f in cloud.fields}
        if not {"x", "y", "status"} <= fields.keys() or any(fields[n].type not in POINT_FORMATS for n in ("x", "y", "status")):
            failures.add(f"/fleet at {t} ns: fields {sorted(fields)} lack x, y or status of a known type")
            continue
        stride, data = cloud.point_stride, cloud.data
        if stride == 0 or len(data) != stride * len(state.id):
            failures.add(f"/fleet at {t} ns: {len(data)} bytes for {len(state.id)} UAVs of stride {stride}")
            continue

        def column(name):
            fmt = POINT_FORMATS[fields[name].type]
            return [struct.unpack_from(fmt, data, i * stride + fields[name].offset)[0] for i in range(len(state.id))]

        f32 = lambda v: struct.unpack("<f", struct.pack("<f", v))[0]
        xs, ys, statuses = column("x"), column("y"), column("status")
        for i, uav in enumerate(state.id):
            if (xs[i], ys[i]) != (f32(state.x[i]), f32(state.y[i])) or statuses[i] != state.status[i]:
                failures.add(f"/fleet at {t} ns: point {i} is not UAV {uav} of /sortie/fleet")
                break


def check_sortie_records(reader, failures):
    metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    run = metadata.get("sortie.run")
    if run is None or not run.get("seed", "").isdigit():
        failures.add("no sortie.run metadata with a seed")
    if "outcome" not in metadata.get("sortie.end", {}):
        failures.add("no sortie.end metadata with the outcome")
    names = [a.name for a in reader.iter_attachments()]
    if "scenario.ron" not in names:
        failures.add("no scenario.ron attachment")


def check_file(path, published):
    """Returns (failures, report) or raises OSError for an unreadable file."""
    data = Path(path).read_bytes()
    failures = Failures()
    walk_records(data, failures)
    if failures:
        return failures, {}
    chunks, linear = linear_messages(data, failures)
    try:
        reader, summary = check_summary(data, chunks, linear, failures)
    except Exception as e:
        failures.add(f"summary read failed: {e}")
        return failures, {}
    if summary is not None:
        check_messages(summary, linear, published, failures)
        check_protobuf_messages(summary, linear, published, failures)
        try:
            check_sortie_records(reader, failures)
        except Exception as e:
            failures.add(f"metadata or attachment read failed: {e}")
    counts = Counter(topic for topic, *_ in linear or [])
    return failures, {"file": str(path), "bytes": len(data), "chunks": chunks, "messages": dict(sorted(counts.items()))}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("replays", nargs="+", help="MCAP files")
    parser.add_argument("--foxglove-schemas", type=Path, help="folder of Foxglove's published foxglove.*.json schemas; protobuf channels are then also checked against the foxglove-schemas-protobuf package")
    parser.add_argument("--quiet", action="store_true", help="print failures only")
    args = parser.parse_args()
    failed = False
    for path in args.replays:
        try:
            failures, report = check_file(path, args.foxglove_schemas)
        except OSError as e:
            print(f"{path}: unreadable: {e}", file=sys.stderr)
            sys.exit(2)
        for f in failures:
            print(f"{path}: {f}")
        failed |= bool(failures)
        if not args.quiet:
            print(json.dumps({**report, "ok": not failures}))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
