//! The firmware's checks and figures: builds `firmware/` (its own cargo
//! workspace) for the robot, runs it in QEMU's `mps2-an386` and compares it
//! with the host.
//!
//! - [`outputs`], golden check 1 (`cargo xtask golden`, `cargo xtask ci`):
//!   for [`golden::SETS`] seeded parameter sets per behaviour, inside the
//!   schema bounds, the firmware's controller outputs over 2000 ticks equal
//!   the host's bit for bit. Both sides digest every output bit with the same
//!   source ([`golden`] is `firmware/src/golden.rs`, compiled here for x86_64)
//!   and the same `fuzzy-nostd`; NaN payloads are normalised to `0x7fc00000`
//!   before digesting (x86 and ARM make different ones). A mismatch is
//!   re-run in QEMU with every tick printed, to name the first differing tick
//!   and joint with both bit patterns.
//! - [`link`], golden check 3 (also part of `cargo xtask golden`): the robot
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
//! - [`bench`] (`cargo xtask bench firmware`): flash and static RAM of the
//!   firmware ELF, and instructions per controller tick under
//!   `qemu -icount shift=0`; flash and static RAM of the STM32F405 ELF.
//!
//! QEMU is installed with apt-get when missing (as root, where apt-get
//! exists); otherwise the error gives the exact install command.

use std::io::{ErrorKind, Read};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use fuzzy_nostd::{Behaviour, Controller, Joint, KickController, KickParams};
use fuzzy_nostd::{WalkController, WalkParams};
use onboard_protocol::host::Client;

use crate::ci::ROBOT_TARGET;

/// The firmware's golden module, compiled for the host: the same generator
/// and digest on both sides, from one source.
#[path = "../../../firmware/src/golden.rs"]
pub mod golden;

mod hil;
pub mod log;
mod retained;
pub mod runner;
mod stm32;

/// The firmware workspace, relative to the root.
pub const FIRMWARE_DIR: &str = "firmware";

/// The name of the firmware benchmark: `cargo xtask bench firmware`.
pub const BENCH_NAME: &str = "firmware";

/// The QEMU system emulator for ARM.
pub const QEMU: &str = "qemu-system-arm";

/// What installs QEMU on Debian and Ubuntu (CI's machines and ours).
const QEMU_INSTALL: &str = "apt-get update && apt-get install -y qemu-system-arm";

/// The longest a golden run in QEMU may take (it takes about 3 s).
const QEMU_TIMEOUT: Duration = Duration::from_secs(300);

/// Targets of the issue: flash, static RAM with an 8-slot table, and
/// instructions per walking tick.
const FLASH_TARGET: u64 = 64 * 1024;
/// See [`FLASH_TARGET`].
const RAM_TARGET: u64 = 16 * 1024;
/// See [`FLASH_TARGET`].
const WALK_TICK_TARGET: f64 = 5_000.0;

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

/// How hard [`link`] tries the firmware's UART: CI's short run, or the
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
    let output = qemu(&elf, &["golden"], false)?;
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

/// Golden check 3: parameter sets uploaded over the firmware's UART read
/// back byte-identical, with the host's hash, and a trial's telemetry is the
/// host's controller output; then golden check 2 ([`hil::check`]) over the
/// same link.
pub fn link(root: &Path, scale: Scale) -> Result<()> {
    let elf = build(root, "gaitlab-firmware")?;
    println!(
        "==> golden checks 3 and 2: the robot firmware on its UART (QEMU, Unix socket): \
         uploads, telemetry, a hardware-in-the-loop trial"
    );
    let start = Instant::now();
    let robot = QemuRobot::start(&elf)?;
    let result = link_checks(robot.stream.try_clone()?, scale);
    let log = robot.stop();
    let figures = result
        .with_context(|| format!("golden check 3 or 2 failed; the firmware's log:\n{log}"))?;
    println!(
        "    ok: {} parameter sets uploaded, read back byte-identical with the host's hashes; \
         {} bytes of noise dropped and counted; {} damaged upload frames (bit flipped, cut, \
         byte lost or repeated) all refused, the table unchanged; {} of {} uploads verified \
         over a lossy line (0.3% of bytes dropped, 0.1% damaged, each way; {} retries), the \
         table holding only sets sent in full; {} of {} trials over it reported, none started \
         twice; {} ticks of telemetry equal the host's controller outputs",
        figures.sets,
        scale.noise_bytes(),
        scale.damaged_frames(),
        figures.lossy.verified,
        scale.lossy_uploads(),
        figures.lossy.retries,
        figures.lossy.reports,
        scale.lossy_trials(),
        figures.telemetry
    );
    let hil = &figures.hil;
    println!(
        "    ok (check 2): with the firmware in the loop, the default walking trial ({} lockstep \
         ticks, every target equal to the host's) ends in the in-process trial's final-state \
         digest {:#018x}, and {} random parameter sets ({} per behaviour as check 1 draws them, \
         on nominal and worn-servos; {} lockstep ticks) in its digest, fitness and fall: {} \
         fell, {} of them ended by the accelerometer rule before the pose rule [{:.1}s]",
        hil.default_ticks,
        hil.default_digest,
        hil.trials,
        hil::RANDOM_SETS,
        hil.ticks,
        hil.falls,
        hil.accel_falls,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The checks of [`link`] over a connected socket, then check 2
/// ([`hil::check`]).
fn link_checks(stream: UnixStream, scale: Scale) -> Result<LinkFigures> {
    stream.set_read_timeout(Some(Duration::from_millis(20)))?;
    // The emulated UART drains the kilobytes of noise and damaged frames
    // these checks send at its own pace: on a loaded machine the answer
    // behind them took longer than the 5 tries of 250 ms a robot gets
    // (twice in the runs of 2026-12-20). The checks are of what the
    // firmware answers, not how fast.
    let patient = onboard_protocol::host::Timeouts {
        reply: Duration::from_secs(2),
        ..onboard_protocol::host::Timeouts::DEFAULT
    };
    let mut client = Client::new(stream)
        .with_timeouts(patient)
        .with_telemetry_every(1);
    let info = client.info().context("handshake with the firmware")?;
    let mut sets = 0;
    let mut uploaded = Vec::new();
    for (slot, (behaviour, index)) in (0u8..).zip([
        (Behaviour::Walk, 0),
        (Behaviour::Walk, 1),
        (Behaviour::Kick, 0),
        (Behaviour::Kick, 1),
    ]) {
        if usize::from(slot) >= usize::from(info.slots) {
            break;
        }
        let mut values = [0.0f32; golden::MAX_PARAMS];
        let n = golden::params(behaviour, index, &mut values);
        let values = values[..n].to_vec();
        let hash = onboard_protocol::params_hash(behaviour, &values);
        let name = behaviour.name();
        let sent = client
            .upload(slot, behaviour, &values)
            .with_context(|| format!("upload of {name} set {index} to slot {slot}"))?;
        let entry = client
            .download(slot)
            .with_context(|| format!("download of slot {slot}"))?;
        if entry.behaviour() != behaviour || value_bits(entry.values()) != value_bits(&values) {
            bail!(
                "slot {slot} reads back as {} {:08x?}, but {name} {:08x?} was uploaded",
                entry.behaviour().name(),
                value_bits(entry.values()),
                value_bits(&values)
            );
        }
        if sent != hash || entry.hash() != hash {
            bail!(
                "slot {slot}: hash {:016x} on upload, {:016x} on download, host's {:016x}",
                sent.0,
                entry.hash().0,
                hash.0
            );
        }
        uploaded.push((slot, behaviour, values));
        sets += 1;
    }
    let listed = client.list().context("list")?;
    for (slot, behaviour, values) in &uploaded {
        let hash = onboard_protocol::params_hash(*behaviour, values);
        if !listed.iter().any(|s| s.slot == *slot && s.hash == hash) {
            bail!(
                "the table listing {listed:?} lacks slot {slot} with hash {:016x}",
                hash.0
            );
        }
    }

    // Garbage on the link (seeded, with delimiters among it): the firmware
    // drops and counts it and answers the next request.
    let before = client.robot_stats().context("stats")?;
    let mut noise = golden::SplitMix64::for_set(Behaviour::Walk, u32::MAX);
    let garbage: Vec<u8> = (0..scale.noise_bytes())
        .map(|_| (noise.next_u64() >> 56) as u8)
        .collect();
    for chunk in garbage.chunks(4096) {
        std::io::Write::write_all(client.get_mut(), chunk)?;
        // A round trip: the firmware has read the chunk.
        client.robot_stats().context("stats during the noise")?;
    }
    let after = client.robot_stats().context("stats after the noise")?;
    if dropped(&after) <= dropped(&before) {
        bail!("the noise left the firmware's drop counters unchanged: {after:?}");
    }
    client.info().context("handshake after the noise")?;
    damaged_frames(&mut client, &info, scale.damaged_frames())?;
    // A one-second trial of the first set, telemetry every tick.
    let Some((slot, behaviour, values)) = uploaded.first() else {
        bail!("the firmware has no slot");
    };
    let mut telemetry = Vec::new();
    let report = client
        .run(*slot, 1.0, |t| telemetry.push(*t))
        .context("trial of slot 0")?;
    if report.end != onboard_protocol::TrialEnd::Completed {
        bail!(
            "the one-second trial ended {:?}, not completed: {report:?}",
            report.end
        );
    }
    let dt = onboard_protocol::period_seconds(info.period_us);
    let host = host_targets(*behaviour, values, dt, report.ticks)?;
    if telemetry.len() < report.ticks as usize {
        bail!(
            "the trial ran {} ticks but only {} telemetry frames arrived",
            report.ticks,
            telemetry.len()
        );
    }
    for t in &telemetry {
        let Some(expected) = host.get((t.tick as usize).wrapping_sub(1)) else {
            bail!("telemetry of tick {} is past the host's run", t.tick);
        };
        let got = t.targets.map(golden::canonical_bits);
        if let Some(difference) = first_joint_difference(t.tick, &got, expected) {
            bail!("trial telemetry differs from the host's controller outputs; {difference}");
        }
    }
    // Then a lossy line (this overwrites the slots).
    let lossy = lossy_line(client.get_ref().try_clone()?, scale)?;
    client.info().context("handshake after the lossy line")?;
    for slot in 0..info.slots {
        let entry = client.download(slot);
        match (entry, lossy.sent.iter().find(|(s, ..)| *s == slot)) {
            (Ok(entry), _) => {
                let held = (entry.behaviour(), value_bits(entry.values()));
                if !lossy
                    .sent
                    .iter()
                    .any(|(s, b, v)| *s == slot && (*b, v.clone()) == held)
                {
                    bail!("after the lossy line, slot {slot} holds a set the host never sent");
                }
            }
            (Err(_), None) => {}
            (Err(e), Some(_)) => return Err(e).context(format!("download of slot {slot}")),
        }
    }

    let hil = hil::check(&mut client)?;
    Ok(LinkFigures {
        sets,
        telemetry: telemetry.len(),
        lossy,
        hil,
    })
}

/// The IEEE-754 bits of `values`.
fn value_bits(values: &[f32]) -> Vec<u32> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// Frames the firmware dropped, by every counter that drops one.
fn dropped(s: &onboard_protocol::Stats) -> u64 {
    u64::from(s.corrupt) + u64::from(s.oversize) + u64::from(s.unknown)
}

/// Sends `count` damaged copies of valid upload frames (one bit flipped,
/// the frame cut short, a byte lost or a byte repeated; seeded), each with
/// its delimiter: the firmware must take none of them for an upload (the
/// table lists the same sets after), count each as dropped, and still
/// answer. The protocol's robustness proptests, against the real UART.
fn damaged_frames(
    client: &mut Client<UnixStream>,
    info: &onboard_protocol::Info,
    count: u32,
) -> Result<()> {
    use onboard_protocol::{Request, Values, frame};
    let listed = client.list().context("list before the damaged frames")?;
    let before = client
        .robot_stats()
        .context("stats before the damaged frames")?;
    let mut rng = golden::SplitMix64::for_set(Behaviour::Kick, 0xf00d);
    let mut below = |n: usize| (rng.next_u64() % n.max(1) as u64) as usize;
    for i in 0..count {
        let behaviour = Behaviour::ALL[i as usize % 2];
        let mut values = [0.0f32; golden::MAX_PARAMS];
        let n = golden::params(behaviour, 2000 + i, &mut values);
        let request = Request::Upload {
            slot: (i % u32::from(info.slots.max(1))) as u8,
            behaviour,
            values: Values::from_slice(&values[..n]).map_err(|_| anyhow!("too many values"))?,
            hash: onboard_protocol::params_hash(behaviour, &values[..n]),
            commit: true,
        };
        let mut wire = [0u8; onboard_protocol::MAX_FRAME];
        let len = frame::encode(0x7000 + (i % 0x1000) as u16, &request, &mut wire)
            .map_err(|e| anyhow!("encoding an upload frame: {e}"))?;
        // The frame without its delimiter, damaged, then delimited again.
        let mut bytes = wire[..len - 1].to_vec();
        let at = below(bytes.len());
        match i % 4 {
            0 => bytes[at] ^= 1 << below(8),
            1 => bytes.truncate(at.max(1)),
            2 => {
                bytes.remove(at);
            }
            _ => bytes.insert(at, bytes[at]),
        }
        bytes.push(0);
        std::io::Write::write_all(client.get_mut(), &bytes)?;
        if i % 50 == 49 {
            client
                .robot_stats()
                .context("stats during the damaged frames")?;
        }
    }
    let after = client
        .robot_stats()
        .context("stats after the damaged frames")?;
    let refused = dropped(&after) - dropped(&before);
    if refused < u64::from(count) {
        bail!("{count} damaged frames, but the firmware counted only {refused} dropped: {after:?}");
    }
    let now = client.list().context("list after the damaged frames")?;
    if now != listed {
        bail!("damaged frames changed the motion table: {listed:?} became {now:?}");
    }
    Ok(())
}

/// What [`lossy_line`] sent and what came through.
struct Lossy {
    /// Every set sent: slot, behaviour, value bits.
    sent: Vec<(u8, Behaviour, Vec<u32>)>,
    /// Uploads the robot verified.
    verified: usize,
    /// Requests the client had to send again.
    retries: u64,
    /// Trials that ended with their report.
    reports: usize,
}

/// Uploads, then short trials, over the firmware's UART through a line
/// that drops 0.3% and flips a bit in 0.1% of the bytes each way (seeded):
/// every upload ends verified or with `NoReply`, and most are verified;
/// every trial ends with its report or `NoReply`, most report, and no trial
/// is started twice by a retried request.
fn lossy_line(stream: UnixStream, scale: Scale) -> Result<Lossy> {
    let uploads = scale.lossy_uploads();
    let line = LossyLine {
        inner: stream,
        up: golden::SplitMix64::for_set(Behaviour::Walk, 0xdead),
        down: golden::SplitMix64::for_set(Behaviour::Kick, 0xbeef),
    };
    let timeouts = onboard_protocol::host::Timeouts {
        reply: Duration::from_millis(60),
        tries: 32,
        ..onboard_protocol::host::Timeouts::DEFAULT
    };
    let mut client = Client::new(line).with_timeouts(timeouts);
    let info = client.info().context("handshake over the lossy line")?;
    let mut lossy = Lossy {
        sent: Vec::new(),
        verified: 0,
        retries: 0,
        reports: 0,
    };
    for i in 0..uploads {
        let behaviour = Behaviour::ALL[i as usize % 2];
        let slot = (i % u32::from(info.slots.max(1))) as u8;
        let mut values = [0.0f32; golden::MAX_PARAMS];
        let n = golden::params(behaviour, 1000 + i, &mut values);
        let values = &values[..n];
        lossy.sent.push((slot, behaviour, value_bits(values)));
        match client.upload(slot, behaviour, values) {
            Ok(hash) if hash == onboard_protocol::params_hash(behaviour, values) => {
                lossy.verified += 1;
            }
            Ok(hash) => bail!("lossy line: upload {i} verified with hash {:016x}", hash.0),
            Err(onboard_protocol::Error::NoReply { .. }) => {}
            Err(e) => return Err(e).context(format!("lossy line: upload {i}")),
        }
    }
    if lossy.verified * 10 < lossy.sent.len() * 9 {
        bail!(
            "lossy line: only {} of {uploads} uploads verified ({:?})",
            lossy.verified,
            client.link_stats()
        );
    }
    // Trials of the default walk, uploaded to slot 0 (retried: the line
    // loses requests).
    let (slot, values) = (0, WalkParams::DEFAULT.to_array());
    lossy
        .sent
        .push((slot, Behaviour::Walk, value_bits(&values)));
    let mut tries = 0;
    while let Err(e) = client.upload(slot, Behaviour::Walk, &values) {
        tries += 1;
        if tries == 10 {
            return Err(e).context("lossy line: uploading the walk to run");
        }
    }
    let trials = scale.lossy_trials();
    let mut ids = Vec::new();
    for k in 0..trials {
        match client.run(slot, 0.25, |_| {}) {
            Ok(report) => ids.push(report.trial),
            Err(onboard_protocol::Error::NoReply { .. }) => {}
            Err(e) => return Err(e).context(format!("lossy line: trial {k} from slot {slot}")),
        }
    }
    lossy.reports = ids.len();
    let mut unique = ids.clone();
    unique.sort_unstable();
    unique.dedup();
    if unique.len() != ids.len() {
        bail!("lossy line: a trial was reported twice: trial numbers {ids:?}");
    }
    if lossy.reports * 10 < trials as usize * 6 {
        bail!(
            "lossy line: only {} of {trials} trials reported ({:?})",
            lossy.reports,
            client.link_stats()
        );
    }
    lossy.retries = client.link_stats().retries;
    Ok(lossy)
}

/// A byte stream that drops and damages bytes, each way.
struct LossyLine {
    inner: UnixStream,
    up: golden::SplitMix64,
    down: golden::SplitMix64,
}

impl LossyLine {
    /// The byte after the line: `None` when dropped (0.3%), a flipped bit
    /// in 0.1% of the rest.
    fn damage(rng: &mut golden::SplitMix64, byte: u8) -> Option<u8> {
        let roll = rng.next_u64() % 1000;
        match roll {
            0..3 => None,
            3 => Some(byte ^ (1 << (rng.next_u64() % 8))),
            _ => Some(byte),
        }
    }
}

impl Read for LossyLine {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        let mut kept = 0;
        for i in 0..n {
            if let Some(byte) = Self::damage(&mut self.down, buf[i]) {
                buf[kept] = byte;
                kept += 1;
            }
        }
        Ok(kept)
    }
}

impl std::io::Write for LossyLine {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let damaged: Vec<u8> = buf
            .iter()
            .filter_map(|&b| Self::damage(&mut self.up, b))
            .collect();
        self.inner.write_all(&damaged)?;
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// What [`link_checks`] compared.
struct LinkFigures {
    /// Parameter sets uploaded and read back.
    sets: usize,
    /// Telemetry ticks compared with the host's outputs.
    telemetry: usize,
    /// What went over the lossy line.
    lossy: Lossy,
    /// What check 2 compared.
    hil: hil::HilFigures,
}

/// The canonical bits of the first `ticks` targets of `behaviour`'s
/// controller for `values`, stepped as the robot's handler steps it: tick `n`
/// at `n as f32 * dt`.
fn host_targets(
    behaviour: Behaviour,
    values: &[f32],
    dt: f32,
    ticks: u32,
) -> Result<Vec<[u32; fuzzy_nostd::JOINT_COUNT]>> {
    fn run<C: Controller>(c: &C, dt: f32, ticks: u32) -> Vec<[u32; fuzzy_nostd::JOINT_COUNT]> {
        let mut state = c.initial_state();
        (1..=ticks)
            .map(|n| {
                let targets = c.step(&mut state, n as f32 * dt, dt);
                targets.as_array().map(golden::canonical_bits)
            })
            .collect()
    }
    let refused =
        |e: fuzzy_nostd::Error| anyhow!("the host refuses the {} set: {e}", behaviour.name());
    Ok(match behaviour {
        Behaviour::Walk => run(
            &WalkController::new(&WalkParams::from_slice(values).map_err(refused)?)
                .map_err(refused)?,
            dt,
            ticks,
        ),
        Behaviour::Kick => run(
            &KickController::new(&KickParams::from_slice(values).map_err(refused)?)
                .map_err(refused)?,
            dt,
            ticks,
        ),
    })
}

/// The first tick and joint where `got` differs from `expected`, as a
/// sentence naming both bit patterns.
fn first_joint_difference(
    tick: u32,
    got: &[u32; fuzzy_nostd::JOINT_COUNT],
    expected: &[u32; fuzzy_nostd::JOINT_COUNT],
) -> Option<String> {
    let j = (0..got.len()).find(|&j| got[j] != expected[j])?;
    let joint = Joint::from_index(j).map_or("?", Joint::name);
    Some(format!(
        "first at tick {tick}, joint {joint} (index {j}): firmware {:#010x}, host {:#010x} \
         (NaN payloads normalised to 0x7fc00000)",
        got[j], expected[j]
    ))
}

/// The robot firmware running in QEMU with UART0 on a Unix socket and
/// QEMU's QMP (its machine protocol, JSON lines) on another, for resets;
/// its defmt log (QEMU's standard output) and QEMU's own messages (its
/// standard error) in files apart, so that no text gets between frames.
struct QemuRobot {
    child: std::process::Child,
    stream: UnixStream,
    dir: PathBuf,
    table: log::LogTable,
    /// The QMP connection, opened on the first [`QemuRobot::reset`].
    qmp: Option<std::io::BufReader<UnixStream>>,
}

impl QemuRobot {
    /// Starts `elf` and connects to its UART (waiting up to 10 s).
    fn start(elf: &Path) -> Result<Self> {
        Self::start_with(elf, "", &[])
    }

    /// [`QemuRobot::start`] with more QEMU arguments; `name` tells its
    /// temporary folder from another run's in the same process.
    fn start_with(elf: &Path, name: &str, args: &[String]) -> Result<Self> {
        Self::start_on(elf, MPS2_AN386, name, args)
    }

    /// [`QemuRobot::start_with`] on another QEMU machine (`machine`: its
    /// `-machine` and `-cpu` arguments); its first serial port is the link.
    fn start_on(elf: &Path, machine: &[&str], name: &str, args: &[String]) -> Result<Self> {
        let dir =
            std::env::temp_dir().join(format!("gaitlab-firmware-{}{name}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let table = log::LogTable::read(elf)?;
        let socket = dir.join("uart0.sock");
        let qmp = dir.join("qmp.sock");
        let _ = std::fs::remove_file(&socket);
        let _ = std::fs::remove_file(&qmp);
        let defmt = std::fs::File::create(dir.join(DEFMT_FILE))?;
        let messages = std::fs::File::create(dir.join(QEMU_FILE))?;
        let chardev = format!(
            "socket,id=uart0,path={},server=on,wait=off",
            socket.display()
        );
        let mut child = Command::new(QEMU)
            .args(machine)
            .args(["-display", "none", "-monitor", "none"])
            .args(["-chardev", &chardev, "-serial", "chardev:uart0"])
            .arg("-qmp")
            .arg(format!("unix:{},server=on,wait=off", qmp.display()))
            .args(["-semihosting-config", "enable=on,target=native"])
            .args(args)
            .arg("-kernel")
            .arg(elf)
            .stdin(Stdio::null())
            .stdout(defmt)
            .stderr(messages)
            .spawn()
            .with_context(|| format!("could not start {QEMU}"))?;
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            match UnixStream::connect(&socket) {
                Ok(stream) => {
                    return Ok(QemuRobot {
                        child,
                        stream,
                        dir,
                        table,
                        qmp: None,
                    });
                }
                Err(_) if Instant::now() < deadline && child.try_wait()?.is_none() => {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    let log = logged(&table, &dir);
                    let _ = std::fs::remove_dir_all(&dir);
                    bail!(
                        "could not connect to the firmware's UART at {}: {e}\n{log}",
                        socket.display()
                    );
                }
            }
        }
    }

    /// What the firmware logged so far, decoded, and what QEMU said.
    fn log(&self) -> String {
        logged(&self.table, &self.dir)
    }

    /// Resets the whole machine (QMP `system_reset`, as the reset button
    /// would): the firmware starts again from its reset vector, RAM keeps
    /// what it held. Returns once QEMU acknowledged it.
    fn reset(&mut self) -> Result<()> {
        use std::io::Write;
        if self.qmp.is_none() {
            let stream = UnixStream::connect(self.dir.join("qmp.sock"))
                .context("could not connect to QEMU's QMP socket")?;
            stream.set_read_timeout(Some(Duration::from_secs(10)))?;
            let mut qmp = std::io::BufReader::new(stream);
            // The greeting, then capability negotiation.
            qmp_reply(&mut qmp)?;
            qmp.get_mut()
                .write_all(b"{\"execute\": \"qmp_capabilities\"}\n")?;
            qmp_reply(&mut qmp)?;
            self.qmp = Some(qmp);
        }
        let Some(qmp) = self.qmp.as_mut() else {
            bail!("no QMP connection");
        };
        qmp.get_mut()
            .write_all(b"{\"execute\": \"system_reset\"}\n")?;
        let reply = qmp_reply(qmp)?;
        if !reply.contains("\"return\"") {
            bail!("QEMU refused system_reset: {reply}");
        }
        Ok(())
    }

    /// Stops QEMU and returns what the firmware logged.
    fn stop(mut self) -> String {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let log = self.log();
        let _ = std::fs::remove_dir_all(&self.dir);
        log
    }
}

/// QEMU's machine for the robot firmware and the golden and bench binaries.
const MPS2_AN386: &[&str] = &["-cpu", "cortex-m4", "-machine", "mps2-an386"];

/// The file in a [`QemuRobot`]'s folder that takes QEMU's standard output:
/// the firmware's defmt frames.
const DEFMT_FILE: &str = "defmt.bin";

/// The file that takes QEMU's standard error: its own messages.
const QEMU_FILE: &str = "qemu.log";

/// The firmware's log in `dir` so far, decoded with `table`, then QEMU's
/// messages if it had any.
fn logged(table: &log::LogTable, dir: &Path) -> String {
    let frames = std::fs::read(dir.join(DEFMT_FILE)).unwrap_or_default();
    let mut text = table.decode(&frames);
    let messages = std::fs::read_to_string(dir.join(QEMU_FILE)).unwrap_or_default();
    if !messages.trim().is_empty() {
        text += &format!("(QEMU) {}\n", messages.trim_end());
    }
    text
}

/// The next QMP line that is not an event (greeting, return or error).
fn qmp_reply(qmp: &mut std::io::BufReader<UnixStream>) -> Result<String> {
    use std::io::BufRead;
    loop {
        let mut line = String::new();
        if qmp
            .read_line(&mut line)
            .context("reading QEMU's QMP socket")?
            == 0
        {
            bail!("QEMU closed its QMP socket");
        }
        if !line.contains("\"event\"") {
            return Ok(line);
        }
    }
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
    let output = match qemu(elf, &["golden", "dump", name, &index.to_string()], false) {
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

/// `cargo xtask bench firmware`: flash, static RAM and instructions per
/// controller tick.
pub fn bench(root: &Path) -> Result<()> {
    crate::ci::ensure_robot_target(root)?;
    ensure_qemu()?;
    let robot = build(root, "gaitlab-firmware")?;
    let bench = build(root, "bench")?;
    let stm32 = build_with(root, stm32::BIN, stm32::PROFILE, &[stm32::FEATURE])?;
    let stm32_bench = build_with(root, "bench", stm32::PROFILE, &[])?;
    let sizes = Sizes::of(&std::fs::read(&robot).with_context(|| robot.display().to_string())?)?;
    let stm32_sizes =
        Sizes::of(&std::fs::read(&stm32).with_context(|| stm32.display().to_string())?)?;
    let output = qemu(&bench, &["bench"], true)?;
    let figures = BenchOutput::parse(&output)?;
    let stm32_figures = BenchOutput::parse(&qemu(&stm32_bench, &["bench"], true)?)?;

    let defaults = [
        (
            "walk",
            WalkController::new(&WalkParams::DEFAULT).map(|c| golden::run(&c, |_, _| {})),
        ),
        (
            "kick",
            KickController::new(&KickParams::DEFAULT).map(|c| golden::run(&c, |_, _| {})),
        ),
    ];
    let per_count = figures.calibration.0 as f64 / figures.calibration.1.max(1) as f64;
    let ram = sizes.static_ram + figures.robot_bytes;
    println!("firmware: {} (release), QEMU mps2-an386", robot.display());
    let mut over = Vec::new();
    let mut row = |what: &str, value: String, ok: bool, target: &str| {
        let mark = if ok { "ok" } else { "OVER" };
        println!("  {what:<26} {value:<44} target {target:<16} {mark}");
        if !ok {
            over.push(what.to_string());
        }
    };
    row(
        "flash",
        format!("{} ({} B)", kib(sizes.flash), sizes.flash),
        sizes.flash <= FLASH_TARGET,
        "<= 64 KiB",
    );
    row(
        "static RAM, 8-slot table",
        format!(
            "{} (.data+.bss+.uninit {} B + robot state {} B)",
            kib(ram),
            sizes.static_ram,
            figures.robot_bytes
        ),
        ram <= RAM_TARGET,
        "<= 16 KiB",
    );
    for (name, digest) in defaults {
        let digest = digest.map_err(|e| anyhow!("the default {name} controller: {e}"))?;
        let Some(&(ticks, total, max, fw_digest)) = figures
            .ticks
            .iter()
            .find_map(|(n, f)| (n == name).then_some(f))
        else {
            bail!("the bench firmware printed no `{name}` line");
        };
        if fw_digest != digest {
            bail!(
                "the bench firmware's default {name} digest {fw_digest:#018x} differs from the \
                 host's {digest:#018x}"
            );
        }
        let mean = total as f64 * per_count / f64::from(ticks.max(1));
        let max = max as f64 * per_count;
        let target = if name == "walk" {
            WALK_TICK_TARGET
        } else {
            f64::INFINITY
        };
        row(
            &format!("{name} tick (instructions)"),
            format!("{mean:.0} mean, {max:.0} max over {ticks} ticks"),
            mean <= target,
            if name == "walk" { "<= 5000" } else { "-" },
        );
    }
    for (name, calls, counts) in &figures.math {
        let each = *counts as f64 * per_count / (*calls).max(1) as f64;
        println!(
            "  {:<26} {each:.0} instructions per call",
            format!("libm::{name}")
        );
    }
    println!(
        "  (for scale: a walking tick calls libm::expf once per distinct gain-model rate \
         (at most two: gain and lift_gain); its oscillator is fuzzy-nostd's own polynomial, not \
         libm::sinf)"
    );
    println!(
        "  (robot state: handler, motion table and storage, in main's frame, which never \
         returns; the call stack above it is not counted)"
    );
    println!(
        "  (instructions from SysTick under -icount shift=0, calibrated with a {}-instruction \
         loop: {per_count:.2} instructions per count; default parameters; digests equal the host's)",
        figures.calibration.0
    );
    // The STM32F405 board: its robot state is a static (in `.bss`), so the
    // ELF's sections count all of it.
    println!(
        "firmware: {} (profile {}, --features {}), STM32F405",
        stm32.display(),
        stm32::PROFILE,
        stm32::FEATURE
    );
    row(
        "flash",
        format!("{} ({} B)", kib(stm32_sizes.flash), stm32_sizes.flash),
        stm32_sizes.flash <= FLASH_TARGET,
        "<= 64 KiB",
    );
    row(
        "static RAM, 8-slot table",
        format!(
            "{} (.data+.bss+.uninit {} B, robot state included)",
            kib(stm32_sizes.static_ram),
            stm32_sizes.static_ram
        ),
        stm32_sizes.static_ram <= RAM_TARGET,
        "<= 16 KiB",
    );
    // Its controller at its opt-levels, counted by the bench binary built
    // with the same profile on mps2-an386 (the same Cortex-M4 core).
    let stm32_per_count =
        stm32_figures.calibration.0 as f64 / stm32_figures.calibration.1.max(1) as f64;
    for (name, digest) in [
        (
            "walk",
            WalkController::new(&WalkParams::DEFAULT).map(|c| golden::run(&c, |_, _| {})),
        ),
        (
            "kick",
            KickController::new(&KickParams::DEFAULT).map(|c| golden::run(&c, |_, _| {})),
        ),
    ] {
        let digest = digest.map_err(|e| anyhow!("the default {name} controller: {e}"))?;
        let Some(&(ticks, total, max, fw_digest)) = stm32_figures
            .ticks
            .iter()
            .find_map(|(n, f)| (n == name).then_some(f))
        else {
            bail!(
                "the {} bench firmware printed no `{name}` line",
                stm32::PROFILE
            );
        };
        if fw_digest != digest {
            bail!(
                "the {} bench firmware's default {name} digest {fw_digest:#018x} differs from \
                 the host's {digest:#018x}",
                stm32::PROFILE
            );
        }
        let mean = total as f64 * stm32_per_count / f64::from(ticks.max(1));
        let max = max as f64 * stm32_per_count;
        let walk = name == "walk";
        row(
            &format!("{name} tick (instructions)"),
            format!("{mean:.0} mean, {max:.0} max over {ticks} ticks"),
            !walk || mean <= WALK_TICK_TARGET,
            if walk { "<= 5000" } else { "-" },
        );
    }
    println!(
        "  (ticks: the bench binary built with profile {} in QEMU mps2-an386, the same core; \
         digests equal the host's)",
        stm32::PROFILE
    );
    if !(39.0..=41.0).contains(&per_count) {
        bail!(
            "the calibration gives {per_count:.2} instructions per SysTick count, not the 40 of \
             a 25 MHz SysTick at one instruction per ns: the figures above are not trustworthy"
        );
    }
    if !over.is_empty() {
        bail!("over target: {}", over.join(", "));
    }
    Ok(())
}

/// A size in KiB, one decimal.
fn kib(bytes: u64) -> String {
    format!("{:.1} KiB", bytes as f64 / 1024.0)
}

/// What the bench firmware printed.
#[derive(Debug, Default, PartialEq)]
struct BenchOutput {
    /// Instructions and SysTick counts of the calibration loop.
    calibration: (u64, u64),
    /// Per behaviour: ticks, total counts, largest counts of one tick, digest.
    ticks: Vec<(String, (u32, u64, u64, u64))>,
    /// Per maths function: calls and their total counts.
    math: Vec<(String, u64, u64)>,
    /// The size of the robot's main-loop state (handler, table, storage).
    robot_bytes: u64,
}

impl BenchOutput {
    fn parse(output: &str) -> Result<Self> {
        let mut parsed = BenchOutput::default();
        let number = |w: &str| {
            w.parse::<u64>()
                .with_context(|| format!("`{w}` is no number"))
        };
        for line in output.lines() {
            let words: Vec<&str> = line.split_ascii_whitespace().collect();
            match words.as_slice() {
                ["calibration", i, c] => parsed.calibration = (number(i)?, number(c)?),
                [name @ ("walk" | "kick"), ticks, total, max, digest] => parsed.ticks.push((
                    name.to_string(),
                    (
                        ticks
                            .parse()
                            .with_context(|| format!("bad line `{line}`"))?,
                        number(total)?,
                        number(max)?,
                        hex(digest)?,
                    ),
                )),
                ["math", name, calls, counts] => {
                    parsed
                        .math
                        .push((name.to_string(), number(calls)?, number(counts)?));
                }
                ["robot", bytes] => parsed.robot_bytes = number(bytes)?,
                ["end"] | [] => {}
                _ => bail!("unexpected line from the bench firmware: `{line}`"),
            }
        }
        if parsed.calibration.1 == 0 {
            bail!("the bench firmware printed no calibration (is -icount working?)");
        }
        Ok(parsed)
    }
}

/// Flash and static RAM of a 32-bit little-endian ELF, from its section
/// headers (what `llvm-size` adds up).
#[derive(Debug, PartialEq)]
struct Sizes {
    /// Allocated sections with contents: vector table, code, read-only data,
    /// and the initial values of `.data`.
    flash: u64,
    /// Allocated writable sections: `.data`, `.bss`, `.uninit`.
    static_ram: u64,
}

impl Sizes {
    fn of(elf: &[u8]) -> Result<Self> {
        const SHF_WRITE: u32 = 0x1;
        const SHF_ALLOC: u32 = 0x2;
        const SHT_NOBITS: u32 = 8;
        let mut sizes = Sizes {
            flash: 0,
            static_ram: 0,
        };
        for section in elf_sections(elf)? {
            let size = u64::from(section.size);
            if section.flags & SHF_ALLOC == 0 {
                continue;
            }
            if section.kind != SHT_NOBITS {
                sizes.flash += size;
            }
            if section.flags & SHF_WRITE != 0 {
                sizes.static_ram += size;
            }
        }
        Ok(sizes)
    }
}

/// One section header of a 32-bit ELF file.
struct ElfSection {
    name: String,
    kind: u32,
    flags: u32,
    address: u32,
    size: u32,
}

/// The section headers of a 32-bit little-endian ELF file (the firmware's),
/// with their names.
fn elf_sections(elf: &[u8]) -> Result<Vec<ElfSection>> {
    let u16_at = |at: usize| -> Result<u16> {
        let b = elf.get(at..at + 2).context("the ELF is cut short")?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    };
    let u32_at = |at: usize| -> Result<u32> {
        let b = elf.get(at..at + 4).context("the ELF is cut short")?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    if elf.get(..6) != Some(b"\x7fELF\x01\x01") {
        bail!("not a 32-bit little-endian ELF file");
    }
    let shoff = u32_at(0x20)? as usize;
    let shentsize = usize::from(u16_at(0x2e)?);
    let shnum = usize::from(u16_at(0x30)?);
    let names = shoff + usize::from(u16_at(0x32)?) * shentsize;
    let names_at = u32_at(names + 16)? as usize;
    (0..shnum)
        .map(|i| {
            let header = shoff + i * shentsize;
            let at = names_at + u32_at(header)? as usize;
            let text = elf.get(at..).context("the ELF is cut short")?;
            let end = text.iter().position(|&b| b == 0).unwrap_or(text.len());
            Ok(ElfSection {
                name: String::from_utf8_lossy(&text[..end]).into_owned(),
                kind: u32_at(header + 4)?,
                flags: u32_at(header + 8)?,
                address: u32_at(header + 12)?,
                size: u32_at(header + 20)?,
            })
        })
        .collect()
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

/// Makes sure `qemu-system-arm` runs: installs it with apt-get when it is
/// missing and this is root on a machine with apt-get; otherwise fails with
/// the command to run.
pub fn ensure_qemu() -> Result<()> {
    if let Some(version) = qemu_version()? {
        println!("    {version}");
        return Ok(());
    }
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    let apt = Command::new("apt-get").arg("--version").output().is_ok();
    if !(root && apt) {
        bail!(
            "`{QEMU}` is not installed (the firmware checks run the robot's firmware in QEMU); \
             on Debian or Ubuntu install it with: sudo sh -c '{QEMU_INSTALL}'"
        );
    }
    println!("    {QEMU} is missing: running `{QEMU_INSTALL}`");
    let status = Command::new("sh")
        .args(["-c", QEMU_INSTALL])
        .env("DEBIAN_FRONTEND", "noninteractive")
        .stdin(Stdio::null())
        .status()
        .map_err(|e| anyhow!("could not run `{QEMU_INSTALL}` ({e}); run it yourself"))?;
    if !status.success() {
        bail!("`{QEMU_INSTALL}` failed ({status}); run it yourself");
    }
    match qemu_version()? {
        Some(version) => {
            println!("    installed {version}");
            Ok(())
        }
        None => bail!("`{QEMU}` is still missing after `{QEMU_INSTALL}`"),
    }
}

/// The first line of `qemu-system-arm --version`; `None` if it is not
/// installed.
fn qemu_version() -> Result<Option<String>> {
    match Command::new(QEMU).arg("--version").output() {
        Ok(output) if output.status.success() => Ok(Some(
            String::from_utf8_lossy(&output.stdout)
                .lines()
                .next()
                .unwrap_or(QEMU)
                .to_string(),
        )),
        Ok(output) => bail!("`{QEMU} --version` failed ({})", output.status),
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).context(format!("could not run `{QEMU}`")),
    }
}

/// Runs `elf` in QEMU's mps2-an386 with semihosting arguments `args` (and
/// one instruction per virtual nanosecond with `icount`); returns what it
/// printed. Fails on a non-zero exit (a firmware panic exits with 1) or
/// after [`QEMU_TIMEOUT`].
fn qemu(elf: &Path, args: &[&str], icount: bool) -> Result<String> {
    let mut semihosting = String::from("enable=on,target=native");
    for arg in args {
        // QEMU's option syntax doubles a comma inside a value.
        semihosting += &format!(",arg={}", arg.replace(',', ",,"));
    }
    let mut command = Command::new(QEMU);
    command.args(["-cpu", "cortex-m4", "-machine", "mps2-an386"]);
    command.args(["-display", "none", "-monitor", "none", "-serial", "none"]);
    if icount {
        command.args(["-icount", "shift=0"]);
    }
    command
        .args(["-semihosting-config", &semihosting])
        .arg("-kernel")
        .arg(elf);
    let shown = format!(
        "{QEMU} ... -semihosting-config {semihosting} -kernel {}",
        elf.display()
    );
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("could not start `{shown}`"))?;
    let mut stdout = child.stdout.take().context("no stdout pipe")?;
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        stdout.read_to_string(&mut text).map(|_| text)
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if start.elapsed() > QEMU_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            bail!(
                "`{shown}` did not finish within {}s",
                QEMU_TIMEOUT.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let text = reader
        .join()
        .map_err(|_| anyhow!("the reader of QEMU's output panicked"))??;
    if !status.success() {
        let mut stderr = String::new();
        if let Some(mut pipe) = child.stderr.take() {
            let _ = pipe.read_to_string(&mut stderr);
        }
        let tail: Vec<&str> = text.lines().rev().take(5).collect();
        bail!(
            "`{shown}` failed ({status}); last output:\n{}\n{}",
            tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
            stderr.trim_end()
        );
    }
    Ok(text)
}

/// Checks of the parsers (the QEMU runs themselves are `cargo xtask golden`).
#[cfg(test)]
mod tests {
    use super::*;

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

    /// The bench parser reads every line it documents.
    #[test]
    fn bench_output_is_parsed() {
        let out = BenchOutput::parse(
            "calibration 2000002 100000\nwalk 2000 337338 174 42425bf0bedf1239\n\
             math sinf 1000 31948\nrobot 6016\nend\n",
        )
        .unwrap();
        assert_eq!(out.calibration, (2_000_002, 100_000));
        assert_eq!(out.ticks[0].1, (2000, 337_338, 174, 0x4242_5bf0_bedf_1239));
        assert_eq!(out.math, [("sinf".to_string(), 1000, 31948)]);
        assert_eq!(out.robot_bytes, 6016);
    }

    /// Section sizes are added up by kind and flags.
    #[test]
    fn elf_sections_are_added_up() {
        let mut elf = vec![0u8; 0x34];
        elf[..6].copy_from_slice(b"\x7fELF\x01\x01");
        elf[0x20..0x24].copy_from_slice(&0x34u32.to_le_bytes());
        elf[0x2e..0x30].copy_from_slice(&40u16.to_le_bytes());
        elf[0x30..0x32].copy_from_slice(&3u16.to_le_bytes());
        // (type, flags, size): .text (PROGBITS, ALLOC|EXEC), .data (PROGBITS,
        // ALLOC|WRITE), .bss (NOBITS, ALLOC|WRITE).
        for (kind, flags, size) in [(1u32, 0x6u32, 1000u32), (1, 0x3, 100), (8, 0x3, 50)] {
            let mut header = [0u8; 40];
            header[4..8].copy_from_slice(&kind.to_le_bytes());
            header[8..12].copy_from_slice(&flags.to_le_bytes());
            header[20..24].copy_from_slice(&size.to_le_bytes());
            elf.extend_from_slice(&header);
        }
        assert_eq!(
            Sizes::of(&elf).unwrap(),
            Sizes {
                flash: 1100,
                static_ram: 150
            }
        );
    }
}
