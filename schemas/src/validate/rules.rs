//! The rules: each message checked against the header and its epoch ([`Validator::check`]
//! and the per-topic checks it calls).

use super::{
    EPOCH_PER_AGENT, EPOCH_PER_AGENT_SINCE_1_2, EpochFacts, EpochState, FOV_VOXELS,
    FRAME_PER_AGENT, Header, Integrity, MAX_FIRST_GLOBAL_ITERATION, MAX_ITERATIONS_PER_EPOCH,
    PerAgent, Validator, Verdict, Violation,
};
use crate::{LogMessage, Record, proto};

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

    pub(super) fn generation(
        &mut self,
        c: &Ctx,
        h: &Header,
        g: &proto::GenerationSummary,
    ) -> Result<(), Violation> {
        ensure!(
            c,
            g.method == h.method as i32 && h.method != proto::Method::Heuristic,
            "method",
            "code {}; /run says {} (generations are neuro-evolution records)",
            g.method,
            h.method.as_str_name()
        );
        if let Some(last) = self.last_generation {
            ensure!(
                c,
                g.generation > last,
                "generation",
                "{} follows generation {last}",
                g.generation
            );
        }
        if let Some(s) = self.epoch {
            ensure!(
                c,
                s.summarized && s.facts.generation == g.generation,
                "generation",
                "{}; a generation record follows its deployed epoch's summary (the last epoch read is generation {}, {})",
                g.generation,
                s.facts.generation,
                if s.summarized {
                    "finished"
                } else {
                    "unfinished"
                }
            );
        }
        let n = h.agents();
        let subpopulations = if h.method == proto::Method::Cone {
            n
        } else {
            0
        };
        for (field, len) in [
            (
                "subpopulation_fitness_mean",
                g.subpopulation_fitness_mean.len(),
            ),
            (
                "subpopulation_fitness_max",
                g.subpopulation_fitness_max.len(),
            ),
        ] {
            ensure!(
                c,
                len == subpopulations,
                field,
                "{len} values; {} has {subpopulations} sub-populations",
                h.method.as_str_name()
            );
        }
        let fov = &g.deployed_fov_counts;
        ensure!(
            c,
            fov.len() == FOV_VOXELS.len(),
            "deployed_fov_counts",
            "{} values; one per FOV {FOV_VOXELS:?}",
            fov.len()
        );
        let agents = u64::from(h.agent_count);
        let fov_sum: u64 = fov.iter().map(|&x| u64::from(x)).sum();
        ensure!(
            c,
            fov_sum <= agents,
            "deployed_fov_counts",
            "{fov:?} sum to {fov_sum}; the team has {agents} agents"
        );
        let roles = [
            g.deployed_detectors,
            g.deployed_evaluators,
            g.deployed_communicators,
            g.deployed_unspecialized,
            g.deployed_inactive,
        ];
        let role_sum: u64 = roles.iter().map(|&x| u64::from(x)).sum();
        ensure!(
            c,
            role_sum == agents,
            "deployed_detectors..deployed_inactive",
            "{roles:?} sum to {role_sum}; the team has {agents} agents"
        );
        // Schema 1.2: none in an older file; one per sub-population (CONE) or one.
        let expressed = &g.expressed_input_genes;
        let units = if h.method == proto::Method::Cone {
            n
        } else {
            1
        };
        ensure!(
            c,
            expressed.is_empty() || expressed.len() == units,
            "expressed_input_genes",
            "{} values; {} has {units} (or none in a file before schema 1.2)",
            expressed.len(),
            h.method.as_str_name()
        );
        let genes = FOV_VOXELS.map(|f| 5 + f);
        if let Some(bad) = expressed.iter().find(|&&x| !genes.contains(&x)) {
            return Err(c.bad(
                "expressed_input_genes",
                format!("{bad}; valid {genes:?} (5 + a field of view)"),
            ));
        }
        let rocks = u64::from(h.world_size_voxels).pow(2);
        for (field, rrvg, exhaustion, exhaustion_field) in [
            (
                "test_rrvg",
                g.test_rrvg,
                &g.test_exhaustion,
                "test_exhaustion",
            ),
            (
                "random_team_rrvg",
                g.random_team_rrvg,
                &g.random_team_exhaustion,
                "random_team_exhaustion",
            ),
        ] {
            if let Some(t) = rrvg {
                ensure!(
                    c,
                    u64::from(t) <= rocks,
                    field,
                    "{t}; valid 0..={rocks} (the rocks of the world)"
                );
            }
            if let Some(x) = exhaustion {
                check_exhaustion(c, exhaustion_field, x, MAX_ITERATIONS_PER_EPOCH)?;
                ensure!(
                    c,
                    u64::from(x.valued_rocks) <= rocks,
                    exhaustion_field,
                    "valued_rocks {}; valid 0..={rocks} (the rocks of the world)",
                    x.valued_rocks
                );
                ensure!(
                    c,
                    rrvg == Some(x.valued_delivered),
                    exhaustion_field,
                    "valued_delivered {}; {field} is {rrvg:?}",
                    x.valued_delivered
                );
            }
        }
        ensure!(
            c,
            g.gene_spread.is_empty() || g.gene_spread.len() == units,
            "gene_spread",
            "{} values; {} has {units} (or none in a file before schema 1.3)",
            g.gene_spread.len(),
            h.method.as_str_name()
        );
        let slots = if h.method == proto::Method::Cone {
            HIDDEN_SLOTS
        } else {
            0
        };
        ensure!(
            c,
            g.slot_gene_spread.is_empty() || g.slot_gene_spread.len() == slots,
            "slot_gene_spread",
            "{} values; {} has {slots} (or none in a file before schema 1.3)",
            g.slot_gene_spread.len(),
            h.method.as_str_name()
        );
        each_value(
            c,
            "gene_spread",
            &g.gene_spread,
            finite_nonnegative,
            "finite, >= 0",
        )?;
        each_value(
            c,
            "slot_gene_spread",
            &g.slot_gene_spread,
            finite_nonnegative,
            "finite, >= 0",
        )?;
        if let Some(r) = g.fitness_repeatability {
            ensure!(
                c,
                (-1.0 - 1e-9..=1.0 + 1e-9).contains(&r),
                "fitness_repeatability",
                "{r}; a correlation, in -1..=1"
            );
        }
        let shares = &g.deployed_action_shares;
        ensure!(
            c,
            shares.is_empty() || shares.len() == 6,
            "deployed_action_shares",
            "{} values; one per activity (6), or none in a file before schema 1.3",
            shares.len()
        );
        each_value(
            c,
            "deployed_action_shares",
            shares,
            |x| (0.0..=1.0).contains(&x),
            "0..=1",
        )?;
        let share_sum: f64 = shares.iter().sum();
        ensure!(
            c,
            shares.is_empty() || (share_sum - 1.0).abs() < 1e-6,
            "deployed_action_shares",
            "{shares:?} sum to {share_sum}; shares of the team's iterations sum to 1"
        );
        ensure!(
            c,
            finite_nonnegative(g.lifetime_rrvg_mean),
            "lifetime_rrvg_mean",
            "{}; valid: finite, >= 0",
            g.lifetime_rrvg_mean
        );
        self.last_generation = Some(g.generation);
        Ok(())
    }

    pub(super) fn checkpoint(
        &mut self,
        c: &Ctx,
        h: &Header,
        k: &proto::Checkpoint,
    ) -> Result<(), Violation> {
        ensure!(
            c,
            k.method == h.method as i32,
            "method",
            "code {}; /run says {}",
            k.method,
            h.method.as_str_name()
        );
        ensure!(
            c,
            k.seed == h.seed,
            "seed",
            "{}; /run says {}",
            k.seed,
            h.seed
        );
        ensure!(
            c,
            k.shape.len() == 3,
            "shape",
            "{:?}; three dimensions (see the schema)",
            k.shape
        );
        let product = k
            .shape
            .iter()
            .try_fold(1usize, |p, &d| p.checked_mul(d as usize));
        ensure!(
            c,
            product == Some(k.genes.len()),
            "shape",
            "{:?} does not hold the {} genes",
            k.shape,
            k.genes.len()
        );
        if h.method == proto::Method::Cone {
            ensure!(
                c,
                k.shape[0] == h.agent_count,
                "shape",
                "{:?}; CONE has one sub-population per agent ({})",
                k.shape,
                h.agent_count
            );
        }
        let team = h
            .agents()
            .checked_mul(k.hidden_neurons as usize)
            .and_then(|x| x.checked_mul(k.genes_per_neuron as usize));
        ensure!(
            c,
            k.team_genes.is_empty() || Some(k.team_genes.len()) == team,
            "team_genes",
            "{} genes; agents x hidden_neurons x genes_per_neuron is {}",
            k.team_genes.len(),
            team.map_or_else(|| "past 64 bits".to_owned(), |t| t.to_string())
        );
        let per_genotype = (k.hidden_neurons as usize).checked_mul(k.genes_per_neuron as usize);
        ensure!(
            c,
            per_genotype
                .and_then(|p| p.checked_mul(k.archive_fitness.len()))
                .is_some_and(|want| want == k.archive_genes.len()),
            "archive_genes",
            "{} genes for {} archived genotypes; hidden_neurons x genes_per_neuron each",
            k.archive_genes.len(),
            k.archive_fitness.len()
        );
        ensure!(
            c,
            k.archive_fitness.is_empty() || h.method == proto::Method::RandomSearch,
            "archive_fitness",
            "{} values; only random search keeps an archive",
            k.archive_fitness.len()
        );
        if let Some(i) = k.archive_fitness.iter().position(|f| f.is_nan()) {
            return Err(c.bad("archive_fitness", format!("value {i} is NaN")));
        }
        for (field, genes) in [
            ("genes", &k.genes),
            ("team_genes", &k.team_genes),
            ("archive_genes", &k.archive_genes),
        ] {
            if let Some(i) = genes.iter().position(|g| !g.is_finite()) {
                return Err(c.bad(field, format!("gene {i} is {}; genes are finite", genes[i])));
            }
        }
        if let Some(s) = self.epoch
            && s.summarized
        {
            ensure!(
                c,
                k.next_global_iteration == self.clock_end,
                "next_global_iteration",
                "{}; the epochs before end at global iteration {}",
                k.next_global_iteration,
                self.clock_end
            );
        }
        Ok(())
    }
}

/// The first of `values` that fails `ok`, as a violation of `field`.
fn each_value(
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

/// Hidden slots of a CONE controller (one `slot_gene_spread` value each).
const HIDDEN_SLOTS: usize = 10;

/// An `Exhaustion`'s counts and iterations: evaluated within the supply, delivered within
/// the evaluated, the iterations inside a simulation of at most `iterations`, half before
/// ninety.
fn check_exhaustion(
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
