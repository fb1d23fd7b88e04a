//! `cargo xtask bench firmware` ([`bench()`]): flash and static RAM of the
//! firmware ELFs, and instructions per controller tick under
//! `qemu -icount shift=0`.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use fuzzy_nostd::{KickController, KickParams};
use fuzzy_nostd::{WalkController, WalkParams};

use super::qemu::{self, ensure_qemu};
use super::{build, build_with, golden, hex, stm32};

/// Targets of the issue: flash, static RAM with an 8-slot table, and
/// instructions per walking tick.
const FLASH_TARGET: u64 = 64 * 1024;
/// See [`FLASH_TARGET`].
const RAM_TARGET: u64 = 16 * 1024;
/// See [`FLASH_TARGET`].
const WALK_TICK_TARGET: f64 = 5_000.0;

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
    let output = qemu::run(&bench, &["bench"], true)?;
    let figures = BenchOutput::parse(&output)?;
    let stm32_figures = BenchOutput::parse(&qemu::run(&stm32_bench, &["bench"], true)?)?;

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
pub(super) struct ElfSection {
    pub(super) name: String,
    pub(super) kind: u32,
    pub(super) flags: u32,
    pub(super) address: u32,
    pub(super) size: u32,
}

/// The section headers of a 32-bit little-endian ELF file (the firmware's),
/// with their names.
pub(super) fn elf_sections(elf: &[u8]) -> Result<Vec<ElfSection>> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
