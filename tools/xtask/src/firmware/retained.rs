//! Golden check 4 (part of `cargo xtask golden`): the motion table survives
//! a reset, and a stored table that is not this build's is never run.
//!
//! The firmware keeps its table as an [`onboard_protocol::record`] in the
//! `.uninit` RAM section, which the runtime does not touch and QEMU keeps
//! across `system_reset` (sent over QMP: the reset button, not a protocol
//! command, so nothing debug-only is in the firmware). Three runs:
//!
//! - **kept**: a cold start logs "no record"; sets committed to two slots
//!   (and one staged, not committed) are listed and read back byte-identical
//!   after a reset, the staged one gone, and a trial runs from a restored
//!   slot; an erase is kept across the next reset too.
//! - **damaged**: QEMU's `loader` device writes one byte into the record's
//!   first committed value at every reset (QEMU's monitor cannot write guest
//!   memory): after the reset the firmware logs the CRC mismatch, lists an
//!   empty table and refuses to run the slot.
//! - **host-made**: records the host builds with the same code, put in
//!   place by the `loader` device before the firmware starts: a valid one is
//!   restored (the two sides agree on the format); one of another format
//!   version, and one for another walking schema with a matching CRC, are
//!   ignored with their reason, and their set is never run.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use fuzzy_nostd::Behaviour;
use onboard_protocol::host::Client;
use onboard_protocol::record::{self, ENTRY_LEN, HEADER_LEN};
use onboard_protocol::{DEFAULT_SLOTS, Error, ErrorCode, Request, Response, SlotEntry, Values};

use super::golden;
use super::link::value_bits;
use super::qemu::QemuRobot;

/// The firmware's slot count (`firmware/src/board/mps2_an386.rs`).
const SLOTS: usize = DEFAULT_SLOTS;

/// How long the firmware may take to log its start after a reset.
const BOOT_TIMEOUT: Duration = Duration::from_secs(10);

/// Golden check 4 on the robot firmware `elf`.
pub fn check(elf: &Path) -> Result<()> {
    println!(
        "==> golden check 4: the motion table across a reset (QEMU system_reset over QMP, \
         the record in .uninit)"
    );
    let start = Instant::now();
    let bytes = std::fs::read(elf).with_context(|| elf.display().to_string())?;
    let (address, size) = section(&bytes, ".uninit")?;
    if size as usize != record::len(SLOTS) {
        bail!(
            "the firmware's .uninit section is {size} bytes, a record of {SLOTS} slots {}: \
             is the record still the only thing in it?",
            record::len(SLOTS)
        );
    }
    let kept = kept(elf).context("golden check 4, the table kept across a reset")?;
    let crc = damaged(elf, address).context("golden check 4, a damaged record")?;
    let made = host_made(elf, address).context("golden check 4, host-made records")?;
    println!(
        "    ok: {} committed sets read back byte-identical after a reset ({} resets, a staged \
         set not kept, an erase kept, a trial run from a restored slot); a record with one \
         byte changed ignored at boot ({crc}), the table empty, its slot refused; host-made \
         records: {made} [{:.1}s]",
        kept.sets,
        kept.resets,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// What [`kept`] did.
struct Kept {
    sets: usize,
    resets: usize,
}

/// The sets `(slot, behaviour, golden set index)` the checks commit.
const COMMITTED: [(u8, Behaviour, u32); 2] = [(2, Behaviour::Walk, 0), (5, Behaviour::Kick, 1)];

/// Run 1: committed sets are kept, a staged one is not, an erase is kept.
fn kept(elf: &Path) -> Result<Kept> {
    let mut robot = QemuRobot::start_with(elf, "-kept", &[])?;
    let result = (|| {
        let mut client = connect(&robot)?;
        expect_boot(&robot, 1, "table: ignored (no record")?;
        let mut sent = Vec::new();
        for (slot, behaviour, index) in COMMITTED {
            let values = set(behaviour, index);
            client
                .upload(slot, behaviour, &values)
                .with_context(|| format!("upload to slot {slot}"))?;
            sent.push((slot, behaviour, values));
        }
        // Staged, not committed: not the table's, so not kept.
        let staged = set(Behaviour::Walk, 1);
        match client.request(&Request::Upload {
            slot: 6,
            behaviour: Behaviour::Walk,
            values: Values::from_slice(&staged).unwrap_or_default(),
            hash: onboard_protocol::params_hash(Behaviour::Walk, &staged),
            commit: false,
        })? {
            Response::Uploaded {
                committed: false, ..
            } => {}
            other => bail!("staging into slot 6 was answered {other:?}"),
        }
        let listed = client.list()?;

        robot.reset()?;
        expect_boot(&robot, 2, "table: restored 2 committed sets")?;
        client.info().context("handshake after the reset")?;
        let relisted = client.list()?;
        if relisted != listed {
            bail!("before the reset the table listed {listed:?}, after it {relisted:?}");
        }
        for (slot, behaviour, values) in &sent {
            same(&client.download(*slot)?, *slot, *behaviour, values)?;
        }
        match client.download(6) {
            Err(Error::Refused {
                code: ErrorCode::SlotEmpty { slot: 6 },
                ..
            }) => {}
            other => bail!("the staged slot 6 reads {other:?} after the reset, not empty"),
        }
        let report = client
            .run(2, 0.2, |_| {})
            .context("trial of restored slot 2")?;
        if report.end != onboard_protocol::TrialEnd::Completed {
            bail!("the trial of restored slot 2 ended {:?}", report.end);
        }

        client.erase(5)?;
        robot.reset()?;
        expect_boot(&robot, 3, "table: restored 1 committed sets")?;
        client.info().context("handshake after the second reset")?;
        let left: Vec<u8> = client.list()?.iter().map(|s| s.slot).collect();
        if left != [2] {
            bail!("after erasing slot 5 and a reset the table holds slots {left:?}, not [2]");
        }
        Ok(Kept {
            sets: sent.len(),
            resets: 2,
        })
    })();
    finish(robot, result)
}

/// Run 2: one byte of a committed value changed at the reset; returns the
/// logged reason.
fn damaged(elf: &Path, address: u32) -> Result<String> {
    let (slot, behaviour, index) = COMMITTED[0];
    let values = set(behaviour, index);
    let offset = HEADER_LEN + usize::from(slot) * ENTRY_LEN + 12;
    let byte = !values[0].to_bits().to_le_bytes()[0];
    let loader = format!(
        "loader,addr={:#x},data={byte:#x},data-len=1",
        address as usize + offset
    );
    let mut robot = QemuRobot::start_with(elf, "-damaged", &["-device".into(), loader])?;
    let result = (|| {
        let mut client = connect(&robot)?;
        expect_boot(&robot, 1, "table: ignored (no record")?;
        client.upload(slot, behaviour, &values)?;
        same(&client.download(slot)?, slot, behaviour, &values)?;
        robot.reset()?;
        let line = expect_boot(&robot, 2, "table: ignored (CRC)")?;
        client.info().context("handshake after the reset")?;
        never_run(&mut client, slot)?;
        Ok(line)
    })();
    finish(robot, result)
}

/// Run 3: records made on the host, put in place before the firmware starts.
fn host_made(elf: &Path, address: u32) -> Result<String> {
    let (slot, behaviour, index) = COMMITTED[0];
    let values = set(behaviour, index);
    let hash = onboard_protocol::params_hash(behaviour, &values);
    let entry = SlotEntry::new(behaviour, &values, hash)
        .map_err(|code| anyhow::anyhow!("golden set refused: {code}"))?;
    let mut good = vec![0u8; record::len(SLOTS)];
    record::format(&mut good, SLOTS)?;
    record::store(&mut good, slot, Some(&entry))?;
    let reseal = |record: &mut Vec<u8>| {
        let body = record.len() - record::CRC_LEN;
        let crc = onboard_protocol::frame::crc32c(&record[..body]);
        record[body..].copy_from_slice(&crc.to_le_bytes());
    };
    let mut other_format = good.clone();
    other_format[4] = 2;
    reseal(&mut other_format);
    let mut other_schema = good.clone();
    other_schema[8] ^= 0x01;
    reseal(&mut other_schema);

    let mut seen = Vec::new();
    for (name, bytes, expected) in [
        ("valid", good, "table: restored 1 committed sets"),
        (
            "format-2",
            other_format,
            "table: ignored (format version): 0x2 in the record, 0x1 expected",
        ),
        ("walk-schema", other_schema, "table: ignored (walk schema)"),
    ] {
        let robot = QemuRobot::start_with(elf, &format!("-{name}"), &loaders(address, &bytes))?;
        let result = (|| {
            let mut client = connect(&robot)?;
            expect_boot(&robot, 1, expected)?;
            if name == "valid" {
                same(&client.download(slot)?, slot, behaviour, &values)
            } else {
                never_run(&mut client, slot)
            }
        })();
        finish(robot, result.with_context(|| format!("the {name} record")))?;
        seen.push(match name {
            "valid" => "a valid one restored".to_string(),
            _ => format!("{name} ignored"),
        });
    }
    Ok(seen.join(", "))
}

/// QEMU arguments that write `bytes` at `address` at every reset, before
/// the firmware starts: one `loader` device per 8 bytes that are not all
/// zero (RAM starts zeroed). A `loader,file=` would be one device, but QEMU
/// refuses it for overlapping the ELF segment that holds `.bss` and
/// `.uninit`.
fn loaders(address: u32, bytes: &[u8]) -> Vec<String> {
    let mut args = Vec::new();
    for (i, chunk) in bytes.chunks(8).enumerate() {
        if chunk.iter().all(|&b| b == 0) {
            continue;
        }
        let mut word = [0u8; 8];
        word[..chunk.len()].copy_from_slice(chunk);
        args.push("-device".to_string());
        args.push(format!(
            "loader,addr={:#x},data={:#x},data-len={}",
            address as usize + 8 * i,
            u64::from_le_bytes(word),
            chunk.len()
        ));
    }
    args
}

/// Golden set `index` of `behaviour`.
fn set(behaviour: Behaviour, index: u32) -> Vec<f32> {
    let mut values = [0.0f32; golden::MAX_PARAMS];
    let n = golden::params(behaviour, index, &mut values);
    values[..n].to_vec()
}

/// A client on the robot's UART, after the handshake.
fn connect(robot: &QemuRobot) -> Result<Client<std::os::unix::net::UnixStream>> {
    let stream = robot.stream.try_clone()?;
    stream.set_read_timeout(Some(Duration::from_millis(20)))?;
    let mut client = Client::new(stream);
    client.info().context("handshake with the firmware")?;
    Ok(client)
}

/// Waits until the firmware logged its `boots`-th start and returns that
/// start's `table:` line, which must begin with `expected`.
fn expect_boot(robot: &QemuRobot, boots: usize, expected: &str) -> Result<String> {
    let deadline = Instant::now() + BOOT_TIMEOUT;
    loop {
        let log = robot.log();
        let lines: Vec<&str> = log
            .lines()
            .map(super::log::message)
            .filter(|l| l.starts_with("table: "))
            .collect();
        if let Some(line) = lines.get(boots - 1) {
            if !line.starts_with(expected) {
                bail!("start {boots} logged `{line}`, expected `{expected}...`");
            }
            return Ok(line.to_string());
        }
        if Instant::now() > deadline {
            bail!("the firmware did not log start {boots} within {BOOT_TIMEOUT:?}:\n{log}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `entry` is `values` of `behaviour` with the host's hash, bit for bit.
fn same(entry: &SlotEntry, slot: u8, behaviour: Behaviour, values: &[f32]) -> Result<()> {
    let hash = onboard_protocol::params_hash(behaviour, values);
    if entry.behaviour() != behaviour
        || value_bits(entry.values()) != value_bits(values)
        || entry.hash() != hash
    {
        bail!(
            "slot {slot} reads back as {} {:08x?} ({}), but {} {:08x?} ({hash}) was committed",
            entry.behaviour().name(),
            value_bits(entry.values()),
            entry.hash(),
            behaviour.name(),
            value_bits(values),
        );
    }
    Ok(())
}

/// The table is empty and a trial of `slot` is refused.
fn never_run(client: &mut Client<std::os::unix::net::UnixStream>, slot: u8) -> Result<()> {
    let listed = client.list()?;
    if !listed.is_empty() {
        bail!("the table should start empty but lists {listed:?}");
    }
    match client.run(slot, 0.2, |_| {}) {
        Err(Error::Refused {
            code: ErrorCode::SlotEmpty { slot: s },
            ..
        }) if s == slot => Ok(()),
        other => bail!("a trial of slot {slot} was answered {other:?}, not refused as empty"),
    }
}

/// Stops QEMU; on failure adds what the firmware logged.
fn finish<T>(robot: QemuRobot, result: Result<T>) -> Result<T> {
    let log = robot.stop();
    result.with_context(|| format!("the firmware's log:\n{log}"))
}

/// The address and size of section `name` of a 32-bit little-endian ELF.
fn section(elf: &[u8], name: &str) -> Result<(u32, u32)> {
    super::bench::elf_sections(elf)?
        .into_iter()
        .find(|section| section.name == name)
        .map(|section| (section.address, section.size))
        .with_context(|| format!("the ELF has no {name} section"))
}

/// The firmware's board layer compiled for the host (as [`golden`] is), so
/// that its `RecordStorage` is tested here with `cargo test`. Not formatted
/// from here: rustfmt would look for the ARM-only board module beside it
/// (the firmware's own `cargo fmt` formats the file).
#[cfg(test)]
#[rustfmt::skip]
#[path = "../../../../firmware/src/board.rs"]
#[allow(dead_code, reason = "only RecordStorage and TableStorage are tested")]
#[allow(unexpected_cfgs, reason = "board.rs names the firmware's `board-stm32f405` feature")]
mod board;

#[cfg(test)]
mod tests {
    use super::board::{RecordStorage, TableStorage};
    use super::*;

    fn walk() -> SlotEntry {
        let values = set(Behaviour::Walk, 0);
        let hash = onboard_protocol::params_hash(Behaviour::Walk, &values);
        SlotEntry::new(Behaviour::Walk, &values, hash).unwrap()
    }

    /// Memory that survives a "reset": the storage is opened again on it.
    #[test]
    fn record_storage_keeps_the_table_across_a_reopen() {
        let mut memory = vec![0u8; record::len(SLOTS)];
        let mut storage = RecordStorage::open(&mut memory, SLOTS);
        assert!(matches!(
            storage.ignored(),
            Some(Error::RecordMissing { found: 0 })
        ));
        assert!((0..SLOTS as u8).all(|slot| storage.load(slot).is_none()));
        storage.store(2, Some(&walk()));
        storage.store(5, Some(&walk()));
        storage.store(5, None);
        storage.store(200, Some(&walk()));

        let mut storage = RecordStorage::open(&mut memory, SLOTS);
        assert!(storage.ignored().is_none());
        for slot in 0..SLOTS as u8 {
            let expected = (slot == 2).then(walk);
            assert_eq!(storage.load(slot), expected, "slot {slot}");
        }
        assert!(storage.refused().is_none());
    }

    /// A damaged record is ignored with its reason and replaced by an empty
    /// one; the next start finds that.
    #[test]
    fn record_storage_ignores_a_damaged_record() {
        let mut memory = vec![0u8; record::len(SLOTS)];
        let mut storage = RecordStorage::open(&mut memory, SLOTS);
        storage.store(2, Some(&walk()));
        memory[HEADER_LEN + 2 * ENTRY_LEN + 20] ^= 0x08;

        let mut storage = RecordStorage::open(&mut memory, SLOTS);
        assert!(matches!(storage.ignored(), Some(Error::RecordCrc { .. })));
        assert_eq!(storage.load(2), None);
        let storage = RecordStorage::open(&mut memory, SLOTS);
        assert!(storage.ignored().is_none());
    }

    /// A valid record with a set the schema refuses: that slot starts empty
    /// (and is emptied in the record), the others are restored.
    #[test]
    fn record_storage_never_hands_out_a_refused_set() {
        let mut memory = vec![0u8; record::len(SLOTS)];
        let mut storage = RecordStorage::open(&mut memory, SLOTS);
        storage.store(2, Some(&walk()));
        storage.store(3, Some(&walk()));
        // Slot 2's first value out of bounds, its hash and the CRC matching.
        let mut values = set(Behaviour::Walk, 0);
        values[0] = 1.0e30;
        let at = HEADER_LEN + 2 * ENTRY_LEN;
        let hash = onboard_protocol::params_hash(Behaviour::Walk, &values);
        memory[at + 4..at + 12].copy_from_slice(&hash.0.to_le_bytes());
        memory[at + 12..at + 16].copy_from_slice(&values[0].to_bits().to_le_bytes());
        let body = memory.len() - record::CRC_LEN;
        let crc = onboard_protocol::frame::crc32c(&memory[..body]);
        memory[body..].copy_from_slice(&crc.to_le_bytes());

        let mut storage = RecordStorage::open(&mut memory, SLOTS);
        assert!(storage.ignored().is_none());
        assert_eq!(storage.load(2), None);
        assert_eq!(storage.load(3), Some(walk()));
        assert!(matches!(
            storage.refused(),
            Some((
                Error::RecordEntry {
                    slot: 2,
                    code: ErrorCode::ParameterOutOfBounds { index: 0, .. }
                },
                1
            ))
        ));
        assert_eq!(record::entry(storage.bytes(), 2).unwrap(), None);
    }

    /// Memory too short for a record: every call is refused, none panics.
    #[test]
    fn record_storage_on_too_little_memory() {
        let mut memory = vec![0u8; 64];
        let mut storage = RecordStorage::open(&mut memory, SLOTS);
        assert!(matches!(
            storage.ignored(),
            Some(Error::RecordTooShort {
                len: 64,
                needed: 1148
            })
        ));
        storage.store(0, Some(&walk()));
        assert_eq!(storage.load(0), None);
    }

    /// A two-section ELF header table, as the linker writes it.
    #[test]
    fn sections_are_found_by_name() {
        let mut elf = vec![0u8; 0x200];
        elf[..6].copy_from_slice(b"\x7fELF\x01\x01");
        let shoff = 0x100u32;
        elf[0x20..0x24].copy_from_slice(&shoff.to_le_bytes());
        elf[0x2e..0x30].copy_from_slice(&40u16.to_le_bytes());
        elf[0x30..0x32].copy_from_slice(&3u16.to_le_bytes());
        elf[0x32..0x34].copy_from_slice(&2u16.to_le_bytes());
        let strings = b"\0.uninit\0.shstrtab\0";
        elf[0x80..0x80 + strings.len()].copy_from_slice(strings);
        let mut put = |i: usize, name: u32, addr: u32, offset: u32, size: u32| {
            let h = shoff as usize + i * 40;
            elf[h..h + 4].copy_from_slice(&name.to_le_bytes());
            elf[h + 12..h + 16].copy_from_slice(&addr.to_le_bytes());
            elf[h + 16..h + 20].copy_from_slice(&offset.to_le_bytes());
            elf[h + 20..h + 24].copy_from_slice(&size.to_le_bytes());
        };
        put(1, 1, 0x2000_000c, 0, 1148);
        put(2, 9, 0, 0x80, strings.len() as u32);
        assert_eq!(section(&elf, ".uninit").unwrap(), (0x2000_000c, 1148));
        assert!(section(&elf, ".bss").is_err());
        assert!(section(&elf[..0x40], ".uninit").is_err());
    }
}
