//! Writing a command's text output.

use std::io::{self, Write};

/// Writes `text` to standard output. A closed pipe (`gaitlab ... | head`) is
/// not an error: the reader has what it wanted.
pub fn stdout(text: &str) -> io::Result<()> {
    let mut out = io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(error) if error.kind() == io::ErrorKind::BrokenPipe => Ok(()),
        result => result,
    }
}
