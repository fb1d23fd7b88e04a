//! The host side of the link (feature `std`): a [`Client`] over any
//! `Read + Write` transport, and [`open`] for serial ports.
//!
//! Every request is sent up to [`Timeouts::tries`] times *with the same
//! sequence number*, waiting [`Timeouts::reply`] for the reply each time, so
//! a retry after a lost reply is recognised by the robot and answered from
//! its reply cache instead of being run again. Replies with another sequence
//! number (late answers to an earlier try of an earlier request) are ignored.
//!
//! The transport's `read` may block for a while (a serial port with a short
//! timeout) or return at once; a read that times out, would block or returns
//! no bytes just means "nothing yet". Time comes from a [`Clock`], so tests
//! can run the whole protocol on virtual time.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::time::{Duration, Instant};

use fuzzy_nostd::{Behaviour, JointTargets};

use crate::frame::{self, Frame, FrameReader, RawFrame};
use crate::table::{self, SlotEntry, params_hash};
use crate::wire::{
    Hash64, Info, Message, Request, Response, SchemaInfo, Sensors, SlotSummary, Stats, Telemetry,
    TrialReport, Values,
};
use crate::{Error, MAX_FRAME, PROTOCOL_VERSION};

/// How many frames the client keeps that it has not looked at yet (pushes
/// that arrive while it waits for a reply); older ones are dropped.
const INBOX: usize = 256;

/// A monotonic time source.
pub trait Clock {
    /// The time since some fixed start.
    fn now(&self) -> Duration;
}

/// The system's monotonic clock.
#[derive(Debug, Clone, Copy)]
pub struct SystemClock {
    start: Instant,
}

impl SystemClock {
    /// A clock starting now.
    pub fn new() -> Self {
        SystemClock {
            start: Instant::now(),
        }
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.start.elapsed()
    }
}

/// How long the client waits and how often it tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timeouts {
    /// How long one try waits for its reply.
    pub reply: Duration,
    /// How many times a request is sent before [`Error::NoReply`].
    pub tries: u32,
    /// How often heartbeats go out during a trial (keep it well under the
    /// robot's watchdog, [`Info::watchdog_ms`]).
    pub heartbeat: Duration,
    /// How long after a trial's planned end the client waits for its report
    /// before asking for it.
    pub report_margin: Duration,
}

impl Timeouts {
    /// 250 ms per try, 5 tries, a heartbeat every 250 ms, 2 s of margin.
    pub const DEFAULT: Timeouts = Timeouts {
        reply: Duration::from_millis(250),
        tries: 5,
        heartbeat: Duration::from_millis(250),
        report_margin: Duration::from_secs(2),
    };
}

impl Default for Timeouts {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The client's own link counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkStats {
    /// Requests sent (first tries).
    pub requests: u64,
    /// Repeated sends of a request after a try timed out.
    pub retries: u64,
    /// Frames dropped: damaged, unknown or malformed.
    pub corrupt: u64,
    /// Replies ignored because their sequence number was not the current one.
    pub stale: u64,
    /// Pushes dropped because nobody read them in time.
    pub dropped_pushes: u64,
}

/// One lockstep step's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HilStep {
    /// The tick (1 is the first controller step).
    pub tick: u32,
    /// The controller's joint targets.
    pub targets: JointTargets,
    /// Whether the trial goes on.
    pub running: bool,
}

/// A frame the client received.
#[derive(Debug)]
enum Incoming {
    Frame(Box<Frame<Response>>),
    OtherVersion { version: u8, seq: u16 },
}

/// The host's end of the link to one robot.
#[derive(Debug)]
pub struct Client<T, C = SystemClock> {
    io: T,
    clock: C,
    timeouts: Timeouts,
    telemetry_every: u16,
    seq: u16,
    reader: FrameReader,
    inbox: VecDeque<Incoming>,
    pushes: VecDeque<Response>,
    info: Option<Info>,
    stats: LinkStats,
}

impl<T: Read + Write> Client<T, SystemClock> {
    /// A client over `io` on the system clock. Its first sequence number
    /// comes from the time of day, so that a restarted host does not repeat
    /// the sequence numbers of the last session.
    pub fn new(io: T) -> Self {
        let seed = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.subsec_nanos() ^ d.as_secs() as u32);
        let mut client = Client::with_clock(io, SystemClock::new());
        client.seq = seed as u16;
        client
    }
}

impl<T: Read + Write, C: Clock> Client<T, C> {
    /// A client over `io` on `clock`, starting at sequence number 1.
    pub fn with_clock(io: T, clock: C) -> Self {
        Client {
            io,
            clock,
            timeouts: Timeouts::DEFAULT,
            telemetry_every: 10,
            seq: 0,
            reader: FrameReader::new(),
            inbox: VecDeque::new(),
            pushes: VecDeque::new(),
            info: None,
            stats: LinkStats::default(),
        }
    }

    /// Replaces the timeouts.
    pub fn with_timeouts(mut self, timeouts: Timeouts) -> Self {
        self.timeouts = timeouts;
        self
    }

    /// Sets how often (in ticks) the robot pushes telemetry during [`Client::run`]
    /// (0: never; the default is 10).
    pub fn with_telemetry_every(mut self, ticks: u16) -> Self {
        self.telemetry_every = ticks;
        self
    }

    /// The timeouts.
    pub fn timeouts(&self) -> Timeouts {
        self.timeouts
    }

    /// The client's link counters.
    pub fn link_stats(&self) -> LinkStats {
        self.stats
    }

    /// The robot's handshake, if [`Client::info`] succeeded.
    pub fn robot(&self) -> Option<&Info> {
        self.info.as_ref()
    }

    /// The transport.
    pub fn get_ref(&self) -> &T {
        &self.io
    }

    /// The transport, mutably.
    pub fn get_mut(&mut self) -> &mut T {
        &mut self.io
    }

    fn next_seq(&mut self) -> u16 {
        self.seq = self.seq.wrapping_add(1);
        self.seq
    }

    /// Sends `request` (up to [`Timeouts::tries`] times, the same sequence
    /// number each time) and returns its reply.
    pub fn request(&mut self, request: &Request) -> Result<Response, Error> {
        let name = Request::name_of(request.id());
        let seq = self.next_seq();
        let mut wire = [0u8; MAX_FRAME + 1];
        // A leading delimiter ends whatever half frame the robot holds.
        let len = 1 + frame::encode(seq, request, wire.get_mut(1..).unwrap_or_default())?;
        let wire = wire.get(..len).unwrap_or_default();
        self.stats.requests += 1;
        for attempt in 0..self.timeouts.tries {
            if attempt > 0 {
                self.stats.retries += 1;
            }
            self.io.write_all(wire)?;
            self.io.flush()?;
            let deadline = self.clock.now() + self.timeouts.reply;
            while let Some(incoming) = self.next_incoming(deadline)? {
                match incoming {
                    Incoming::OtherVersion { version, seq: s } if s == seq => {
                        return Err(Error::VersionMismatch {
                            host: PROTOCOL_VERSION,
                            robot: version,
                        });
                    }
                    Incoming::OtherVersion { .. } => self.stats.stale += 1,
                    Incoming::Frame(frame) if frame.message.is_push() => {
                        self.keep_push(frame.message)
                    }
                    Incoming::Frame(frame) if frame.seq != seq => self.stats.stale += 1,
                    Incoming::Frame(frame) => {
                        return match frame.message {
                            Response::Error(crate::ErrorCode::UnsupportedVersion { supported }) => {
                                Err(Error::VersionMismatch {
                                    host: PROTOCOL_VERSION,
                                    robot: supported,
                                })
                            }
                            reply => Ok(reply),
                        };
                    }
                }
            }
        }
        Err(Error::NoReply {
            request: name,
            tries: self.timeouts.tries,
            timeout_ms: self.timeouts.reply.as_millis() as u64,
        })
    }

    /// Sends `request` once without waiting for its reply.
    fn send(&mut self, request: &Request) -> Result<(), Error> {
        let seq = self.next_seq();
        let mut wire = [0u8; MAX_FRAME + 1];
        let len = 1 + frame::encode(seq, request, wire.get_mut(1..).unwrap_or_default())?;
        self.io.write_all(wire.get(..len).unwrap_or_default())?;
        self.io.flush()?;
        Ok(())
    }

    fn keep_push(&mut self, push: Response) {
        if self.pushes.len() >= INBOX {
            self.pushes.pop_front();
            self.stats.dropped_pushes += 1;
        }
        self.pushes.push_back(push);
    }

    /// The next frame received before `deadline`.
    fn next_incoming(&mut self, deadline: Duration) -> Result<Option<Incoming>, Error> {
        loop {
            if let Some(incoming) = self.inbox.pop_front() {
                return Ok(Some(incoming));
            }
            if self.clock.now() >= deadline {
                return Ok(None);
            }
            self.read_some()?;
        }
    }

    /// One read from the transport; complete frames go to the inbox.
    fn read_some(&mut self) -> Result<(), Error> {
        let mut buf = [0u8; 512];
        let n = match self.io.read(&mut buf) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) =>
            {
                0
            }
            Err(e) => return Err(e.into()),
        };
        for &byte in buf.get(..n).unwrap_or_default() {
            let Some(raw) = self.reader.push(byte) else {
                continue;
            };
            let incoming = raw.and_then(RawFrame::parse::<Response>).and_then(|raw| {
                if raw.version != PROTOCOL_VERSION {
                    return Ok(Incoming::OtherVersion {
                        version: raw.version,
                        seq: raw.seq,
                    });
                }
                Ok(Incoming::Frame(Box::new(Frame {
                    version: raw.version,
                    seq: raw.seq,
                    message: raw.message()?,
                })))
            });
            match incoming {
                Ok(incoming) if self.inbox.len() < INBOX => self.inbox.push_back(incoming),
                Ok(_) => self.stats.dropped_pushes += 1,
                Err(_) => self.stats.corrupt += 1,
            }
        }
        Ok(())
    }

    /// The handshake: the robot's versions, schemas and capacity. Refuses a
    /// robot of another protocol version or with another parameter schema
    /// than this host's.
    pub fn info(&mut self) -> Result<Info, Error> {
        let info = match self.request(&Request::Hello)? {
            Response::Info(info) => info,
            other => return Err(unexpected("hello", &other)),
        };
        if info.protocol != PROTOCOL_VERSION {
            return Err(Error::VersionMismatch {
                host: PROTOCOL_VERSION,
                robot: info.protocol,
            });
        }
        for behaviour in Behaviour::ALL {
            let host = SchemaInfo::of(behaviour);
            let robot = info.schemas.iter().find(|s| s.behaviour == behaviour);
            if robot != Some(&host) {
                return Err(Error::SchemaMismatch {
                    behaviour,
                    host: host.hash,
                    robot: robot.map_or(Hash64(0), |s| s.hash),
                });
            }
        }
        self.info = Some(info);
        Ok(info)
    }

    /// The occupied slots of the motion table.
    pub fn list(&mut self) -> Result<Vec<SlotSummary>, Error> {
        match self.request(&Request::List)? {
            Response::Table { slots, .. } => Ok(slots.to_vec()),
            other => Err(reply_error("list", None, other)),
        }
    }

    /// Uploads a parameter set into `slot` and commits it, in one frame and
    /// one round trip. Checks the values against the host's schema first,
    /// and that the robot acknowledged the hash of exactly these values;
    /// returns that hash.
    pub fn upload(
        &mut self,
        slot: u8,
        behaviour: Behaviour,
        values: &[f32],
    ) -> Result<Hash64, Error> {
        table::validate(behaviour, values)
            .map_err(|code| Error::from_code("upload", behaviour, code))?;
        let hash = params_hash(behaviour, values);
        let request = Request::Upload {
            slot,
            behaviour,
            values: Values::from_slice(values).map_err(|_| Error::BufferTooSmall)?,
            hash,
            commit: true,
        };
        match self.request(&request)? {
            Response::Uploaded {
                slot: s,
                hash: robot,
                committed: true,
            } if s == slot => {
                if robot == hash {
                    Ok(hash)
                } else {
                    Err(Error::HashMismatch {
                        slot,
                        expected: hash,
                        robot,
                    })
                }
            }
            other => Err(reply_error("upload", Some(behaviour), other)),
        }
    }

    /// Reads `slot`'s parameter set back, checking it against the schema
    /// and its hash.
    pub fn download(&mut self, slot: u8) -> Result<SlotEntry, Error> {
        match self.request(&Request::Download { slot })? {
            Response::Params {
                slot: s,
                behaviour,
                values,
                hash,
            } if s == slot => SlotEntry::new(behaviour, &values, hash).map_err(|code| match code {
                crate::ErrorCode::HashMismatch { computed, .. } => Error::HashMismatch {
                    slot,
                    expected: computed,
                    robot: hash,
                },
                code => Error::from_code("download", behaviour, code),
            }),
            other => Err(reply_error("download", None, other)),
        }
    }

    /// Empties `slot`.
    pub fn erase(&mut self, slot: u8) -> Result<(), Error> {
        match self.request(&Request::Erase { slot })? {
            Response::Erased { slot: s } if s == slot => Ok(()),
            other => Err(reply_error("erase", None, other)),
        }
    }

    /// Stops any trial: the robot goes to the safe pose. Returns the trial
    /// it stopped, if one was running.
    pub fn stop(&mut self) -> Result<Option<u16>, Error> {
        match self.request(&Request::Stop)? {
            Response::Stopped { trial } => Ok(trial),
            other => Err(reply_error("stop", None, other)),
        }
    }

    /// One heartbeat: the running trial and its ticks, if any.
    pub fn heartbeat(&mut self) -> Result<Option<(u16, u32)>, Error> {
        match self.request(&Request::Heartbeat)? {
            Response::Alive { trial, tick } => Ok(trial.map(|t| (t, tick))),
            other => Err(reply_error("heartbeat", None, other)),
        }
    }

    /// The last finished trial's report.
    pub fn report(&mut self) -> Result<Option<TrialReport>, Error> {
        match self.request(&Request::Report)? {
            Response::Report(report) => Ok(report),
            other => Err(reply_error("report", None, other)),
        }
    }

    /// The robot's link counters.
    pub fn robot_stats(&mut self) -> Result<Stats, Error> {
        match self.request(&Request::Stats)? {
            Response::Stats(stats) => Ok(stats),
            other => Err(reply_error("stats", None, other)),
        }
    }

    fn start(&mut self, slot: u8, seconds: f32, lockstep: bool) -> Result<(u16, u32), Error> {
        let duration_ms = seconds * 1000.0;
        if !(duration_ms >= 1.0 && duration_ms < u32::MAX as f32) {
            let max_ms = self.info.map_or(u32::MAX, |i| i.max_trial_ms);
            return Err(Error::Refused {
                request: "run",
                code: crate::ErrorCode::BadDuration { max_ms },
            });
        }
        let request = Request::Run {
            slot,
            duration_ms: duration_ms.round() as u32,
            telemetry_every: if lockstep { 0 } else { self.telemetry_every },
            lockstep,
        };
        match self.request(&request)? {
            Response::TrialStarted { trial, ticks } => Ok((trial, ticks)),
            other => Err(reply_error("run", None, other)),
        }
    }

    /// Runs a trial from `slot` for `seconds` on the robot's own clock:
    /// sends heartbeats while it runs, hands each telemetry push to
    /// `on_telemetry`, and returns the trial's report. If the report does
    /// not arrive in time the client asks for it, and stops the trial
    /// first if the robot is still running it. Call [`Client::info`] first:
    /// the wait is planned with the robot's control period (10 ms if unknown).
    pub fn run(
        &mut self,
        slot: u8,
        seconds: f32,
        mut on_telemetry: impl FnMut(&Telemetry),
    ) -> Result<TrialReport, Error> {
        self.pushes.clear();
        let (trial, ticks) = self.start(slot, seconds, false)?;
        let period_us = self.info.map_or(10_000, |i| i.period_us);
        let planned = Duration::from_micros(u64::from(ticks) * u64::from(period_us));
        let deadline = self.clock.now() + planned + self.timeouts.report_margin;
        let mut next_heartbeat = self.clock.now() + self.timeouts.heartbeat;
        loop {
            while let Some(push) = self.pushes.pop_front() {
                match push {
                    Response::Telemetry(t) if t.trial == trial => on_telemetry(&t),
                    Response::Finished(report) if report.trial == trial => return Ok(report),
                    _ => {}
                }
            }
            let now = self.clock.now();
            if now >= deadline {
                break;
            }
            if now >= next_heartbeat {
                self.send(&Request::Heartbeat)?;
                next_heartbeat = now + self.timeouts.heartbeat;
            }
            // Heartbeat replies are not waited for; pushes are kept.
            while let Some(incoming) = self.next_incoming(next_heartbeat.min(deadline))? {
                if let Incoming::Frame(frame) = incoming
                    && frame.message.is_push()
                {
                    self.keep_push(frame.message);
                    break;
                }
            }
        }
        if let Some(report) = self.report()?.filter(|r| r.trial == trial) {
            return Ok(report);
        }
        // Still running on the robot (or the report was lost): never leave a
        // trial running that nobody watches.
        self.stop()?;
        self.report()?
            .filter(|r| r.trial == trial)
            .ok_or(Error::NoReport { trial })
    }

    /// Starts a lockstep (hardware-in-the-loop) trial from `slot` for
    /// `seconds`; returns its number and its number of ticks. Each
    /// [`Client::hil_step`] then runs one control tick.
    pub fn hil_begin(&mut self, slot: u8, seconds: f32) -> Result<(u16, u32), Error> {
        self.start(slot, seconds, true)
    }

    /// One lockstep tick: the sensors in, the controller's joint targets out.
    pub fn hil_step(&mut self, sensors: Sensors) -> Result<HilStep, Error> {
        match self.request(&Request::HilStep(sensors))? {
            Response::Targets {
                tick,
                targets,
                running,
            } => Ok(HilStep {
                tick,
                targets: JointTargets::from_array(targets),
                running,
            }),
            other => Err(reply_error("hil_step", None, other)),
        }
    }
}

/// How [`serve_paced`] paces the control ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pace {
    /// One tick every control period of the wall clock, as on a robot.
    #[default]
    RealTime,
    /// While a trial runs, ticks as fast as the body allows (reading the
    /// link between batches of a few milliseconds, so that heartbeats and
    /// `Stop` still arrive); one tick per period while idle. The watchdog
    /// still runs on the wall clock. For an emulated robot whose trials
    /// should not take as long as a real one's.
    Fast,
}

/// Serves the robot side over `io` in real time: bytes from the host go to
/// `handler` as they arrive, and every control period (the handler's
/// [`HandlerConfig::period_us`](crate::HandlerConfig::period_us)) the handler
/// ticks and `on_tick` gets the body and the tick's targets (`None`: hold).
/// Runs while `keep_going()` is true.
///
/// This is the loop of an emulated robot (`gaitlab robot emulate`, a
/// simulated body behind a pseudo-terminal) and of tests; `io`'s reads should
/// time out within a few milliseconds.
pub fn serve<T: Read + Write, B: crate::Body, const N: usize>(
    io: &mut T,
    handler: &mut crate::Handler<N>,
    body: &mut B,
    on_tick: impl FnMut(&mut B, Option<JointTargets>),
    keep_going: impl Fn() -> bool,
) -> Result<(), Error> {
    serve_paced(io, handler, body, Pace::RealTime, on_tick, keep_going)
}

/// [`serve`] with the ticks paced by `pace`.
pub fn serve_paced<T: Read + Write, B: crate::Body, const N: usize>(
    io: &mut T,
    handler: &mut crate::Handler<N>,
    body: &mut B,
    pace: Pace,
    mut on_tick: impl FnMut(&mut B, Option<JointTargets>),
    keep_going: impl Fn() -> bool,
) -> Result<(), Error> {
    /// How long a fast batch of ticks runs before the link is read again.
    const BATCH: Duration = Duration::from_millis(5);
    let start = Instant::now();
    let period = Duration::from_micros(u64::from(handler.config().period_us.max(1)));
    let now_ms = || start.elapsed().as_millis() as u32;
    let mut next_tick = Duration::ZERO;
    let mut buf = [0u8; 512];
    let mut out = [0u8; MAX_FRAME];
    while keep_going() {
        let n = match io.read(&mut buf) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) =>
            {
                0
            }
            Err(e) => return Err(e.into()),
        };
        let mut input = buf.get(..n).unwrap_or_default();
        while !input.is_empty() {
            let fed = handler.feed(input, now_ms(), body, &mut out);
            io.write_all(out.get(..fed.reply).unwrap_or_default())?;
            if fed.targets.is_some() {
                on_tick(body, fed.targets);
            }
            input = fed.rest;
        }
        let batch = start.elapsed() + BATCH;
        loop {
            let due = start.elapsed() >= next_tick;
            let fast = pace == Pace::Fast && handler.trial().is_some() && start.elapsed() < batch;
            if !due && !fast {
                break;
            }
            // Only due ticks move the schedule: after a fast trial the
            // robot's idle ticks go on at the period, with no backlog.
            if due {
                next_tick += period;
            }
            let tick = handler.tick(now_ms(), body, &mut out);
            io.write_all(out.get(..tick.frame).unwrap_or_default())?;
            on_tick(body, tick.targets);
        }
        io.flush()?;
    }
    Ok(())
}

/// Opens the serial port at `path` (8N1, no flow control) and returns a
/// client on it. Reads poll every 10 ms; the client's own [`Timeouts`] decide
/// when to give up.
pub fn open(path: &str, baud: u32) -> Result<Client<Box<dyn serialport::SerialPort>>, Error> {
    if !std::path::Path::new(path).exists() && cfg!(unix) {
        return Err(Error::NoSuchPort {
            path: path.to_owned(),
            reason: "no such file".to_owned(),
        });
    }
    let port = serialport::new(path, baud)
        .timeout(Duration::from_millis(10))
        .open()
        .map_err(|e| match e.kind {
            // On Unix the path was there a moment ago: a port held by
            // another program (its exclusive lock) is busy, not missing.
            serialport::ErrorKind::NoDevice
            | serialport::ErrorKind::Io(std::io::ErrorKind::NotFound)
                if !cfg!(unix) || !std::path::Path::new(path).exists() =>
            {
                Error::NoSuchPort {
                    path: path.to_owned(),
                    reason: e.description,
                }
            }
            _ => Error::OpenPort {
                path: path.to_owned(),
                reason: e.description,
            },
        })?;
    Ok(Client::new(port))
}

fn unexpected(request: &'static str, reply: &Response) -> Error {
    Error::Unexpected {
        request,
        reply: Response::name_of(reply.id()),
    }
}

/// The error for a reply that is not the success reply of `request`.
fn reply_error(request: &'static str, behaviour: Option<Behaviour>, reply: Response) -> Error {
    match (reply, behaviour) {
        (Response::Error(code), Some(behaviour)) => Error::from_code(request, behaviour, code),
        (Response::Error(code), None) => Error::Refused { request, code },
        (other, _) => unexpected(request, &other),
    }
}
