//! Golden check 5 (part of `cargo xtask golden`): the STM32F405 board's
//! firmware (`--profile release-stm32 --features board-stm32f405 --bin stm32f405`) in QEMU's
//! `netduinoplus2` (an STM32F405RGT6), as far as QEMU emulates the chip.
//!
//! QEMU 7.2's netduinoplus2 emulates the core, SysTick, the USARTs, TIM2-5,
//! SPI, ADC, SYSCFG and EXTI; it maps RCC, GPIO, I2C1-3, DMA and the flash
//! interface as unimplemented devices (reads 0, writes ignored) and the
//! flash itself as ROM (writes ignored). So the firmware comes up there with
//! no I²C controller: no servo driver, no accelerometer, every trial
//! refused; and a commit's flash write does not verify (logged). What is
//! checked over USART1 (QEMU's first `-serial`) with the host's protocol
//! client:
//!
//! - the boot log says why the outputs are disabled and that the empty
//!   flash sector holds no record;
//! - the handshake: protocol and schema versions, 8 slots, the 80 Hz
//!   period, and `max_trial_ms` 0 (no trials without servos);
//! - uploads read back byte-identical with the host's hash, the list shows
//!   them, an erase empties a slot (which then reads back as empty);
//! - a trial and a lockstep (hardware-in-the-loop) trial are refused with
//!   `BadDuration { max_ms: 0 }` and the table is unchanged;
//! - each commit and erase reached the flash-writing code, which logs that
//!   QEMU's ROM did not take the write;
//! - a record the host builds, put into flash sector 1 by QEMU's `loader`
//!   device before the firmware starts (as the first entry of the sector's
//!   log, the rest erased), is restored at boot and reads back: the boot
//!   path reads the table from flash.
//!
//! The flash erase and program sequence itself and the I²C drivers are not
//! emulated; they are tested on the host (`cargo test -p board-drivers`:
//! mock I²C buses with the datasheets' registers, a RAM NOR flash).

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use fuzzy_nostd::Behaviour;
use onboard_protocol::host::Client;
use onboard_protocol::record;
use onboard_protocol::{DEFAULT_SLOTS, Error, ErrorCode, SlotEntry};

use super::golden;
use super::link::value_bits;
use super::qemu::QemuRobot;

/// The firmware binary of the STM32F405 board.
pub const BIN: &str = "stm32f405";

/// The cargo profile it is built with (`firmware/Cargo.toml`: opt-level
/// "s", to fit the 64 KiB flash budget).
pub const PROFILE: &str = "release-stm32";

/// The cargo feature that builds it.
pub const FEATURE: &str = "board-stm32f405";

/// QEMU's STM32F405 machine.
pub const MACHINE: &[&str] = &["-machine", "netduinoplus2"];

/// Where the motion table's record lives: flash sector 1
/// (`firmware/src/board/stm32f405.rs`, `memory-stm32f405.x`).
const TABLE_ADDRESS: u32 = 0x0800_4000;

/// Its size.
const SECTOR_LEN: usize = 16 * 1024;

/// How long the firmware may take to log its start.
const BOOT_TIMEOUT: Duration = Duration::from_secs(10);

/// Golden check 5 on the STM32F405 firmware `elf`.
pub fn check(elf: &Path) -> Result<()> {
    println!(
        "==> golden check 5: the STM32F405 board's firmware in QEMU netduinoplus2 (USART1): \
         handshake, uploads, list, erase, a refused trial, a record restored from flash, a \
         corrupt one ignored"
    );
    let start = Instant::now();
    let robot = QemuRobot::start_on(elf, MACHINE, "-stm32", &[])?;
    let result = protocol(&robot);
    let log = robot.stop();
    let sets =
        result.with_context(|| format!("golden check 5 failed; the firmware's log:\n{log}"))?;
    for expected in [
        "I2C1: no controller answers",
        "outputs disabled: every trial is refused",
        "table: ignored (no record, magic)",
        "table: writing flash sector 1 did not verify",
    ] {
        if !log.contains(expected) {
            bail!("golden check 5: the firmware's log lacks `{expected}`:\n{log}");
        }
    }
    let restored = restored(elf).context("golden check 5, a record restored from flash")?;
    println!(
        "    ok: on USART1, the handshake (max_trial_ms 0: no I2C controller, so no servos), \
         {sets} sets uploaded and read back byte-identical with the host's hashes, listed, one \
         erased; a trial and a lockstep trial refused (BadDuration, max 0 ms); every commit reached the flash code \
         (QEMU's ROM does not take the write: logged); {restored} [{:.1}s]",
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The protocol over the board's USART; returns the number of sets
/// uploaded.
fn protocol(robot: &QemuRobot) -> Result<usize> {
    let stream = robot.stream.try_clone()?;
    stream.set_read_timeout(Some(Duration::from_millis(20)))?;
    let mut client = Client::new(stream);
    let info = client
        .info()
        .context("handshake with the STM32F405 firmware")?;
    if usize::from(info.slots) != DEFAULT_SLOTS || info.period_us != 12_500 {
        bail!("the handshake reports {info:?}: 8 slots and a 12500 us period expected");
    }
    if info.max_trial_ms != 0 {
        bail!(
            "the handshake reports max_trial_ms {} without servos: trials must be refused",
            info.max_trial_ms
        );
    }
    let sets = [
        (Behaviour::Walk, 0),
        (Behaviour::Kick, 0),
        (Behaviour::Walk, 1),
    ];
    for (slot, (behaviour, index)) in (0u8..).zip(sets) {
        let values = set(behaviour, index);
        let hash = client
            .upload(slot, behaviour, &values)
            .with_context(|| format!("upload to slot {slot}"))?;
        same(&client.download(slot)?, slot, behaviour, &values)?;
        if hash != onboard_protocol::params_hash(behaviour, &values) {
            bail!("slot {slot}: the robot acknowledged hash {:016x}", hash.0);
        }
    }
    let listed = client.list().context("list")?;
    if listed.iter().map(|s| s.slot).collect::<Vec<_>>() != [0, 1, 2] {
        bail!("the table lists {listed:?}, slots 0, 1, 2 expected");
    }
    client.erase(1).context("erase slot 1")?;
    match client.download(1) {
        Err(Error::Refused {
            code: ErrorCode::SlotEmpty { slot: 1 },
            ..
        }) => {}
        other => bail!("slot 1 after the erase reads {other:?}, not SlotEmpty"),
    }
    let listed = client.list().context("list after the erase")?;
    if listed.iter().map(|s| s.slot).collect::<Vec<_>>() != [0, 2] {
        bail!("after erasing slot 1 the table lists {listed:?}");
    }
    match client.run(0, 1.0, |_| {}) {
        Err(Error::Refused {
            code: ErrorCode::BadDuration { max_ms: 0 },
            ..
        }) => {}
        other => bail!("a trial without servos ended {other:?}, not refused"),
    }
    match client.hil_begin(0, 1.0) {
        Err(Error::Refused {
            code: ErrorCode::BadDuration { max_ms: 0 },
            ..
        }) => {}
        other => bail!("a lockstep trial without servos began {other:?}, not refused"),
    }
    if client.list().context("list after the refused trials")? != listed {
        bail!("the refused trials changed the table");
    }
    Ok(sets.len())
}

/// A host-made record with one set, put into flash sector 1 before the
/// firmware starts, is restored at boot and reads back.
fn restored(elf: &Path) -> Result<String> {
    let good = boot_with_record(elf, false)?;
    boot_with_record(elf, true)?;
    Ok(format!(
        "{good}; the same record with one byte flipped ignored at boot with its reason (CRC), \
         the table empty"
    ))
}

/// Boots the firmware with a host-made record in flash sector 1 (one byte
/// of it flipped when `corrupt`): a good record is restored, a corrupt one
/// is ignored with its reason logged and the table starts empty.
fn boot_with_record(elf: &Path, corrupt: bool) -> Result<String> {
    let (behaviour, slot) = (Behaviour::Kick, 5u8);
    let values = set(behaviour, 3);
    let hash = onboard_protocol::params_hash(behaviour, &values);
    let entry = SlotEntry::new(behaviour, &values, hash)
        .map_err(|code| anyhow::anyhow!("golden set refused: {code}"))?;
    let mut bytes = vec![0u8; record::len(DEFAULT_SLOTS)];
    record::format(&mut bytes, DEFAULT_SLOTS)?;
    record::store(&mut bytes, slot, Some(&entry))?;
    if corrupt {
        // A byte near the record's end, past its header (an empty slot's):
        // only the CRC can tell.
        let at = bytes.len() - 8;
        bytes[at] ^= 0x01;
    }
    // The sector as the firmware would leave it: the record in the log's
    // entry 0, the rest erased (0xff; QEMU's flash starts as zeros).
    bytes.resize(SECTOR_LEN, 0xff);
    let dir = std::env::temp_dir().join(format!("gaitlab-stm32-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let file = dir.join("record.bin");
    std::fs::write(&file, &bytes)?;
    let loader = format!("loader,file={},addr={TABLE_ADDRESS:#x}", file.display());
    let robot = QemuRobot::start_on(elf, MACHINE, "-stm32-flash", &["-device".into(), loader]);
    let robot = match robot {
        Ok(robot) => robot,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&dir);
            return Err(e);
        }
    };
    let result = (|| {
        let stream = robot.stream.try_clone()?;
        stream.set_read_timeout(Some(Duration::from_millis(20)))?;
        let mut client = Client::new(stream);
        client.info().context("handshake")?;
        let deadline = Instant::now() + BOOT_TIMEOUT;
        let expected = if corrupt {
            "table: ignored (CRC)"
        } else {
            "table: restored 1 committed sets from flash sector 1"
        };
        while !robot.log().contains(expected) {
            if Instant::now() > deadline {
                bail!("the boot log lacks `{expected}`");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        if corrupt {
            let listed = client.list()?;
            if !listed.is_empty() {
                bail!("a corrupt record was used: the table lists {listed:?}");
            }
            return Ok(());
        }
        if robot.log().contains("hold no valid record") {
            bail!("the firmware skipped entries of a log with one entry");
        }
        same(&client.download(slot)?, slot, behaviour, &values)?;
        let listed = client.list()?;
        if listed.len() != 1 {
            bail!("the restored table lists {listed:?}, one set expected");
        }
        Ok(())
    })();
    let log = robot.stop();
    let _ = std::fs::remove_dir_all(&dir);
    result.with_context(|| format!("the firmware's log:\n{log}"))?;
    Ok(format!(
        "a host-made record in flash sector 1 restored at boot ({} slot {slot} read back)",
        behaviour.name()
    ))
}

/// Golden set `index` of `behaviour`.
fn set(behaviour: Behaviour, index: u32) -> Vec<f32> {
    let mut values = [0.0f32; golden::MAX_PARAMS];
    let n = golden::params(behaviour, index, &mut values);
    values[..n].to_vec()
}

/// `entry` holds exactly `values` of `behaviour`, with the host's hash.
fn same(entry: &SlotEntry, slot: u8, behaviour: Behaviour, values: &[f32]) -> Result<()> {
    if entry.behaviour() != behaviour || value_bits(entry.values()) != value_bits(values) {
        bail!(
            "slot {slot} reads back as {} {:08x?}, but {} {:08x?} was uploaded",
            entry.behaviour().name(),
            value_bits(entry.values()),
            behaviour.name(),
            value_bits(values)
        );
    }
    if entry.hash() != onboard_protocol::params_hash(behaviour, values) {
        bail!("slot {slot}: hash {:016x} read back", entry.hash().0);
    }
    Ok(())
}
