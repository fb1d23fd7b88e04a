//! The firmware's main loop, board-agnostic: the link's bytes go to the
//! protocol [`Handler`], its replies go back, every timer period the handler
//! ticks (a running trial steps its controller), and the targets go to the
//! servos. The motion table is mirrored into the board's storage after every
//! change and restored from it at start.

#![forbid(unsafe_code)]

use onboard_protocol::{Body, Handler, HandlerConfig, Hash64, MAX_FRAME};

use crate::board::{Accelerometer, Board, SerialLink, ServoOutputs, TableStorage, TickTimer};

/// The handler's view of the body: the board's accelerometer (no tracker).
struct BodyOf<'a, A>(&'a mut A);

impl<A: Accelerometer> Body for BodyOf<'_, A> {
    fn accelerometer(&mut self) -> [f32; 2] {
        self.0.read()
    }
}

/// The robot: a board and the protocol handler with a `SLOTS`-slot table.
pub struct Robot<L, T, S, A, P, const SLOTS: usize> {
    board: Board<L, T, S, A, P>,
    handler: Handler<SLOTS>,
    stored: [Option<Hash64>; SLOTS],
    /// Time since start, counted in control periods (µs).
    now_us: u64,
    out: [u8; MAX_FRAME],
}

impl<L, T, S, A, P, const SLOTS: usize> Robot<L, T, S, A, P, SLOTS>
where
    L: SerialLink,
    T: TickTimer,
    S: ServoOutputs,
    A: Accelerometer,
    P: TableStorage,
{
    /// The robot on `board`: restores the table from storage, then starts
    /// the control tick at the handler's period.
    pub fn new(mut board: Board<L, T, S, A, P>, config: HandlerConfig) -> Self {
        let mut handler = Handler::new(config);
        let mut stored = [None; SLOTS];
        for (slot, hash) in (0u8..).zip(stored.iter_mut()) {
            // A `SlotEntry` is only made by the checks an upload passes
            // (values inside the schema, the hash of the values, a
            // controller that builds), so a stored set that fails them never
            // gets here, let alone runs.
            if let Some(entry) = board.storage.load(slot) {
                let _ = handler.restore(slot, entry);
            }
            *hash = handler.table().get(slot).ok().flatten().map(|e| e.hash());
        }
        board.timer.start(config.period_us);
        Robot {
            board,
            handler,
            stored,
            now_us: 0,
            out: [0u8; MAX_FRAME],
        }
    }

    /// The protocol handler.
    pub fn handler(&self) -> &Handler<SLOTS> {
        &self.handler
    }

    /// The board.
    pub fn board(&self) -> &Board<L, T, S, A, P> {
        &self.board
    }

    /// Runs the main loop forever.
    pub fn run(mut self) -> ! {
        loop {
            self.poll();
        }
    }

    /// The millisecond clock the handler's watchdog reads (wrapping).
    fn now_ms(&self) -> u32 {
        (self.now_us / 1000) as u32
    }

    /// One pass of the main loop: at most one byte from the link, then the
    /// control tick if a period ended (so that a stream of bytes cannot
    /// delay a tick by more than one byte's handling).
    pub fn poll(&mut self) {
        if let Some(byte) = self.board.link.read_byte() {
            let input = [byte];
            let now_ms = self.now_ms();
            let mut body = BodyOf(&mut self.board.accelerometer);
            let fed = self.handler.feed(&input, now_ms, &mut body, &mut self.out);
            if let Some(targets) = fed.targets {
                self.board.servos.apply(&targets);
            }
            if fed.reply > 0 {
                // Stored before the reply goes out: once the host has the
                // acknowledgement of a commit or an erase, a reset keeps it.
                self.mirror_table();
                self.board
                    .link
                    .write(self.out.get(..fed.reply).unwrap_or_default());
            }
        }
        if self.board.timer.tick_elapsed() {
            self.now_us = self
                .now_us
                .wrapping_add(u64::from(self.handler.config().period_us));
            let now_ms = self.now_ms();
            let mut body = BodyOf(&mut self.board.accelerometer);
            let tick = self.handler.tick(now_ms, &mut body, &mut self.out);
            if let Some(targets) = tick.targets {
                self.board.servos.apply(&targets);
            }
            if tick.frame > 0 {
                self.board
                    .link
                    .write(self.out.get(..tick.frame).unwrap_or_default());
            }
        }
    }

    /// Writes every slot whose committed set changed to storage.
    fn mirror_table(&mut self) {
        for (slot, stored) in (0u8..).zip(self.stored.iter_mut()) {
            let entry = self.handler.table().get(slot).ok().flatten();
            let hash = entry.map(|e| e.hash());
            if hash != *stored {
                self.board.storage.store(slot, entry);
                *stored = hash;
            }
        }
    }
}
