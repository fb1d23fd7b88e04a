//! # board-drivers — the devices of gaitlab's real robot board
//!
//! **Side: robot** (`#![no_std]`, no allocation), tested on the host against
//! mock buses that follow the datasheets' registers. The firmware's
//! STM32F405 board (`firmware/src/board/stm32f405.rs`) drives its devices
//! through these; nothing here knows the MCU:
//!
//! - [`pca9685`]: the NXP PCA9685 16-channel PWM driver on I²C, at the 50 Hz
//!   of hobby servos (two of them carry the 22 joints).
//! - [`servo`]: which PCA9685 channel drives which joint, and the pulse
//!   width of a joint target, clamped into the joint's limits and the
//!   servo's pulse range.
//! - [`mpu6050`]: the InvenSense MPU-6050 accelerometer on I²C, in m/s²,
//!   turned into the robot's 2-axis reading by its mounting.
//! - [`flash`]: a region of NOR flash that keeps one record (the motion
//!   table) as an append-only log of entries, each read back to verify, the
//!   region erased only when every entry is used.
//!
//! The I²C drivers are generic over [`embedded_hal::i2c::I2c`], the flash
//! region over [`embedded_storage::nor_flash::NorFlash`].

#![no_std]

// The tests use std's Vec for mock buses and flash images.
#[cfg(test)]
extern crate std;

pub mod flash;
pub mod mpu6050;
pub mod pca9685;
pub mod servo;

use core::fmt;

/// What a driver can fail with; `E` is the bus's (or the flash's) own error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error<E> {
    /// The I²C bus or the flash refused the operation (on I²C, a NACK
    /// usually: no device answers at the address).
    Io(E),
    /// A device answered, but its identity register says it is another one.
    WrongDevice {
        /// The device's I²C address.
        address: u8,
        /// What its identity register holds.
        found: u8,
    },
    /// No such PWM channel (a PCA9685 has 16).
    Channel {
        /// The channel asked for.
        channel: u8,
    },
    /// The bytes do not fit the flash region, or the flash's write size
    /// is one this driver cannot pad to.
    TooLarge {
        /// The bytes to store.
        len: usize,
        /// The region's size.
        capacity: usize,
    },
    /// Bytes programmed into flash read back differently: the flash did not
    /// take the write (worn, write-protected, or an emulator's ROM).
    Verify {
        /// The first differing byte, from the region's start.
        offset: u32,
    },
}

impl<E: fmt::Debug> fmt::Display for Error<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io(e) => write!(f, "bus or flash error: {e:?}"),
            Error::WrongDevice { address, found } => write!(
                f,
                "the device at I2C address {address:#04x} identifies as {found:#04x}"
            ),
            Error::Channel { channel } => write!(f, "no PWM channel {channel}"),
            Error::TooLarge { len, capacity } => {
                write!(f, "{len} bytes do not fit a {capacity}-byte flash region")
            }
            Error::Verify { offset } => {
                write!(
                    f,
                    "flash byte {offset} read back differently after programming"
                )
            }
        }
    }
}

impl<E: fmt::Debug> core::error::Error for Error<E> {}
