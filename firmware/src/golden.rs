//! Golden check 1, the firmware's half: seeded random parameter sets inside
//! each schema's bounds, and a digest of every output bit of a 2000-tick run
//! of each.
//!
//! The host's half (`tools/xtask/src/firmware.rs`) carries the same
//! generator and digest and computes them with the same `fuzzy-nostd` on
//! x86_64; `cargo xtask golden` compares the two. Each set is reported with
//! its [`onboard_protocol::params_hash`] too, so that a generator that drifted
//! on one side is told apart from a controller whose outputs differ.
//!
//! **NaN payloads are normalised**: a NaN target is digested as
//! `0x7fc0_0000` (x86 produces `0xffc0_0000` for `0/0`, the Cortex-M4F
//! `0x7fc0_0000`). A healthy controller never outputs NaN: every target is
//! inside its joint's limits.

#![forbid(unsafe_code)]

use fuzzy_nostd::{Behaviour, Controller, JOINT_COUNT, KickController, KickParams};
use fuzzy_nostd::{WalkController, WalkParams};

/// The seed of every run (the ASCII of `gaitlab1`).
pub const SEED: u64 = 0x6761_6974_6c61_6231;

/// Parameter sets per behaviour.
pub const SETS: u32 = 64;

/// Ticks per set: 20 s at 100 Hz.
pub const TICKS: u32 = 2000;

/// The control period, in seconds; tick `n` (from 1) is at `n as f32 * DT`,
/// exactly as in `fuzzy-nostd/tests/golden.rs`.
pub const DT: f32 = 0.01;

/// The most parameters a behaviour has.
pub const MAX_PARAMS: usize = onboard_protocol::MAX_PARAMS;

/// SplitMix64: a tiny, fixed generator that both sides carry.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The generator of parameter set `index` of `behaviour`.
    pub const fn for_set(behaviour: Behaviour, index: u32) -> Self {
        let tag: u64 = match behaviour {
            Behaviour::Walk => 1,
            Behaviour::Kick => 2,
        };
        SplitMix64(SEED ^ (tag << 48) ^ index as u64)
    }

    /// The next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A value in `[0, 1)` with 24 random bits (exact in f32).
    pub fn next_unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / 16_777_216.0)
    }
}

/// Parameter set `index` of `behaviour`, written to the front of `out`;
/// returns how many values it has.
pub fn params(behaviour: Behaviour, index: u32, out: &mut [f32; MAX_PARAMS]) -> usize {
    let schema = behaviour.schema();
    let n = schema.len().min(MAX_PARAMS);
    let mut rng = SplitMix64::for_set(behaviour, index);
    let mut unit = [0.0f32; MAX_PARAMS];
    for u in unit.iter_mut().take(n) {
        *u = rng.next_unit();
    }
    // Units in [0, 1) always map inside the bounds.
    if schema.from_unit(&unit[..n], &mut out[..n]).is_err() {
        return 0;
    }
    n
}

/// The bits of `angle` as digested: NaN normalised to `0x7fc0_0000`.
pub fn canonical_bits(angle: f32) -> u32 {
    if angle.is_nan() {
        0x7fc0_0000
    } else {
        angle.to_bits()
    }
}

/// 64-bit FNV-1a.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Fnv1a {
    /// The offset basis.
    pub const fn new() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }

    /// Digests `bytes`.
    pub fn eat(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The digest.
    pub const fn finish(self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

/// Runs `controller` for [`TICKS`] ticks; calls `on_tick(n, bits)` with the
/// canonical bits of each tick's 22 targets and returns their digest (all
/// ticks, joints in [`fuzzy_nostd::Joint::ALL`] order, little-endian).
pub fn run<C: Controller>(
    controller: &C,
    mut on_tick: impl FnMut(u32, &[u32; JOINT_COUNT]),
) -> u64 {
    let mut digest = Fnv1a::new();
    let mut state = controller.initial_state();
    for tick in 1..=TICKS {
        let targets = controller.step(&mut state, tick as f32 * DT, DT);
        let bits = targets.as_array().map(canonical_bits);
        for b in bits {
            digest.eat(&b.to_le_bytes());
        }
        on_tick(tick, &bits);
    }
    digest.finish()
}

/// The digest of `values` for `behaviour` (see [`run`]); `None` when the
/// controller refuses them.
pub fn digest(
    behaviour: Behaviour,
    values: &[f32],
    on_tick: impl FnMut(u32, &[u32; JOINT_COUNT]),
) -> Option<u64> {
    match behaviour {
        Behaviour::Walk => {
            let params = WalkParams::from_slice(values).ok()?;
            Some(run(&WalkController::new(&params).ok()?, on_tick))
        }
        Behaviour::Kick => {
            let params = KickParams::from_slice(values).ok()?;
            Some(run(&KickController::new(&params).ok()?, on_tick))
        }
    }
}
