//! `gaitlab robot --port PATH info | list | upload | download | erase | run |
//! stop`: the robot's motion table over the serial link; and `gaitlab robot
//! emulate`: a simulated robot behind a pseudo-terminal.
//!
//! Every command but `emulate` opens the port, checks the handshake (the
//! robot must speak this host's protocol version and have its parameter
//! schemas), and sends one or a few requests. `--port` may also come from
//! `GAITLAB_PORT`.

use std::io::{IsTerminal, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use fuzzy_nostd::Behaviour;
use gaitlab_host::ParamFile;
use gaitlab_sim::{Environment, Settings, Simulator};
use onboard_protocol::host::{Client, Pace};
use onboard_protocol::{
    DEFAULT_SLOTS, ErrorCode, FirmwareVersion, Handler, HandlerConfig, Info, PROTOCOL_VERSION,
    Request, Response, SchemaInfo, TrialEnd, TrialReport,
};
use serialport::{SerialPort, TTYPort};

use crate::emulated::{SimulatedBody, robot_fitness};
use crate::{args, output};

/// Arguments of `gaitlab robot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The robot's serial port: a device (/dev/ttyUSB0) or the path that
    /// `gaitlab robot emulate` prints.
    #[arg(long, short, env = "GAITLAB_PORT", value_name = "PATH", global = true)]
    pub port: Option<String>,
    /// The link's baud rate.
    #[arg(long, default_value_t = 115_200, global = true)]
    pub baud: u32,
    /// What to do.
    #[command(subcommand)]
    pub command: RobotCommand,
}

/// The subcommands of `gaitlab robot`.
#[derive(Debug, clap::Subcommand)]
pub enum RobotCommand {
    /// Show the robot's protocol and firmware versions, its parameter
    /// schemas (and whether they match this host's) and its motion table's
    /// capacity.
    Info,
    /// List the motion table: each slot's behaviour and parameter-set hash.
    List,
    /// Upload a parameter file into a slot (checked here first, verified by
    /// the robot, committed atomically).
    Upload {
        /// The slot.
        #[arg(long)]
        slot: u8,
        /// The behaviour the file must be for (by default, the one it names).
        #[arg(long, value_parser = args::behaviour())]
        behaviour: Option<Behaviour>,
        /// The parameter file (`gaitlab params walk --format toml` writes one).
        file: PathBuf,
    },
    /// Print a slot's parameter set as a parameter file (the layout of
    /// `gaitlab params --format toml`, so that it uploads again as it is).
    Download {
        /// The slot.
        #[arg(long)]
        slot: u8,
    },
    /// Empty a slot.
    Erase {
        /// The slot.
        #[arg(long)]
        slot: u8,
    },
    /// Run a trial from a slot on the robot, show its progress, and print
    /// its report (ticks, how it ended, the tracker's end position, fitness).
    /// On Ctrl-C the heartbeats stop and the robot's watchdog moves it to its
    /// safe pose (within `info`'s watchdog time).
    Run {
        /// The slot.
        #[arg(long)]
        slot: u8,
        /// How long, in s. [default: the simulation's trial length, 20 s for
        /// walking, 10 s for kicking]
        #[arg(long)]
        seconds: Option<f32>,
        /// Print one JSON object instead of sentences.
        #[arg(long)]
        json: bool,
    },
    /// Stop any trial at once: the robot moves to its safe pose.
    Stop,
    /// Emulate a robot: serve the robot-side protocol on a new
    /// pseudo-terminal with a simulated body, until Ctrl-C (or the end of
    /// standard input when it is a terminal or a pipe).
    Emulate(EmulateArgs),
}

/// Arguments of `gaitlab robot emulate`.
#[derive(Debug, clap::Args)]
pub struct EmulateArgs {
    /// The body's world: `nominal` (the learning simulation), `randomised`
    /// (the same, each trial another robot of the class), a built-in reality
    /// profile (worn-servos, slippery-floor, heavy-battery), or a profile
    /// file.
    #[arg(long, value_name = "NAME", default_value = "nominal")]
    pub profile: String,
    /// The first trial's seed (trial k uses seed + k).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also make PATH a symbolic link to the pseudo-terminal (removed on exit).
    #[arg(long, value_name = "PATH")]
    pub link: Option<PathBuf>,
    /// Run trials as fast as the simulation allows instead of in real time
    /// (the same ticks and results; the watchdog still runs on the clock).
    #[arg(long)]
    pub fast: bool,
}

/// Runs `gaitlab robot`.
pub fn run(args: &Args) -> Result<()> {
    let command = match &args.command {
        RobotCommand::Emulate(emulate_args) => return emulate(emulate_args),
        command => command,
    };
    let Some(port) = &args.port else {
        bail!(
            "no serial port given: pass --port PATH or set GAITLAB_PORT \
             (`gaitlab robot emulate` prints the path of an emulated robot)"
        );
    };
    let mut robot = Robot::open(port, args.baud)?;
    match command {
        RobotCommand::Info => robot.info(),
        RobotCommand::List => robot.list(),
        RobotCommand::Upload {
            slot,
            behaviour,
            file,
        } => robot.upload(*slot, *behaviour, file),
        RobotCommand::Download { slot } => robot.download(*slot),
        RobotCommand::Erase { slot } => robot.erase(*slot),
        RobotCommand::Run {
            slot,
            seconds,
            json,
        } => robot.run(*slot, *seconds, *json),
        RobotCommand::Stop => robot.stop(),
        RobotCommand::Emulate(emulate_args) => emulate(emulate_args),
    }
}

/// An open link to a robot.
struct Robot {
    port: String,
    client: Client<Box<dyn SerialPort>>,
}

impl Robot {
    fn open(port: &str, baud: u32) -> Result<Robot> {
        let client = onboard_protocol::host::open(port, baud)?;
        Ok(Robot {
            port: port.to_owned(),
            client,
        })
    }

    /// The handshake: refuses a robot of another protocol version or schema.
    fn handshake(&mut self) -> Result<Info> {
        Ok(self.client.info()?)
    }

    /// Refuses a slot the robot does not have before asking it.
    fn check_slot(info: &Info, slot: u8) -> Result<()> {
        if slot >= info.slots {
            bail!(
                "slot {slot} does not exist: the robot's motion table has slots 0 to {}",
                info.slots.saturating_sub(1)
            );
        }
        Ok(())
    }

    fn info(&mut self) -> Result<()> {
        // Asked directly (not through `Client::info`, which refuses a
        // mismatch) so that both sides of a mismatch are shown.
        let start = Instant::now();
        let reply = self.client.request(&Request::Hello)?;
        let elapsed = start.elapsed();
        let Response::Info(info) = reply else {
            bail!("the robot answered `hello` with `{}`", reply_name(&reply));
        };
        let mut text = format!(
            "robot on {} (answered in {:.1} ms)\n",
            self.port,
            elapsed.as_secs_f64() * 1e3
        );
        let version_ok = info.protocol == PROTOCOL_VERSION;
        text += &format!(
            "protocol version  {} (host {PROTOCOL_VERSION}: {})\n",
            info.protocol,
            if version_ok { "match" } else { "MISMATCH" }
        );
        text += &format!("firmware version  {}\n", info.firmware);
        let mut mismatched = Vec::new();
        for behaviour in Behaviour::ALL {
            let host = SchemaInfo::of(behaviour);
            let robot = info.schemas.iter().find(|s| s.behaviour == behaviour);
            let verdict = if robot == Some(&host) {
                "match"
            } else {
                mismatched.push(behaviour.name());
                "MISMATCH"
            };
            let robot = robot.map_or("none".to_owned(), |s| {
                format!("{:#018x}, {} parameters", s.hash.0, s.params)
            });
            text += &format!(
                "{:<4} schema       {robot} (host {:#018x}, {} parameters: {verdict})\n",
                behaviour.name(),
                host.hash.0,
                host.params
            );
        }
        text += &format!("motion table      {} slots\n", info.slots);
        text += &format!(
            "control           {:.2} Hz ({} µs), watchdog {} ms, trials up to {} s, frames up to {} bytes\n",
            1e6 / f64::from(info.period_us.max(1)),
            info.period_us,
            info.watchdog_ms,
            info.max_trial_ms / 1000,
            info.max_frame
        );
        output::stdout(&text).context("cannot write to standard output")?;
        if !version_ok {
            bail!(
                "protocol version mismatch: the host speaks {PROTOCOL_VERSION}, the robot speaks {} \
                 (update the firmware or the host)",
                info.protocol
            );
        }
        if !mismatched.is_empty() {
            bail!(
                "parameter schema mismatch ({}): the firmware was built with another \
                 fuzzy-nostd; rebuild and flash it from this checkout",
                mismatched.join(", ")
            );
        }
        Ok(())
    }

    fn list(&mut self) -> Result<()> {
        let info = self.handshake()?;
        let slots = self.client.list()?;
        let mut text = format!("{:>4}  {:<9}  parameter-set hash\n", "slot", "behaviour");
        for slot in 0..info.slots {
            match slots.iter().find(|s| s.slot == slot) {
                Some(s) => {
                    text += &format!("{slot:>4}  {:<9}  {}\n", s.behaviour.name(), s.hash);
                }
                None => text += &format!("{slot:>4}  -\n"),
            }
        }
        output::stdout(&text).context("cannot write to standard output")
    }

    fn upload(&mut self, slot: u8, behaviour: Option<Behaviour>, file: &Path) -> Result<()> {
        let params = match behaviour {
            Some(behaviour) => ParamFile::read_as(behaviour, file)?,
            None => ParamFile::read(file)?,
        };
        let info = self.handshake()?;
        Self::check_slot(&info, slot)?;
        let start = Instant::now();
        let hash = self
            .client
            .upload(slot, params.behaviour(), params.values())
            .map_err(hint)?;
        eprintln!(
            "slot {slot}: {} parameters from {} uploaded, verified and committed \
             (hash {hash}, {:.1} ms)",
            params.behaviour().name(),
            file.display(),
            start.elapsed().as_secs_f64() * 1e3
        );
        Ok(())
    }

    fn download(&mut self, slot: u8) -> Result<()> {
        let info = self.handshake()?;
        Self::check_slot(&info, slot)?;
        let entry = self.client.download(slot).map_err(hint)?;
        let params = ParamFile::new(entry.behaviour(), entry.values().to_vec())?;
        output::stdout(&params.to_toml()).context("cannot write to standard output")
    }

    fn erase(&mut self, slot: u8) -> Result<()> {
        let info = self.handshake()?;
        Self::check_slot(&info, slot)?;
        self.client.erase(slot).map_err(hint)?;
        eprintln!("slot {slot} erased");
        Ok(())
    }

    fn run(&mut self, slot: u8, seconds: Option<f32>, json: bool) -> Result<()> {
        let info = self.handshake()?;
        Self::check_slot(&info, slot)?;
        let behaviour = self
            .client
            .list()?
            .iter()
            .find(|s| s.slot == slot)
            .map(|s| s.behaviour)
            .with_context(|| {
                format!("slot {slot} is empty: put a parameter set there with `gaitlab robot upload --slot {slot} FILE`")
            })?;
        let seconds = seconds.unwrap_or(Settings::default().trial_seconds(behaviour));
        let (planned, wire_seconds) = trial_length(seconds, &info)?;
        let period_s = f64::from(info.period_us.max(1)) * 1e-6;

        let bar = indicatif::ProgressBar::new(u64::from(planned));
        bar.set_style(
            indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} ticks {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(format!("{} from slot {slot}", behaviour.name()));
        let mut telemetry = 0u32;
        let start = Instant::now();
        let report = self.client.run(slot, wire_seconds, |t| {
            telemetry += 1;
            bar.set_position(u64::from(t.tick));
            bar.set_message(format!("accel {:+.2} {:+.2} m/s²", t.accel[0], t.accel[1]));
        });
        bar.finish_and_clear();
        let report = report.map_err(hint)?;
        let wall_s = start.elapsed().as_secs_f64();

        let text = if json {
            report_json(&report, behaviour, period_s, telemetry)
        } else {
            report_text(&report, behaviour, period_s, telemetry, wall_s)
        };
        output::stdout(&text).context("cannot write to standard output")
    }

    fn stop(&mut self) -> Result<()> {
        // No handshake: stopping must work even on a robot this host
        // would refuse for its version or schemas.
        let stopped = self.client.stop()?;
        let text = match stopped {
            Some(trial) => format!("stopped trial {trial}; the robot is in its safe pose\n"),
            None => "no trial was running; the robot is in its safe pose\n".to_owned(),
        };
        output::stdout(&text).context("cannot write to standard output")
    }
}

/// A trial of `seconds` on the robot of `info`, in whole control ticks (the
/// nearest number, at least one): that number, and the duration to ask for
/// so that the robot, which rounds a duration in ms up to whole ticks, runs
/// exactly that many.
pub(crate) fn trial_length(seconds: f32, info: &Info) -> Result<(u32, f32)> {
    let period_us = u64::from(info.period_us.max(1));
    let max_s = f64::from(info.max_trial_ms) / 1000.0;
    let ticks = (f64::from(seconds) * 1e6 / period_us as f64)
        .round()
        .max(1.0);
    if !(seconds > 0.0 && ticks * period_us as f64 <= f64::from(info.max_trial_ms) * 1000.0) {
        bail!("--seconds {seconds}: a trial on this robot lasts more than 0 and at most {max_s} s");
    }
    let ticks = ticks as u64;
    // The largest whole ms that is at most `ticks` periods: the robot's
    // ceil(ms / period) is then `ticks` (a period is longer than 1 ms), or,
    // for periods under 1 ms, as close as whole ms allow.
    let ms = (ticks * period_us / 1000).max(1);
    Ok((u32::try_from(ticks).unwrap_or(u32::MAX), ms as f32 / 1000.0))
}

/// Adds what to do to the robot's refusals that have an obvious remedy.
fn hint(error: onboard_protocol::Error) -> anyhow::Error {
    let remedy = match &error {
        onboard_protocol::Error::Refused {
            code: ErrorCode::SlotEmpty { slot },
            ..
        } => format!("put a parameter set there with `gaitlab robot upload --slot {slot} FILE`"),
        onboard_protocol::Error::Refused {
            code: ErrorCode::Busy { .. },
            ..
        } => "wait for it to end, or stop it with `gaitlab robot stop`".to_owned(),
        _ => return error.into(),
    };
    anyhow::anyhow!("{error}: {remedy}")
}

fn reply_name(reply: &Response) -> &'static str {
    use onboard_protocol::wire::Message;
    Response::name_of(reply.id())
}

fn end_name(end: TrialEnd) -> &'static str {
    match end {
        TrialEnd::Completed => "completed",
        TrialEnd::Fell => "fell",
        TrialEnd::Stopped => "stopped",
        TrialEnd::Watchdog => "watchdog",
    }
}

fn report_text(
    report: &TrialReport,
    behaviour: Behaviour,
    period_s: f64,
    telemetry: u32,
    wall_s: f64,
) -> String {
    let how = match report.end {
        TrialEnd::Completed => "completed",
        TrialEnd::Fell => "fell (the accelerometer saw the robot tilt over)",
        TrialEnd::Stopped => "stopped by a `stop` request",
        TrialEnd::Watchdog => "stopped by the robot's watchdog (heartbeats stopped)",
    };
    let mut text = format!(
        "trial {} from slot {} ({}): {how} after {} ticks ({:.2} s on the robot, {wall_s:.2} s here)\n",
        report.trial,
        report.slot,
        behaviour.name(),
        report.ticks,
        f64::from(report.ticks) * period_s,
    );
    match report.end_position {
        Some([x, y]) => {
            text += &format!(
                "end position (tracker): x_e {:.1} mm, y_e {:.1} mm\n",
                x * 1000.0,
                y * 1000.0
            );
        }
        None => text += "end position: unknown (the robot has no tracker)\n",
    }
    if let Some(fitness) = robot_fitness(behaviour, report.fallen(), report.end_position) {
        text += &format!("fitness x_e - |y_e|: {fitness:.1} mm\n");
    }
    let frames = if telemetry == 1 { "frame" } else { "frames" };
    text += &format!("telemetry: {telemetry} {frames}\n");
    text
}

fn report_json(
    report: &TrialReport,
    behaviour: Behaviour,
    period_s: f64,
    telemetry: u32,
) -> String {
    let [x_mm, y_mm] = match report.end_position {
        Some([x, y]) => [Some(f64::from(x) * 1000.0), Some(f64::from(y) * 1000.0)],
        None => [None, None],
    };
    let value = serde_json::json!({
        "trial": report.trial,
        "slot": report.slot,
        "behaviour": behaviour.name(),
        "ticks": report.ticks,
        "seconds": f64::from(report.ticks) * period_s,
        "end": end_name(report.end),
        "fell": report.fallen(),
        "x_mm": x_mm,
        "y_mm": y_mm,
        "fitness": robot_fitness(behaviour, report.fallen(), report.end_position),
        "telemetry": telemetry,
    });
    format!("{value}\n")
}

/// The emulated robot's firmware version: this gaitlab's version.
fn firmware_version() -> FirmwareVersion {
    let part = |s: &str| s.parse().unwrap_or(0);
    FirmwareVersion {
        major: part(env!("CARGO_PKG_VERSION_MAJOR")),
        minor: part(env!("CARGO_PKG_VERSION_MINOR")),
        patch: part(env!("CARGO_PKG_VERSION_PATCH")),
    }
}

/// A symbolic link that is removed when dropped.
struct Link(PathBuf);

impl Link {
    fn create(link: &Path, target: &str) -> Result<Link> {
        // A link left by an emulator that was killed is replaced; anything
        // else at that path is not ours to remove.
        if let Ok(meta) = std::fs::symlink_metadata(link) {
            if !meta.file_type().is_symlink() {
                bail!(
                    "cannot link `{}` to the pseudo-terminal: something that is not a \
                     symbolic link is there; choose another --link path",
                    link.display()
                );
            }
            std::fs::remove_file(link)
                .with_context(|| format!("cannot replace the old link `{}`", link.display()))?;
        }
        symlink(target, link).with_context(|| {
            format!(
                "cannot create the link `{}` to the pseudo-terminal",
                link.display()
            )
        })?;
        Ok(Link(link.to_owned()))
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[cfg(unix)]
fn symlink(target: &str, link: &Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(target, link)
}

#[cfg(not(unix))]
fn symlink(_target: &str, _link: &Path) -> std::io::Result<()> {
    Err(std::io::Error::other(
        "symbolic links are only made on Unix",
    ))
}

/// Whether the end of standard input should stop the emulator: when it is a
/// terminal (Ctrl-D) or a pipe (the parent process went away); not when it
/// is `/dev/null` or a file (a job started in the background).
fn stdin_can_close() -> bool {
    if std::io::stdin().is_terminal() {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        std::fs::metadata("/dev/stdin").is_ok_and(|m| m.file_type().is_fifo())
    }
    #[cfg(not(unix))]
    false
}

/// Runs `gaitlab robot emulate`.
fn emulate(args: &EmulateArgs) -> Result<()> {
    let environment = Environment::named(&args.profile)?;
    let simulator = Simulator::robovie_m()?;
    let mut body = SimulatedBody::new(simulator, environment, args.seed);
    let config = HandlerConfig {
        firmware: firmware_version(),
        period_us: body.period_us(),
        ..HandlerConfig::DEFAULT
    };
    let mut handler: Handler<DEFAULT_SLOTS> = Handler::new(config);

    // The robot's end is the master; hosts open the slave by its path. The
    // slave stays open here too: with no slave open, reading the master
    // fails, and the emulator would end when the last host closes the port.
    let (mut robot_end, host_end) =
        TTYPort::pair().context("cannot open a pseudo-terminal pair for the emulated robot")?;
    let path = host_end.name().context("the pseudo-terminal has no path")?;
    robot_end
        .set_timeout(Duration::from_millis(2))
        .context("cannot set the pseudo-terminal's timeout")?;
    let _link = args
        .link
        .as_deref()
        .map(|link| Link::create(link, &path))
        .transpose()?;

    let running = Arc::new(AtomicBool::new(true));
    {
        let running = running.clone();
        ctrlc::set_handler(move || running.store(false, Ordering::Relaxed))
            .context("cannot install the Ctrl-C handler")?;
    }
    if stdin_can_close() {
        let running = running.clone();
        std::thread::spawn(move || {
            let mut sink = [0u8; 256];
            let mut stdin = std::io::stdin();
            while matches!(stdin.read(&mut sink), Ok(n) if n > 0) {}
            running.store(false, Ordering::Relaxed);
        });
    }

    output::stdout(&format!("{path}\n")).context("cannot write to standard output")?;
    eprintln!(
        "emulated robot on {path}{}: {} slots, {} body at {:.0} Hz{}, first seed {}; Ctrl-C to stop",
        args.link
            .as_ref()
            .map_or(String::new(), |l| format!(" (linked from {})", l.display())),
        DEFAULT_SLOTS,
        body.environment().name,
        1e6 / f64::from(config.period_us),
        if args.fast { " (trials run fast)" } else { "" },
        args.seed
    );

    let mut was_running = false;
    let pace = if args.fast {
        Pace::Fast
    } else {
        Pace::RealTime
    };
    onboard_protocol::host::serve_paced(
        &mut robot_end,
        &mut handler,
        &mut body,
        pace,
        |body, targets| {
            let trial = body.trial();
            if let (Some((behaviour, seed)), false) = (trial, was_running) {
                eprintln!("trial: {} (seed {seed}) started", behaviour.name());
            }
            was_running = trial.is_some();
            body.apply(targets);
            for trial in body.take_finished() {
                eprintln!("{}", finished_line(&trial));
            }
        },
        || running.load(Ordering::Relaxed),
    )
    .context("the emulated robot's link failed")?;
    drop(host_end);
    eprintln!("emulated robot stopped");
    Ok(())
}

/// One line about a trial the emulated robot ran, as the simulation measured it.
fn finished_line(trial: &crate::emulated::Finished) -> String {
    let result = &trial.result;
    let fall = match result.fell_at_s {
        Some(t) => format!(", fell at {t:.2} s"),
        None => String::new(),
    };
    format!(
        "trial: {} (seed {}): {} ticks, {:.2} s simulated{fall}; x_e {:.1} mm, y_e {:.1} mm",
        result.behaviour.name(),
        trial.seed,
        trial.ticks,
        result.duration_s,
        result.x_mm,
        result.y_mm
    )
}

#[cfg(test)]
mod tests {
    use onboard_protocol::Hash64;

    use super::*;

    fn info(period_us: u32) -> Info {
        let schema = |behaviour| SchemaInfo {
            behaviour,
            hash: Hash64(0),
            params: 0,
        };
        Info {
            protocol: PROTOCOL_VERSION,
            firmware: firmware_version(),
            schemas: [schema(Behaviour::Walk), schema(Behaviour::Kick)],
            slots: 8,
            max_frame: 256,
            period_us,
            watchdog_ms: 1000,
            max_trial_ms: 120_000,
        }
    }

    /// The robot's own rounding (ms up to whole ticks) of the duration
    /// asked for gives exactly the planned ticks.
    #[test]
    fn trials_last_whole_ticks() {
        for period_us in [13_333, 10_000, 20_000, 1_000, 4_167] {
            let info = info(period_us);
            for seconds in [0.2f32, 1.0, 2.0, 10.0, 20.0, 119.9] {
                let (ticks, wire) = trial_length(seconds, &info).unwrap();
                let expected = (f64::from(seconds) * 1e6 / f64::from(period_us)).round();
                assert_eq!(f64::from(ticks), expected, "{seconds} s at {period_us} µs");
                let ms = (wire * 1000.0).round() as u64;
                let robot = (ms * 1000).div_ceil(u64::from(period_us));
                assert_eq!(robot, u64::from(ticks), "{seconds} s at {period_us} µs");
            }
        }
        assert_eq!(trial_length(2.0, &info(13_333)).unwrap().0, 150);
        assert!(trial_length(0.0, &info(13_333)).is_err());
        assert!(trial_length(-1.0, &info(13_333)).is_err());
        assert!(trial_length(f32::NAN, &info(13_333)).is_err());
        assert!(trial_length(121.0, &info(13_333)).is_err());
        assert_eq!(trial_length(0.001, &info(13_333)).unwrap().0, 1);
    }
}
