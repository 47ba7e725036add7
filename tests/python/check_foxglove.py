#!/usr/bin/env python3
"""Independent check of `redrock replay RUN.mcap --foxglove OUT.mcap`.

Reads OUT.mcap with the official Python `mcap` reader and decodes every message with
Foxglove's own classes (`foxglove-schemas-protobuf`), or, for redrock's one extra message,
with the descriptor embedded in the file. Reads RUN.mcap with `mcap` + `mcap-protobuf-support`
(its embedded schemas), and checks the output against the raw frames and events of the
replayed epoch, recomputed here without redrock code:

- every channel's schema is one of Foxglove's (by name, with the same fields as Foxglove's
  published schema) or redrock.foxglove.v1.SwarmStats; every message decodes as its schema
  and re-encodes to the same bytes (nothing unknown, nothing lost);
- one /scene/agents message per replayed frame, with one entity per agent of the frame, at
  the frame's position (within one voxel), coloured by activity (one colour per activity);
- the rock clouds: at every message, the cells of each state equal those the events up to
  its iteration give (evaluation, then delivery, of the world's valued rocks); /stats counts
  likewise at every frame;
- one foxglove.Log per event of the epoch; log times on the fixed clock (iteration i at i s).

Exit code 0 if every pair passes, 1 otherwise.

Usage: check_foxglove.py RUN.mcap OUT.mcap [RUN.mcap OUT.mcap ...]
"""

import importlib
import struct
import sys
from collections import Counter, defaultdict

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import NonSeekingReader, make_reader
from mcap_protobuf.decoder import DecoderFactory

# Topic -> schema name: the output's contract (replay/src/foxglove/mod.rs, docs/foxglove.md).
TOPICS = {
    "/tf": "foxglove.FrameTransform",
    "/scene/world": "foxglove.SceneUpdate",
    "/scene/agents": "foxglove.SceneUpdate",
    "/scene/links": "foxglove.SceneUpdate",
    "/rocks/unseen": "foxglove.PointCloud",
    "/rocks/evaluated": "foxglove.PointCloud",
    "/rocks/delivered": "foxglove.PointCloud",
    "/stats": "redrock.foxglove.v1.SwarmStats",
    "/events": "foxglove.Log",
}
ROCK_TOPICS = ["/rocks/unseen", "/rocks/evaluated", "/rocks/delivered"]
NANOS = 1_000_000_000
# redrock.v1.EventKind values (from the run file's own descriptor, checked below).
EVALUATION, DELIVERY = "EVENT_KIND_EVALUATION", "EVENT_KIND_DELIVERY"


def foxglove_class(schema_name):
    """Foxglove's published class for `foxglove.X` (None if Foxglove has no such schema)."""
    short = schema_name.removeprefix("foxglove.")
    try:
        module = importlib.import_module(f"foxglove_schemas_protobuf.{short}_pb2")
    except ImportError:
        return None
    return getattr(module, short, None)


def embedded_class(schema):
    """The class of a message from the FileDescriptorSet embedded in the schema record."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def same_fields(embedded, published):
    """The embedded descriptor of a Foxglove message has the published one's fields."""
    a = {(f.name, f.number, f.type) for f in embedded.DESCRIPTOR.fields}
    b = {(f.name, f.number, f.type) for f in published.DESCRIPTOR.fields}
    return a == b


def read_run(path):
    """The run file's worlds, frames and events, by epoch key (generation, epoch, test)."""
    worlds, frames, events = {}, defaultdict(list), defaultdict(list)
    kind_name = None
    with open(path, "rb") as f:
        # Streamed, not seeking: a killed run's .partial has no summary, and is read as far
        # as it goes, as redrock reads it.
        reader = NonSeekingReader(f, decoder_factories=[DecoderFactory()])
        messages = reader.iter_decoded_messages(log_time_order=False)
        while True:
            try:
                _, channel, _, m = next(messages)
            except StopIteration:
                break
            except Exception as e:  # noqa: BLE001 - where a cut file ends
                print(f"  {path}: read up to: {type(e).__name__}", file=sys.stderr)
                break
            if channel.topic == "/world":
                worlds[(m.generation, m.epoch, m.test)] = m
            elif channel.topic == "/frames":
                frames[(m.generation, m.epoch, m.test)].append(m)
            elif channel.topic == "/events":
                if kind_name is None:
                    kind_name = type(m).DESCRIPTOR.fields_by_name["kind"].enum_type
                events[(m.generation, m.epoch, m.test)].append(
                    (m.iteration, kind_name.values_by_number[m.kind].name, m)
                )
    return worlds, frames, events


def rock_states_by_iteration(world, events):
    """Per iteration: the state (0 unseen, 1 evaluated, 2 delivered) of every valued cell
    after that iteration's events, as a function iteration -> {cell: state}."""
    size = world.size_voxels
    valued = set(world.valued_rock_cells)
    state = {c: 0 for c in valued}
    changes = []  # (iteration, cell, new state), in event order
    for iteration, kind, e in events:
        target = {EVALUATION: 1, DELIVERY: 2}.get(kind)
        if target is None or e.rock_x_voxels >= size:
            continue
        cell = e.rock_y_voxels * size + e.rock_x_voxels
        if cell in valued and state[cell] < target:
            state[cell] = target
            changes.append((iteration, cell, target))
    return valued, changes


class Sweep:
    """The rock states after the events up to an iteration, for queries in time order."""

    def __init__(self, valued, changes):
        self.sets = [set(valued), set(), set()]
        self.state = {c: 0 for c in valued}
        self.changes = changes
        self.next = 0

    def at(self, iteration):
        while self.next < len(self.changes) and self.changes[self.next][0] <= iteration:
            _, cell, target = self.changes[self.next]
            self.sets[self.state[cell]].discard(cell)
            self.sets[target].add(cell)
            self.state[cell] = target
            self.next += 1
        return self.sets


def cloud_cells(cloud, size):
    fields = {f.name: (f.offset, f.type) for f in cloud.fields}
    assert {"x", "y", "z", "red", "green", "blue", "alpha"} <= fields.keys(), fields
    cells = []
    data = cloud.data
    for off in range(0, len(data), cloud.point_stride):
        x, y, _ = struct.unpack_from("<fff", data, off + fields["x"][0])
        cells.append(int(y) * size + int(x))
    return cells


def check(run_path, out_path):
    problems = []
    worlds, frames, events = read_run(run_path)
    counts = Counter()
    decoded = defaultdict(list)  # topic -> [(log_time, message)]
    meta = {}
    with open(out_path, "rb") as f:
        reader = make_reader(f)
        for record in reader.iter_metadata():
            if record.name == "redrock.replay":
                meta = dict(record.metadata)
        classes = {}
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            expected = TOPICS.get(channel.topic)
            if expected is None:
                problems.append(f"unexpected topic {channel.topic}")
                continue
            if schema.name != expected or schema.encoding != "protobuf":
                problems.append(f"{channel.topic}: schema {schema.name} ({schema.encoding})")
                continue
            if channel.message_encoding != "protobuf":
                problems.append(f"{channel.topic}: message encoding {channel.message_encoding}")
            if schema.id not in classes:
                embedded = embedded_class(schema)
                if schema.name.startswith("foxglove."):
                    published = foxglove_class(schema.name)
                    if published is None:
                        problems.append(f"{schema.name} is not one of Foxglove's schemas")
                        published = embedded
                    elif not same_fields(embedded, published):
                        problems.append(f"{schema.name}: embedded fields differ from Foxglove's")
                    classes[schema.id] = published
                else:
                    classes[schema.id] = embedded
            cls = classes[schema.id]
            m = cls.FromString(message.data)
            if m.SerializeToString(deterministic=True) != message.data:
                problems.append(f"{channel.topic}: message {message.sequence} does not re-encode")
            if message.log_time % NANOS:
                problems.append(f"{channel.topic}: log time {message.log_time} off the clock")
            counts[channel.topic] += 1
            decoded[channel.topic].append((message.log_time, m))
    if not meta:
        return problems + ["no redrock.replay metadata record"]
    key = (int(meta["generation"]), int(meta["epoch"]), meta["test"] == "true")
    first, end, stride = (int(meta[k]) for k in ("first_iteration", "end_iteration", "stride"))
    world = worlds.get(key)
    if world is None:
        return problems + [f"epoch {key} is not in {run_path}"]
    size = world.size_voxels
    replayed = [
        fr for fr in frames[key] if first <= fr.iteration < end and (fr.iteration - first) % stride == 0
    ]
    epoch_events = [e for e in events[key] if e[0] < end]

    # Explorers: one message per replayed frame, one entity per agent, at its position.
    agents = decoded["/scene/agents"]
    if len(agents) != len(replayed):
        problems.append(f"{len(agents)} /scene/agents messages for {len(replayed)} frames")
    colour_of = {}
    for (log_time, update), frame in zip(agents, replayed):
        if log_time != frame.iteration * NANOS:
            problems.append(f"agents at {log_time} for frame {frame.iteration}")
            break
        n = len(frame.x_voxels)
        ids = [e.id for e in update.entities]
        if ids != [f"agent-{a}" for a in range(n)]:
            problems.append(f"frame {frame.iteration}: entities {ids[:3]}... for {n} agents")
            break
        for a, e in enumerate(update.entities):
            p = e.spheres[0].pose.position
            want = (frame.x_voxels[a], frame.y_voxels[a], frame.z_voxels[a])
            if max(abs(p.x - want[0]), abs(p.y - want[1]), abs(p.z - want[2])) > 1.0:
                problems.append(f"frame {frame.iteration} agent {a}: at {p} not {want}")
                break
            if e.frame_id != "world" or e.timestamp.seconds != frame.iteration:
                problems.append(f"frame {frame.iteration} agent {a}: frame/timestamp")
                break
            c = e.spheres[0].color
            colour = (round(c.r, 6), round(c.g, 6), round(c.b, 6))
            act = frame.activity[a] if a < len(frame.activity) else None
            if colour_of.setdefault(act, colour) != colour:
                problems.append(f"activity {act}: two colours")
        else:
            continue
        break
    if len(set(colour_of.values())) != len(colour_of):
        problems.append(f"two activities share a colour: {colour_of}")
    if len(colour_of) < 2 and replayed:
        problems.append(f"only {len(colour_of)} activity seen: the check shows too little")

    # Rocks: every cloud against the events up to its iteration.
    valued, changes = rock_states_by_iteration(world, epoch_events)
    clouds = {t: decoded[t] for t in ROCK_TOPICS}
    for state, topic in enumerate(ROCK_TOPICS):
        if not clouds[topic]:
            problems.append(f"{topic}: no message")
            continue
        sweep = Sweep(valued, changes)
        for log_time, cloud in clouds[topic]:
            iteration = log_time // NANOS
            want = sweep.at(iteration)[state]
            got = cloud_cells(cloud, size)
            if len(got) != len(want) or set(got) != want:
                problems.append(
                    f"{topic} at iteration {iteration}: {len(got)} rocks, events say {len(want)}"
                )
                break
        final = Sweep(valued, changes).at(end)[state]
        if set(cloud_cells(clouds[topic][-1][1], size)) != final:
            problems.append(f"{topic}: the last cloud is not the epoch's end ({len(final)} rocks)")
    stats = decoded["/stats"]
    if len(stats) != len(replayed):
        problems.append(f"{len(stats)} /stats messages for {len(replayed)} frames")
    sweep = Sweep(valued, changes)
    for (log_time, s), frame in zip(stats, replayed):
        sets = sweep.at(frame.iteration)
        truth = (len(sets[1]), len(sets[2]), len(valued))
        if (s.evaluated_rocks, s.delivered_rocks, s.valued_rocks) != truth:
            problems.append(f"/stats at {frame.iteration}: rock counts differ from the events")
            break
        if s.rrvg != frame.rrvg:
            problems.append(f"/stats at {frame.iteration}: rrvg {s.rrvg} not {frame.rrvg}")
            break
    if changes and not any(t == 2 for _, _, t in changes):
        problems.append("no delivery in the epoch: the check shows too little")

    # Events: one log message per event of the replayed range.
    logged = [e for e in epoch_events if e[0] >= first]
    if counts["/events"] != len(logged):
        problems.append(f"{counts['/events']} log messages for {len(logged)} events")
    for (log_time, m), (iteration, _, _) in zip(decoded["/events"], logged):
        if log_time != iteration * NANOS or m.timestamp.seconds != iteration:
            problems.append(f"event at iteration {iteration} logged at {log_time}")
            break
    for topic in ("/tf", "/scene/world"):
        if counts[topic] != 1:
            problems.append(f"{topic}: {counts[topic]} messages, expected 1")
    return problems


def main() -> int:
    args = sys.argv[1:]
    if not args or len(args) % 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    failed = False
    for run_path, out_path in zip(args[::2], args[1::2]):
        problems = check(run_path, out_path)
        status = "ok" if not problems else "FAILED"
        print(f"{out_path}: {status}")
        for p in problems[:20]:
            print(f"  {p}")
        failed |= bool(problems)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
