//! The firmware's checks and figures: builds `firmware/` (its own cargo
//! workspace) for the robot, runs it in QEMU's `mps2-an386` and compares it
//! with the host.
//!
//! - [`outputs`], golden check 1 (`cargo xtask golden`, `cargo xtask ci`):
//!   for [`golden::SETS`] seeded parameter sets per behaviour, inside the
//!   schema bounds, the firmware's controller outputs over 2000 ticks equal
//!   the host's bit for bit. Both sides digest every output bit with the same
//!   source ([`golden`](mod@golden) is `firmware/src/golden.rs`, compiled here for x86_64)
//!   and the same `fuzzy-nostd`; NaN payloads are normalised to `0x7fc00000`
//!   before digesting (x86 and ARM make different ones). A mismatch is
//!   re-run in QEMU with every tick printed, to name the first differing tick
//!   and joint with both bit patterns.
//! - [`link()`], golden check 3 (also part of `cargo xtask golden`): the robot
//!   firmware runs in QEMU with its UART0 on a Unix socket; through
//!   `onboard_protocol::host::Client` the host checks the handshake (protocol
//!   and schema versions), uploads parameter sets, reads each back
//!   byte-identical with the host's hash, sends noise that it must drop and
//!   count, sends damaged copies of valid upload frames none of which may
//!   change the table, runs a short trial whose telemetry (every tick)
//!   equals the host's controller outputs bit for bit, and uploads and runs
//!   trials over a lossy line (bytes dropped and damaged each way) after
//!   which the table holds only sets sent in full and no trial ran twice:
//!   the protocol's robustness and lossy-link tests against the firmware's
//!   real UART, a short run in CI and their full counts with
//!   `cargo xtask golden --firmware --soak` ([`Scale`]).
//!   Then golden check 2 over the same link ([`hil`]): the default walking
//!   trial and random parameter sets (falling ones among them) in the Rapier
//!   world with the firmware's controller in the loop end in exactly the
//!   in-process trial's final-state digest, fitness and fall time.
//! - [`retained`], golden check 4 (also part of `cargo xtask golden`): the
//!   motion table survives a reset (QEMU `system_reset` over QMP), and a
//!   damaged record, or one of another format or schema, is ignored at boot
//!   with its reason logged and its set never run.
//! - [`stm32`], golden check 5 (also part of `cargo xtask golden`): the
//!   STM32F405 board's firmware in QEMU's `netduinoplus2`, as far as QEMU
//!   emulates that chip: the protocol over USART1, outputs disabled without
//!   I²C, the table restored from flash.
//! - [`bench()`] (`cargo xtask bench firmware`): flash and static RAM of the
//!   firmware ELF, and instructions per controller tick under
//!   `qemu -icount shift=0`; flash and static RAM of the STM32F405 ELF.
//!
//! QEMU is installed with apt-get when missing (as root, where apt-get
//! exists); otherwise the error gives the exact install command.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use fuzzy_nostd::{Behaviour, Joint};

use crate::ci::ROBOT_TARGET;

/// The firmware's golden module, compiled for the host: the same generator
/// and digest on both sides, from one source.
#[path = "../../../firmware/src/golden.rs"]
pub mod golden;

mod bench;
mod hil;
mod link;
pub mod log;
mod qemu;
mod retained;
pub mod runner;
mod stm32;

pub use bench::bench;
pub use link::link;
pub use qemu::ensure_qemu;

/// The firmware workspace, relative to the root.
pub const FIRMWARE_DIR: &str = "firmware";

/// The name of the firmware benchmark: `cargo xtask bench firmware`.
pub const BENCH_NAME: &str = "firmware";

/// The QEMU system emulator for ARM.
pub const QEMU: &str = "qemu-system-arm";

/// `cargo xtask golden`'s firmware part: golden checks 1, 3, 2, 4 and 5.
pub fn golden(root: &Path, scale: Scale) -> Result<()> {
    crate::ci::ensure_robot_target(root)?;
    ensure_qemu()?;
    outputs(root)?;
    link(root, scale)?;
    retained::check(&build(root, "gaitlab-firmware")?)?;
    // The STM32F405 build's controller: the same bits at its opt-level.
    outputs_at(root, stm32::PROFILE)?;
    stm32::check(&build_with(
        root,
        stm32::BIN,
        stm32::PROFILE,
        &[stm32::FEATURE],
    )?)
}

/// How hard [`link()`] tries the firmware's UART: CI's short run, or the
/// protocol issue's full counts (`cargo xtask golden --firmware --soak`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// A short run, for every CI run.
    Ci,
    /// The counts of the protocol's own lossy-link tests (minutes).
    Soak,
}

impl Scale {
    /// Bytes of noise sent at once.
    fn noise_bytes(self) -> usize {
        match self {
            Scale::Ci => 4096,
            Scale::Soak => 65_536,
        }
    }

    /// Damaged copies of valid upload frames.
    fn damaged_frames(self) -> u32 {
        match self {
            Scale::Ci => 200,
            Scale::Soak => 5000,
        }
    }

    /// Uploads over the lossy line.
    fn lossy_uploads(self) -> u32 {
        match self {
            Scale::Ci => 40,
            Scale::Soak => 1000,
        }
    }

    /// Short trials over the lossy line.
    fn lossy_trials(self) -> u32 {
        match self {
            Scale::Ci => 3,
            Scale::Soak => 20,
        }
    }
}

/// Golden check 1: the controllers' output bits, firmware against host.
pub fn outputs(root: &Path) -> Result<()> {
    outputs_at(root, "release")
}

/// Golden check 1 with the golden binary built with cargo profile
/// `profile` (the STM32F405 build's `release-stm32`, opt-level "s", too).
fn outputs_at(root: &Path, profile: &str) -> Result<()> {
    let elf = build_with(root, "golden", profile, &[])?;
    println!(
        "==> golden check 1: controller output bits, firmware (profile {profile}) in QEMU \
         mps2-an386 vs host"
    );
    let start = Instant::now();
    let output = qemu::run(&elf, &["golden"], false)?;
    let firmware = parse_golden(&output)?;
    let (mut sets, mut refused) = (0, 0);
    for behaviour in Behaviour::ALL {
        for index in 0..golden::SETS {
            let (hash, digest) = host_set(behaviour, index);
            let Some(found) = firmware.iter().find(|s| s.is(behaviour, index)) else {
                bail!(
                    "the firmware printed no line for {} set {index}",
                    behaviour.name()
                );
            };
            if found.hash != hash {
                bail!(
                    "{} set {index}: the firmware generated a parameter set with hash \
                     {:016x}, the host {hash:016x}: the two sides' generators differ",
                    behaviour.name(),
                    found.hash
                );
            }
            match (found.digest, digest) {
                (Some(f), Some(h)) if f != h => {
                    return Err(first_difference(&elf, behaviour, index));
                }
                (Some(_), None) | (None, Some(_)) => bail!(
                    "{} set {index}: {} refuses the parameter set, the other side runs it",
                    behaviour.name(),
                    if digest.is_none() {
                        "the host"
                    } else {
                        "the firmware"
                    }
                ),
                (None, None) => refused += 1,
                _ => {}
            }
            sets += 1;
        }
    }
    println!(
        "    ok: {sets} parameter sets ({} per behaviour, seed {:#018x}) x {} ticks x {} joints: \
         every output bit of the firmware equals the host's (NaN payloads normalised to \
         0x7fc00000; {refused} sets refused by both controllers) [{:.1}s]",
        golden::SETS,
        golden::SEED,
        golden::TICKS,
        fuzzy_nostd::JOINT_COUNT,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// One `set` line of the firmware's golden output.
#[derive(Debug, PartialEq)]
struct SetLine {
    behaviour: String,
    index: u32,
    hash: u64,
    /// `None`: the firmware's controller refused the set.
    digest: Option<u64>,
}

impl SetLine {
    fn is(&self, behaviour: Behaviour, index: u32) -> bool {
        self.behaviour == behaviour.name() && self.index == index
    }
}

/// The host's parameter-set hash and digest of a set (`None`: refused).
fn host_set(behaviour: Behaviour, index: u32) -> (u64, Option<u64>) {
    let mut values = [0.0f32; golden::MAX_PARAMS];
    let n = golden::params(behaviour, index, &mut values);
    let values = &values[..n];
    let hash = onboard_protocol::params_hash(behaviour, values).0;
    (hash, golden::digest(behaviour, values, |_, _| {}))
}

/// Reads the firmware's golden output: checks its header against the
/// host's constants and returns its `set` lines.
fn parse_golden(output: &str) -> Result<Vec<SetLine>> {
    let mut lines = output.lines();
    let header = lines.next().unwrap_or_default();
    let expected = format!(
        "golden seed {:016x} sets {} ticks {}",
        golden::SEED,
        golden::SETS,
        golden::TICKS
    );
    if header != expected {
        bail!("the firmware's golden header is `{header}`, the host's `{expected}`");
    }
    let mut sets = Vec::new();
    let mut ended = false;
    for line in lines {
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        match words.as_slice() {
            ["set", behaviour, index, hash, digest] => sets.push(SetLine {
                behaviour: behaviour.to_string(),
                index: index
                    .parse()
                    .with_context(|| format!("bad line `{line}`"))?,
                hash: hex(hash).with_context(|| format!("bad line `{line}`"))?,
                digest: match *digest {
                    "refused" => None,
                    d => Some(hex(d).with_context(|| format!("bad line `{line}`"))?),
                },
            }),
            ["end"] => ended = true,
            ["tick", ..] => {}
            _ => bail!("unexpected line from the firmware: `{line}`"),
        }
    }
    if !ended {
        bail!("the firmware's golden output stopped before `end`");
    }
    Ok(sets)
}

/// A hexadecimal number without prefix.
fn hex<T: TryFrom<u64>>(text: &str) -> Result<T> {
    let value = u64::from_str_radix(text, 16).with_context(|| format!("`{text}` is not hex"))?;
    T::try_from(value).map_err(|_| anyhow!("`{text}` is too large"))
}

/// Re-runs one set in QEMU with every tick printed and names the first
/// tick and joint where the firmware's bits differ from the host's.
fn first_difference(elf: &Path, behaviour: Behaviour, index: u32) -> anyhow::Error {
    let name = behaviour.name();
    let set = format!("{name} set {index} (of seed {:#018x})", golden::SEED);
    let output = match qemu::run(elf, &["golden", "dump", name, &index.to_string()], false) {
        Ok(output) => output,
        Err(error) => {
            return anyhow!("{set}: the digests differ, and the per-tick re-run failed: {error:#}");
        }
    };
    let mut firmware = Vec::new();
    for line in output.lines() {
        let mut words = line.split_ascii_whitespace();
        if words.next() != Some("tick") {
            continue;
        }
        let bits: Result<Vec<u32>> = words.skip(1).map(hex).collect();
        match bits {
            Ok(bits) => firmware.push(bits),
            Err(error) => return anyhow!("{set}: bad tick line `{line}`: {error:#}"),
        }
    }
    let mut host = Vec::new();
    let mut values = [0.0f32; golden::MAX_PARAMS];
    let n = golden::params(behaviour, index, &mut values);
    golden::digest(behaviour, &values[..n], |_, bits| host.push(bits.to_vec()));
    for (tick, (f, h)) in (1..).zip(firmware.iter().zip(&host)) {
        if let Some(j) = (0..h.len()).find(|&j| f.get(j) != h.get(j)) {
            let joint = Joint::from_index(j).map_or("?", Joint::name);
            let f = f.get(j).map_or("missing".into(), |b| format!("{b:#010x}"));
            return anyhow!(
                "{set}: the firmware's outputs differ from the host's; first at tick {tick} \
                 (t = {tick} * {} s), joint {joint} (index {j}): firmware {f}, host {:#010x} \
                 (NaN payloads normalised to 0x7fc00000)",
                golden::DT,
                h[j]
            );
        }
    }
    anyhow!(
        "{set}: the digests differ but the {} ticks printed by the firmware match the \
         host's first {} ticks",
        firmware.len(),
        host.len()
    )
}

/// Builds firmware binary `bin` (release) and returns its ELF.
fn build(root: &Path, bin: &str) -> Result<PathBuf> {
    build_with(root, bin, "release", &[])
}

/// Builds firmware binary `bin` with cargo profile `profile` and cargo
/// `features`, and returns its ELF.
fn build_with(root: &Path, bin: &str, profile: &str, features: &[&str]) -> Result<PathBuf> {
    let dir = root.join(FIRMWARE_DIR);
    let mut command = crate::cargo(&dir);
    // From inside firmware/, so that its .cargo/config.toml (target, linker
    // script) applies; its own target folder, whatever the caller's.
    command.args([
        "build",
        "--profile",
        profile,
        "--bin",
        bin,
        "--target-dir",
        "target",
    ]);
    let features = features.join(",");
    let option = if profile == "release" {
        "--release".to_string()
    } else {
        format!("--profile {profile}")
    };
    let mut shown = format!("(cd {FIRMWARE_DIR} && cargo build {option} --bin {bin}");
    if !features.is_empty() {
        command.args(["--features", &features]);
        shown += &format!(" --features {features}");
    }
    shown += ")";
    println!("==> {shown}");
    crate::run(command, &shown)?;
    Ok(dir
        .join("target")
        .join(ROBOT_TARGET)
        .join(profile)
        .join(bin))
}

/// Checks of the parsers (the QEMU runs themselves are `cargo xtask golden`).
#[cfg(test)]
mod tests {
    use super::*;
    use fuzzy_nostd::{WalkController, WalkParams};

    /// The generator is pinned: a change would silently check other sets.
    #[test]
    fn generator_is_pinned() {
        let mut rng = golden::SplitMix64::for_set(Behaviour::Walk, 0);
        assert_eq!(rng.next_u64(), 0x9964_2dfc_a801_6afb);
    }

    /// Every generated set is inside its schema's bounds.
    #[test]
    fn generated_sets_are_inside_the_bounds() {
        for behaviour in Behaviour::ALL {
            for index in 0..golden::SETS {
                let mut values = [0.0f32; golden::MAX_PARAMS];
                let n = golden::params(behaviour, index, &mut values);
                assert_eq!(n, behaviour.schema().len());
                behaviour.schema().validate(&values[..n]).unwrap();
            }
        }
    }

    /// The default walk digest is the committed golden one.
    #[test]
    fn default_walk_digest_is_the_committed_one() {
        let walk = WalkController::new(&WalkParams::DEFAULT).unwrap();
        let file = include_str!("../../../fuzzy-nostd/tests/golden/controllers.txt");
        let digest = format!("walk digest {:#018x}", golden::run(&walk, |_, _| {}));
        assert!(
            file.lines().any(|l| l == digest),
            "{digest} not in controllers.txt"
        );
    }

    /// The golden output parser reads sets and refusals and wants `end`.
    #[test]
    fn golden_output_is_parsed() {
        let header = format!(
            "golden seed {:016x} sets {} ticks {}",
            golden::SEED,
            golden::SETS,
            golden::TICKS
        );
        let text = format!(
            "{header}\nset walk 0 00000000000000ff 0000000000000010\nset kick 3 1 refused\nend\n"
        );
        let sets = parse_golden(&text).unwrap();
        assert_eq!(sets.len(), 2);
        assert_eq!(sets[0].hash, 0xff);
        assert_eq!(sets[0].digest, Some(0x10));
        assert_eq!(sets[1].digest, None);
        assert!(parse_golden(&format!("{header}\n")).is_err());
        assert!(parse_golden("golden seed 0 sets 1 ticks 1\nend\n").is_err());
    }
}
