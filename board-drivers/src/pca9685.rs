//! The NXP PCA9685: 16 PWM channels of 12 bits on I²C, here at the 50 Hz of
//! hobby servos (datasheet Rev. 4, 16 April 2015).
//!
//! [`Pca9685::init`] follows the datasheet's sequence: the prescaler can
//! only be written while the oscillator sleeps (MODE1 SLEEP), so it puts the
//! chip to sleep with register auto-increment on, writes PRE_SCALE for
//! [`SERVO_HZ`] from the 25 MHz internal oscillator, sets totem-pole outputs
//! (MODE2 OUTDRV, what servo boards expect), wakes the oscillator, waits the
//! 500 µs it needs and sets RESTART. Every channel starts fully off (no
//! pulse: the servo does not hold or move) until [`Pca9685::set_counts`].

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;

use crate::Error;

/// The address of a board with no address jumper set (A5..A0 low).
pub const DEFAULT_ADDRESS: u8 = 0x40;

/// The internal oscillator, typical (the datasheet allows a few percent;
/// [`crate::servo`]'s pulse widths inherit that error).
pub const OSCILLATOR_HZ: u32 = 25_000_000;

/// The PWM frequency of hobby servos.
pub const SERVO_HZ: u32 = 50;

/// Channels per chip.
pub const CHANNELS: usize = 16;

/// Steps of one PWM period.
pub const STEPS: u32 = 4096;

/// Register addresses.
pub mod reg {
    /// Mode register 1.
    pub const MODE1: u8 = 0x00;
    /// Mode register 2.
    pub const MODE2: u8 = 0x01;
    /// LED0_ON_L: channel n's four registers start at `LED0_ON_L + 4 n`.
    pub const LED0_ON_L: u8 = 0x06;
    /// ALL_LED_ON_L: the four registers that write every channel at once.
    pub const ALL_LED_ON_L: u8 = 0xfa;
    /// The PWM frequency's prescaler.
    pub const PRE_SCALE: u8 = 0xfe;
}

/// MODE1 bits.
pub mod mode1 {
    /// Restart the PWM channels after a sleep.
    pub const RESTART: u8 = 0x80;
    /// Register auto-increment (burst writes of several registers).
    pub const AI: u8 = 0x20;
    /// Low-power mode, oscillator off (PRE_SCALE is writable only then).
    pub const SLEEP: u8 = 0x10;
}

/// MODE2 bits.
pub mod mode2 {
    /// Totem-pole outputs (open-drain when clear).
    pub const OUTDRV: u8 = 0x04;
}

/// LEDn_OFF_H bit 4: the channel is fully off (no pulse at all).
pub const FULL_OFF: u8 = 0x10;

/// The PRE_SCALE value for `hz`: round(25 MHz / (4096 · hz)) − 1, inside the
/// register's 3..=255 (121 for 50 Hz).
pub const fn prescale(hz: u32) -> u8 {
    let hz = if hz == 0 { 1 } else { hz };
    let step = STEPS * hz;
    let value = (OSCILLATOR_HZ + step / 2) / step;
    let value = value.saturating_sub(1);
    if value < 3 {
        3
    } else if value > 255 {
        255
    } else {
        value as u8
    }
}

/// The OFF count (PWM steps from the period's start) of a `pulse_us`-long
/// pulse at [`SERVO_HZ`]: one step is (PRE_SCALE + 1) / 25 MHz (4.88 µs),
/// rounded to the nearest step, at most 4095.
pub const fn counts_from_us(pulse_us: u16) -> u16 {
    let step_div = prescale(SERVO_HZ) as u32 + 1;
    let counts = (pulse_us as u32 * (OSCILLATOR_HZ / 1_000_000) + step_div / 2) / step_div;
    if counts > STEPS - 1 {
        (STEPS - 1) as u16
    } else {
        counts as u16
    }
}

/// One PCA9685 on an I²C bus.
#[derive(Debug)]
pub struct Pca9685<I2C> {
    i2c: I2C,
    address: u8,
}

impl<I2C: I2c> Pca9685<I2C> {
    /// The chip at `address` on `i2c`; nothing is sent until
    /// [`Pca9685::init`].
    pub const fn new(i2c: I2C, address: u8) -> Self {
        Pca9685 { i2c, address }
    }

    /// Sets the chip up for servos (see the module documentation), with
    /// every channel fully off. An absent chip fails here with
    /// [`Error::Io`] (a NACK).
    pub fn init(&mut self, delay: &mut impl DelayNs) -> Result<(), Error<I2C::Error>> {
        use mode1::{AI, RESTART, SLEEP};
        self.write(&[reg::MODE1, SLEEP | AI])?;
        self.write(&[reg::PRE_SCALE, prescale(SERVO_HZ)])?;
        self.write(&[reg::MODE2, mode2::OUTDRV])?;
        self.all_off()?;
        self.write(&[reg::MODE1, AI])?;
        // The oscillator needs 500 µs after SLEEP is cleared.
        delay.delay_us(500);
        self.write(&[reg::MODE1, RESTART | AI])
    }

    /// Every channel fully off (no pulse), in one write.
    pub fn all_off(&mut self) -> Result<(), Error<I2C::Error>> {
        self.write(&[reg::ALL_LED_ON_L, 0, 0, 0, FULL_OFF])
    }

    /// Sets all 16 channels in one burst write: channel n's pulse starts at
    /// step 0 and ends at `counts[n]` (see [`counts_from_us`]); 0 turns the
    /// channel fully off. Needs the auto-increment that [`Pca9685::init`]
    /// sets.
    pub fn set_counts(&mut self, counts: &[u16; CHANNELS]) -> Result<(), Error<I2C::Error>> {
        let mut burst = [0u8; 1 + 4 * CHANNELS];
        burst[0] = reg::LED0_ON_L;
        for (registers, &count) in burst[1..].chunks_exact_mut(4).zip(counts) {
            registers.copy_from_slice(&led_registers(count));
        }
        self.write(&burst)
    }

    /// Sets one channel (see [`Pca9685::set_counts`]).
    pub fn set_channel(&mut self, channel: u8, count: u16) -> Result<(), Error<I2C::Error>> {
        if usize::from(channel) >= CHANNELS {
            return Err(Error::Channel { channel });
        }
        let [on_l, on_h, off_l, off_h] = led_registers(count);
        self.write(&[reg::LED0_ON_L + 4 * channel, on_l, on_h, off_l, off_h])
    }

    /// The bus back.
    pub fn release(self) -> I2C {
        self.i2c
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), Error<I2C::Error>> {
        self.i2c.write(self.address, bytes).map_err(Error::Io)
    }
}

/// LEDn_ON_L, ON_H, OFF_L, OFF_H for a pulse from step 0 to `count` (0:
/// fully off).
const fn led_registers(count: u16) -> [u8; 4] {
    if count == 0 {
        return [0, 0, 0, FULL_OFF];
    }
    let count = if count > 4095 { 4095 } else { count };
    [0, 0, (count & 0xff) as u8, (count >> 8) as u8]
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal_mock::eh1::delay::NoopDelay;
    use embedded_hal_mock::eh1::i2c::{Mock, Transaction};
    use std::vec;

    /// The datasheet's formula: round(25e6 / (4096 * 50)) - 1 = 121.
    #[test]
    fn prescale_for_50_hz_is_121() {
        assert_eq!(prescale(50), 121);
        // The datasheet's own example: 200 Hz gives 0x1E.
        assert_eq!(prescale(200), 0x1e);
        // The register's limits.
        assert_eq!(prescale(1), 255);
        assert_eq!(prescale(100_000), 3);
    }

    /// One step is 122 / 25 MHz = 4.88 µs.
    #[test]
    fn pulse_widths_become_counts() {
        assert_eq!(counts_from_us(1500), 307);
        assert_eq!(counts_from_us(500), 102);
        assert_eq!(counts_from_us(2500), 512);
        assert_eq!(counts_from_us(u16::MAX), 4095);
    }

    /// Sleep, PRE_SCALE, MODE2, all off, wake, restart: nothing else.
    #[test]
    fn init_follows_the_datasheet() {
        let expected = [
            Transaction::write(0x41, vec![0x00, 0x30]),
            Transaction::write(0x41, vec![0xfe, 121]),
            Transaction::write(0x41, vec![0x01, 0x04]),
            Transaction::write(0x41, vec![0xfa, 0, 0, 0, 0x10]),
            Transaction::write(0x41, vec![0x00, 0x20]),
            Transaction::write(0x41, vec![0x00, 0xa0]),
        ];
        let mut i2c = Mock::new(&expected);
        let mut chip = Pca9685::new(i2c.clone(), 0x41);
        chip.init(&mut NoopDelay::new()).unwrap();
        i2c.done();
    }

    /// An absent chip (NACK on the first write) is an error, and nothing
    /// more is sent.
    #[test]
    fn an_absent_chip_fails_init() {
        use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
        let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
        let expected = [Transaction::write(0x40, vec![0x00, 0x30]).with_error(nack)];
        let mut i2c = Mock::new(&expected);
        let mut chip = Pca9685::new(i2c.clone(), DEFAULT_ADDRESS);
        assert_eq!(chip.init(&mut NoopDelay::new()), Err(Error::Io(nack)));
        i2c.done();
    }

    /// A burst write sets LED0..LED15 ON = 0, OFF = count, 0 fully off.
    #[test]
    fn counts_go_out_in_one_burst() {
        let mut counts = [0u16; CHANNELS];
        counts[0] = 307;
        counts[15] = 0x1ff;
        let mut bytes = vec![0x06];
        for n in 0..CHANNELS {
            bytes.extend_from_slice(&match n {
                0 => [0, 0, 0x33, 0x01],
                15 => [0, 0, 0xff, 0x01],
                _ => [0, 0, 0, 0x10],
            });
        }
        let expected = [Transaction::write(0x40, bytes)];
        let mut i2c = Mock::new(&expected);
        let mut chip = Pca9685::new(i2c.clone(), 0x40);
        chip.set_counts(&counts).unwrap();
        i2c.done();
    }

    /// One channel's four registers, at LED0_ON_L + 4 n.
    #[test]
    fn one_channel_is_four_registers() {
        let expected = [Transaction::write(
            0x40,
            vec![0x06 + 4 * 5, 0, 0, 0x00, 0x02],
        )];
        let mut i2c = Mock::new(&expected);
        let mut chip = Pca9685::new(i2c.clone(), 0x40);
        chip.set_channel(5, 512).unwrap();
        assert_eq!(
            chip.set_channel(16, 300),
            Err(Error::Channel { channel: 16 })
        );
        i2c.done();
    }
}
