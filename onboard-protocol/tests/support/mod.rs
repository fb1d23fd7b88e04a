//! Test support: a robot (the real [`Handler`]) behind a simulated serial
//! line with noise, on virtual time, and the named message examples.

#![allow(dead_code)]

pub mod examples;

use std::cell::RefCell;
use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::rc::Rc;
use std::time::Duration;

use fuzzy_nostd::JointTargets;
use onboard_protocol::host::{Client, Clock, Timeouts};
use onboard_protocol::{Body, Handler, HandlerConfig, MAX_FRAME};

/// SplitMix64: a tiny generator whose sequence for a seed never changes.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && self.unit() < p
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
}

/// What one direction of the line does to the bytes it carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Probability that a byte is lost.
    pub drop: f64,
    /// Probability that a byte arrives twice.
    pub duplicate: f64,
    /// Probability that a bit is flipped (each of a byte's 8 bits on its own).
    pub flip: f64,
    /// Probability that a byte (and so everything after it) is held back.
    pub delay: f64,
    /// The longest hold-back, in ms.
    pub max_delay_ms: u64,
}

impl Noise {
    /// A perfect line.
    pub const NONE: Noise = Noise {
        drop: 0.0,
        duplicate: 0.0,
        flip: 0.0,
        delay: 0.0,
        max_delay_ms: 0,
    };
}

/// One direction of the line: bytes with their arrival times, in order.
#[derive(Debug)]
struct Lane {
    noise: Noise,
    queue: VecDeque<(u64, u8)>,
    last_arrival: u64,
    /// Whole frames still to drop (counted at each 0x00).
    drop_frames: usize,
}

impl Lane {
    fn new(noise: Noise) -> Self {
        Lane {
            noise,
            queue: VecDeque::new(),
            last_arrival: 0,
            drop_frames: 0,
        }
    }

    fn send(&mut self, rng: &mut Rng, now: u64, bytes: &[u8]) {
        for &byte in bytes {
            if self.drop_frames > 0 {
                if byte == 0 {
                    self.drop_frames -= 1;
                }
                continue;
            }
            let n = self.noise;
            if rng.chance(n.drop) {
                continue;
            }
            let mut byte = byte;
            for bit in 0..8 {
                if rng.chance(n.flip) {
                    byte ^= 1 << bit;
                }
            }
            let mut at = now;
            if rng.chance(n.delay) {
                at += 1 + rng.below(n.max_delay_ms.max(1));
            }
            at = at.max(self.last_arrival);
            self.last_arrival = at;
            self.queue.push_back((at, byte));
            if rng.chance(n.duplicate) {
                self.queue.push_back((at, byte));
            }
        }
    }

    fn arrived(&mut self, now: u64, max: usize) -> Vec<u8> {
        let mut out = Vec::new();
        while out.len() < max {
            match self.queue.front() {
                Some(&(at, byte)) if at <= now => {
                    out.push(byte);
                    self.queue.pop_front();
                }
                _ => break,
            }
        }
        out
    }
}

/// A body for tests: a fixed accelerometer reading and tracker position.
#[derive(Debug, Clone, Default)]
pub struct TestBody {
    /// What the accelerometer reads.
    pub accel: [f32; 2],
    /// What the tracker reports at the end of a trial.
    pub end_position: Option<[f32; 2]>,
}

impl Body for TestBody {
    fn accelerometer(&mut self) -> [f32; 2] {
        self.accel
    }

    fn end_position(&mut self) -> Option<[f32; 2]> {
        self.end_position
    }
}

/// The robot end of the line: a handler ticked on virtual time.
#[derive(Debug)]
pub struct Robot {
    /// The robot's protocol handler.
    pub handler: Handler,
    /// Its body.
    pub body: TestBody,
    /// Virtual time, ms.
    pub now_ms: u64,
    next_tick_ms: u64,
    period_ms: u64,
    up: Lane,
    down: Lane,
    rng: Rng,
    /// Every tick's targets while a trial ran.
    pub applied: Vec<JointTargets>,
    /// Drop every push (telemetry, trial finished).
    pub drop_pushes: bool,
}

impl Robot {
    /// A robot with `config` behind a line with this noise each way.
    pub fn new(config: HandlerConfig, up: Noise, down: Noise, seed: u64) -> Rc<RefCell<Robot>> {
        Rc::new(RefCell::new(Robot {
            handler: Handler::new(config),
            body: TestBody::default(),
            now_ms: 0,
            next_tick_ms: 0,
            period_ms: u64::from(config.period_us / 1000).max(1),
            up: Lane::new(up),
            down: Lane::new(down),
            rng: Rng::new(seed),
            applied: Vec::new(),
            drop_pushes: false,
        }))
    }

    /// Drops the next `n` frames the robot sends, whole.
    pub fn drop_next_replies(&mut self, n: usize) {
        self.down.drop_frames += n;
    }

    /// Hands the bytes that arrived by now to the handler.
    fn deliver(&mut self) {
        let bytes = self.up.arrived(self.now_ms, usize::MAX);
        let mut replies = Vec::new();
        let now = self.now_ms as u32;
        let Robot { handler, body, .. } = self;
        if let Some(targets) = handler.receive(&bytes, now, body, |f| replies.push(f.to_vec())) {
            self.applied.push(targets);
        }
        for reply in replies {
            self.down.send(&mut self.rng, self.now_ms, &reply);
        }
    }

    /// Advances virtual time by one millisecond, ticking the handler.
    pub fn advance(&mut self) {
        self.now_ms += 1;
        self.deliver();
        while self.next_tick_ms <= self.now_ms {
            self.next_tick_ms += self.period_ms;
            let mut out = [0u8; MAX_FRAME];
            let Robot { handler, body, .. } = self;
            let tick = handler.tick(self.now_ms as u32, body, &mut out);
            if let Some(targets) = tick.targets {
                self.applied.push(targets);
            }
            if tick.frame > 0 && !self.drop_pushes {
                self.down
                    .send(&mut self.rng, self.now_ms, &out[..tick.frame]);
            }
        }
    }
}

/// The host's end of the line (`Read + Write`).
#[derive(Debug, Clone)]
pub struct SimLink(pub Rc<RefCell<Robot>>);

impl Write for SimLink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let mut robot = self.0.borrow_mut();
        let now = robot.now_ms;
        let Robot { up, rng, .. } = &mut *robot;
        up.send(rng, now, buf);
        robot.deliver();
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Read for SimLink {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let mut robot = self.0.borrow_mut();
        for _ in 0..2 {
            let now = robot.now_ms;
            let bytes = robot.down.arrived(now, buf.len());
            if !bytes.is_empty() {
                buf[..bytes.len()].copy_from_slice(&bytes);
                return Ok(bytes.len());
            }
            robot.advance();
        }
        Err(io::ErrorKind::TimedOut.into())
    }
}

/// The robot's virtual time, as the host's clock.
#[derive(Debug, Clone)]
pub struct SimClock(pub Rc<RefCell<Robot>>);

impl Clock for SimClock {
    fn now(&self) -> Duration {
        Duration::from_millis(self.0.borrow().now_ms)
    }
}

/// A client on a new simulated robot.
pub fn client(
    up: Noise,
    down: Noise,
    seed: u64,
    timeouts: Timeouts,
) -> (Client<SimLink, SimClock>, Rc<RefCell<Robot>>) {
    let robot = Robot::new(HandlerConfig::DEFAULT, up, down, seed);
    let client =
        Client::with_clock(SimLink(robot.clone()), SimClock(robot.clone())).with_timeouts(timeouts);
    (client, robot)
}

/// Encodes a request frame.
pub fn request(seq: u16, request: &onboard_protocol::Request) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME];
    let len = onboard_protocol::frame::encode(seq, request, &mut out).unwrap();
    out[..len].to_vec()
}

/// Decodes every response frame in `bytes` (panics on a bad one).
pub fn responses(bytes: &[u8]) -> Vec<onboard_protocol::Frame<onboard_protocol::Response>> {
    let mut reader = onboard_protocol::FrameReader::new();
    let mut out = Vec::new();
    for &b in bytes {
        if let Some(raw) = reader.push(b) {
            out.push(onboard_protocol::frame::decode(raw.unwrap()).unwrap());
        }
    }
    out
}
