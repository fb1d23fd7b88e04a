//! `cargo xtask qemu ELF`, the runner of `cargo run` in `firmware/`: the
//! firmware in QEMU's `mps2-an386` with UART0 on a pseudo-terminal (QEMU
//! prints its path: `char device redirected to /dev/pts/N`) and its defmt
//! log decoded, line by line, as it arrives.
//!
//! QEMU writes that pty notice to its standard output, the same stream as
//! the semihosting output, before the firmware starts: lines that begin
//! with [`PTY_NOTICE`] are passed on as text, everything after them is
//! defmt frames.

use std::io::{Read, Write};
use std::path::Path;
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};

use super::QEMU;
use super::log::LogTable;

/// How QEMU's notice of `-serial pty` begins.
const PTY_NOTICE: &[u8] = b"char device redirected";

/// Runs the firmware `elf` until QEMU exits (a semihosting exit, or
/// Ctrl-C); fails if it exits with a failure (a panic exits with 1).
pub fn run(elf: &Path) -> Result<()> {
    let table = LogTable::read(elf)?;
    let mut child = Command::new(QEMU)
        .args(["-cpu", "cortex-m4", "-machine", "mps2-an386"])
        .args(["-display", "none", "-monitor", "none", "-serial", "pty"])
        .args(["-semihosting-config", "enable=on,target=native"])
        .arg("-kernel")
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .with_context(|| format!("could not start {QEMU} (see firmware/README.md)"))?;
    let mut frames = child.stdout.take().context("no stdout pipe")?;
    let mut decoder = table.decoder();
    let mut buffer = [0u8; 4096];
    let mut text = String::new();
    let mut out = std::io::stdout();
    // QEMU's output before the first frame, while it may be a notice.
    let mut head = Some(Vec::new());
    loop {
        let n = frames.read(&mut buffer).context("reading QEMU's output")?;
        if n == 0 {
            break;
        }
        match head.as_mut() {
            Some(bytes) => {
                bytes.extend_from_slice(&buffer[..n]);
                if let Some(rest) = notices(bytes, &mut text) {
                    decoder.feed(&rest, &mut text);
                    head = None;
                }
            }
            None => decoder.feed(&buffer[..n], &mut text),
        }
        out.write_all(text.as_bytes())?;
        out.flush()?;
        text.clear();
    }
    let status = child.wait()?;
    if !status.success() {
        bail!("{QEMU} exited with {status}");
    }
    Ok(())
}

/// Moves the whole notice lines at the start of `head` to `text`; the bytes
/// after them once they cannot be the start of a notice (the first frame),
/// `None` while they still may be.
fn notices(head: &mut Vec<u8>, text: &mut String) -> Option<Vec<u8>> {
    while head.starts_with(PTY_NOTICE) {
        let end = head.iter().position(|&b| b == b'\n')?;
        text.push_str(&String::from_utf8_lossy(&head[..=end]));
        head.drain(..=end);
    }
    if PTY_NOTICE.starts_with(head) {
        return None;
    }
    Some(std::mem::take(head))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The notice is text; what follows it is left for the decoder.
    #[test]
    fn notices_are_text_and_frames_are_left() {
        let mut text = String::new();
        let mut head = b"char device redi".to_vec();
        assert_eq!(notices(&mut head, &mut text), None);
        head.extend_from_slice(b"rected to /dev/pts/3 (label serial0)\n");
        assert_eq!(notices(&mut head, &mut text), None);
        head.extend_from_slice(&[1, 2, 0]);
        assert_eq!(notices(&mut head, &mut text), Some(vec![1, 2, 0]));
        assert_eq!(
            text,
            "char device redirected to /dev/pts/3 (label serial0)\n"
        );
    }
}
