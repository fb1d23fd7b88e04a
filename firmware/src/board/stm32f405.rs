//! The board for an STM32F405 (Cortex-M4F at 168 MHz max, 1 MiB flash,
//! 192 KiB RAM: the MCU of hobby robot boards), through the stm32f4xx-hal
//! crate, with the servos and the accelerometer on I²C
//! ([`board_drivers`]). QEMU's `netduinoplus2` machine (an STM32F405RGT6)
//! runs it as far as QEMU emulates the chip (see `firmware/README.md`).
//!
//! | capability | here |
//! |---|---|
//! | [`SerialLink`] | [`UsartLink`]: USART1 on PA9 (TX) / PA10 (RX), 115200 8N1, received by interrupt into a ring; QEMU's first `-serial` |
//! | [`TickTimer`] | [`SysTickTimer`]: the HAL's SysTick counter (µs) |
//! | [`ServoOutputs`] | [`PwmServos`]: two PCA9685 (0x40, 0x41) on I2C1, [`ServoMap::ROBOVIE`] |
//! | [`Accelerometer`] | [`ImuAccelerometer`]: an MPU-6050 (0x68) on I2C1, ±4 g, [`Mounting::FLAT_X_FORWARD`] |
//! | [`TableStorage`] | [`FlashTable`]: [`RecordStorage`] on a RAM image of the newest valid record in flash sector 1 ([`TABLE_ADDRESS`]), appended to the sector's log ([`FlashLog`], 14 entries) on every change |
//!
//! I2C1 (PB8 SCL, PB9 SDA, 400 kHz) is shared by the three chips
//! (`embedded-hal-bus`'s `RefCellDevice`). The clock is the internal 16 MHz
//! oscillator, no PLL: the controller's tick (about 4600 instructions) takes
//! a fraction of a millisecond of the 12.5 ms period, no crystal is
//! assumed, and QEMU (which models no RCC, so the HAL would wait forever
//! for a PLL to lock) runs the same code.
//!
//! A board whose I²C devices do not answer (QEMU, which emulates no I²C
//! controller; a robot with the servo board unplugged) still comes up: each
//! driver that failed to start is left out and [`Presence`] says which,
//! servo outputs then send nothing, the accelerometer reads NaN (which the
//! fall rule counts as a fall), and `main` refuses every trial.
//!
//! `unsafe` here: reading the table's flash sector (memory mapped),
//! probing whether the I2C1 controller exists, and unmasking USART1's
//! interrupt, each with a SAFETY comment.

#![allow(unsafe_code)]

use core::cell::RefCell;

use board_drivers::flash::FlashLog;
/// What the table's flash log held at start (see [`FlashTable::found`]).
pub use board_drivers::flash::Found;
use board_drivers::mpu6050::{self, Mounting, Mpu6050, Range};
use board_drivers::pca9685::{self, Pca9685};
use board_drivers::servo::{DRIVERS, ServoMap};
use cortex_m::interrupt::Mutex;
use embedded_hal_bus::i2c::RefCellDevice;
use embedded_storage::nor_flash::{ErrorType, NorFlash, NorFlashErrorKind, ReadNorFlash};
use fuzzy_nostd::JointTargets;
use stm32f4xx_hal::flash::FlashExt;
use stm32f4xx_hal::i2c::{self, I2c};
use stm32f4xx_hal::interrupt;
use stm32f4xx_hal::nb;
use stm32f4xx_hal::pac;
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::serial::{Rx, Serial, Tx};
use stm32f4xx_hal::timer::{SysCounterUs, SysTimerExt};

use super::{
    Accelerometer, Board, RecordStorage, SerialLink, ServoOutputs, TableStorage, TickTimer,
};

/// The system clock: the internal RC oscillator (HSI), no PLL.
pub const SYSCLK_HZ: u32 = 16_000_000;

/// The link's rate.
pub const BAUD: u32 = 115_200;

/// The I²C bus rate (all three chips take fast mode).
pub const I2C_HZ: u32 = 400_000;

/// The board's motion table capacity.
pub const SLOTS: usize = onboard_protocol::DEFAULT_SLOTS;

/// The bytes of the motion-table record ([`onboard_protocol::record`]).
pub const RECORD_LEN: usize = onboard_protocol::record::len(SLOTS);

/// The flash sector that keeps the record (`memory-stm32f405.x` keeps the
/// linker out of it).
pub const TABLE_SECTOR: u8 = 1;

/// Where sector 1 starts, from the start of flash.
pub const TABLE_OFFSET: u32 = 0x4000;

/// Its address.
pub const TABLE_ADDRESS: u32 = 0x0800_0000 + TABLE_OFFSET;

/// Its size.
pub const TABLE_SECTOR_LEN: u32 = 16 * 1024;

/// The PCA9685 addresses: driver 0 (waist and legs), driver 1 (arms).
pub const SERVO_ADDRESSES: [u8; DRIVERS] = [pca9685::DEFAULT_ADDRESS, pca9685::DEFAULT_ADDRESS + 1];

/// The shared I²C bus, as each device sees it.
pub type Bus = RefCellDevice<'static, I2c<pac::I2C1>>;

/// The complete board.
pub type Stm32f405 = Board<UsartLink, SysTickTimer, PwmServos, ImuAccelerometer, FlashTable>;

/// Which of the board's I²C devices answered at start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, defmt::Format)]
pub struct Presence {
    /// Whether the I2C1 controller itself is there (QEMU: no).
    pub i2c: bool,
    /// Whether each PCA9685 answered and took its set-up.
    pub servo_drivers: [bool; DRIVERS],
    /// Whether the MPU-6050 answered as one and took its set-up.
    pub accelerometer: bool,
}

impl Presence {
    /// Whether the robot can run a trial: every servo driver and the
    /// accelerometer are there.
    pub fn complete(&self) -> bool {
        self.servo_drivers.iter().all(|&d| d) && self.accelerometer
    }
}

/// Takes the board: clocks, USART1, SysTick, I2C1 and its devices, the
/// table from flash. `None` if the peripherals were already taken or the
/// USART refuses its configuration.
pub fn take() -> Option<(Stm32f405, Presence)> {
    let dp = pac::Peripherals::take()?;
    let cp = cortex_m::Peripherals::take()?;
    // The reset state: HSI at 16 MHz for the core and both APB buses. (The
    // HAL's `freeze` would link its PLL search, 2.4 KB, to change nothing.)
    let mut rcc = dp.RCC.constrain();
    let gpioa = dp.GPIOA.split(&mut rcc);
    let gpiob = dp.GPIOB.split(&mut rcc);
    let serial = Serial::new(dp.USART1, (gpioa.pa9, gpioa.pa10), BAUD.bps(), &mut rcc).ok()?;
    let timer = SysTickTimer {
        counter: cp.SYST.counter_us(&rcc.clocks),
    };
    let i2c = I2c::new(
        dp.I2C1,
        (gpiob.pb8, gpiob.pb9),
        i2c::Mode::fast(I2C_HZ.Hz(), i2c::DutyCycle::Ratio2to1),
        &mut rcc,
    );
    let mut presence = Presence {
        i2c: i2c1_present(),
        servo_drivers: [false; DRIVERS],
        accelerometer: false,
    };
    let bus: &'static RefCell<I2c<pac::I2C1>> =
        cortex_m::singleton!(: RefCell<I2c<pac::I2C1>> = RefCell::new(i2c))?;
    let mut servos = PwmServos {
        drivers: [None, None],
        map: ServoMap::ROBOVIE,
        failures: 0,
    };
    let mut accelerometer = ImuAccelerometer {
        imu: None,
        mounting: Mounting::FLAT_X_FORWARD,
        failures: 0,
    };
    // Without the controller every transfer would wait forever for a start
    // condition (the HAL has no timeout): no device is tried.
    if presence.i2c {
        for (i, address) in SERVO_ADDRESSES.into_iter().enumerate() {
            let mut driver = Pca9685::new(RefCellDevice::new(bus), address);
            if driver.init(&mut CycleDelay).is_ok() {
                servos.drivers[i] = Some(driver);
                presence.servo_drivers[i] = true;
            }
        }
        let mut imu = Mpu6050::new(RefCellDevice::new(bus), mpu6050::DEFAULT_ADDRESS, Range::G4);
        if imu.init().is_ok() {
            accelerometer.imu = Some(imu);
            presence.accelerometer = true;
        }
    }
    let storage = FlashTable::open(TableSector { flash: dp.FLASH })?;
    Some((
        Board {
            link: UsartLink::new(serial),
            timer,
            servos,
            accelerometer,
            storage,
        },
        presence,
    ))
}

/// Whether the I2C1 controller exists: the HAL wrote the APB1 clock in MHz
/// into CR2.FREQ; a register that reads it back is a real controller
/// (QEMU's netduinoplus2 maps I2C1 as an unimplemented device that reads 0).
fn i2c1_present() -> bool {
    // SAFETY: `I2C1::ptr()` is the controller's register block, always
    // mapped on this chip; reading CR2 has no side effect, and the HAL's
    // `I2c` (which owns the peripheral) is not in the middle of a transfer.
    let freq = unsafe { (*pac::I2C1::ptr()).cr2().read().freq().bits() };
    u32::from(freq) == SYSCLK_HZ / 1_000_000
}

/// Bytes the USART1 interrupt can keep until the main loop takes them:
/// more than the longest frame the host sends, so that one arriving while
/// the loop writes the servos (about 3 ms of I²C) is not lost.
pub const RX_BUFFER: usize = 512;

/// What USART1's receive interrupt fills and [`UsartLink::read_byte`]
/// empties: a ring of bytes, behind a critical section.
struct RxRing {
    rx: Rx<pac::USART1>,
    bytes: [u8; RX_BUFFER],
    head: usize,
    len: usize,
    /// Bytes lost to line errors (overrun, framing, noise, parity) or to a
    /// full ring.
    lost: u32,
}

impl RxRing {
    /// Takes every byte the USART holds.
    fn drain_usart(&mut self) {
        loop {
            match self.rx.read() {
                Ok(byte) => {
                    if self.len == RX_BUFFER {
                        self.lost = self.lost.wrapping_add(1);
                    } else {
                        self.bytes[(self.head + self.len) % RX_BUFFER] = byte;
                        self.len += 1;
                    }
                }
                Err(nb::Error::WouldBlock) => break,
                // The HAL cleared the error by reading the data register;
                // the frame it broke fails its CRC, and the protocol drops
                // and counts it.
                Err(nb::Error::Other(_)) => self.lost = self.lost.wrapping_add(1),
            }
        }
    }

    fn pop(&mut self) -> Option<u8> {
        if self.len == 0 {
            return None;
        }
        let byte = self.bytes[self.head];
        self.head = (self.head + 1) % RX_BUFFER;
        self.len -= 1;
        Some(byte)
    }
}

/// USART1's receiver and its ring, shared by the interrupt and the link.
static RX_RING: Mutex<RefCell<Option<RxRing>>> = Mutex::new(RefCell::new(None));

/// USART1's interrupt (receive register not empty, or a line error): moves
/// the byte into the ring.
#[interrupt]
fn USART1() {
    cortex_m::interrupt::free(|cs| {
        if let Some(ring) = RX_RING.borrow(cs).borrow_mut().as_mut() {
            ring.drain_usart();
        }
    });
}

/// USART1 as the link to the host: bytes are received by interrupt into a
/// ring of [`RX_BUFFER`] bytes (the USART itself holds one, which the
/// polled main loop would lose while it writes the servos), and sent by
/// polling.
pub struct UsartLink {
    tx: Tx<pac::USART1>,
}

impl UsartLink {
    /// Starts receiving `serial` by interrupt; its transmitter is the link's.
    fn new(serial: Serial<pac::USART1>) -> Self {
        let (tx, mut rx) = serial.split();
        rx.listen();
        cortex_m::interrupt::free(|cs| {
            RX_RING.borrow(cs).replace(Some(RxRing {
                rx,
                bytes: [0; RX_BUFFER],
                head: 0,
                len: 0,
                lost: 0,
            }));
        });
        // SAFETY: the handler above only touches `RX_RING`, inside a
        // critical section, and the ring is in place before the interrupt
        // can fire; unmasking it breaks no critical section in progress.
        unsafe { cortex_m::peripheral::NVIC::unmask(pac::Interrupt::USART1) };
        UsartLink { tx }
    }

    /// Bytes lost to line errors or to a full ring so far.
    pub fn lost(&self) -> u32 {
        cortex_m::interrupt::free(|cs| {
            RX_RING
                .borrow(cs)
                .borrow()
                .as_ref()
                .map_or(0, |ring| ring.lost)
        })
    }
}

impl SerialLink for UsartLink {
    fn read_byte(&mut self) -> Option<u8> {
        cortex_m::interrupt::free(|cs| RX_RING.borrow(cs).borrow_mut().as_mut()?.pop())
    }

    fn write(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            // Writing a USART byte cannot fail; it can only wait.
            let _ = nb::block!(self.tx.write(byte));
        }
    }
}

/// The HAL's SysTick counter as the control tick (polled: no interrupt).
pub struct SysTickTimer {
    counter: SysCounterUs,
}

impl TickTimer for SysTickTimer {
    fn start(&mut self, period_us: u32) {
        // A period SysTick cannot count (over 8 s at 2 MHz) is refused by
        // the HAL; the firmware's 12.5 ms is far from it.
        let _ = self.counter.start(period_us.max(1).micros());
    }

    fn tick_elapsed(&mut self) -> bool {
        self.counter.wait().is_ok()
    }
}

/// The servos: two PCA9685 on I2C1. A driver that did not start is left
/// out (its servos get no pulse, so they neither hold nor move).
pub struct PwmServos {
    drivers: [Option<Pca9685<Bus>>; DRIVERS],
    map: ServoMap,
    failures: u32,
}

impl PwmServos {
    /// Writes that failed so far (each retried with the next targets).
    pub fn failures(&self) -> u32 {
        self.failures
    }
}

impl ServoOutputs for PwmServos {
    fn apply(&mut self, targets: &JointTargets) {
        // Clamped into the joint limits and the servos' pulse range.
        let counts = self.map.counts(targets);
        for (driver, counts) in self.drivers.iter_mut().zip(&counts) {
            if let Some(driver) = driver
                && driver.set_counts(counts).is_err()
            {
                self.failures = self.failures.wrapping_add(1);
            }
        }
    }
}

/// The MPU-6050 as the body's 2-axis accelerometer. Without it, or when a
/// read fails, it reads NaN: the fall rule counts a non-finite reading as
/// a fall (a broken sensor cannot vouch that the robot is upright).
pub struct ImuAccelerometer {
    imu: Option<Mpu6050<Bus>>,
    mounting: Mounting,
    failures: u32,
}

impl ImuAccelerometer {
    /// Reads that failed so far.
    pub fn failures(&self) -> u32 {
        self.failures
    }
}

impl Accelerometer for ImuAccelerometer {
    fn read(&mut self) -> [f32; 2] {
        let Some(imu) = self.imu.as_mut() else {
            return [f32::NAN; 2];
        };
        match imu.read() {
            Ok(reading) => self.mounting.body(reading),
            Err(_) => {
                self.failures = self.failures.wrapping_add(1);
                [f32::NAN; 2]
            }
        }
    }
}

/// The motion table: a [`RecordStorage`] on a RAM image of the newest valid
/// record in sector 1's log, read at start; every [`TableStorage::store`]
/// (a commit, or an erase of a committed set) appends the image to the log
/// and verifies it (the sector is erased once per [`FlashLog::entries`]
/// writes).
pub struct FlashTable {
    record: RecordStorage<'static>,
    log: FlashLog<TableSector>,
    found: Found,
    failures: u32,
}

impl FlashTable {
    /// The newest record in `sector` that passes [`onboard_protocol::record::check`]
    /// (or, if none does, the newest one, for [`RecordStorage::open`] to say
    /// why it is ignored).
    fn open(sector: TableSector) -> Option<Self> {
        let image: &'static mut [u8; RECORD_LEN] =
            cortex_m::singleton!(: [u8; RECORD_LEN] = [0u8; RECORD_LEN])?;
        let mut log = FlashLog::new(sector, 0, TABLE_SECTOR_LEN, RECORD_LEN);
        let valid = |bytes: &[u8]| onboard_protocol::record::check(bytes, SLOTS).is_ok();
        let found = log.read(image, valid).unwrap_or_else(|_| {
            // Cannot happen (the record fits the sector); erased bytes are
            // "no record".
            image.fill(0xff);
            Found::Empty
        });
        Some(FlashTable {
            record: RecordStorage::open(image, SLOTS),
            log,
            found,
            failures: 0,
        })
    }

    /// Which entry of the sector's log the record came from.
    pub fn found(&self) -> Found {
        self.found
    }

    /// The entries of the sector's log.
    pub fn entries(&self) -> u32 {
        self.log.entries()
    }

    /// The record (why it was ignored at start, if it was).
    pub fn record(&self) -> &RecordStorage<'static> {
        &self.record
    }

    /// Writes of the sector that failed or did not verify so far.
    pub fn failures(&self) -> u32 {
        self.failures
    }
}

impl TableStorage for FlashTable {
    fn load(&mut self, slot: u8) -> Option<onboard_protocol::SlotEntry> {
        self.record.load(slot)
    }

    fn store(&mut self, slot: u8, entry: Option<&onboard_protocol::SlotEntry>) {
        self.record.store(slot, entry);
        if let Err(error) = self.log.write(self.record.bytes()) {
            self.failures = self.failures.wrapping_add(1);
            let (kind, offset) = match error {
                board_drivers::Error::Verify { offset } => ("did not verify", offset),
                _ => ("failed", 0),
            };
            // The set stays in the table (RAM) until the next reset.
            defmt::warn!(
                "table: writing flash sector {=u8} {=str} (byte {=u32}); slot {=u8} is not \
                 kept across a reset",
                TABLE_SECTOR,
                kind,
                offset,
                slot
            );
        }
    }
}

/// Flash sector 1 as NOR flash (offsets from the sector's start), through
/// the HAL's sector erase and byte programming.
pub struct TableSector {
    flash: pac::FLASH,
}

impl ErrorType for TableSector {
    type Error = NorFlashErrorKind;
}

impl ReadNorFlash for TableSector {
    const READ_SIZE: usize = 1;

    fn read(&mut self, offset: u32, bytes: &mut [u8]) -> Result<(), Self::Error> {
        let end = (offset as usize).checked_add(bytes.len());
        if end.is_none_or(|end| end > TABLE_SECTOR_LEN as usize) {
            return Err(NorFlashErrorKind::OutOfBounds);
        }
        let base = (TABLE_ADDRESS + offset) as *const u8;
        for (i, byte) in bytes.iter_mut().enumerate() {
            // SAFETY: `offset + i` < TABLE_SECTOR_LEN (checked above), so
            // the address is inside flash sector 1, always mapped and
            // readable; the linker puts nothing there (memory-stm32f405.x),
            // and a volatile read sees what the last program left.
            *byte = unsafe { base.add(i).read_volatile() };
        }
        Ok(())
    }

    fn capacity(&self) -> usize {
        TABLE_SECTOR_LEN as usize
    }
}

impl NorFlash for TableSector {
    const WRITE_SIZE: usize = 1;
    const ERASE_SIZE: usize = TABLE_SECTOR_LEN as usize;

    fn erase(&mut self, from: u32, to: u32) -> Result<(), Self::Error> {
        if from != 0 || to != TABLE_SECTOR_LEN {
            return Err(NorFlashErrorKind::NotAligned);
        }
        self.flash
            .unlocked()
            .erase(TABLE_SECTOR)
            .map_err(|_| NorFlashErrorKind::Other)
    }

    fn write(&mut self, offset: u32, bytes: &[u8]) -> Result<(), Self::Error> {
        let end = (offset as usize).checked_add(bytes.len());
        if end.is_none_or(|end| end > TABLE_SECTOR_LEN as usize) {
            return Err(NorFlashErrorKind::OutOfBounds);
        }
        self.flash
            .unlocked()
            .program((TABLE_OFFSET + offset) as usize, bytes.iter())
            .map_err(|_| NorFlashErrorKind::Other)
    }
}

/// A busy-wait delay on the core clock (the PCA9685's 500 µs oscillator
/// start): SysTick is the control tick, so it cannot also be the delay.
struct CycleDelay;

impl embedded_hal::delay::DelayNs for CycleDelay {
    fn delay_ns(&mut self, ns: u32) {
        let cycles = (u64::from(ns) * u64::from(SYSCLK_HZ / 1_000_000)).div_ceil(1000);
        cortex_m::asm::delay(u32::try_from(cycles).unwrap_or(u32::MAX));
    }
}
