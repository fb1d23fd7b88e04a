//! Golden check 1 on the robot: prints, over semihosting, the parameter-set
//! hash and output digest of every seeded set ([`gaitlab_firmware::golden`]),
//! then exits QEMU.
//!
//! With the semihosting arguments `dump BEHAVIOUR INDEX` it prints the bits
//! of every tick of that one set instead (`cargo xtask golden` asks for them
//! to show the first difference).
//!
//! ```text
//! golden seed 6761697474c616231 sets 64 ticks 2000
//! set walk 0 PARAMS_HASH DIGEST          (or: set walk 0 PARAMS_HASH refused)
//! tick 1 BITS x 22                       (dump mode)
//! end
//! ```

#![no_std]
#![no_main]
#![forbid(unsafe_code)]

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprint, hprintln};
use fuzzy_nostd::Behaviour;
use gaitlab_firmware::board::mps2_an386;
use gaitlab_firmware::golden::{self, MAX_PARAMS, SEED, SETS, TICKS};
use onboard_protocol::params_hash;
use panic_semihosting as _;

#[entry]
fn main() -> ! {
    let mut buffer = [0u8; 128];
    let mut words = mps2_an386::command_line(&mut buffer)
        .unwrap_or_default()
        .split_ascii_whitespace()
        .skip_while(|w| *w != "dump");
    hprintln!("golden seed {:016x} sets {} ticks {}", SEED, SETS, TICKS);
    let status = match (words.next(), words.next(), words.next()) {
        (Some(_), Some(name), Some(index)) => {
            match (Behaviour::from_name(name), index.parse::<u32>()) {
                (Some(behaviour), Ok(index)) => {
                    report(behaviour, index, true);
                    debug::EXIT_SUCCESS
                }
                _ => {
                    hprintln!("error: usage: dump walk|kick INDEX");
                    debug::EXIT_FAILURE
                }
            }
        }
        _ => {
            for behaviour in Behaviour::ALL {
                for index in 0..SETS {
                    report(behaviour, index, false);
                }
            }
            debug::EXIT_SUCCESS
        }
    };
    hprintln!("end");
    debug::exit(status);
    loop {
        cortex_m::asm::wfi();
    }
}

/// Prints one set's line, and with `ticks` every tick's bits before it.
fn report(behaviour: Behaviour, index: u32, ticks: bool) {
    let mut values = [0.0f32; MAX_PARAMS];
    let n = golden::params(behaviour, index, &mut values);
    let values = &values[..n];
    let hash = params_hash(behaviour, values).0;
    let digest = golden::digest(behaviour, values, |tick, bits| {
        if ticks {
            hprint!("tick {}", tick);
            for b in bits {
                hprint!(" {:08x}", b);
            }
            hprintln!();
        }
    });
    let name = behaviour.name();
    match digest {
        Some(digest) => hprintln!("set {} {} {:016x} {:016x}", name, index, hash, digest),
        None => hprintln!("set {} {} {:016x} refused", name, index, hash),
    }
}
