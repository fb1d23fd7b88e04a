//! `gaitlab render TRACE.csv [--out FILE.gif] [--filmstrip FILE.png]
//! [--compare OTHER.csv]`: a recorded trial (from `gaitlab trial --trace`,
//! also with `--hil` against the firmware or `gaitlab robot emulate`)
//! replayed as an animated GIF and/or a PNG filmstrip; with `--compare`, a
//! second trace drawn over it, translucent (a real trial beside its
//! simulation). `gaitlab trial --render/--filmstrip` writes the same files
//! straight from a trial.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use gaitlab_render::{Animation, Options, Replay};
use gaitlab_sim::{Settings, Simulator, Trace};

/// Arguments of `gaitlab render`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The trace to replay (CSV, as `gaitlab trial --trace` writes it).
    #[arg(value_name = "TRACE.csv")]
    pub trace: PathBuf,
    /// Where to write the animated GIF; without it and without
    /// `--filmstrip`, next to the trace with the extension `.gif`.
    #[arg(long, value_name = "FILE.gif")]
    pub out: Option<PathBuf>,
    /// Where to write a PNG of evenly spaced moments of the trial.
    #[arg(long, value_name = "FILE.png")]
    pub filmstrip: Option<PathBuf>,
    /// A second trace drawn translucent over the first, at the same times
    /// (for example a real or reality-profile trial beside the nominal one).
    #[arg(long, value_name = "OTHER.csv")]
    pub compare: Option<PathBuf>,
}

/// Runs `gaitlab render`.
pub fn run(args: &Args) -> Result<()> {
    let simulator = Simulator::robovie_m()?;
    let settings = simulator.settings();
    let model = simulator.model();
    let main = Replay::new(model, Trace::read_csv_file(&args.trace)?, &settings)
        .with_context(|| format!("replaying {}", args.trace.display()))?;
    let other = match &args.compare {
        Some(path) => Some(
            Replay::new(model, Trace::read_csv_file(path)?, &settings)
                .with_context(|| format!("replaying {}", path.display()))?,
        ),
        None => None,
    };
    let out = match (&args.out, &args.filmstrip) {
        (None, None) => Some(args.trace.with_extension("gif")),
        (out, _) => out.clone(),
    };
    write(
        &main,
        other.as_ref(),
        out.as_deref(),
        args.filmstrip.as_deref(),
    )
}

/// Replays `trace` of a trial with `settings` into the files asked for.
pub fn write_trace(
    simulator: &Simulator,
    settings: &Settings,
    trace: Trace,
    gif: Option<&Path>,
    filmstrip: Option<&Path>,
) -> Result<()> {
    let replay = Replay::new(simulator.model(), trace, settings)?;
    write(&replay, None, gif, filmstrip)
}

/// Writes the GIF and the filmstrip asked for, with the default options.
fn write(
    main: &Replay,
    other: Option<&Replay>,
    gif: Option<&Path>,
    filmstrip: Option<&Path>,
) -> Result<()> {
    let animation = Animation::new(main, other, &Options::default())?;
    if let Some(path) = gif {
        let bytes = gaitlab_render::gif(&animation)?;
        std::fs::write(path, bytes)
            .with_context(|| format!("cannot write the animation `{}`", path.display()))?;
    }
    if let Some(path) = filmstrip {
        let bytes = gaitlab_render::filmstrip(&animation)?;
        std::fs::write(path, bytes)
            .with_context(|| format!("cannot write the filmstrip `{}`", path.display()))?;
    }
    Ok(())
}
