//! The robot side, board-agnostic: bytes in, reply frames out, and one call
//! per control tick.
//!
//! A board (the firmware, the emulator's simulated body, a test) drives a
//! [`Handler`] with two calls and implements [`Body`]:
//!
//! ```text
//! on bytes from the UART:  fed = handler.feed(bytes, now_ms, &mut body, &mut out)
//!                          send out[..fed.reply]; apply fed.targets; go on with fed.rest
//! every control period:    tick = handler.tick(now_ms, &mut body, &mut out)
//!                          apply tick.targets; send out[..tick.frame]
//! ```
//!
//! The handler reads no clock: `now_ms` (any millisecond counter, wrapping)
//! is only for the watchdog, and a trial's time is its tick count times the
//! control period ([`HandlerConfig::period_us`]).
//!
//! - **Dedup.** The handler keeps the last reply frame with the request's
//!   sequence number and CRC. A request that repeats both (a host retry
//!   after a lost reply) gets the same bytes again and is not run twice:
//!   an upload is not staged twice, a trial is not started twice, a
//!   lockstep step does not step the controller twice. `Hello` starts a
//!   new host session and clears the cache.
//! - **Watchdog.** During a trial, after [`HandlerConfig::watchdog_ms`]
//!   without a valid frame from the host the trial stops in the safe pose
//!   ([`JointTargets::STANDING`]) and ends as [`TrialEnd::Watchdog`].
//! - **Falls.** Each tick of a trial, before the controller steps, the
//!   accelerometer reading goes through [`HandlerConfig::fall`] (a
//!   [`FallDetector`]): when its horizontal magnitude has stayed above
//!   6.9 m/s² for 5 ticks with the default (a tilt past 45 degrees for
//!   62.5 ms at the robot's 80 Hz; see [`crate::fall`]), the trial ends as [`TrialEnd::Fell`] on that tick,
//!   without stepping. A non-finite reading counts as over the limit: a
//!   broken sensor cannot vouch that the robot is upright. The simulation's
//!   in-process trial applies the same rule to the same readings.
//! - **Bad input.** Frames that fail COBS, length, id or CRC checks are
//!   dropped and counted ([`Stats`]); frames that pass the CRC but are
//!   malformed or of another protocol version get an error reply. The
//!   handler keeps running and answers the next request.

use fuzzy_nostd::{Behaviour, JointTargets};

use crate::fall::{FallDetector, FallRule};
use crate::frame::{self, FrameReader, RawFrame};
use crate::table::{ActiveController, MotionTable, SlotEntry};
use crate::wire::{
    ErrorCode, FirmwareVersion, Info, Message, Request, Response, SchemaInfo, Stats, Telemetry,
    TrialEnd, TrialReport,
};
use crate::{DEFAULT_SLOTS, Error, MAX_FRAME, PROTOCOL_VERSION};

/// What the handler needs from the robot's body.
pub trait Body {
    /// The accelerometer now, in m/s²: x forward, y to the robot's left
    /// (both near 0 when upright).
    fn accelerometer(&mut self) -> [f32; 2];

    /// A trial on the robot's own clock is starting with a controller for
    /// `behaviour`: the moment to zero a tracker (or, in an emulator, to
    /// start a simulated trial). Called once per such trial, before its
    /// first tick; not for lockstep trials. The default does nothing.
    fn trial_started(&mut self, behaviour: Behaviour) {
        let _ = behaviour;
    }

    /// Where a tracker sees the robot now, in metres from where the trial
    /// started (x forward, y left); `None` (the default) without a tracker.
    /// Read once, when a trial ends.
    fn end_position(&mut self) -> Option<[f32; 2]> {
        None
    }
}

/// A control period of `period_us` microseconds in seconds: the `dt` the
/// robot steps its controller with. A quotient of two exact numbers, so the
/// f32 nearest the true period (for 12 500 us the same bits as the
/// simulation's `1.0 / 80.0`); a host that reproduces the robot's outputs
/// must use this, not its own formula.
pub fn period_seconds(period_us: u32) -> f32 {
    period_us as f32 / 1_000_000.0
}

/// The handler's fixed settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandlerConfig {
    /// The firmware version reported in the handshake.
    pub firmware: FirmwareVersion,
    /// The control period: how often the board calls [`Handler::tick`], in µs.
    pub period_us: u32,
    /// How long a trial runs without a valid frame from the host, in ms.
    pub watchdog_ms: u32,
    /// The longest trial, in ms.
    pub max_trial_ms: u32,
    /// When the accelerometer says the robot has fallen.
    pub fall: FallRule,
}

impl HandlerConfig {
    /// 100 Hz control, a 1 s watchdog, trials up to 2 minutes, a fall at
    /// 6.9 m/s² (sin 45° · g) for 5 ticks ([`FallRule::DEFAULT`]; the
    /// firmware and the emulated robot tick at 80 Hz, the simulation's rate).
    pub const DEFAULT: HandlerConfig = HandlerConfig {
        firmware: FirmwareVersion {
            major: 0,
            minor: 1,
            patch: 0,
        },
        period_us: 10_000,
        watchdog_ms: 1_000,
        max_trial_ms: 120_000,
        fall: FallRule::DEFAULT,
    };

    /// The control period in seconds (see [`period_seconds`]).
    pub fn dt_s(&self) -> f32 {
        period_seconds(self.period_us)
    }
}

impl Default for HandlerConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What [`Handler::feed`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fed<'i> {
    /// The input after the frame that was handled (feed it next).
    pub rest: &'i [u8],
    /// Bytes of a reply frame written to the output buffer (0: none).
    pub reply: usize,
    /// Targets to apply at once: the safe pose when this frame stopped a trial.
    pub targets: Option<JointTargets>,
}

/// What [`Handler::tick`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// The joint targets for this tick: the controller's while a trial runs,
    /// the safe pose on the tick a trial ends; `None` while idle (hold).
    pub targets: Option<JointTargets>,
    /// Bytes of a push frame (telemetry, trial finished) written to the
    /// output buffer (0: none).
    pub frame: usize,
}

/// A running trial.
#[derive(Debug, Clone)]
struct Trial {
    id: u16,
    slot: u8,
    controller: ActiveController,
    ticks: u32,
    total: u32,
    telemetry_every: u16,
    lockstep: bool,
    fall: FallDetector,
}

/// The last reply, for repeated requests.
#[derive(Debug, Clone)]
struct Cache {
    seq: u16,
    crc: u32,
    len: usize,
    frame: [u8; MAX_FRAME],
}

/// The robot-side protocol handler with a motion table of `SLOTS` slots.
#[derive(Debug, Clone)]
pub struct Handler<const SLOTS: usize = DEFAULT_SLOTS> {
    reader: FrameReader,
    core: Core<SLOTS>,
}

/// Everything but the frame reader (so that a frame borrowed from the
/// reader can be handled while the rest changes).
#[derive(Debug, Clone)]
struct Core<const SLOTS: usize> {
    config: HandlerConfig,
    table: MotionTable<SLOTS>,
    trial: Option<Trial>,
    last_report: Option<TrialReport>,
    finished: Option<TrialReport>,
    next_trial: u16,
    pushes: u16,
    stats: Stats,
    last_rx_ms: u32,
    cache: Option<Cache>,
}

impl<const SLOTS: usize> Handler<SLOTS> {
    /// A handler with an empty table, no trial running.
    pub const fn new(config: HandlerConfig) -> Self {
        Handler {
            reader: FrameReader::new(),
            core: Core {
                config,
                table: MotionTable::new(),
                trial: None,
                last_report: None,
                finished: None,
                next_trial: 1,
                pushes: 0,
                stats: Stats {
                    frames: 0,
                    corrupt: 0,
                    oversize: 0,
                    unknown: 0,
                    malformed: 0,
                    wrong_version: 0,
                    duplicates: 0,
                },
                last_rx_ms: 0,
                cache: None,
            },
        }
    }

    /// The settings.
    pub fn config(&self) -> &HandlerConfig {
        &self.core.config
    }

    /// The motion table.
    pub fn table(&self) -> &MotionTable<SLOTS> {
        &self.core.table
    }

    /// Makes `entry` the committed set of `slot` (what was staged there is
    /// dropped), as a committed upload of it would: for a board restoring
    /// its table from storage at start. A [`SlotEntry`] is only made by the
    /// checks an upload passes ([`SlotEntry::new`]), so nothing unchecked
    /// gets into the table this way either.
    pub fn restore(&mut self, slot: u8, entry: SlotEntry) -> Result<(), ErrorCode> {
        let hash = entry.hash();
        self.core.table.stage(slot, entry)?;
        self.core.table.commit(slot, hash).map(|_| ())
    }

    /// The link counters.
    pub fn stats(&self) -> Stats {
        self.core.stats
    }

    /// The running trial's number and ticks run, if one runs.
    pub fn trial(&self) -> Option<(u16, u32)> {
        self.core.trial.as_ref().map(|t| (t.id, t.ticks))
    }

    /// The last finished trial's report.
    pub fn last_report(&self) -> Option<&TrialReport> {
        self.core.last_report.as_ref()
    }

    /// Takes bytes from the host (any chunking) up to and including the
    /// first frame that produces a reply or targets, writes that reply into
    /// `out`, and returns the rest of the input.
    pub fn feed<'i, B: Body>(
        &mut self,
        input: &'i [u8],
        now_ms: u32,
        body: &mut B,
        out: &mut [u8; MAX_FRAME],
    ) -> Fed<'i> {
        for (i, &byte) in input.iter().enumerate() {
            if let Some(raw) = self.reader.push(byte) {
                let (reply, targets) = self.core.frame(raw, now_ms, body, out);
                if reply > 0 || targets.is_some() {
                    return Fed {
                        rest: input.get(i + 1..).unwrap_or_default(),
                        reply,
                        targets,
                    };
                }
            }
        }
        Fed {
            rest: &[],
            reply: 0,
            targets: None,
        }
    }

    /// [`Handler::feed`] over all of `input`: each reply frame goes to
    /// `send`; returns the last targets to apply at once, if any.
    pub fn receive<B: Body>(
        &mut self,
        mut input: &[u8],
        now_ms: u32,
        body: &mut B,
        mut send: impl FnMut(&[u8]),
    ) -> Option<JointTargets> {
        let mut out = [0u8; MAX_FRAME];
        let mut targets = None;
        while !input.is_empty() {
            let fed = self.feed(input, now_ms, body, &mut out);
            if let Some(reply) = out.get(..fed.reply).filter(|r| !r.is_empty()) {
                send(reply);
            }
            targets = fed.targets.or(targets);
            input = fed.rest;
        }
        targets
    }

    /// One control period: steps a running trial (reading the
    /// accelerometer), checks the watchdog, and writes at most one push
    /// frame into `out`.
    pub fn tick<B: Body>(&mut self, now_ms: u32, body: &mut B, out: &mut [u8; MAX_FRAME]) -> Tick {
        self.core.tick(now_ms, body, out)
    }
}

impl<const SLOTS: usize> Core<SLOTS> {
    fn count(&mut self, error: &Error) {
        let counter = match error {
            Error::Oversize => &mut self.stats.oversize,
            Error::UnknownMessage { .. } => &mut self.stats.unknown,
            _ => &mut self.stats.corrupt,
        };
        *counter = counter.wrapping_add(1);
    }

    fn info(&self) -> Info {
        Info {
            protocol: PROTOCOL_VERSION,
            firmware: self.config.firmware,
            schemas: Behaviour::ALL.map(SchemaInfo::of),
            slots: SLOTS as u8,
            max_frame: MAX_FRAME as u16,
            period_us: self.config.period_us,
            watchdog_ms: self.config.watchdog_ms,
            max_trial_ms: self.config.max_trial_ms,
        }
    }

    /// Handles one frame from the reader; returns the reply length and the
    /// targets to apply at once.
    fn frame<B: Body>(
        &mut self,
        raw: Result<&[u8], Error>,
        now_ms: u32,
        body: &mut B,
        out: &mut [u8; MAX_FRAME],
    ) -> (usize, Option<JointTargets>) {
        let frame = match raw.and_then(RawFrame::parse::<Request>) {
            Ok(frame) => frame,
            Err(error) => {
                self.count(&error);
                return (0, None);
            }
        };
        self.stats.frames = self.stats.frames.wrapping_add(1);
        self.last_rx_ms = now_ms;
        let reply = |response: &Response, out: &mut [u8; MAX_FRAME]| {
            frame::encode(frame.seq, response, out).unwrap_or(0)
        };
        if frame.id == Request::Hello.id() {
            // A new host session: forget the reply cache. Answered in any
            // protocol version, so that the host learns ours.
            self.cache = None;
            return (reply(&Response::Info(self.info()), out), None);
        }
        if frame.version != PROTOCOL_VERSION {
            self.stats.wrong_version = self.stats.wrong_version.wrapping_add(1);
            let code = ErrorCode::UnsupportedVersion {
                supported: PROTOCOL_VERSION,
            };
            return (reply(&Response::Error(code), out), None);
        }
        if let Some(cache) = &self.cache
            && cache.seq == frame.seq
            && cache.crc == frame.crc
        {
            self.stats.duplicates = self.stats.duplicates.wrapping_add(1);
            *out = cache.frame;
            return (cache.len, None);
        }
        let (response, targets) = match frame.message::<Request>() {
            Ok(request) => self.execute(request, now_ms, body),
            Err(_) => {
                self.stats.malformed = self.stats.malformed.wrapping_add(1);
                (Response::Error(ErrorCode::Malformed), None)
            }
        };
        let len = reply(&response, out);
        self.cache = Some(Cache {
            seq: frame.seq,
            crc: frame.crc,
            len,
            frame: *out,
        });
        (len, targets)
    }

    fn execute<B: Body>(
        &mut self,
        request: Request,
        now_ms: u32,
        body: &mut B,
    ) -> (Response, Option<JointTargets>) {
        let mut targets = None;
        let result = match request {
            Request::Hello => Ok(Response::Info(self.info())),
            Request::Upload {
                slot,
                behaviour,
                values,
                hash,
                commit,
            } => self.upload(slot, behaviour, &values, hash, commit),
            Request::Commit { slot, hash } => {
                self.table
                    .commit(slot, hash)
                    .map(|entry| Response::Uploaded {
                        slot,
                        hash: entry.hash(),
                        committed: true,
                    })
            }
            Request::Download { slot } => self.table.get(slot).and_then(|entry| {
                let entry = entry.ok_or(ErrorCode::SlotEmpty { slot })?;
                Ok(Response::Params {
                    slot,
                    behaviour: entry.behaviour(),
                    values: crate::Values::from_slice(entry.values()).unwrap_or_default(),
                    hash: entry.hash(),
                })
            }),
            Request::Erase { slot } => self.table.erase(slot).map(|()| Response::Erased { slot }),
            Request::List => Ok(Response::Table {
                capacity: SLOTS as u8,
                slots: self.table.summary(),
            }),
            Request::Run {
                slot,
                duration_ms,
                telemetry_every,
                lockstep,
            } => {
                let started = self.start(slot, duration_ms, telemetry_every, lockstep, now_ms);
                if started.is_ok()
                    && !lockstep
                    && let Ok(Some(entry)) = self.table.get(slot)
                {
                    body.trial_started(entry.behaviour());
                }
                started
            }
            Request::Stop => {
                let trial = self.trial.as_ref().map(|t| t.id);
                if trial.is_some() {
                    self.finish(TrialEnd::Stopped, body);
                }
                targets = Some(JointTargets::STANDING);
                Ok(Response::Stopped { trial })
            }
            Request::Heartbeat => Ok(Response::Alive {
                trial: self.trial.as_ref().map(|t| t.id),
                tick: self.trial.as_ref().map_or(0, |t| t.ticks),
            }),
            Request::HilStep(sensors) => self.hil_step(sensors.accel, body).map(|r| {
                if matches!(r, Response::Targets { running: false, .. }) {
                    targets = Some(JointTargets::STANDING);
                }
                r
            }),
            Request::Report => Ok(Response::Report(self.last_report)),
            Request::Stats => Ok(Response::Stats(self.stats)),
        };
        (result.unwrap_or_else(Response::Error), targets)
    }

    fn upload(
        &mut self,
        slot: u8,
        behaviour: Behaviour,
        values: &[f32],
        hash: crate::Hash64,
        commit: bool,
    ) -> Result<Response, ErrorCode> {
        self.table.get(slot)?;
        let entry = SlotEntry::new(behaviour, values, hash)?;
        self.table.stage(slot, entry)?;
        if commit {
            self.table.commit(slot, hash)?;
        }
        Ok(Response::Uploaded {
            slot,
            hash,
            committed: commit,
        })
    }

    fn start(
        &mut self,
        slot: u8,
        duration_ms: u32,
        telemetry_every: u16,
        lockstep: bool,
        now_ms: u32,
    ) -> Result<Response, ErrorCode> {
        if let Some(trial) = &self.trial {
            return Err(ErrorCode::Busy { trial: trial.id });
        }
        let entry = self.table.get(slot)?.ok_or(ErrorCode::SlotEmpty { slot })?;
        if duration_ms == 0 || duration_ms > self.config.max_trial_ms {
            return Err(ErrorCode::BadDuration {
                max_ms: self.config.max_trial_ms,
            });
        }
        let period_us = u64::from(self.config.period_us.max(1));
        let total = (u64::from(duration_ms) * 1000).div_ceil(period_us);
        let total = u32::try_from(total).unwrap_or(u32::MAX);
        let id = self.next_trial;
        self.next_trial = self.next_trial.wrapping_add(1);
        self.trial = Some(Trial {
            id,
            slot,
            controller: entry.controller()?,
            ticks: 0,
            total,
            telemetry_every,
            lockstep,
            fall: FallDetector::new(self.config.fall),
        });
        self.last_rx_ms = now_ms;
        Ok(Response::TrialStarted {
            trial: id,
            ticks: total,
        })
    }

    /// Ends the running trial: records its report (sent as a push by the
    /// next [`Handler::tick`]).
    fn finish<B: Body>(&mut self, end: TrialEnd, body: &mut B) {
        if let Some(trial) = self.trial.take() {
            let end_position = if trial.lockstep {
                None
            } else {
                body.end_position()
            };
            let report = TrialReport {
                trial: trial.id,
                slot: trial.slot,
                ticks: trial.ticks,
                end,
                end_position,
            };
            self.last_report = Some(report);
            self.finished = Some(report);
        }
    }

    /// Gives `accel` to the running trial's fall detector; whether it fell.
    fn fell(&mut self, accel: [f32; 2]) -> bool {
        self.trial
            .as_mut()
            .is_some_and(|trial| trial.fall.update(accel))
    }

    /// One controller step of the running trial, if it is not over.
    fn step(&mut self) -> Option<(u32, JointTargets)> {
        let dt = self.config.dt_s();
        let trial = self.trial.as_mut()?;
        if trial.ticks >= trial.total {
            return None;
        }
        trial.ticks += 1;
        let time = trial.ticks as f32 * dt;
        Some((trial.ticks, trial.controller.step(time, dt)))
    }

    fn hil_step<B: Body>(&mut self, accel: [f32; 2], body: &mut B) -> Result<Response, ErrorCode> {
        match &self.trial {
            Some(trial) if trial.lockstep => {}
            _ => return Err(ErrorCode::NotRunning),
        }
        let stopped = |tick| Response::Targets {
            tick,
            targets: *JointTargets::STANDING.as_array(),
            running: false,
        };
        if self.fell(accel) {
            let tick = self.trial.as_ref().map_or(0, |t| t.ticks);
            self.finish(TrialEnd::Fell, body);
            return Ok(stopped(tick));
        }
        let Some((tick, targets)) = self.step() else {
            let tick = self.trial.as_ref().map_or(0, |t| t.ticks);
            self.finish(TrialEnd::Completed, body);
            return Ok(stopped(tick));
        };
        let running = self.trial.as_ref().is_some_and(|t| t.ticks < t.total);
        if !running {
            self.finish(TrialEnd::Completed, body);
        }
        Ok(Response::Targets {
            tick,
            targets: *targets.as_array(),
            running,
        })
    }

    fn push(&mut self, message: &Response, out: &mut [u8; MAX_FRAME]) -> usize {
        self.pushes = self.pushes.wrapping_add(1);
        frame::encode(self.pushes, message, out).unwrap_or(0)
    }

    fn tick<B: Body>(&mut self, now_ms: u32, body: &mut B, out: &mut [u8; MAX_FRAME]) -> Tick {
        let mut tick = Tick {
            targets: None,
            frame: 0,
        };
        if let Some(trial) = &self.trial {
            let lockstep = trial.lockstep;
            if now_ms.wrapping_sub(self.last_rx_ms) > self.config.watchdog_ms {
                self.finish(TrialEnd::Watchdog, body);
                tick.targets = Some(JointTargets::STANDING);
            } else if !lockstep {
                tick.targets = Some(self.realtime_step(body, out, &mut tick.frame));
            }
        }
        if tick.frame == 0
            && let Some(report) = self.finished.take()
        {
            tick.frame = self.push(&Response::Finished(report), out);
        }
        tick
    }

    /// One tick of a trial on the robot's own clock.
    fn realtime_step<B: Body>(
        &mut self,
        body: &mut B,
        out: &mut [u8; MAX_FRAME],
        frame: &mut usize,
    ) -> JointTargets {
        let accel = body.accelerometer();
        if self.fell(accel) {
            self.finish(TrialEnd::Fell, body);
            return JointTargets::STANDING;
        }
        let Some((tick, targets)) = self.step() else {
            self.finish(TrialEnd::Completed, body);
            return JointTargets::STANDING;
        };
        if let Some(trial) = &self.trial
            && trial.telemetry_every > 0
            && tick % u32::from(trial.telemetry_every) == 0
        {
            let telemetry = Telemetry {
                trial: trial.id,
                tick,
                targets: *targets.as_array(),
                accel,
            };
            *frame = self.push(&Response::Telemetry(telemetry), out);
        }
        targets
    }
}
