//! The InvenSense MPU-6050 (and its register-compatible successors) as the
//! body's accelerometer, on I²C (Register Map Rev. 4.2 and Product
//! Specification Rev. 3.4).
//!
//! [`Mpu6050::init`] checks WHO_AM_I, wakes the chip (PWR_MGMT_1: SLEEP
//! cleared, clocked from the X gyroscope's PLL as the datasheet recommends)
//! and sets the accelerometer's full-scale range (ACCEL_CONFIG AFS_SEL);
//! [`Mpu6050::read`] burst-reads ACCEL_XOUT_H..ACCEL_ZOUT_L (0x3B..0x40,
//! big-endian two's complement) and scales them with the range's
//! sensitivity to m/s². [`Mounting`] turns the sensor's three axes into the
//! robot's two (x forward, y left).

use embedded_hal::i2c::I2c;

use crate::Error;

/// The address with AD0 low (0x69 with AD0 high).
pub const DEFAULT_ADDRESS: u8 = 0x68;

/// Standard gravity, m/s² per g.
pub const STANDARD_GRAVITY: f32 = 9.806_65;

/// Register addresses.
pub mod reg {
    /// Accelerometer configuration: AFS_SEL in bits 4:3.
    pub const ACCEL_CONFIG: u8 = 0x1c;
    /// The first of the six accelerometer output registers.
    pub const ACCEL_XOUT_H: u8 = 0x3b;
    /// Power management 1: SLEEP (bit 6), CLKSEL (bits 2:0).
    pub const PWR_MGMT_1: u8 = 0x6b;
    /// The chip's identity.
    pub const WHO_AM_I: u8 = 0x75;
}

/// PWR_MGMT_1 after wake-up: SLEEP clear, CLKSEL = 1 (PLL on the X gyro).
pub const WAKE_PLL_X: u8 = 0x01;

/// WHO_AM_I of the chips this driver accepts: MPU-6050 (0x68), MPU-6500
/// (0x70) and MPU-9250 (0x71), whose accelerometer registers are the same.
pub const IDENTITIES: [u8; 3] = [0x68, 0x70, 0x71];

/// The accelerometer's full-scale range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// ±2 g, 16384 LSB/g.
    G2,
    /// ±4 g, 8192 LSB/g.
    G4,
    /// ±8 g, 4096 LSB/g.
    G8,
    /// ±16 g, 2048 LSB/g.
    G16,
}

impl Range {
    /// AFS_SEL (ACCEL_CONFIG bits 4:3).
    pub const fn afs_sel(self) -> u8 {
        match self {
            Range::G2 => 0,
            Range::G4 => 1,
            Range::G8 => 2,
            Range::G16 => 3,
        }
    }

    /// The sensitivity, in LSB per g (Product Specification table 6.2).
    pub const fn lsb_per_g(self) -> f32 {
        match self {
            Range::G2 => 16_384.0,
            Range::G4 => 8_192.0,
            Range::G8 => 4_096.0,
            Range::G16 => 2_048.0,
        }
    }
}

/// One MPU-6050 on an I²C bus.
#[derive(Debug)]
pub struct Mpu6050<I2C> {
    i2c: I2C,
    address: u8,
    range: Range,
}

impl<I2C: I2c> Mpu6050<I2C> {
    /// The chip at `address` on `i2c`, to be set to `range`; nothing is
    /// sent until [`Mpu6050::init`].
    pub const fn new(i2c: I2C, address: u8, range: Range) -> Self {
        Mpu6050 {
            i2c,
            address,
            range,
        }
    }

    /// Checks the chip's identity, wakes it and sets its range. An absent
    /// chip fails with [`Error::Io`] (a NACK), another chip with
    /// [`Error::WrongDevice`].
    pub fn init(&mut self) -> Result<(), Error<I2C::Error>> {
        let mut who = [0u8; 1];
        self.i2c
            .write_read(self.address, &[reg::WHO_AM_I], &mut who)
            .map_err(Error::Io)?;
        if !IDENTITIES.contains(&who[0]) {
            return Err(Error::WrongDevice {
                address: self.address,
                found: who[0],
            });
        }
        self.write(&[reg::PWR_MGMT_1, WAKE_PLL_X])?;
        self.write(&[reg::ACCEL_CONFIG, self.range.afs_sel() << 3])
    }

    /// The raw readings, x, y, z, in LSB of the range.
    pub fn read_raw(&mut self) -> Result<[i16; 3], Error<I2C::Error>> {
        let mut bytes = [0u8; 6];
        self.i2c
            .write_read(self.address, &[reg::ACCEL_XOUT_H], &mut bytes)
            .map_err(Error::Io)?;
        Ok([
            i16::from_be_bytes([bytes[0], bytes[1]]),
            i16::from_be_bytes([bytes[2], bytes[3]]),
            i16::from_be_bytes([bytes[4], bytes[5]]),
        ])
    }

    /// The specific force on the sensor's axes x, y, z, in m/s² (at rest
    /// and level, z reads +g).
    pub fn read(&mut self) -> Result<[f32; 3], Error<I2C::Error>> {
        let scale = STANDARD_GRAVITY / self.range.lsb_per_g();
        Ok(self.read_raw()?.map(|lsb| f32::from(lsb) * scale))
    }

    /// The bus back.
    pub fn release(self) -> I2C {
        self.i2c
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), Error<I2C::Error>> {
        self.i2c.write(self.address, bytes).map_err(Error::Io)
    }
}

/// One of the sensor's axes, with a sign.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorAxis {
    /// The sensor's +x.
    PlusX,
    /// The sensor's −x.
    MinusX,
    /// The sensor's +y.
    PlusY,
    /// The sensor's −y.
    MinusY,
    /// The sensor's +z.
    PlusZ,
    /// The sensor's −z.
    MinusZ,
}

impl SensorAxis {
    fn of(self, reading: [f32; 3]) -> f32 {
        let [x, y, z] = reading;
        match self {
            SensorAxis::PlusX => x,
            SensorAxis::MinusX => -x,
            SensorAxis::PlusY => y,
            SensorAxis::MinusY => -y,
            SensorAxis::PlusZ => z,
            SensorAxis::MinusZ => -z,
        }
    }
}

/// How the sensor sits in the robot: which of its axes points forward and
/// which to the robot's left (the body's x and y).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mounting {
    /// The sensor axis along the robot's forward direction.
    pub forward: SensorAxis,
    /// The sensor axis toward the robot's left.
    pub left: SensorAxis,
}

impl Mounting {
    /// The breakout flat on the torso's back plate, chip up, its +x
    /// arrow forward: sensor x forward, y left, z up.
    pub const FLAT_X_FORWARD: Mounting = Mounting {
        forward: SensorAxis::PlusX,
        left: SensorAxis::PlusY,
    };

    /// The robot's 2-axis reading, [x forward, y left], from the sensor's
    /// three.
    pub fn body(&self, reading: [f32; 3]) -> [f32; 2] {
        [self.forward.of(reading), self.left.of(reading)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal_mock::eh1::i2c::{Mock, Transaction};
    use std::vec;

    /// WHO_AM_I, then wake, then the range: the datasheet's registers.
    #[test]
    fn init_checks_identity_wakes_and_sets_the_range() {
        let expected = [
            Transaction::write_read(0x68, vec![0x75], vec![0x68]),
            Transaction::write(0x68, vec![0x6b, 0x01]),
            Transaction::write(0x68, vec![0x1c, 0x08]),
        ];
        let mut i2c = Mock::new(&expected);
        let mut imu = Mpu6050::new(i2c.clone(), DEFAULT_ADDRESS, Range::G4);
        imu.init().unwrap();
        i2c.done();
    }

    /// Another chip at the address is not taken for an accelerometer.
    #[test]
    fn another_chip_is_refused() {
        let expected = [Transaction::write_read(0x69, vec![0x75], vec![0x12])];
        let mut i2c = Mock::new(&expected);
        let mut imu = Mpu6050::new(i2c.clone(), 0x69, Range::G2);
        assert_eq!(
            imu.init(),
            Err(Error::WrongDevice {
                address: 0x69,
                found: 0x12
            })
        );
        i2c.done();
    }

    /// A burst read of 0x3B..0x40, big-endian, scaled by the range's
    /// sensitivity: 8192 LSB is 1 g at ±4 g.
    #[test]
    fn readings_are_scaled_to_m_s2() {
        let expected = [Transaction::write_read(
            0x68,
            vec![0x3b],
            vec![0x20, 0x00, 0xf0, 0x00, 0x80, 0x00],
        )];
        let mut i2c = Mock::new(&expected);
        let mut imu = Mpu6050::new(i2c.clone(), 0x68, Range::G4);
        let [x, y, z] = imu.read().unwrap();
        assert_eq!(x, STANDARD_GRAVITY);
        assert_eq!(y, -0.5 * STANDARD_GRAVITY);
        assert_eq!(z, -4.0 * STANDARD_GRAVITY);
        i2c.done();
    }

    /// Each range's sensitivity and AFS_SEL.
    #[test]
    fn ranges_follow_the_datasheet() {
        for (range, afs, lsb) in [
            (Range::G2, 0, 16384.0),
            (Range::G4, 1, 8192.0),
            (Range::G8, 2, 4096.0),
            (Range::G16, 3, 2048.0),
        ] {
            assert_eq!(range.afs_sel(), afs);
            assert_eq!(range.lsb_per_g(), lsb);
        }
    }

    /// The mounting picks and signs the sensor's axes.
    #[test]
    fn mounting_maps_axes() {
        let reading = [1.0, 2.0, 3.0];
        assert_eq!(Mounting::FLAT_X_FORWARD.body(reading), [1.0, 2.0]);
        let turned = Mounting {
            forward: SensorAxis::MinusY,
            left: SensorAxis::PlusX,
        };
        assert_eq!(turned.body(reading), [-2.0, 1.0]);
        let upright = Mounting {
            forward: SensorAxis::PlusZ,
            left: SensorAxis::MinusX,
        };
        assert_eq!(upright.body(reading), [3.0, -1.0]);
    }
}
