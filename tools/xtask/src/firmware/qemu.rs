//! QEMU: installing it ([`ensure_qemu`]), running a golden or bench binary
//! in `mps2-an386` ([`run`]), and the robot firmware on a socket
//! ([`QemuRobot`]).

use std::io::{ErrorKind, Read};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};

use super::{QEMU, log};

/// What installs QEMU on Debian and Ubuntu (CI's machines and ours).
const QEMU_INSTALL: &str = "apt-get update && apt-get install -y qemu-system-arm";

/// The longest a golden run in QEMU may take (it takes about 3 s).
const QEMU_TIMEOUT: Duration = Duration::from_secs(300);

/// The robot firmware running in QEMU with UART0 on a Unix socket and
/// QEMU's QMP (its machine protocol, JSON lines) on another, for resets;
/// its defmt log (QEMU's standard output) and QEMU's own messages (its
/// standard error) in files apart, so that no text gets between frames.
pub(super) struct QemuRobot {
    child: std::process::Child,
    pub(super) stream: UnixStream,
    dir: PathBuf,
    table: log::LogTable,
    /// The QMP connection, opened on the first [`QemuRobot::reset`].
    qmp: Option<std::io::BufReader<UnixStream>>,
}

impl QemuRobot {
    /// Starts `elf` and connects to its UART (waiting up to 10 s).
    pub(super) fn start(elf: &Path) -> Result<Self> {
        Self::start_with(elf, "", &[])
    }

    /// [`QemuRobot::start`] with more QEMU arguments; `name` tells its
    /// temporary folder from another run's in the same process.
    pub(super) fn start_with(elf: &Path, name: &str, args: &[String]) -> Result<Self> {
        Self::start_on(elf, MPS2_AN386, name, args)
    }

    /// [`QemuRobot::start_with`] on another QEMU machine (`machine`: its
    /// `-machine` and `-cpu` arguments); its first serial port is the link.
    pub(super) fn start_on(
        elf: &Path,
        machine: &[&str],
        name: &str,
        args: &[String],
    ) -> Result<Self> {
        let dir =
            std::env::temp_dir().join(format!("gaitlab-firmware-{}{name}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let table = log::LogTable::read(elf)?;
        let socket = dir.join("uart0.sock");
        let qmp = dir.join("qmp.sock");
        let _ = std::fs::remove_file(&socket);
        let _ = std::fs::remove_file(&qmp);
        let defmt = std::fs::File::create(dir.join(DEFMT_FILE))?;
        let messages = std::fs::File::create(dir.join(QEMU_FILE))?;
        let chardev = format!(
            "socket,id=uart0,path={},server=on,wait=off",
            socket.display()
        );
        let mut child = Command::new(QEMU)
            .args(machine)
            .args(["-display", "none", "-monitor", "none"])
            .args(["-chardev", &chardev, "-serial", "chardev:uart0"])
            .arg("-qmp")
            .arg(format!("unix:{},server=on,wait=off", qmp.display()))
            .args(["-semihosting-config", "enable=on,target=native"])
            .args(args)
            .arg("-kernel")
            .arg(elf)
            .stdin(Stdio::null())
            .stdout(defmt)
            .stderr(messages)
            .spawn()
            .with_context(|| format!("could not start {QEMU}"))?;
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            match UnixStream::connect(&socket) {
                Ok(stream) => {
                    return Ok(QemuRobot {
                        child,
                        stream,
                        dir,
                        table,
                        qmp: None,
                    });
                }
                Err(_) if Instant::now() < deadline && child.try_wait()?.is_none() => {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    let log = logged(&table, &dir);
                    let _ = std::fs::remove_dir_all(&dir);
                    bail!(
                        "could not connect to the firmware's UART at {}: {e}\n{log}",
                        socket.display()
                    );
                }
            }
        }
    }

    /// What the firmware logged so far, decoded, and what QEMU said.
    pub(super) fn log(&self) -> String {
        logged(&self.table, &self.dir)
    }

    /// Resets the whole machine (QMP `system_reset`, as the reset button
    /// would): the firmware starts again from its reset vector, RAM keeps
    /// what it held. Returns once QEMU acknowledged it.
    pub(super) fn reset(&mut self) -> Result<()> {
        use std::io::Write;
        if self.qmp.is_none() {
            let stream = UnixStream::connect(self.dir.join("qmp.sock"))
                .context("could not connect to QEMU's QMP socket")?;
            stream.set_read_timeout(Some(Duration::from_secs(10)))?;
            let mut qmp = std::io::BufReader::new(stream);
            // The greeting, then capability negotiation.
            qmp_reply(&mut qmp)?;
            qmp.get_mut()
                .write_all(b"{\"execute\": \"qmp_capabilities\"}\n")?;
            qmp_reply(&mut qmp)?;
            self.qmp = Some(qmp);
        }
        let Some(qmp) = self.qmp.as_mut() else {
            bail!("no QMP connection");
        };
        qmp.get_mut()
            .write_all(b"{\"execute\": \"system_reset\"}\n")?;
        let reply = qmp_reply(qmp)?;
        if !reply.contains("\"return\"") {
            bail!("QEMU refused system_reset: {reply}");
        }
        Ok(())
    }

    /// Stops QEMU and returns what the firmware logged.
    pub(super) fn stop(mut self) -> String {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let log = self.log();
        let _ = std::fs::remove_dir_all(&self.dir);
        log
    }
}

/// QEMU's machine for the robot firmware and the golden and bench binaries.
const MPS2_AN386: &[&str] = &["-cpu", "cortex-m4", "-machine", "mps2-an386"];

/// The file in a [`QemuRobot`]'s folder that takes QEMU's standard output:
/// the firmware's defmt frames.
const DEFMT_FILE: &str = "defmt.bin";

/// The file that takes QEMU's standard error: its own messages.
const QEMU_FILE: &str = "qemu.log";

/// The firmware's log in `dir` so far, decoded with `table`, then QEMU's
/// messages if it had any.
fn logged(table: &log::LogTable, dir: &Path) -> String {
    let frames = std::fs::read(dir.join(DEFMT_FILE)).unwrap_or_default();
    let mut text = table.decode(&frames);
    let messages = std::fs::read_to_string(dir.join(QEMU_FILE)).unwrap_or_default();
    if !messages.trim().is_empty() {
        text += &format!("(QEMU) {}\n", messages.trim_end());
    }
    text
}

/// The next QMP line that is not an event (greeting, return or error).
fn qmp_reply(qmp: &mut std::io::BufReader<UnixStream>) -> Result<String> {
    use std::io::BufRead;
    loop {
        let mut line = String::new();
        if qmp
            .read_line(&mut line)
            .context("reading QEMU's QMP socket")?
            == 0
        {
            bail!("QEMU closed its QMP socket");
        }
        if !line.contains("\"event\"") {
            return Ok(line);
        }
    }
}

/// Makes sure `qemu-system-arm` runs: installs it with apt-get when it is
/// missing and this is root on a machine with apt-get; otherwise fails with
/// the command to run.
pub fn ensure_qemu() -> Result<()> {
    if let Some(version) = qemu_version()? {
        println!("    {version}");
        return Ok(());
    }
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    let apt = Command::new("apt-get").arg("--version").output().is_ok();
    if !(root && apt) {
        bail!(
            "`{QEMU}` is not installed (the firmware checks run the robot's firmware in QEMU); \
             on Debian or Ubuntu install it with: sudo sh -c '{QEMU_INSTALL}'"
        );
    }
    println!("    {QEMU} is missing: running `{QEMU_INSTALL}`");
    let status = Command::new("sh")
        .args(["-c", QEMU_INSTALL])
        .env("DEBIAN_FRONTEND", "noninteractive")
        .stdin(Stdio::null())
        .status()
        .map_err(|e| anyhow!("could not run `{QEMU_INSTALL}` ({e}); run it yourself"))?;
    if !status.success() {
        bail!("`{QEMU_INSTALL}` failed ({status}); run it yourself");
    }
    match qemu_version()? {
        Some(version) => {
            println!("    installed {version}");
            Ok(())
        }
        None => bail!("`{QEMU}` is still missing after `{QEMU_INSTALL}`"),
    }
}

/// The first line of `qemu-system-arm --version`; `None` if it is not
/// installed.
fn qemu_version() -> Result<Option<String>> {
    match Command::new(QEMU).arg("--version").output() {
        Ok(output) if output.status.success() => Ok(Some(
            String::from_utf8_lossy(&output.stdout)
                .lines()
                .next()
                .unwrap_or(QEMU)
                .to_string(),
        )),
        Ok(output) => bail!("`{QEMU} --version` failed ({})", output.status),
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).context(format!("could not run `{QEMU}`")),
    }
}

/// Runs `elf` in QEMU's mps2-an386 with semihosting arguments `args` (and
/// one instruction per virtual nanosecond with `icount`); returns what it
/// printed. Fails on a non-zero exit (a firmware panic exits with 1) or
/// after [`QEMU_TIMEOUT`].
pub(super) fn run(elf: &Path, args: &[&str], icount: bool) -> Result<String> {
    let mut semihosting = String::from("enable=on,target=native");
    for arg in args {
        // QEMU's option syntax doubles a comma inside a value.
        semihosting += &format!(",arg={}", arg.replace(',', ",,"));
    }
    let mut command = Command::new(QEMU);
    command.args(["-cpu", "cortex-m4", "-machine", "mps2-an386"]);
    command.args(["-display", "none", "-monitor", "none", "-serial", "none"]);
    if icount {
        command.args(["-icount", "shift=0"]);
    }
    command
        .args(["-semihosting-config", &semihosting])
        .arg("-kernel")
        .arg(elf);
    let shown = format!(
        "{QEMU} ... -semihosting-config {semihosting} -kernel {}",
        elf.display()
    );
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("could not start `{shown}`"))?;
    let mut stdout = child.stdout.take().context("no stdout pipe")?;
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        stdout.read_to_string(&mut text).map(|_| text)
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if start.elapsed() > QEMU_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            bail!(
                "`{shown}` did not finish within {}s",
                QEMU_TIMEOUT.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let text = reader
        .join()
        .map_err(|_| anyhow!("the reader of QEMU's output panicked"))??;
    if !status.success() {
        let mut stderr = String::new();
        if let Some(mut pipe) = child.stderr.take() {
            let _ = pipe.read_to_string(&mut stderr);
        }
        let tail: Vec<&str> = text.lines().rev().take(5).collect();
        bail!(
            "`{shown}` failed ({status}); last output:\n{}\n{}",
            tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
            stderr.trim_end()
        );
    }
    Ok(text)
}
