//! # gaitlab-firmware — the controller on the robot
//!
//! **Side: robot.** The firmware links `fuzzy-nostd` and `onboard-protocol`
//! unchanged (the same source the host's simulation links) and adds only what
//! a microcontroller needs around them:
//!
//! - [`board`]: the capabilities the firmware needs from a board, as small
//!   traits (serial link, tick timer, servo outputs, accelerometer, motion
//!   table storage), and [`board::mps2_an386`], a complete board for QEMU's
//!   `mps2-an386` machine (Cortex-M4F). A real board (for example an STM32F4
//!   driving PWM servos) is one more module beside it.
//! - [`robot`]: the main loop, board-agnostic: UART bytes to
//!   [`onboard_protocol::Handler`], its replies back, a controller tick per
//!   timer period, targets to the servos, the table mirrored into storage.
//! - [`golden`]: the seeded parameter sets and output digests of golden
//!   check 1 (host and firmware compute the same ones; `cargo xtask golden`
//!   compares them).
//!
//! `unsafe` appears only in [`board::mps2_an386`], where memory-mapped
//! registers and semihosting calls require it; every other module forbids it.

#![no_std]
#![deny(unsafe_code)]

pub mod board;
pub mod boot;
pub mod golden;
pub mod robot;
