//! Golden check 3 ([`link()`]): the robot firmware in QEMU, driven over its
//! UART through `onboard_protocol::host::Client`: handshake, uploads read
//! back, noise and damaged frames, telemetry against the host, a lossy line.

use std::io::Read;
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use fuzzy_nostd::{Behaviour, Controller, Joint, KickController, KickParams};
use fuzzy_nostd::{WalkController, WalkParams};
use onboard_protocol::host::Client;

use super::qemu::QemuRobot;
use super::{Scale, build, golden, hil};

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
pub(super) fn value_bits(values: &[f32]) -> Vec<u32> {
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
pub(super) fn host_targets(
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
pub(super) fn first_joint_difference(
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
