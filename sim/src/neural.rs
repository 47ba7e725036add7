//! The adaptive-topology feed-forward controller of section 7.2 and Table 2.
//!
//! Inputs: SI0..SI3 the previous motor outputs, SI4 the last evaluated rock's value, SI5..
//! one per FOV voxel (1 where a rock is classified valued). 10 hidden and 4 output sigmoid
//! neurons. A genotype is one hidden neuron: 5 + 49 input weights and 4 output weights
//! (58 floats); at FOV f only the first 5 + f input weights are expressed, so the expressed
//! length is 10, 18, 34 or 58. The winning output is the action; when MO0 (detect) wins,
//! its value sets the FOV for the next iterations.

use wide::{f32x4, i32x4};

use crate::rng::SimRng;
use crate::sim::{Activity, CHOICES, Controller, Decision, Observation};
use redrock_schemas::config::{FOV_SIZES, MotorOutputs};

/// Non-visual inputs (SI0..SI4): the schema's count, which the validation of
/// `expressed_input_genes` reads too.
pub const NON_VISUAL: usize = redrock_schemas::validate::NON_VISUAL_INPUTS as usize;
/// Visual inputs at the largest FOV (SI5..SI53).
pub const MAX_VISUAL: usize = 49;
/// Input weights per neuron.
pub const INPUTS: usize = NON_VISUAL + MAX_VISUAL;
/// Motor outputs (MO0..MO3).
pub const OUTPUTS: usize = 4;
/// Genes per neuron: 54 input weights then 4 output weights.
pub const GENES: usize = INPUTS + OUTPUTS;
/// Hidden neurons per controller (Table 1).
pub const HIDDEN: usize = 10;
/// The hidden sums as three 4-lane vectors (10 neurons and two padding lanes, whose weights
/// are zero and whose sums are never read). Explicit vectors: with a plain `[f32; 10]` the
/// compiler kept each sum in its own register and shuffled them in and out of vectors for
/// every input, 40 instructions per input. Each lane is a separate IEEE multiply and add,
/// so the sums are bit for bit those of the scalar loop.
const HIDDEN_VECTORS: usize = 3;
type Hidden = [f32x4; HIDDEN_VECTORS];
/// Weight bound (Table 1: [-10, 10]).
pub const WEIGHT_LIMIT: f32 = 10.0;

/// One hidden neuron's genes.
pub type Neuron = [f32; GENES];

/// Expressed genotype length at FOV index `fov` (Table 2: 10, 18, 34, 58).
#[must_use]
pub fn expressed_length(fov_index: usize) -> usize {
    NON_VISUAL + FOV_SIZES[fov_index] as usize + OUTPUTS
}

/// FOV index set by MO0's value when MO0 wins (Table 2):
/// (0, 0.25] -> FOV 1, (0.25, 0.5] -> 9, (0.5, 0.75] -> 25, (0.75, 1] -> 49.
#[must_use]
pub fn fov_from_output(mo0: f32) -> usize {
    if mo0 <= 0.25 {
        0
    } else if mo0 <= 0.5 {
        1
    } else if mo0 <= 0.75 {
        2
    } else {
        3
    }
}

/// The logistic function of every neuron. libm's `expf`, not the platform's: the same bits
/// on every machine (pinned in `tests/determinism.rs`).
#[must_use]
pub fn sigmoid(x: f32) -> f32 {
    // From 17 on, expf(-x) < 2^-24 (half an ulp of 1.0), so the result is exactly 1.0:
    // the same bits without the call, whose underflow path (x > 87) is 20x slower.
    if x >= 17.0 {
        return 1.0;
    }
    1.0 / (1.0 + libm::expf(-x))
}

/// [`sigmoid`] of four values at once, the same bits lane for lane.
///
/// libm's `expf` (FreeBSD's `e_expf.c`) is branchy scalar code: argument reduction
/// `z = k ln2 + r` with `k` picked by one of three rules on `|z|`, a rational approximation
/// on `r`, and `2^k` applied by `scalbnf`. Here every lane computes the three rules and
/// selects, each operation the same IEEE single-precision operation in the same order, and
/// `scalbnf` is one multiply by `2^k` (exactly what libm's `scalbn` does for `k` in
/// -126..=127, which covers every `|z| < 87.34`). Saturated lanes (`x >= 17`, where the
/// scalar sigmoid returns 1, and `x <= -88.72`, where `expf` overflows and it returns 0)
/// are selected; NaN and the narrow band -88.72 < x <= -87.34 are rare, and the whole
/// vector then takes the scalar path. Checked against [`sigmoid`] on every
/// finite `f32` (an ignored test) and on 16 million random ones (a regular one).
#[must_use]
pub fn sigmoid4(x: f32x4) -> f32x4 {
    // libm's constants, by their bits.
    const LN2_HI: f32 = f32::from_bits(0x3f31_7200);
    const LN2_LO: f32 = f32::from_bits(0x35bf_be8e);
    const INV_LN2: f32 = f32::from_bits(0x3fb8_aa3b);
    const P1: f32 = f32::from_bits(0x3e2a_aa8f);
    const P2: f32 = f32::from_bits(0xbb35_5215);
    let z = -x;
    let bits: i32x4 = wide::bytemuck::cast(z);
    let hx = bits & i32x4::splat(0x7fff_ffff);
    let negative = bits.simd_lt(i32x4::ZERO);
    // z >= 88.72284 (up to +inf): libm's expf overflows to inf, and the sigmoid is 0.
    let overflow = hx.simd_ge(i32x4::splat(0x42b1_7218)) & !negative;
    // x >= 17 (z <= -17, with the underflow cases): 1, as the scalar sigmoid returns.
    let saturated = x.simd_ge(f32x4::splat(17.0));
    // Left to the scalar code: NaN, and 87.33655 <= z < 88.72284, where libm's scalbnf
    // takes two steps.
    let rare = hx.simd_gt(i32x4::splat(0x7f80_0000))
        | (hx.simd_ge(i32x4::splat(0x42ae_ac50)) & !negative & !overflow);
    if rare.any() {
        return f32x4::new(x.to_array().map(sigmoid));
    }
    // |z| > 1.5 ln2: k = trunc(z / ln2 +- 0.5).
    let half = negative.select(f32x4::splat(-0.5), f32x4::splat(0.5));
    // Out-of-range lanes (discarded below) may convert to anything: no saturation needed.
    let k_far = (f32x4::splat(INV_LN2) * z + half).fast_trunc_int();
    // 0.5 ln2 < |z| <= 1.5 ln2: k = +-1; |z| <= 0.5 ln2: k = 0.
    let k_near = negative.select(i32x4::splat(-1), i32x4::splat(1));
    let k = hx.simd_gt(i32x4::splat(0x3f85_1592)).select(
        k_far,
        hx.simd_gt(i32x4::splat(0x3eb1_7218))
            .select(k_near, i32x4::ZERO),
    );
    // With k = 0, hi = z - 0 = z and lo = 0: libm's third rule, bit for bit.
    let kf = k.round_float();
    let hi = z - kf * f32x4::splat(LN2_HI);
    let lo = kf * f32x4::splat(LN2_LO);
    let r = hi - lo;
    let rr = r * r;
    let c = r - rr * (f32x4::splat(P1) + rr * f32x4::splat(P2));
    let one = f32x4::splat(1.0);
    let y = one + ((r * c / (f32x4::splat(2.0) - c) - lo) + hi);
    let scale: f32x4 = wide::bytemuck::cast((k + i32x4::splat(127)) << 23);
    // |z| <= 2^-14: libm returns 1 + z.
    let e = hx
        .simd_le(i32x4::splat(0x3900_0000))
        .select(one + z, y * scale);
    let s = one / (one + e);
    let s = overflow.select(f32x4::ZERO, s);
    saturated.select(one, s)
}

/// A controller's weights: `HIDDEN` neurons.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    /// The genes, neuron by neuron: neuron `h` is `weights[h * GENES..(h + 1) * GENES]`.
    pub weights: Vec<f32>,
    /// Input weights transposed, input-major (`w_in[k][h]`), so the forward pass
    /// updates all hidden sums per input: ten independent accumulators instead of one chain.
    w_in: Vec<Hidden>,
    /// Output weights, `w_out[h]` lane `j` for neuron `h` to output `j`.
    w_out: [f32x4; HIDDEN],
}

impl Network {
    /// A network from its hidden neurons in slot order.
    #[must_use]
    pub fn from_neurons(neurons: &[Neuron]) -> Self {
        assert_eq!(
            neurons.len(),
            HIDDEN,
            "a controller has {HIDDEN} hidden neurons"
        );
        let mut w_in = vec![[0.0f32; 4 * HIDDEN_VECTORS]; INPUTS];
        let mut w_out = [f32x4::ZERO; HIDDEN];
        for (h, n) in neurons.iter().enumerate() {
            for k in 0..INPUTS {
                w_in[k][h] = n[k];
            }
            w_out[h] = f32x4::new(std::array::from_fn(|j| n[INPUTS + j]));
        }
        let w_in = w_in
            .iter()
            .map(|row| std::array::from_fn(|j| f32x4::new(std::array::from_fn(|l| row[4 * j + l]))))
            .collect();
        Self {
            weights: neurons.iter().flatten().copied().collect(),
            w_in,
            w_out,
        }
    }

    /// Motor outputs for `inputs` (the first `5 + FOV` entries are used). No allocation.
    /// Inputs that are exactly 0 (most visual inputs) are skipped: they add nothing.
    #[must_use]
    pub fn forward(&self, inputs: &[f32]) -> [f32; OUTPUTS] {
        let n_in = inputs.len().min(INPUTS);
        let mut hidden = [f32x4::ZERO; HIDDEN_VECTORS];
        for (k, &x) in inputs[..n_in].iter().enumerate() {
            if x != 0.0 {
                self.add_input(&mut hidden, k, x);
            }
        }
        self.outputs(&hidden)
    }

    /// [`Self::forward`] for a sparse view: the non-visual inputs SI0..SI4, then visual
    /// inputs that are 1 at the ascending patch positions `valued` and 0 elsewhere. The
    /// same sums in the same order as the dense pass (a weight times 1.0 is the weight),
    /// so the same bits, without visiting the zeros.
    #[must_use]
    pub fn forward_sparse(&self, non_visual: &[f32; NON_VISUAL], valued: &[u8]) -> [f32; OUTPUTS] {
        let mut hidden = [f32x4::ZERO; HIDDEN_VECTORS];
        for (k, &x) in non_visual.iter().enumerate() {
            if x != 0.0 {
                self.add_input(&mut hidden, k, x);
            }
        }
        for &v in valued {
            self.add_input(&mut hidden, NON_VISUAL + usize::from(v), 1.0);
        }
        self.outputs(&hidden)
    }

    /// Adds input `k` with value `x` to every hidden sum.
    #[inline]
    fn add_input(&self, hidden: &mut Hidden, k: usize, x: f32) {
        let x = f32x4::splat(x);
        for (acc, &w) in hidden.iter_mut().zip(&self.w_in[k]) {
            *acc += w * x;
        }
    }

    /// The output layer on the hidden sums. Not inlined: when it was (with the scalar
    /// output layer, before the vector sums), the passes compiled to 60% more instructions
    /// (callgrind); not measured again since.
    #[inline(never)]
    fn outputs(&self, hidden: &Hidden) -> [f32; OUTPUTS] {
        // A loop, not `array::map`, which compiled to a call per array (callgrind).
        let mut act = [[0.0f32; 4]; HIDDEN_VECTORS];
        for (a, &h) in act.iter_mut().zip(hidden) {
            *a = sigmoid4(h).to_array();
        }
        // Output j sums over the hidden neurons in order, one lane per output.
        let mut sums = f32x4::ZERO;
        for (h, &a) in act.as_flattened()[..HIDDEN].iter().enumerate() {
            sums += self.w_out[h] * f32x4::splat(a);
        }
        sigmoid4(sums).to_array()
    }
}

/// Index of the largest output (ties: the lowest index).
#[must_use]
pub fn winner(outputs: &[f32; OUTPUTS]) -> usize {
    let mut best = 0;
    for k in 1..OUTPUTS {
        if outputs[k] > outputs[best] {
            best = k;
        }
    }
    best
}

/// The motor outputs as the controller uses them: raw, or divided by their sum (shares of
/// 1; left as they are in the one case without a positive sum, all four 0).
#[must_use]
pub fn read_outputs(out: [f32; OUTPUTS], reading: MotorOutputs) -> [f32; OUTPUTS] {
    match reading {
        MotorOutputs::Raw => out,
        MotorOutputs::Normalized => {
            let sum = out[0] + out[1] + out[2] + out[3];
            if sum > 0.0 { out.map(|o| o / sum) } else { out }
        }
    }
}

/// Neural controllers for a team: one network per agent, with each agent's previous motor
/// outputs as teaching inputs.
#[derive(Debug, Clone)]
pub struct NeuralTeam {
    networks: Vec<Network>,
    previous: Vec<[f32; OUTPUTS]>,
    adaptive_fov: bool,
    reading: MotorOutputs,
}

impl NeuralTeam {
    /// A team from one network per agent.
    #[must_use]
    pub fn new(networks: Vec<Network>) -> Self {
        let n = networks.len();
        Self {
            networks,
            previous: vec![[0.0; OUTPUTS]; n],
            adaptive_fov: true,
            reading: MotorOutputs::Raw,
        }
    }

    /// Reads the motor outputs as `reading` says (`evolution.motor_outputs`).
    #[must_use]
    pub fn with_outputs(mut self, reading: MotorOutputs) -> Self {
        self.reading = reading;
        self
    }

    /// Keeps every agent at its initial FOV (an ablation of the adaptive topology, and what
    /// the benchmarks use to measure each FOV).
    #[must_use]
    pub fn with_fixed_fov(mut self) -> Self {
        self.adaptive_fov = false;
        self
    }
}

impl Controller for NeuralTeam {
    fn decide(&mut self, agent: u32, obs: &Observation<'_>, _rng: &mut SimRng) -> Decision {
        let a = agent as usize;
        let [p0, p1, p2, p3] = self.previous[a];
        let non_visual = [p0, p1, p2, p3, obs.last_evaluation_value];
        let out = read_outputs(
            self.networks[a].forward_sparse(&non_visual, obs.valued),
            self.reading,
        );
        self.previous[a] = out;
        let k = winner(&out);
        Decision {
            activity: CHOICES[k],
            fov_index: (self.adaptive_fov && k == 0).then(|| fov_from_output(out[0])),
        }
    }

    fn wants_view(&self) -> bool {
        true
    }

    /// SI0..SI3 are "the 4 motor output values ... from the previous simulation iteration"
    /// (section 7.2). In a forced iteration the network does not run, so the previous
    /// iteration's motor outputs are those of the motor that acted: 1 for it, 0 for the
    /// others (recharge flights use the movement actuator, MO2; a committed evaluation
    /// flight the evaluation sensor, MO1).
    fn forced(&mut self, agent: u32, activity: Activity) {
        if let Some(k) = activity.motor_output() {
            let mut out = [0.0; OUTPUTS];
            out[k] = 1.0;
            self.previous[agent as usize] = out;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expressed_lengths_match_table_2() {
        assert_eq!([0, 1, 2, 3].map(expressed_length), [10, 18, 34, 58]);
    }

    #[test]
    fn fov_switching_thresholds() {
        assert_eq!(fov_from_output(0.01), 0);
        assert_eq!(fov_from_output(0.25), 0);
        assert_eq!(fov_from_output(0.2501), 1);
        assert_eq!(fov_from_output(0.5), 1);
        assert_eq!(fov_from_output(0.75), 2);
        assert_eq!(fov_from_output(0.76), 3);
        assert_eq!(fov_from_output(1.0), 3);
    }

    #[test]
    fn forward_matches_a_hand_computation_and_ignores_unexpressed_weights() {
        let mut neurons = [[0.0f32; GENES]; HIDDEN];
        // Neuron 0: weight 1 on SI4 and 2 on the first visual input; output weight 3 on MO1.
        neurons[0][4] = 1.0;
        neurons[0][5] = 2.0;
        neurons[0][INPUTS + 1] = 3.0;
        // A weight on visual input 10 is unexpressed at FOV 9 (inputs 5..14).
        neurons[0][5 + 10] = 100.0;
        let net = Network::from_neurons(&neurons);
        let mut inputs = vec![0.0; NON_VISUAL + 9];
        inputs[4] = 1.0;
        inputs[5] = 1.0;
        let out = net.forward(&inputs);
        let h0 = sigmoid(3.0);
        // Other neurons have zero weights: sigmoid(0) = 0.5 each, times output weight 0.
        assert!((out[1] - sigmoid(3.0 * h0)).abs() < 1e-6);
        assert!((out[0] - 0.5).abs() < 1e-6);
        assert_eq!(winner(&out), 1);
    }

    /// Compares `sigmoid4` with `sigmoid` on the `f32`s whose bits are `bits`, four at a time
    /// (the lanes of one vector take different paths when their values differ).
    fn check_sigmoid4(bits: impl Iterator<Item = u32>) -> u64 {
        let mut checked = 0;
        let mut lanes = [0u32; 4];
        for (i, b) in bits.enumerate() {
            lanes[i % 4] = b;
            if i % 4 == 3 {
                let x = lanes.map(f32::from_bits);
                let got = sigmoid4(f32x4::new(x)).to_array().map(f32::to_bits);
                let want = x.map(|v| sigmoid(v).to_bits());
                assert_eq!(got, want, "inputs {x:?}");
                checked += 4;
            }
        }
        checked
    }

    /// 16 million inputs: uniform bit patterns (every magnitude and the special values),
    /// uniform values on [-100, 100] (where the hidden and output sums live), and the
    /// boundaries of libm's argument-reduction rules and of the 17 cut-off, mixed in lanes.
    #[test]
    fn sigmoid4_gives_the_scalar_bits() {
        use rand::RngExt;
        let mut rng = crate::rng::rng_for(13, 0, 0, 0);
        let uniform_bits = (0..8_000_000)
            .map(|_| rng.random::<u32>())
            .collect::<Vec<_>>();
        let mut rng = crate::rng::rng_for(14, 0, 0, 0);
        let in_range = (0..8_000_000)
            .map(|_| rng.random_range(-100.0f32..100.0).to_bits())
            .collect::<Vec<_>>();
        let mut edges = Vec::new();
        for edge in [
            0x42ae_ac50u32,
            0x42b1_7218,
            0x42cf_f1b5,
            0x3f85_1592,
            0x3eb1_7218,
            0x3900_0000,
            17.0f32.to_bits(),
        ] {
            for d in 0..64 {
                for sign in [0, 0x8000_0000] {
                    edges.push((edge - 32 + d) | sign);
                }
            }
        }
        edges.extend([
            0,
            0x8000_0000,
            0x7f80_0000,
            0xff80_0000,
            0x7fc0_0000,
            1,
            0x8000_0001,
        ]);
        while edges.len() % 4 != 0 {
            edges.push(0);
        }
        let n = check_sigmoid4(
            uniform_bits
                .into_iter()
                .chain(in_range)
                .chain(edges.iter().copied()),
        );
        assert!(n >= 16_000_000);
    }

    /// Every `f32` (about 4.3e9 inputs, a minute in a release build):
    /// `cargo test --release -p redrock-sim --lib sigmoid4_on_every_f32 -- --ignored`.
    #[test]
    #[ignore = "exhaustive: a minute in a release build"]
    fn sigmoid4_on_every_f32() {
        assert_eq!(check_sigmoid4(0..=u32::MAX), 1 << 32);
    }

    /// The network as first written (main before issue 13): neuron by neuron from the
    /// genes, scalar sums in input order, the scalar sigmoid. The reference for the
    /// vectorized passes, which share their layout and lanes with each other.
    fn scalar_forward(net: &Network, inputs: &[f32]) -> [f32; OUTPUTS] {
        let w = |h: usize, k: usize| net.weights[h * GENES + k];
        let mut hidden = [0.0f32; HIDDEN];
        for (k, &x) in inputs.iter().enumerate().take(INPUTS) {
            if x != 0.0 {
                for (h, acc) in hidden.iter_mut().enumerate() {
                    *acc += w(h, k) * x;
                }
            }
        }
        let mut sums = [0.0f32; OUTPUTS];
        for (h, &a) in hidden.iter().enumerate() {
            let act = sigmoid(a);
            for (j, s) in sums.iter_mut().enumerate() {
                *s += w(h, INPUTS + j) * act;
            }
        }
        sums.map(sigmoid)
    }

    /// The dense and the sparse pass must give the scalar pass's bits: random networks,
    /// views of every FOV at several densities, non-visual inputs sometimes exactly 0.
    #[test]
    fn sparse_forward_gives_the_dense_bits() {
        use rand::RngExt;
        let mut rng = crate::rng::rng_for(7, 0, 0, 0);
        let mut checked = 0;
        for _ in 0..200 {
            let neurons: Vec<Neuron> = (0..HIDDEN)
                .map(|_| std::array::from_fn(|_| rng.random_range(-WEIGHT_LIMIT..WEIGHT_LIMIT)))
                .collect();
            let net = Network::from_neurons(&neurons);
            for &fov in &FOV_SIZES {
                let density = rng.random::<f64>();
                let non_visual: [f32; NON_VISUAL] = std::array::from_fn(|_| {
                    if rng.random_bool(0.3) {
                        0.0
                    } else {
                        rng.random::<f32>()
                    }
                });
                let valued: Vec<u8> = (0..fov as u8)
                    .filter(|_| rng.random_bool(density))
                    .collect();
                let mut dense = non_visual.to_vec();
                dense.extend((0..fov as u8).map(|p| f32::from(u8::from(valued.contains(&p)))));
                let want = scalar_forward(&net, &dense).map(f32::to_bits);
                let dense_bits = net.forward(&dense).map(f32::to_bits);
                let got = net.forward_sparse(&non_visual, &valued).map(f32::to_bits);
                assert_eq!(
                    dense_bits, want,
                    "fov {fov}: dense pass against the scalar one"
                );
                assert_eq!(got, want, "fov {fov}, valued {valued:?}");
                checked += 1;
            }
        }
        assert_eq!(checked, 800);
    }

    #[test]
    #[allow(
        clippy::float_cmp,
        reason = "the one-hot outputs are set, not computed"
    )]
    fn forced_iterations_set_the_previous_outputs_to_the_motor_that_acted() {
        // MO1 follows SI1 (weight 10 into neuron 0, output weight 10), offset by neuron 2
        // (-10 to MO1 at its constant 0.5); neuron 1 gives MO0 a steady sigmoid(2). With
        // all inputs 0, MO1 = sigmoid(0) loses to MO0; with SI1 = 1 it wins.
        let mut neurons = [[0.0f32; GENES]; HIDDEN];
        neurons[0][1] = 10.0;
        neurons[0][INPUTS + 1] = 10.0;
        neurons[1][INPUTS] = 4.0;
        neurons[2][INPUTS + 1] = -10.0;
        let mut team = NeuralTeam::new(vec![Network::from_neurons(&neurons)]);
        let obs = Observation {
            last_evaluation_value: 0.0,
            fov_index: 1,
            valued: &[],
        };
        let mut rng = crate::rng::rng_for(1, 0, 0, 0);
        let before = team.decide(0, &obs, &mut rng);
        team.forced(0, Activity::Recharge);
        assert_eq!(team.previous[0], [0.0, 0.0, 1.0, 0.0]);
        team.forced(0, Activity::Evaluate);
        assert_eq!(team.previous[0], [0.0, 1.0, 0.0, 0.0]);
        let after = team.decide(0, &obs, &mut rng);
        assert_eq!(before.activity, Activity::Detect);
        // SI1 = 1 drives neuron 0 to sigmoid(10), MO1 to sigmoid(10 sigmoid(10) - 5).
        let mo1 = sigmoid(10.0 * sigmoid(10.0) - 5.0);
        assert!((team.previous[0][1] - mo1).abs() < 1e-6);
        assert_eq!(after.activity, Activity::Evaluate);
        assert_ne!(
            before.activity, after.activity,
            "the input made the difference"
        );
    }

    #[test]
    fn team_sets_fov_when_detect_wins() {
        let mut neurons = [[0.0f32; GENES]; HIDDEN];
        for n in &mut neurons {
            n[INPUTS] = 5.0; // strong MO0
        }
        let mut team = NeuralTeam::new(vec![Network::from_neurons(&neurons)]);
        let obs = Observation {
            last_evaluation_value: 0.0,
            fov_index: 1,
            valued: &[],
        };
        let d = team.decide(0, &obs, &mut crate::rng::rng_for(1, 0, 0, 0));
        assert_eq!(d.activity, Activity::Detect);
        assert_eq!(
            d.fov_index,
            Some(3),
            "MO0 = sigmoid(25) > 0.75 selects FOV 49"
        );
    }
    /// `evolution.motor_outputs = "normalized"`: shares of the four outputs. The winner is
    /// the raw winner; with MO0 = sigmoid(25) (about 1) and MO1 = MO2 = sigmoid(5) (0.993),
    /// and MO3 = sigmoid(0), raw MO0 gives FOV 49 and its share (0.29) FOV 9.
    #[test]
    #[allow(
        clippy::float_cmp,
        reason = "the raw reading returns its input unchanged: exact equality is the claim"
    )]
    fn normalized_outputs_are_shares_that_keep_the_winner() {
        let raw = [0.9f32, 0.3, 0.6, 0.2];
        let n = read_outputs(raw, MotorOutputs::Normalized);
        assert!((n.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!((n[0] - 0.45).abs() < 1e-6 && (n[3] - 0.1).abs() < 1e-6);
        assert_eq!(winner(&n), winner(&raw));
        assert_eq!(read_outputs(raw, MotorOutputs::Raw), raw);
        assert_eq!(read_outputs([0.0; 4], MotorOutputs::Normalized), [0.0; 4]);

        let mut neurons = [[0.0f32; GENES]; HIDDEN];
        for n in &mut neurons {
            n[INPUTS] = 5.0;
            n[INPUTS + 1] = 1.0;
            n[INPUTS + 2] = 1.0;
        }
        let obs = Observation {
            last_evaluation_value: 0.0,
            fov_index: 1,
            valued: &[],
        };
        let mut rng = crate::rng::rng_for(1, 0, 0, 0);
        let net = Network::from_neurons(&neurons);
        let d = NeuralTeam::new(vec![net.clone()]).decide(0, &obs, &mut rng);
        assert_eq!((d.activity, d.fov_index), (Activity::Detect, Some(3)));
        let mut team = NeuralTeam::new(vec![net]).with_outputs(MotorOutputs::Normalized);
        let d = team.decide(0, &obs, &mut rng);
        assert_eq!((d.activity, d.fov_index), (Activity::Detect, Some(1)));
        // The next iteration sees the shares as SI0..SI3.
        assert!((team.previous[0].iter().sum::<f32>() - 1.0).abs() < 1e-6);
    }
}
