//! The robot firmware's log: defmt frames (rzCOBS-encoded, `0x00` between
//! frames) that `defmt-semihosting` writes to semihosting's standard output,
//! which QEMU passes on to its own, byte for byte. They are decoded here with
//! the format strings of the firmware ELF's `.defmt` section (the
//! `defmt-decoder` crate: nothing else to install), one line per frame,
//! `LEVEL message` as defmt's own tools print them.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result, anyhow};
use defmt_decoder::{DecodeError, StreamDecoder, Table};

/// The levels a decoded line may start with ([`message`] drops them).
const LEVELS: [&str; 5] = ["TRACE", "DEBUG", "INFO", "WARN", "ERROR"];

/// The log format of one firmware build: its ELF's defmt table.
pub struct LogTable {
    table: Table,
}

impl LogTable {
    /// Reads the defmt table of the firmware ELF `elf`.
    pub fn read(elf: &Path) -> Result<Self> {
        let bytes =
            std::fs::read(elf).with_context(|| format!("could not read {}", elf.display()))?;
        Self::parse(&bytes).with_context(|| format!("the defmt table of {}", elf.display()))
    }

    /// The defmt table of the ELF file `elf`.
    pub fn parse(elf: &[u8]) -> Result<Self> {
        let table = Table::parse(elf).map_err(|e| anyhow!("{e:#}"))?.context(
            "the ELF has no .defmt section (a firmware that does not log through defmt)",
        )?;
        Ok(LogTable { table })
    }

    /// A decoder for one run's output, fed as it arrives.
    pub fn decoder(&self) -> LogDecoder<'_> {
        LogDecoder {
            stream: self.table.new_stream_decoder(),
        }
    }

    /// The text of every whole frame in `bytes` (a run's output from its
    /// start): see [`LogDecoder::feed`].
    pub fn decode(&self, bytes: &[u8]) -> String {
        let mut text = String::new();
        self.decoder().feed(bytes, &mut text);
        text
    }
}

/// Decodes one run's output in pieces, as QEMU writes it.
pub struct LogDecoder<'t> {
    stream: Box<dyn StreamDecoder + Send + Sync + 't>,
}

impl LogDecoder<'_> {
    /// Takes the next `bytes` of the output and appends a line to `text` for
    /// every frame they complete. A frame the table cannot decode (output
    /// from another build, or damaged) becomes a line saying so; the frame
    /// after it decodes again.
    pub fn feed(&mut self, bytes: &[u8], text: &mut String) {
        self.stream.received(bytes);
        loop {
            match self.stream.decode() {
                Ok(frame) => {
                    let _ = writeln!(text, "{}", frame.display(false));
                }
                Err(DecodeError::UnexpectedEof) => break,
                Err(DecodeError::Malformed) => {
                    text.push_str("(a defmt frame this firmware's table cannot decode)\n");
                }
            }
        }
    }
}

/// A decoded line without its level: `INFO table: ...` is `table: ...`.
pub fn message(line: &str) -> &str {
    line.split_once(' ')
        .filter(|(level, _)| LEVELS.contains(level))
        .map_or(line, |(_, message)| message)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The level goes, the message stays; a line without a level is kept.
    #[test]
    fn message_drops_the_level() {
        assert_eq!(message("INFO table: restored 2"), "table: restored 2");
        assert_eq!(message("WARN table: slot 1"), "table: slot 1");
        assert_eq!(message("table: x"), "table: x");
        assert_eq!(message("INFORMED x"), "INFORMED x");
    }

    /// An ELF without a defmt table is refused with the reason.
    #[test]
    fn a_file_that_is_no_elf_is_refused() {
        assert!(LogTable::parse(b"not an ELF").is_err());
    }
}
