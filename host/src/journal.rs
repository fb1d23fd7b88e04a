//! The run journal: every evaluation of a learning run as one JSON line in
//! `journal.jsonl`, written and flushed to disk (`fsync`) before the learner
//! uses it, and how a killed run resumes from it.
//!
//! [`Journal`] is an [`Observer`]: hand it to
//! [`interleaved`](crate::interleave::interleaved) or a baseline. One line
//! per evaluation:
//!
//! ```json
//! {"role":"real","evaluator":"reality:worn-servos","iteration":5,"generation":5,
//!  "individual":0,"seed":123,"x":[0.5,0.25],"fitness":412.0,"fell":false,
//!  "record":{"x_mm":420.0,"y_mm":-8.0,...},"unix_ms":1765660800000}
//! ```
//!
//! **Resuming.** A run is a pure function of its configuration and of the
//! evaluations it receives (every seed and GA draw derives from the run
//! seed, and every trial has its own seed). So a killed run resumes by
//! running again from the start with each evaluator wrapped in a [`Replay`]:
//! a trial already in the journal (found by its role and seed, and checked
//! to be the same point bit for bit) is answered from the journal, any
//! other one is run for real and journaled. A journal holds one learner
//! run. No journaled trial runs twice;
//! only a trial that was running when the process died runs again, since
//! its result was never recorded. [`Journal::resume`] also cuts a last line
//! that the kill left half-written. (Serde writes `f64` in the shortest form
//! that reads back to the same bits, and with its `float_roundtrip` feature
//! reads it back exactly, so replayed values are bit-identical.)

use std::collections::{HashMap, HashSet};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use crate::HostError;
use crate::evaluator::{Candidate, Evaluation, Evaluator, TrialRecord};
use crate::interleave::{EvaluationEvent, Observer, Role};

/// One line of a journal, as read back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// Which evaluator role produced it.
    pub role: Role,
    /// The evaluator's label.
    pub evaluator: String,
    /// Table I's iteration.
    pub iteration: usize,
    /// The generation.
    pub generation: usize,
    /// The individual's index in its batch.
    pub individual: usize,
    /// The trial's seed.
    pub seed: u64,
    /// The seed the trial's world was drawn from, when not `seed` (a
    /// generation sharing one world: [`Candidate::world_seed`]); absent in
    /// journals from before it could differ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world_seed: Option<u64>,
    /// The point in the unit cube.
    pub x: Vec<f64>,
    /// The evaluation's fitness (the line holds [`Evaluation`]'s fields at
    /// its top level; they are read one by one, not through
    /// `#[serde(flatten)]`, which loses numbers when serde_json's
    /// `arbitrary_precision` is on, as a workspace build with the firmware
    /// log decoder turns it on).
    pub fitness: f64,
    /// Whether the trial fell.
    pub fell: bool,
    /// What was measured.
    pub record: TrialRecord,
    /// Wall-clock time of the write, ms since the Unix epoch.
    pub unix_ms: u128,
}

impl Entry {
    /// The seed the trial's world was drawn from.
    pub fn world_seed(&self) -> u64 {
        self.world_seed.unwrap_or(self.seed)
    }

    /// The evaluation the line records.
    pub fn evaluation(&self) -> Evaluation {
        Evaluation {
            fitness: self.fitness,
            fell: self.fell,
            record: self.record.clone(),
        }
    }
}

/// An append-only JSON-lines journal of evaluations.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: BufWriter<File>,
    known: HashSet<(Role, u64)>,
    lines: u64,
}

#[derive(Serialize)]
struct Line<'a> {
    role: Role,
    evaluator: &'a str,
    iteration: usize,
    generation: usize,
    individual: usize,
    seed: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    world_seed: Option<u64>,
    x: &'a [f64],
    #[serde(flatten)]
    evaluation: &'a Evaluation,
    unix_ms: u128,
}

impl Journal {
    /// Creates a new journal at `path`; an existing file is refused, never
    /// overwritten.
    pub fn create(path: &Path) -> Result<Self, HostError> {
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|source| io_error("create journal", path, source))?;
        Ok(Journal {
            path: path.to_owned(),
            file: BufWriter::new(file),
            known: HashSet::new(),
            lines: 0,
        })
    }

    /// Opens an existing journal to continue it: reads every entry, cuts a
    /// half-written last line (the trace of a kill), and appends from there.
    /// Events of trials already in the journal are not written again.
    pub fn resume(path: &Path) -> Result<(Self, Vec<Entry>), HostError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| io_error("read journal", path, source))?;
        let complete = text.rfind('\n').map_or(0, |i| i + 1);
        let mut entries = Vec::new();
        for (k, line) in text[..complete].lines().enumerate() {
            let entry: Entry = serde_json::from_str(line).map_err(|e| HostError::Journal {
                path: path.to_owned(),
                line: Some(k + 1),
                message: format!("not a journal entry: {e}"),
            })?;
            entries.push(entry);
        }
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|source| io_error("open journal", path, source))?;
        file.set_len(complete as u64)
            .map_err(|source| io_error("truncate journal", path, source))?;
        let mut file = BufWriter::new(file);
        use std::io::Seek;
        file.seek(std::io::SeekFrom::End(0))
            .map_err(|source| io_error("open journal", path, source))?;
        let journal = Journal {
            path: path.to_owned(),
            file,
            known: entries.iter().map(|e| (e.role, e.seed)).collect(),
            lines: entries.len() as u64,
        };
        Ok((journal, entries))
    }

    /// Lines in the journal (read and written).
    pub fn lines(&self) -> u64 {
        self.lines
    }

    /// The journal's file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

fn io_error(action: &'static str, path: &Path, source: std::io::Error) -> HostError {
    HostError::Io {
        action,
        path: path.to_owned(),
        source,
    }
}

impl Observer for Journal {
    /// Appends one line per new event, then flushes and syncs the file.
    fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
        let unix_ms = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_millis());
        let mut wrote = false;
        for e in events {
            if !self.known.insert((e.role, e.seed)) {
                continue; // replayed from this journal
            }
            let line = Line {
                role: e.role,
                evaluator: e.evaluator,
                iteration: e.iteration,
                generation: e.generation,
                individual: e.individual,
                seed: e.seed,
                world_seed: (e.world_seed != e.seed).then_some(e.world_seed),
                x: e.x,
                evaluation: e.evaluation,
                unix_ms,
            };
            // Plain numbers, strings and options: serialising cannot fail.
            let text = serde_json::to_string(&line).expect("a journal line serialises");
            writeln!(self.file, "{text}").map_err(|e| io_error("write journal", &self.path, e))?;
            self.lines += 1;
            wrote = true;
        }
        if wrote {
            self.file
                .flush()
                .map_err(|e| io_error("write journal", &self.path, e))?;
            self.file
                .get_ref()
                .sync_data()
                .map_err(|e| io_error("sync journal", &self.path, e))?;
        }
        Ok(())
    }
}

/// An evaluator that answers trials already in a journal from it and runs
/// only the others.
pub struct Replay<E> {
    inner: E,
    path: PathBuf,
    /// By seed: the trial's point, its world's seed and what it measured.
    recorded: HashMap<u64, (Vec<f64>, u64, Evaluation)>,
    replayed: usize,
    ran: usize,
}

impl<E: Evaluator> Replay<E> {
    /// Wraps `inner`, answering from the `entries` of role `role` (read from
    /// the journal at `path`, which error messages name).
    pub fn new(inner: E, role: Role, entries: &[Entry], path: &Path) -> Self {
        Replay {
            inner,
            path: path.to_owned(),
            recorded: entries
                .iter()
                .filter(|e| e.role == role)
                .map(|e| (e.seed, (e.x.clone(), e.world_seed(), e.evaluation())))
                .collect(),
            replayed: 0,
            ran: 0,
        }
    }

    /// Trials answered from the journal so far.
    pub fn replayed(&self) -> usize {
        self.replayed
    }

    /// Trials the wrapped evaluator ran.
    pub fn ran(&self) -> usize {
        self.ran
    }
}

impl<E: Evaluator> Evaluator for Replay<E> {
    fn label(&self) -> String {
        self.inner.label()
    }

    fn batch_limit(&self) -> Option<usize> {
        self.inner.batch_limit()
    }

    fn simulation(&mut self) -> Option<&mut crate::evaluator::SimEvaluator> {
        self.inner.simulation()
    }

    fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
        let mut out: Vec<Option<Evaluation>> = Vec::with_capacity(batch.len());
        let mut missing = Vec::new();
        for c in batch {
            match self.recorded.get(&c.seed) {
                Some((x, world_seed, evaluation)) => {
                    let same = x.len() == c.x.len()
                        && x.iter().zip(c.x).all(|(a, b)| a.to_bits() == b.to_bits())
                        && *world_seed == c.world_seed;
                    if !same {
                        return Err(HostError::Journal {
                            path: self.path.clone(),
                            line: None,
                            message: format!(
                                "the trial with seed {} was recorded at another point or \
                                 in another world: \
                                 the journal is from another configuration, schema or \
                                 version of gaitlab; resume it with the gaitlab that \
                                 started it, or start a new run",
                                c.seed
                            ),
                        });
                    }
                    out.push(Some(evaluation.clone()));
                }
                None => {
                    out.push(None);
                    missing.push(*c);
                }
            }
        }
        self.replayed += batch.len() - missing.len();
        let mut fresh = if missing.is_empty() {
            Vec::new()
        } else {
            self.inner.evaluate(&missing)?
        }
        .into_iter();
        self.ran += missing.len();
        out.into_iter()
            .map(|slot| {
                slot.or_else(|| fresh.next())
                    .ok_or_else(|| HostError::Evaluator {
                        evaluator: self.inner.label(),
                        message: "returned fewer results than candidates".to_owned(),
                    })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::choice::Choice;
    use crate::correction::{ModelKind, Noise};
    use crate::evaluator::FnEvaluator;
    use crate::ga::{GaConfig, Initialisation};
    use crate::interleave::{
        BestFrom, InterleaveConfig, Outcome, Recentre, RepeatRule, interleaved,
    };
    use crate::search::Search;
    use crate::space::SearchSpace;

    fn space() -> SearchSpace {
        SearchSpace::interval(-20.0, 20.0, 0.0, 0.5).unwrap()
    }

    fn config() -> InterleaveConfig {
        config_with(Search::Ga)
    }

    fn config_with(search: Search) -> InterleaveConfig {
        let mut ga = GaConfig::paper(space().step_unit());
        ga.population = 6;
        ga.initialisation = Initialisation::Uniform;
        InterleaveConfig {
            ga,
            search,
            h: 3,
            rounds: 4,
            real_count: 3,
            sigma: 0.1,
            model: ModelKind::Interpolating,
            seed: 9,
            real_first: false,
            // Distinct picks and repeats, one at a time: replay must
            // follow them too.
            distinct_radius: 0.05,
            repeats: 2,
            repeat_rule: RepeatRule::Leader,
            pick_resimulations: 0,
            recentre: Recentre::Never,
            // CMA-ES restarted after every real evaluation (no step of a
            // search from 0.05 reaches 0.3): replay must follow it too.
            restart_step: if search == Search::Cmaes { 0.3 } else { 0.0 },
            pick_mean: false,
            // Generations in one world each: their trials keep their own
            // seeds, and replay checks the world's too.
            common_random_numbers: true,
            noise: Noise::Estimated,
            simulation_noise: Noise::Ignored,
            best_from: BestFrom::Measured,
            grounding: Default::default(),
        }
    }

    fn f_s(v: &[f64]) -> f64 {
        -(v[0] + 4.0).abs()
    }

    fn f_r(v: &[f64]) -> f64 {
        -(v[0] - 3.0).abs()
    }

    /// A real evaluator that "dies" (errors) when asked for more than
    /// `budget` trials, like a robot whose host was killed.
    struct Dying {
        inner: FnEvaluator<fn(&[f64]) -> f64>,
        budget: usize,
        ran: usize,
    }

    impl Evaluator for Dying {
        fn label(&self) -> String {
            self.inner.label()
        }
        fn batch_limit(&self) -> Option<usize> {
            Some(1) // a robot: one trial after another
        }
        fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
            if self.ran + batch.len() > self.budget {
                return Err(HostError::Evaluator {
                    evaluator: self.label(),
                    message: "killed".to_owned(),
                });
            }
            self.ran += batch.len();
            self.inner.evaluate(batch)
        }
    }

    fn dying(budget: usize) -> Dying {
        Dying {
            inner: FnEvaluator::new("fn:F_R", space(), f_r as fn(&[f64]) -> f64),
            budget,
            ran: 0,
        }
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gaitlab-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn uninterrupted(search: Search) -> Outcome {
        let mut sim = FnEvaluator::new("fn:F_S", space(), f_s);
        let mut real = FnEvaluator::new("fn:F_R", space(), f_r);
        interleaved(
            &config_with(search),
            space().default_unit(),
            &mut sim,
            &mut real,
            &mut crate::interleave::NoObserver,
        )
        .unwrap()
    }

    #[test]
    fn every_evaluation_is_journaled_once_and_existing_files_are_kept() {
        let dir = temp("journal");
        let path = dir.join("journal.jsonl");
        let mut sim = FnEvaluator::new("fn:F_S", space(), f_s);
        let mut real = FnEvaluator::new("fn:F_R", space(), f_r);
        let mut journal = Journal::create(&path).unwrap();
        let out = interleaved(
            &config(),
            space().default_unit(),
            &mut sim,
            &mut real,
            &mut journal,
        )
        .unwrap();
        assert_eq!(journal.lines() as usize, out.sim_trials + out.real_trials);
        drop(journal);

        let (_, entries) = Journal::resume(&path).unwrap();
        assert_eq!(entries.len(), out.sim_trials + out.real_trials);
        let reals = entries.iter().filter(|e| e.role == Role::Real).count();
        assert_eq!(reals, out.real_trials);

        let before = std::fs::read_to_string(&path).unwrap();
        let error = Journal::create(&path).unwrap_err().to_string();
        assert!(error.contains("create journal"), "{error}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_killed_run_resumes_to_the_same_result_without_rerunning_real_trials() {
        for search in Search::values() {
            resumes_to_the_same_result(search);
        }
    }

    fn resumes_to_the_same_result(search: Search) {
        let expected = uninterrupted(search);
        // Killed after every real trial but the last: between a round's new
        // gaits, between them and its repeats, between two repeats.
        for killed_after in 1..config_with(search).real_budget() {
            resumes_after(search, killed_after, &expected);
        }
    }

    fn resumes_after(search: Search, killed_after: usize, expected: &Outcome) {
        let dir = temp(&format!("resume-{}-{killed_after}", search.name()));
        let path = dir.join("journal.jsonl");

        let mut sim = FnEvaluator::new("fn:F_S", space(), f_s);
        let mut real = dying(killed_after);
        let mut journal = Journal::create(&path).unwrap();
        let killed = interleaved(
            &config_with(search),
            space().default_unit(),
            &mut sim,
            &mut real,
            &mut journal,
        );
        assert!(killed.is_err());
        drop(journal);
        // ... and the kill tore the last line in half.
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("{\"role\":\"real\",\"evalu");
        std::fs::write(&path, &text).unwrap();

        // Resume.
        let (mut journal, entries) = Journal::resume(&path).unwrap();
        let journaled_real = entries.iter().filter(|e| e.role == Role::Real).count();
        assert_eq!(journaled_real, killed_after, "every finished real trial");
        let mut sim = Replay::new(
            FnEvaluator::new("fn:F_S", space(), f_s),
            Role::Simulated,
            &entries,
            &path,
        );
        let mut real = Replay::new(dying(usize::MAX), Role::Real, &entries, &path);
        let resumed = interleaved(
            &config_with(search),
            space().default_unit(),
            &mut sim,
            &mut real,
            &mut journal,
        )
        .unwrap();
        assert_eq!(resumed.history, expected.history);
        assert_eq!(resumed.returned, expected.returned);
        assert_eq!(resumed.best_real, expected.best_real);
        assert_eq!(
            real.replayed(),
            journaled_real,
            "journaled real trials replayed"
        );
        assert_eq!(
            real.ran(),
            config_with(search).real_budget() - journaled_real,
            "no real trial ran twice"
        );
        assert_eq!(
            journal.lines() as usize,
            expected.sim_trials + expected.real_trials
        );
        drop(journal);
        let (_, all) = Journal::resume(&path).unwrap();
        assert_eq!(all.len(), expected.sim_trials + expected.real_trials);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_journal_from_another_configuration_is_refused() {
        let dir = temp("mismatch");
        let path = dir.join("journal.jsonl");
        let mut sim = FnEvaluator::new("fn:F_S", space(), f_s);
        let mut real = FnEvaluator::new("fn:F_R", space(), f_r);
        let mut journal = Journal::create(&path).unwrap();
        interleaved(
            &config(),
            space().default_unit(),
            &mut sim,
            &mut real,
            &mut journal,
        )
        .unwrap();
        drop(journal);
        let resumed_with = |other: &InterleaveConfig| {
            let (mut journal, entries) = Journal::resume(&path).unwrap();
            let mut sim = Replay::new(
                FnEvaluator::new("fn:F_S", space(), f_s),
                Role::Simulated,
                &entries,
                &path,
            );
            let mut real = Replay::new(
                FnEvaluator::new("fn:F_R", space(), f_r),
                Role::Real,
                &entries,
                &path,
            );
            let run = interleaved(
                other,
                space().default_unit(),
                &mut sim,
                &mut real,
                &mut journal,
            );
            run.unwrap_err().to_string()
        };
        let mut other = config();
        other.ga.mutation_sigma = vec![0.05]; // same seeds, other points
        let error = resumed_with(&other);
        assert!(error.contains("another configuration"), "{error}");
        // The same seeds and points in other worlds (this F_S ignores them).
        let mut other = config();
        other.common_random_numbers = !other.common_random_numbers;
        let error = resumed_with(&other);
        assert!(error.contains("in another world"), "{error}");

        std::fs::write(&path, "{\"role\":\"real\"}\n").unwrap();
        let error = Journal::resume(&path).unwrap_err().to_string();
        assert!(error.contains(":1: not a journal entry"), "{error}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
