//! Golden digests of both controllers' outputs.
//!
//! What this protects: the exact bits that a parameter set produces. A gait
//! learned in simulation is only the gait the robot runs if the controller
//! computes the same bits everywhere and at every version; any change to the
//! rule base, the gain model, the maths library, the oscillator or the
//! defaults changes these digests. Such a change may be intended, but then it
//! invalidates recorded trials and learned parameter sets, so it must be
//! seen: the file changes only through `cargo xtask golden --bless`, and its
//! diff is read in review.
//!
//! Each digest is a 64-bit FNV-1a over the bits of all 22 joint targets at
//! every tick of a 20-s trial at 100 Hz (tick `n` at `t = n * 0.01` s, with
//! `dt = 0.01` s), with default parameters.

use fuzzy_nostd::{Controller, Joint, KickController, KickParams, WalkController, WalkParams};

const GOLDEN_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/controllers.txt");
const BLESS: &str = "GAITLAB_BLESS";

/// The digest of a trial, and the targets of its last tick.
fn trial_digest<C: Controller>(controller: &C) -> (u64, [f32; fuzzy_nostd::JOINT_COUNT]) {
    const DT: f32 = 0.01;
    let mut digest: u64 = 0xcbf2_9ce4_8422_2325;
    let mut state = controller.initial_state();
    let mut last = [0.0; fuzzy_nostd::JOINT_COUNT];
    for tick in 1..=2000u32 {
        let targets = controller.step(&mut state, tick as f32 * DT, DT);
        for angle in targets.as_array() {
            for byte in angle.to_bits().to_le_bytes() {
                digest = (digest ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        last = *targets.as_array();
    }
    (digest, last)
}

fn render() -> String {
    let walk = trial_digest(&WalkController::new(&WalkParams::DEFAULT).unwrap());
    let kick = trial_digest(&KickController::new(&KickParams::DEFAULT).unwrap());
    let mut text = String::from(
        "# Golden digests of fuzzy-nostd's controllers (see tests/golden.rs).\n\
         # Regenerate only with `cargo xtask golden --bless`, and read the diff.\n",
    );
    for (name, (digest, last)) in [("walk", walk), ("kick", kick)] {
        text += &format!("{name} digest {digest:#018x}\n");
        for joint in Joint::ALL {
            let angle = last[joint.index()];
            if angle != 0.0 {
                text += &format!(
                    "{name} final {} {angle:e} ({:#010x})\n",
                    joint.name(),
                    angle.to_bits()
                );
            }
        }
    }
    text
}

#[test]
fn golden_controller_digests() {
    let actual = render();
    if std::env::var(BLESS).as_deref() == Ok("1") {
        std::fs::write(GOLDEN_FILE, &actual).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(GOLDEN_FILE).unwrap_or_default();
    assert!(
        expected == actual,
        "controller outputs differ from {GOLDEN_FILE}.\n\
         If the change is intended, run `cargo xtask golden --bless` and read the diff.\n\
         --- expected\n{expected}\n--- actual\n{actual}"
    );
}
