#!/usr/bin/env python3
"""Independent check of redrock MCAP files with the official Python readers.

Decodes every message of every file with `mcap` + `mcap-protobuf-support`, using only the
schemas embedded in the file (no redrock code), and checks the topic contract and a few
cross-channel invariants. Exit code 0 if every file passes, 1 otherwise.

Usage: check_mcap.py FILE.mcap [FILE.mcap ...]
"""

import sys
import tomllib
from collections import Counter

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

TOPICS = {
    "/run": "redrock.v1.RunInfo",
    "/world": "redrock.v1.World",
    "/frames": "redrock.v1.Frame",
    "/epochs": "redrock.v1.EpochSummary",
    "/events": "redrock.v1.Event",
    "/generations": "redrock.v1.GenerationSummary",
    "/genomes": "redrock.v1.Checkpoint",
}
# RecordLevel enum: 1 summary, 2 events, 3 frames.
REQUIRED = {1: {"/run", "/world", "/epochs"}, 2: {"/run", "/world", "/epochs", "/events"}}
REQUIRED[3] = REQUIRED[2] | {"/frames"}


def check(path: str) -> list[str]:
    problems = []
    counts = Counter()
    run = None
    last_log_time = -1
    last_frame = None
    epochs = []
    deliveries = 0
    # Per epoch key (generation, epoch, test): the valued cells of its /world, and its rock
    # events in file order, for the exhaustion recomputed from events alone.
    worlds = {}
    rock_events = {}
    generations = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        if header.profile != "redrock":
            problems.append(f"header profile {header.profile!r}, expected 'redrock'")
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            counts[channel.topic] += 1
            if channel.topic not in TOPICS:
                problems.append(f"unexpected topic {channel.topic}")
                continue
            if schema.name != TOPICS[channel.topic] or schema.encoding != "protobuf":
                problems.append(f"{channel.topic}: schema {schema.name} ({schema.encoding})")
            if message.log_time < last_log_time:
                problems.append(f"log_time decreases at sequence {message.sequence}")
            last_log_time = message.log_time
            if channel.topic == "/run":
                run = decoded
            elif channel.topic == "/frames":
                n = run.agent_count
                for field in ("x_voxels", "y_voxels", "z_voxels", "activity", "energy_deciunits", "fov_voxels"):
                    if len(getattr(decoded, field)) != n:
                        problems.append(f"frame {decoded.iteration}: {field} has {len(getattr(decoded, field))} != {n}")
                last_frame = decoded
            elif channel.topic == "/epochs":
                epochs.append(decoded)
            elif channel.topic == "/world":
                worlds[(decoded.generation, decoded.epoch, decoded.test)] = decoded
            elif channel.topic == "/generations":
                generations.append(decoded)
            elif channel.topic == "/events":
                if decoded.kind == 2:  # EVENT_KIND_DELIVERY
                    deliveries += 1
                if decoded.kind in (1, 2, 6):
                    key = (decoded.generation, decoded.epoch, decoded.test)
                    rock_events.setdefault(key, []).append(decoded)
        attachments = [a.name for a in reader.iter_attachments()]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    if run is None:
        return problems + ["no /run message"]
    if run.schema_version.major != 1:
        problems.append(f"schema major {run.schema_version.major}")
    missing = REQUIRED[run.record_level] - set(counts)
    if missing:
        problems.append(f"record level {run.record_level} but no messages on {sorted(missing)}")
    if "config.toml" not in attachments:
        problems.append("no config.toml attachment")
    if metadata.get("redrock.run", {}).get("config_toml") != run.config_toml:
        problems.append("metadata config differs from /run config")
    for e in epochs:
        total = [sum(x) for x in zip(e.iterations_detect, e.iterations_evaluate, e.iterations_move,
                                     e.iterations_communicate, e.iterations_recharge, e.iterations_idle)]
        if any(t != e.iterations for t in total):
            problems.append(f"epoch {e.generation}/{e.epoch}: activity iterations do not sum to {e.iterations}")
    # Events cover the heuristic run, and for NE runs the detail generations and the test.
    if run.record_level >= 2 and run.method == 1 and epochs and deliveries != sum(e.rrvg for e in epochs):
        problems.append(f"{deliveries} delivery events but RRVG {sum(e.rrvg for e in epochs)}")
    if run.method in (2, 3, 4):
        if counts["/generations"] == 0 or counts["/genomes"] == 0:
            problems.append("NE run without /generations or /genomes")
        if sum(1 for e in epochs if e.test) != 1:
            problems.append("NE run without exactly one test simulation")
    problems += check_exhaustion(run, epochs, worlds, rock_events, generations)
    problems += check_bursts(path, run, epochs, generations)
    # The frame of an epoch's last iteration shows its final RRVG (strides may skip it).
    if last_frame is not None and epochs and last_frame.iteration == epochs[-1].iterations - 1 \
            and last_frame.rrvg != epochs[-1].rrvg:
        problems.append(f"last frame rrvg {last_frame.rrvg} != epoch rrvg {epochs[-1].rrvg}")
    print(f"{path}: {sum(counts.values())} messages decoded " + ", ".join(f"{t}={c}" for t, c in sorted(counts.items())))
    return problems


def exhaustion_from_events(world, events):
    """(valued rocks, distinct evaluated, distinct delivered, iteration of the evaluation that
    reached ceil(v/2), of the one that reached ceil(9v/10)) from a /world and its events."""
    v = len(world.valued_rock_cells)
    size = world.size_voxels
    evaluated, delivered, firsts = set(), set(), []
    for e in events:
        if e.kind == 6:
            continue
        cell = e.rock_x_voxels + e.rock_y_voxels * size
        if e.kind == 1 and cell not in evaluated:
            evaluated.add(cell)
            firsts.append(e.iteration)
        elif e.kind == 2:
            delivered.add(cell)
    half, ninety = -(-v // 2), -(-9 * v // 10)
    at = lambda k: firsts[k - 1] if v > 0 and len(firsts) >= k else None
    return v, len(evaluated), len(delivered), at(half), at(ninety)


def fields(x):
    opt = lambda name: getattr(x, name) if x.HasField(name) else None
    return (x.valued_rocks, x.valued_evaluated, x.valued_delivered,
            opt("iteration_half_evaluated"), opt("iteration_ninety_evaluated"))


def check_exhaustion(run, epochs, worlds, rock_events, generations):
    """Every epoch recorded with its valued cells and events: its /epochs exhaustion equals
    the one recomputed from its events. An NE run's last generation, tested on the test
    world with the team the final test runs, reports the same exhaustion as that test."""
    problems = []
    if run.schema_version.minor < 3 or run.record_level < 2:
        return problems
    test_epoch = None
    for e in epochs:
        key = (e.generation, e.epoch, e.test)
        if e.test:
            test_epoch = e
        world = worlds.get(key)
        if not e.HasField("exhaustion"):
            problems.append(f"epoch {key}: no exhaustion in a schema 1.3 file")
            continue
        if world is None or world.valued_rocks_omitted:
            continue
        events = rock_events.get(key, [])
        want = exhaustion_from_events(world, events)
        if fields(e.exhaustion) != want:
            problems.append(f"epoch {key}: exhaustion {fields(e.exhaustion)}, from events {want}")
        # Every valued rock's evaluation follows a detection of it by its detector.
        detected = {}
        for ev in events:
            if ev.kind == 6:
                detected.setdefault((ev.agent, ev.rock_x_voxels, ev.rock_y_voxels), ev.iteration)
            elif ev.kind == 1:
                t = detected.get((ev.detector, ev.rock_x_voxels, ev.rock_y_voxels))
                if t is None or t > ev.iteration:
                    problems.append(f"epoch {key}: rock ({ev.rock_x_voxels}, {ev.rock_y_voxels}) "
                                    f"evaluated at {ev.iteration} without an earlier detection "
                                    f"by its detector {ev.detector}")
                    break
    if generations and test_epoch is not None and generations[-1].HasField("test_exhaustion"):
        if fields(generations[-1].test_exhaustion) != fields(test_epoch.exhaustion):
            problems.append(f"last generation's test {fields(generations[-1].test_exhaustion)} "
                            f"differs from the test simulation's {fields(test_epoch.exhaustion)}")
    if run.method in (2, 3, 4) and generations and generations[0].generation == 0 \
            and not generations[0].HasField("random_team_rrvg"):
        problems.append("generation 0 without the random team's test")
    return problems


def check_bursts(path, run, epochs, generations):
    """Schema 1.4, conventional NE and CONE: each unit's best fitness so far, its generations
    without improving its best since the last burst, and its bursts, recomputed from the
    lifetime epochs' credits and genotype indices by ESP's rule as docs/model.md states it
    (conventional NE: one unit, a genotype's fitness its mean credit; CONE: a unit per agent,
    a controller's fitness its agent's credit in one epoch). A file named *-bursts.mcap must
    hold a burst."""
    problems = []
    if run.schema_version.minor < 4 or run.method not in (2, 3):
        return problems
    evolution = tomllib.loads(run.config_toml)["evolution"]
    window = evolution["burst_stagnation_generations"] if evolution["burst"] == "stagnation" else None
    lifetime = {}
    for e in epochs:
        if not e.test and e.epoch < evolution["epochs"]:
            lifetime.setdefault(e.generation, []).append(e)
    units = 1 if run.method == 2 else run.agent_count
    best = [float("-inf")] * units
    phase = [float("-inf")] * units
    stagnant = [0] * units
    bursts = 0
    for g in generations:
        lives = lifetime.get(g.generation, [])
        if not lives or any(len(e.genotypes) != run.agent_count for e in lives):
            problems.append(f"generation {g.generation}: lifetime epochs without genotype indices")
            return problems
        if run.method == 2:
            sums = {}
            for e in lives:
                for a, used in enumerate(e.genotypes):
                    s, n = sums.get(used.indices[0], (0.0, 0))
                    sums[used.indices[0]] = (s + e.credit[a], n + 1)
            gen_best = [max(s / n for s, n in sums.values())]
        else:
            gen_best = [max(e.credit[a] for e in lives) for a in range(units)]
        if not (len(g.burst) == len(g.stagnant_generations) == len(g.best_fitness_so_far) == units):
            problems.append(f"generation {g.generation}: {len(g.burst)} burst values, "
                            f"{len(g.stagnant_generations)} stagnation counts and "
                            f"{len(g.best_fitness_so_far)} best fitnesses for {units} units")
            return problems
        for u in range(units):
            f = gen_best[u]
            best[u] = max(best[u], f)
            if f > phase[u]:
                phase[u], stagnant[u] = f, 0
            else:
                stagnant[u] += 1
            burst = window is not None and stagnant[u] >= window
            got = (g.best_fitness_so_far[u], g.stagnant_generations[u], g.burst[u])
            if abs(got[0] - best[u]) > 1e-9 * max(1.0, abs(best[u])) or got[1:] != (stagnant[u], burst):
                problems.append(f"generation {g.generation} unit {u}: recorded {got}, from the "
                                f"epochs {(best[u], stagnant[u], burst)}")
                return problems
            if burst:
                bursts += 1
                phase[u], stagnant[u] = float("-inf"), 0
    if path.endswith("-bursts.mcap") and bursts == 0:
        problems.append("no unit burst in a run made to burst")
    return problems


def main() -> int:
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    failed = 0
    for path in sys.argv[1:]:
        problems = check(path)
        for p in problems:
            print(f"{path}: FAIL {p}", file=sys.stderr)
        failed += bool(problems)
    print(f"{len(sys.argv) - 1 - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
