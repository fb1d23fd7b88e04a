//! `cargo xtask bench sim --vs-mujoco`: the MuJoCo side of the comparison.
//!
//! MuJoCo (PyPI `mujoco`) is found in (or installed into) a virtual
//! environment under `target/` ([`VENV`]), as `cargo xtask fuzzylite` does
//! for pyfuzzylite; after the one install the comparison runs offline. The
//! mirror of the robot and the replay are `tools/xtask/mujoco/mirror.py`,
//! which the sim bench runs with this venv's Python (`-- --vs-mujoco PYTHON`).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Result;

/// The MuJoCo release the comparison runs on (numpy comes with it).
pub const MUJOCO: &str = "mujoco==4.1.0";

/// The virtual environment, relative to the workspace root (rebuildable:
/// delete it and the next run installs again).
pub const VENV: &str = "target/mujoco-venv";

/// The Python of [`VENV`], installing MuJoCo into it if needed.
pub fn python(root: &Path) -> Result<PathBuf> {
    let venv = root.join(VENV);
    let python = venv.join("bin").join("python");
    if imports_mujoco(&python) {
        return Ok(python);
    }
    crate::install_venv(root, VENV, MUJOCO, "the MuJoCo comparison")?;
    if !imports_mujoco(&python) {
        anyhow::bail!("{MUJOCO} is installed in {VENV} but `import mujoco` fails");
    }
    Ok(python)
}

/// Whether `python` imports MuJoCo's `rollout` module.
fn imports_mujoco(python: &Path) -> bool {
    Command::new(python)
        .args(["-c", "import mujoco, mujoco.rollout, numpy"])
        .output()
        .is_ok_and(|output| output.status.success())
}
