//! The robot's motion table: numbered slots, each holding at most one
//! committed parameter set (what a trial runs) and one staged set (what an
//! upload wrote and a commit will make the slot's set).
//!
//! A [`SlotEntry`] can only be made by checking its values against the
//! behaviour's schema, building its controller once, and comparing the
//! host's hash with [`params_hash`] of the values; a slot changes only by
//! [`MotionTable::commit`] of such an entry (or by an erase). So a set that
//! was damaged, cut short or refused never replaces what a slot held.

use fuzzy_nostd::{Behaviour, Controller, JointTargets, KickController, KickParams};
use fuzzy_nostd::{KickState, WalkController, WalkParams, WalkState};

use crate::wire::{ErrorCode, Hash64, SlotSummary, Values};
use crate::{DEFAULT_SLOTS, MAX_SLOTS};

/// The hash of a parameter set: 64-bit FNV-1a over the behaviour's schema
/// hash (eight little-endian bytes), then each value's IEEE-754 bits (four
/// little-endian bytes each). The host sends it with every upload, the robot
/// recomputes it before it keeps anything, and [`crate::Response::Table`]
/// lists it, so a set has the same name on both sides.
pub fn params_hash(behaviour: Behaviour, values: &[f32]) -> Hash64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    eat(&behaviour.schema().hash().to_le_bytes());
    for value in values {
        eat(&value.to_bits().to_le_bytes());
    }
    Hash64(h)
}

/// Checks `values` against `behaviour`'s schema: the count, then each value
/// finite and inside its bounds (the first offender is reported by index).
pub fn validate(behaviour: Behaviour, values: &[f32]) -> Result<(), ErrorCode> {
    let schema = behaviour.schema();
    if values.len() != schema.len() {
        return Err(ErrorCode::WrongParameterCount {
            expected: saturate(schema.len()),
            found: saturate(values.len()),
        });
    }
    for (index, (spec, &value)) in schema.params.iter().zip(values).enumerate() {
        let index = saturate(index);
        if !value.is_finite() {
            return Err(ErrorCode::ParameterNotFinite { index });
        }
        if value < spec.min || value > spec.max {
            return Err(ErrorCode::ParameterOutOfBounds { index, value });
        }
    }
    Ok(())
}

fn saturate(n: usize) -> u8 {
    u8::try_from(n).unwrap_or(u8::MAX)
}

/// A checked parameter set: its values passed the schema, its controller
/// builds, and its hash is the hash of its values.
#[derive(Debug, Clone, PartialEq)]
pub struct SlotEntry {
    behaviour: Behaviour,
    values: Values,
    hash: Hash64,
}

impl SlotEntry {
    /// Checks `values` for `behaviour` and that `hash` (the host's) is
    /// [`params_hash`] of them.
    pub fn new(behaviour: Behaviour, values: &[f32], hash: Hash64) -> Result<Self, ErrorCode> {
        validate(behaviour, values)?;
        let computed = params_hash(behaviour, values);
        if computed != hash {
            return Err(ErrorCode::HashMismatch {
                sent: hash,
                computed,
            });
        }
        let values = Values::from_slice(values).map_err(|_| ErrorCode::WrongParameterCount {
            expected: saturate(behaviour.schema().len()),
            found: saturate(values.len()),
        })?;
        let entry = SlotEntry {
            behaviour,
            values,
            hash,
        };
        entry.controller()?;
        Ok(entry)
    }

    /// The behaviour.
    pub fn behaviour(&self) -> Behaviour {
        self.behaviour
    }

    /// The values, in schema order.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The hash ([`params_hash`]).
    pub fn hash(&self) -> Hash64 {
        self.hash
    }

    /// The set's controller, ready to run.
    pub fn controller(&self) -> Result<ActiveController, ErrorCode> {
        ActiveController::new(self.behaviour, &self.values)
    }
}

/// A controller of either behaviour with its state: what a running trial
/// steps.
#[derive(Debug, Clone)]
#[allow(
    clippy::large_enum_variant,
    reason = "one lives in the handler, and boxing would need an allocator"
)]
pub enum ActiveController {
    /// Walking.
    Walk(WalkController, WalkState),
    /// Kicking.
    Kick(KickController, KickState),
}

impl ActiveController {
    /// Builds the controller of `behaviour` from checked values, in its
    /// initial state.
    pub fn new(behaviour: Behaviour, values: &[f32]) -> Result<Self, ErrorCode> {
        let refused = |error: fuzzy_nostd::Error| param_error(behaviour, error);
        Ok(match behaviour {
            Behaviour::Walk => {
                let c = WalkController::new(&WalkParams::from_slice(values).map_err(refused)?)
                    .map_err(refused)?;
                let state = c.initial_state();
                ActiveController::Walk(c, state)
            }
            Behaviour::Kick => {
                let c = KickController::new(&KickParams::from_slice(values).map_err(refused)?)
                    .map_err(refused)?;
                let state = c.initial_state();
                ActiveController::Kick(c, state)
            }
        })
    }

    /// One control step ending at `time_s` (see [`Controller::step`]).
    pub fn step(&mut self, time_s: f32, dt_s: f32) -> JointTargets {
        match self {
            ActiveController::Walk(c, state) => c.step(state, time_s, dt_s),
            ActiveController::Kick(c, state) => c.step(state, time_s, dt_s),
        }
    }
}

/// The wire code of a `fuzzy-nostd` parameter error.
fn param_error(behaviour: Behaviour, error: fuzzy_nostd::Error) -> ErrorCode {
    let schema = behaviour.schema();
    let index = |name: &str| saturate(schema.find(name).map_or(usize::MAX, |(i, _)| i));
    match error {
        fuzzy_nostd::Error::WrongParameterCount { expected, found } => {
            ErrorCode::WrongParameterCount {
                expected: saturate(expected),
                found: saturate(found),
            }
        }
        fuzzy_nostd::Error::ParameterNotFinite { name } => {
            ErrorCode::ParameterNotFinite { index: index(name) }
        }
        fuzzy_nostd::Error::ParameterOutOfBounds { name, value, .. } => {
            ErrorCode::ParameterOutOfBounds {
                index: index(name),
                value,
            }
        }
        // A set inside its schema always builds; anything else is refused
        // as malformed rather than trusted.
        _ => ErrorCode::Malformed,
    }
}

#[derive(Debug, Clone)]
struct Slot {
    committed: Option<SlotEntry>,
    staged: Option<SlotEntry>,
}

impl Slot {
    const EMPTY: Slot = Slot {
        committed: None,
        staged: None,
    };
}

/// `N` slots of parameter sets (at most [`MAX_SLOTS`]).
#[derive(Debug, Clone)]
pub struct MotionTable<const N: usize = DEFAULT_SLOTS> {
    slots: [Slot; N],
}

impl<const N: usize> Default for MotionTable<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> MotionTable<N> {
    const CAPACITY_FITS: () = assert!(N <= MAX_SLOTS, "a motion table has at most MAX_SLOTS slots");

    /// An empty table.
    pub const fn new() -> Self {
        let () = Self::CAPACITY_FITS;
        MotionTable {
            slots: [const { Slot::EMPTY }; N],
        }
    }

    /// The number of slots.
    pub const fn capacity(&self) -> usize {
        N
    }

    fn slot(&self, slot: u8) -> Result<&Slot, ErrorCode> {
        self.slots
            .get(usize::from(slot))
            .ok_or(self.out_of_range(slot))
    }

    fn slot_mut(&mut self, slot: u8) -> Result<&mut Slot, ErrorCode> {
        let error = self.out_of_range(slot);
        self.slots.get_mut(usize::from(slot)).ok_or(error)
    }

    fn out_of_range(&self, slot: u8) -> ErrorCode {
        ErrorCode::SlotOutOfRange {
            slot,
            capacity: saturate(N),
        }
    }

    /// The committed set in `slot`, if any.
    pub fn get(&self, slot: u8) -> Result<Option<&SlotEntry>, ErrorCode> {
        Ok(self.slot(slot)?.committed.as_ref())
    }

    /// The staged (not yet committed) set in `slot`, if any.
    pub fn staged(&self, slot: u8) -> Result<Option<&SlotEntry>, ErrorCode> {
        Ok(self.slot(slot)?.staged.as_ref())
    }

    /// Stages `entry` in `slot`, replacing what was staged there; the
    /// committed set does not change.
    pub fn stage(&mut self, slot: u8, entry: SlotEntry) -> Result<(), ErrorCode> {
        self.slot_mut(slot)?.staged = Some(entry);
        Ok(())
    }

    /// Makes the set staged in `slot` its committed set, if its hash is
    /// `hash`; otherwise nothing changes.
    pub fn commit(&mut self, slot: u8, hash: Hash64) -> Result<&SlotEntry, ErrorCode> {
        let s = self.slot_mut(slot)?;
        match &s.staged {
            None => return Err(ErrorCode::NothingStaged { slot }),
            Some(staged) if staged.hash != hash => {
                return Err(ErrorCode::HashMismatch {
                    sent: hash,
                    computed: staged.hash,
                });
            }
            Some(_) => s.committed = s.staged.take(),
        }
        s.committed
            .as_ref()
            .ok_or(ErrorCode::NothingStaged { slot })
    }

    /// Empties `slot` (committed and staged).
    pub fn erase(&mut self, slot: u8) -> Result<(), ErrorCode> {
        *self.slot_mut(slot)? = Slot::EMPTY;
        Ok(())
    }

    /// The occupied slots, in slot order.
    pub fn iter(&self) -> impl Iterator<Item = (u8, &SlotEntry)> {
        (0..=u8::MAX)
            .zip(&self.slots)
            .filter_map(|(n, slot)| slot.committed.as_ref().map(|entry| (n, entry)))
    }

    /// The occupied slots as [`crate::Response::Table`] lists them.
    pub fn summary(&self) -> heapless::Vec<SlotSummary, MAX_SLOTS> {
        self.iter()
            .map(|(slot, entry)| SlotSummary {
                slot,
                behaviour: entry.behaviour,
                hash: entry.hash,
            })
            .take(MAX_SLOTS)
            .collect()
    }
}
