//! A run's folder on disk ([`RunFolder`]): created empty, opened to resume,
//! and written to only by files that are new or have the same bytes.

use std::path::{Path, PathBuf};

use super::{RunConfig, files};
use crate::HostError;
use crate::journal::Journal;

/// A run folder.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// Creates the folder of a new run (refusing one that holds anything)
    /// with its `config.toml` and an empty journal.
    pub fn create(dir: &Path, config: &RunConfig) -> Result<(RunFolder, Journal), HostError> {
        if dir.exists() {
            let mut entries = std::fs::read_dir(dir).map_err(io("read run folder", dir))?;
            if entries.next().is_some() {
                return Err(HostError::RunFolder {
                    dir: dir.to_owned(),
                    message: "is not empty; nothing in it is overwritten: give a new folder \
                              with --out, or continue the run in it with --resume"
                        .to_owned(),
                });
            }
        }
        std::fs::create_dir_all(dir).map_err(io("create run folder", dir))?;
        let folder = RunFolder {
            dir: dir.to_owned(),
        };
        folder.write_new(files::CONFIG, config.to_toml().as_bytes())?;
        let journal = Journal::create(&folder.path(files::JOURNAL))?;
        Ok((folder, journal))
    }

    /// Opens an existing run folder: its recorded configuration.
    pub fn open(dir: &Path) -> Result<(RunFolder, RunConfig), HostError> {
        let config_path = dir.join(files::CONFIG);
        if !config_path.is_file() {
            return Err(HostError::RunFolder {
                dir: dir.to_owned(),
                message: format!(
                    "is not a gaitlab learn run folder (it has no {})",
                    files::CONFIG
                ),
            });
        }
        let text = std::fs::read_to_string(&config_path)
            .map_err(io("read run configuration", &config_path))?;
        let config = RunConfig::parse_recorded(&text, &config_path.display().to_string())?;
        Ok((
            RunFolder {
                dir: dir.to_owned(),
            },
            config,
        ))
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// A file of the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Whether the run finished (its summary exists).
    pub fn is_finished(&self) -> bool {
        self.path(files::SUMMARY).exists()
    }

    /// Writes `name` unless it exists: through a `.partial-NAME` file and a
    /// rename, so that a kill never leaves half a file under its name. A
    /// file already there with the same bytes is kept (a resumed run
    /// writing what the killed one had written); with other bytes it is
    /// refused, never overwritten.
    pub fn write_new(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, HostError> {
        let path = self.path(name);
        if path.exists() {
            let old = std::fs::read(&path).map_err(io("read run file", &path))?;
            if old == bytes {
                return Ok(path);
            }
            return Err(HostError::RunFolder {
                dir: self.dir.clone(),
                message: format!("already has a different `{name}`, which is not overwritten"),
            });
        }
        let partial = self.path(&format!(".partial-{name}"));
        std::fs::write(&partial, bytes).map_err(io("write run file", &partial))?;
        std::fs::rename(&partial, &path).map_err(io("write run file", &path))?;
        Ok(path)
    }
}

/// The error of an I/O `action` on `path`, for `map_err`.
fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> HostError {
    let path = path.to_owned();
    move |source| HostError::Io {
        action,
        path,
        source,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::choice::Choice;
    use crate::correction::Noise;
    use crate::interleave::{BestFrom, RepeatRule};
    use crate::search::Search;
    use fuzzy_nostd::Behaviour;

    #[test]
    fn run_folders_never_overwrite() {
        let dir = std::env::temp_dir().join(format!("gaitlab-run-folder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let config = RunConfig::default().for_behaviour(Behaviour::Walk).unwrap();
        let (folder, journal) = RunFolder::create(&dir, &config).unwrap();
        drop(journal);
        let error = RunFolder::create(&dir, &config).unwrap_err().to_string();
        assert!(error.contains("not empty"), "{error}");
        folder.write_new("a.txt", b"one").unwrap();
        folder.write_new("a.txt", b"one").unwrap(); // the same bytes: kept
        let error = folder.write_new("a.txt", b"two").unwrap_err().to_string();
        assert!(error.contains("`a.txt`"), "{error}");
        assert_eq!(std::fs::read(dir.join("a.txt")).unwrap(), b"one");
        let (_, recorded) = RunFolder::open(&dir).unwrap();
        assert_eq!(recorded, config);
        assert_eq!(recorded.remeasure, 5);
        assert!(!folder.is_finished());
        // The folder's config.toml as a gaitlab before `keys` wrote it: the
        // configuration it resumes with.
        let path = dir.join(files::CONFIG);
        let open_without = |keys: &[&str]| {
            let text = std::fs::read_to_string(&path).unwrap();
            let old: String = text
                .lines()
                .filter(|l| !keys.iter().any(|k| l.starts_with(k)))
                .map(|l| format!("{l}\n"))
                .collect();
            std::fs::write(&path, old).unwrap();
            RunFolder::open(&dir).unwrap().1
        };
        // Made before runs re-measured their result: resumed as it was
        // made, without the fresh trials.
        let recorded = open_without(&["remeasure"]);
        assert_eq!(recorded.remeasure, 0);
        assert_eq!((recorded.distinct_radius, recorded.repeats()), (0.08, 4));
        let choices = |c: &RunConfig| {
            (
                BestFrom::from_name(&c.best_from),
                RepeatRule::from_name(&c.repeat_rule),
            )
        };
        assert_eq!(
            choices(&recorded),
            (Some(BestFrom::LowerBound), Some(RepeatRule::Leader))
        );
        // Made when the measured gaits competed by their smoothed mean: it
        // says so, and resumes so.
        let text = std::fs::read_to_string(&path).unwrap();
        let smoothed = text.replace(
            "\nbest_from = \"measured-lower-bound\"\n",
            "\nbest_from = \"measured\"\n",
        );
        assert_ne!(smoothed, text);
        std::fs::write(&path, smoothed).unwrap();
        let recorded = RunFolder::open(&dir).unwrap().1;
        assert_eq!(choices(&recorded).0, Some(BestFrom::Measured));
        // Made before the result was taken from the measured gaits and the
        // repeats raced: Table I's result, the repeats by their ranking.
        let recorded = open_without(&["best_from", "repeat_rule"]);
        assert_eq!(
            choices(&recorded),
            (Some(BestFrom::Population), Some(RepeatRule::Ranking))
        );
        // Made before distinct picks, repeats and the noise estimate:
        // Table I's picks, measurements taken as exact.
        let recorded = open_without(&["distinct_radius", "repeat_share", "noise"]);
        assert_eq!((recorded.distinct_radius, recorded.repeats()), (0.0, 0));
        assert_eq!(recorded.noise.noise(), Some(Noise::Ignored));
        // Made before `measure`: its robot's own report, as then, and the
        // same configuration as a run asking for the default.
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\nmeasure = \"robot\"\n"), "{text}");
        let without = open_without(&["measure"]);
        assert_eq!(without.measure, "robot");
        assert_eq!(without, recorded);
        // Made before `search` (and so before the keys that move CMA-ES's
        // mean and step): bred by the paper's GA, as then (the default is
        // CMA-ES now), with neither.
        assert_eq!(recorded.search(), Some(Search::Cmaes));
        let ga = open_without(&["search", "recentre", "restart_step"]);
        assert_eq!(ga.search(), Some(Search::Ga));
        assert_eq!((ga.recentre.as_str(), ga.restart_step), ("never", 0.0));
        std::fs::remove_dir_all(&dir).unwrap();
        let error = RunFolder::open(&dir).unwrap_err().to_string();
        assert!(error.contains("not a gaitlab learn run folder"), "{error}");
    }
}
