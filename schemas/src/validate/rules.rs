//! The rules: each message checked against the header and its epoch ([`Validator::check`]
//! and the per-topic checks it calls).

use super::{
    EPOCH_PER_AGENT, EPOCH_PER_AGENT_LIFETIME, EPOCH_PER_AGENT_SINCE_1_2, EpochFacts, EpochState,
    FOV_VOXELS, FRAME_PER_AGENT, Header, Integrity, MAX_FIRST_GLOBAL_ITERATION,
    MAX_ITERATIONS_PER_EPOCH, PerAgent, Validator, Verdict, Violation,
};
use crate::proto;
use crate::reader::LogMessage;
use crate::topic::Record;

/// The message being checked, for naming violations.
pub(super) struct Ctx {
    topic: &'static str,
    sequence: u32,
}

impl Ctx {
    pub(super) fn new(topic: &'static str, sequence: u32) -> Self {
        Self { topic, sequence }
    }

    pub(super) fn bad(&self, field: &'static str, problem: impl Into<String>) -> Violation {
        Violation {
            topic: self.topic,
            sequence: self.sequence,
            field,
            problem: problem.into(),
        }
    }

    /// Every per-agent field of `fields` holds `n` values.
    pub(super) fn per_agent<M>(
        &self,
        m: &M,
        fields: &[PerAgent<M>],
        n: usize,
    ) -> Result<(), Violation> {
        for f in fields {
            let len = (f.len)(m);
            ensure!(
                self,
                len == n,
                f.name,
                "{len} values; one per agent: /run agent_count is {n}"
            );
        }
        Ok(())
    }

    /// The first agent whose value fails `ok`, as a violation of `field`.
    pub(super) fn each<T: Copy + std::fmt::Debug>(
        &self,
        field: &'static str,
        values: &[T],
        ok: impl Fn(T) -> bool,
        valid: impl FnOnce() -> String,
    ) -> Result<(), Violation> {
        match values.iter().position(|&v| !ok(v)) {
            None => Ok(()),
            Some(agent) => Err(self.bad(
                field,
                format!("agent {agent} has {:?}; valid {}", values[agent], valid()),
            )),
        }
    }

    /// `value` (an agent id in `field`) is below `agents`.
    pub(super) fn agent(
        &self,
        field: &'static str,
        value: u32,
        agents: u32,
    ) -> Result<(), Violation> {
        ensure!(
            self,
            value < agents,
            field,
            "agent {value}; valid 0..{agents} (/run agent_count)"
        );
        Ok(())
    }

    /// `log_time` of the message is `expected` (the simulated clock).
    pub(super) fn clock(
        &self,
        log_time: u64,
        expected: Option<u64>,
        what: &str,
    ) -> Result<(), Violation> {
        match expected {
            Some(e) => ensure!(
                self,
                e == log_time,
                "log_time",
                "{log_time} ns; {what} is at {e} ns on the simulated clock"
            ),
            None => {
                return Err(self.bad(
                    "log_time",
                    format!("{log_time} ns; {what} is past the end of the clock"),
                ));
            }
        }
        Ok(())
    }
}

/// Hidden slots of a CONE controller (one `slot_gene_spread` value, one genotype index each).
pub(super) const HIDDEN_SLOTS: usize = 10;

pub(super) fn finite_nonnegative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

impl Validator {
    /// A validator for a whole file, read from its start: `/run` comes first.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// A validator for one epoch's messages read on their own (e.g. its frames and events,
    /// through a log-time range), with the header and world read before.
    #[must_use]
    pub fn for_epoch(header: Header, epoch: EpochFacts) -> Self {
        Self {
            header: Some(header),
            epoch: Some(EpochState {
                facts: epoch,
                summarized: false,
                last_frame: None,
                last_event: None,
            }),
            clock_end: epoch.first_global_iteration,
            ..Self::default()
        }
    }

    /// The header, once a valid `/run` was read (or given).
    #[must_use]
    pub fn header(&self) -> Option<&Header> {
        self.header.as_ref()
    }

    /// What was left out so far.
    #[must_use]
    pub fn integrity(&self) -> &Integrity {
        &self.integrity
    }

    /// What was left out.
    #[must_use]
    pub fn into_integrity(self) -> Integrity {
        self.integrity
    }

    /// Checks one message; a message that breaks a rule is recorded and left out.
    pub fn check(&mut self, msg: &LogMessage) -> Verdict {
        let c = Ctx::new(msg.topic(), msg.sequence);
        let result = match (&msg.record, self.header) {
            (Record::Run(run), None) => match Header::of(run, msg.sequence) {
                Ok(h) => {
                    self.header = Some(h);
                    Ok(())
                }
                Err(v) => return Verdict::Fatal(v),
            },
            (Record::Run(_), Some(_)) => Err(c.bad("(record)", "a second /run header")),
            (_, None) => Err(c.bad("(record)", "comes before the /run header")),
            (Record::World(w), Some(h)) => self.world(&c, &h, w, msg.log_time_nanos),
            (Record::Frame(f), Some(h)) => self.frame(&c, &h, f, msg.log_time_nanos),
            (Record::Event(e), Some(h)) => self.event(&c, &h, e, msg.log_time_nanos),
            (Record::Epoch(e), Some(h)) => self.summary(&c, &h, e, msg.log_time_nanos),
            (Record::Generation(g), Some(h)) => self.generation(&c, &h, g),
            (Record::Checkpoint(k), Some(h)) => self.checkpoint(&c, &h, k),
        };
        match result {
            Ok(()) => Verdict::Valid,
            Err(v) => {
                self.integrity.record(v);
                Verdict::LeftOut
            }
        }
    }

    pub(super) fn world(
        &mut self,
        c: &Ctx,
        h: &Header,
        w: &proto::World,
        log_time: u64,
    ) -> Result<(), Violation> {
        let size = w.size_voxels;
        ensure!(
            c,
            size == h.world_size_voxels,
            "size_voxels",
            "{size}; /run world_size_voxels is {}",
            h.world_size_voxels
        );
        for (field, v) in [
            ("lander_x_voxels", w.lander_x_voxels),
            ("lander_y_voxels", w.lander_y_voxels),
            ("lander_z_voxels", w.lander_z_voxels),
        ] {
            ensure!(c, v < size, field, "{v}; the world is 0..{size}");
        }
        let base = u64::from(size) * u64::from(size);
        ensure!(
            c,
            u64::from(w.rock_count) == base,
            "rock_count",
            "{}; one rock per base voxel: {base}",
            w.rock_count
        );
        ensure!(
            c,
            w.valued_rock_count <= w.rock_count,
            "valued_rock_count",
            "{}; valid 0..={}",
            w.valued_rock_count,
            w.rock_count
        );
        let cells = &w.valued_rock_cells;
        if w.valued_rocks_omitted {
            ensure!(
                c,
                cells.is_empty(),
                "valued_rock_cells",
                "{} cells, but valued_rocks_omitted is set",
                cells.len()
            );
        } else {
            ensure!(
                c,
                cells.len() == w.valued_rock_count as usize,
                "valued_rock_cells",
                "{} cells; valued_rock_count is {}",
                cells.len(),
                w.valued_rock_count
            );
            if let Some(i) = cells.windows(2).position(|p| p[0] >= p[1]) {
                return Err(c.bad(
                    "valued_rock_cells",
                    format!(
                        "cell {} follows {}; cells are distinct and ascending",
                        cells[i + 1],
                        cells[i]
                    ),
                ));
            }
            if let Some(&last) = cells.last() {
                ensure!(
                    c,
                    u64::from(last) < base,
                    "valued_rock_cells",
                    "cell {last} (x {}, y {}); base cells are 0..{base} (x + y * {size})",
                    last % size,
                    last / size
                );
            }
        }
        let inside = |v: f64| v.is_finite() && (0.0..=f64::from(size)).contains(&v);
        if let Some((k, bad)) = w.centroids.iter().enumerate().find(|(_, p)| {
            !inside(p.x_voxels) || !inside(p.y_voxels) || !finite_nonnegative(p.sigma_voxels)
        }) {
            return Err(c.bad(
                "centroids",
                format!(
                    "centroid {k} at ({}, {}) sigma {}; valid: inside 0..={size}, sigma finite >= 0",
                    bad.x_voxels, bad.y_voxels, bad.sigma_voxels
                ),
            ));
        }
        let first = w.first_global_iteration;
        ensure!(
            c,
            first <= MAX_FIRST_GLOBAL_ITERATION,
            "first_global_iteration",
            "{first}; valid 0..={MAX_FIRST_GLOBAL_ITERATION} (log times in nanoseconds must fit 64 bits)"
        );
        ensure!(
            c,
            first >= self.clock_end,
            "first_global_iteration",
            "{first}; the epochs before end at global iteration {}, and the clock never goes back",
            self.clock_end
        );
        let facts = EpochFacts::of(w);
        c.clock(
            log_time,
            facts.log_time_nanos(0),
            "the world's first iteration",
        )?;
        self.clock_end = first;
        self.epoch = Some(EpochState {
            facts,
            summarized: false,
            last_frame: None,
            last_event: None,
        });
        Ok(())
    }

    /// The epoch a frame, event or summary with this key belongs to: the current world's.
    pub(super) fn current(&self, c: &Ctx, key: (u32, u32, bool)) -> Result<EpochState, Violation> {
        let (generation, epoch, test) = key;
        let name = || format!("generation {generation} epoch {epoch} (test {test})");
        let Some(state) = self.epoch else {
            return Err(c.bad("epoch", format!("{} has no /world before it", name())));
        };
        let f = state.facts;
        ensure!(
            c,
            f.key() == key,
            "epoch",
            "{}, but the current /world is generation {} epoch {} (test {})",
            name(),
            f.generation,
            f.epoch,
            f.test
        );
        ensure!(
            c,
            !state.summarized,
            "epoch",
            "{} comes after its /epochs summary",
            name()
        );
        Ok(state)
    }

    /// `iteration` lies inside the epoch (as far as it is known).
    pub(super) fn iteration(c: &Ctx, s: &EpochState, iteration: u32) -> Result<(), Violation> {
        let end = s.facts.iterations.unwrap_or(MAX_ITERATIONS_PER_EPOCH);
        ensure!(
            c,
            iteration < end,
            "iteration",
            "{iteration}; the epoch has iterations 0..{end}{}",
            if s.facts.iterations.is_none() {
                " at most (MAX_ITERATIONS_PER_EPOCH)"
            } else {
                ""
            }
        );
        Ok(())
    }

    pub(super) fn frame(
        &mut self,
        c: &Ctx,
        h: &Header,
        f: &proto::Frame,
        log_time: u64,
    ) -> Result<(), Violation> {
        let mut s = self.current(c, (f.generation, f.epoch, f.test))?;
        let it = f.iteration;
        Self::iteration(c, &s, it)?;
        ensure!(
            c,
            it.is_multiple_of(h.frame_stride),
            "iteration",
            "{it}; frames are recorded every {} iterations (/run frame_stride)",
            h.frame_stride
        );
        if let Some(last) = s.last_frame {
            ensure!(
                c,
                it > last,
                "iteration",
                "{it} follows a frame of iteration {last}; frames advance"
            );
        }
        c.clock(
            log_time,
            s.facts.log_time_nanos(it),
            &format!("iteration {it}"),
        )?;
        c.per_agent(f, FRAME_PER_AGENT, h.agents())?;
        let size = h.world_size_voxels;
        for (field, values) in [
            ("x_voxels", &f.x_voxels),
            ("y_voxels", &f.y_voxels),
            ("z_voxels", &f.z_voxels),
        ] {
            c.each(
                field,
                values,
                |v| v < size,
                || format!("0..{size} (the world)"),
            )?;
        }
        c.each(
            "activity",
            &f.activity,
            |a| crate::roles::activity::slot(a).is_some(),
            || "0..=5 (the Activity enum)".to_owned(),
        )?;
        c.each(
            "fov_voxels",
            &f.fov_voxels,
            |v| FOV_VOXELS.contains(&v),
            || format!("{FOV_VOXELS:?}"),
        )?;
        s.last_frame = Some(it);
        self.advance(s, it);
        Ok(())
    }

    /// Keeps `s` as the current epoch, whose clock has reached `iteration`.
    pub(super) fn advance(&mut self, s: EpochState, iteration: u32) {
        let end = s.facts.first_global_iteration + u64::from(iteration) + 1;
        self.clock_end = self.clock_end.max(end);
        self.epoch = Some(s);
    }

    pub(super) fn event(
        &mut self,
        c: &Ctx,
        h: &Header,
        e: &proto::Event,
        log_time: u64,
    ) -> Result<(), Violation> {
        let mut s = self.current(c, (e.generation, e.epoch, e.test))?;
        let it = e.iteration;
        Self::iteration(c, &s, it)?;
        if let Some(last) = s.last_event {
            ensure!(
                c,
                it >= last,
                "iteration",
                "{it} follows an event of iteration {last}; events advance"
            );
        }
        c.clock(
            log_time,
            s.facts.log_time_nanos(it),
            &format!("iteration {it}"),
        )?;
        let kind = proto::EventKind::try_from(e.kind)
            .ok()
            .filter(|&k| k != proto::EventKind::Unspecified)
            .ok_or_else(|| {
                c.bad(
                    "kind",
                    format!("code {}; valid 1..=6 (the EventKind enum)", e.kind),
                )
            })?;
        let n = h.agent_count;
        c.agent("agent", e.agent, n)?;
        if matches!(
            kind,
            proto::EventKind::Evaluation | proto::EventKind::Delivery | proto::EventKind::Detection
        ) {
            let size = h.world_size_voxels;
            for (field, v) in [
                ("rock_x_voxels", e.rock_x_voxels),
                ("rock_y_voxels", e.rock_y_voxels),
            ] {
                ensure!(c, v < size, field, "{v}; the world's base is 0..{size}");
            }
            c.agent("detector", e.detector, n)?;
            c.agent("evaluator", e.evaluator, n)?;
            if let Some(&relay) = e.relays.iter().find(|&&r| r >= n) {
                c.agent("relays", relay, n)?;
            }
        }
        for (field, v) in [
            ("energy_units", e.energy_units),
            ("energy_reward_units", e.energy_reward_units),
        ] {
            ensure!(c, finite_nonnegative(v), field, "{v}; valid: finite, >= 0");
        }
        s.last_event = Some(it);
        self.advance(s, it);
        Ok(())
    }

    pub(super) fn summary(
        &mut self,
        c: &Ctx,
        h: &Header,
        e: &proto::EpochSummary,
        log_time: u64,
    ) -> Result<(), Violation> {
        let mut s = self.current(c, (e.generation, e.epoch, e.test))?;
        let its = e.iterations;
        ensure!(
            c,
            (1..=MAX_ITERATIONS_PER_EPOCH).contains(&its),
            "iterations",
            "{its}; valid 1..={MAX_ITERATIONS_PER_EPOCH} (MAX_ITERATIONS_PER_EPOCH)"
        );
        if let Some(known) = s.facts.iterations {
            ensure!(
                c,
                its == known,
                "iterations",
                "{its}; this epoch was read before with {known}"
            );
        }
        let seen = s.last_frame.max(s.last_event);
        if let Some(last) = seen {
            ensure!(
                c,
                last < its,
                "iterations",
                "{its}; the epoch's frames or events reach iteration {last}"
            );
        }
        c.clock(
            log_time,
            s.facts.log_time_nanos(its - 1),
            "the epoch's last iteration",
        )?;
        c.per_agent(e, EPOCH_PER_AGENT, h.agents())?;
        for f in EPOCH_PER_AGENT_SINCE_1_2 {
            let len = (f.len)(e);
            ensure!(
                c,
                len == 0 || len == h.agents(),
                f.name,
                "{len} values; one per agent (/run agent_count is {}), or none in a file before schema 1.2",
                h.agents()
            );
        }
        for f in EPOCH_PER_AGENT_LIFETIME {
            let len = (f.len)(e);
            ensure!(
                c,
                len == 0 || (len == h.agents() && !e.test),
                f.name,
                "{len} values in a{} epoch; one per agent (/run agent_count is {}) in a \
                 lifetime epoch, or none",
                if e.test { " test" } else { "n" },
                h.agents()
            );
        }
        let genotypes = &e.genotypes;
        let per_controller = match h.method {
            proto::Method::Cone => Some(HIDDEN_SLOTS),
            proto::Method::Conventional | proto::Method::RandomSearch => Some(1),
            _ => None,
        };
        if let Some(agent) = genotypes
            .iter()
            .position(|g| Some(g.indices.len()) != per_controller)
        {
            return Err(c.bad(
                "genotypes",
                format!(
                    "agent {agent} has {} indices; a {} controller is built from {}",
                    genotypes[agent].indices.len(),
                    h.method.as_str_name(),
                    per_controller.map_or_else(
                        || "no genotypes".to_owned(),
                        |k| format!(
                            "{k} (one per {})",
                            if k == 1 { "agent" } else { "hidden slot" }
                        )
                    )
                ),
            ));
        }
        if !e.iterations_evaluate_committed.is_empty() {
            let committed = &e.iterations_evaluate_committed;
            if let Some(a) = (0..h.agents()).find(|&a| committed[a] > e.iterations_evaluate[a]) {
                return Err(c.bad(
                    "iterations_evaluate_committed",
                    format!(
                        "agent {a} has {}; valid 0..={} (its iterations_evaluate)",
                        committed[a], e.iterations_evaluate[a]
                    ),
                ));
            }
        }
        // At most one automatic send per iteration.
        c.each(
            "auto_communications",
            &e.auto_communications,
            |v| v <= its,
            || format!("0..={its} (the epoch's iterations)"),
        )?;
        for agent in 0..h.agents() {
            let counts = crate::roles::iterations_of(e, agent);
            let sum: u64 = counts.iter().map(|&x| u64::from(x)).sum();
            ensure!(
                c,
                sum == u64::from(its),
                "iterations_detect..iterations_idle",
                "agent {agent}'s activity counts {counts:?} sum to {sum}; the epoch has {its} iterations"
            );
        }
        c.each(
            "fov_final_voxels",
            &e.fov_final_voxels,
            |v| FOV_VOXELS.contains(&v),
            || format!("{FOV_VOXELS:?}"),
        )?;
        c.each(
            "energy_final_units",
            &e.energy_final_units,
            finite_nonnegative,
            || "finite, >= 0".to_owned(),
        )?;
        c.each("credit", &e.credit, f64::is_finite, || "finite".to_owned())?;
        ensure!(
            c,
            finite_nonnegative(e.lander_energy_given_units),
            "lander_energy_given_units",
            "{}; valid: finite, >= 0",
            e.lander_energy_given_units
        );
        if let Some(x) = &e.exhaustion {
            check_exhaustion(c, "exhaustion", x, its)?;
            ensure!(
                c,
                x.valued_rocks == s.facts.valued_rocks,
                "exhaustion.valued_rocks",
                "{}; the epoch's /world has {} valued rocks",
                x.valued_rocks,
                s.facts.valued_rocks
            );
            ensure!(
                c,
                x.valued_delivered == e.rrvg,
                "exhaustion.valued_delivered",
                "{}; the epoch's rrvg is {}",
                x.valued_delivered,
                e.rrvg
            );
        }
        s.facts.iterations = Some(its);
        s.summarized = true;
        self.clock_end = self
            .clock_end
            .max(s.facts.first_global_iteration + u64::from(its));
        self.epoch = Some(s);
        Ok(())
    }
}

/// The first of `values` that fails `ok`, as a violation of `field`.
pub(super) fn each_value(
    c: &Ctx,
    field: &'static str,
    values: &[f64],
    ok: impl Fn(f64) -> bool,
    valid: &str,
) -> Result<(), Violation> {
    match values.iter().position(|&v| !ok(v)) {
        None => Ok(()),
        Some(i) => Err(c.bad(field, format!("value {i} is {}; valid {valid}", values[i]))),
    }
}

/// An `Exhaustion`'s counts and iterations: evaluated within the supply, delivered within
/// the evaluated, the iterations inside a simulation of at most `iterations`, half before
/// ninety.
pub(super) fn check_exhaustion(
    c: &Ctx,
    field: &'static str,
    x: &proto::Exhaustion,
    iterations: u32,
) -> Result<(), Violation> {
    ensure!(
        c,
        x.valued_evaluated <= x.valued_rocks,
        field,
        "valued_evaluated {}; valid 0..={} (valued_rocks)",
        x.valued_evaluated,
        x.valued_rocks
    );
    ensure!(
        c,
        x.valued_delivered <= x.valued_evaluated,
        field,
        "valued_delivered {}; valid 0..={} (valued_evaluated: a rock is evaluated before it is delivered)",
        x.valued_delivered,
        x.valued_evaluated
    );
    for (name, it) in [
        ("iteration_half_evaluated", x.iteration_half_evaluated),
        ("iteration_ninety_evaluated", x.iteration_ninety_evaluated),
    ] {
        if let Some(i) = it {
            ensure!(
                c,
                i < iterations,
                field,
                "{name} {i}; valid 0..{iterations} (the simulation's iterations)"
            );
        }
    }
    let (half, ninety) = (x.iteration_half_evaluated, x.iteration_ninety_evaluated);
    ensure!(
        c,
        match (half, ninety) {
            (Some(a), Some(b)) => a <= b,
            (None, Some(_)) => false,
            _ => true,
        },
        field,
        "iteration_half_evaluated {half:?} after iteration_ninety_evaluated {ninety:?}"
    );
    Ok(())
}

mod evolution;
