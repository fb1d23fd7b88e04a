//! Per-tick records of a trial, written and read as CSV: what the controller
//! commanded and where the robot went.
//!
//! # Columns
//!
//! One header line, then one line per control tick; every value is the
//! shortest decimal that reads back to the same `f32`. Columns are found by
//! name when a trace is read, and new ones are only ever appended, so a
//! reader that counts columns from the left keeps working.
//!
//! | column | unit | what |
//! | --- | --- | --- |
//! | `time_s` | s | simulated time at the end of the tick |
//! | `<joint>` (22, URDF names in joint-map order) | rad | the target sent at the start of the tick |
//! | `pelvis_x`, `pelvis_y`, `pelvis_z` | m | pelvis (root link) position |
//! | `pelvis_qx`, `pelvis_qy`, `pelvis_qz`, `pelvis_qw` | | pelvis orientation, unit quaternion |
//! | `accel_x`, `accel_y` | m/s² | the torso accelerometer (x forward, y left) |
//! | `measured_<joint>` (22) | rad | the joint's angle at the end of the tick (0 for a joint the trial freezes) |
//! | `ball_x`, `ball_y`, `ball_z` | m | the ball's centre; only in traces of trials with a ball (kicking) |
//!
//! Joint angles and the pelvis pose are enough to place every link of the
//! robot ([`crate::RobotModel::boxes_at`]), which is how a trace is replayed.

use std::io::{self, Write};
use std::path::Path;

use fuzzy_nostd::{JOINT_COUNT, Joint, JointTargets};

use crate::SimError;

/// One control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceRow {
    /// Simulated time at the end of the tick, in s.
    pub time_s: f32,
    /// The joint targets sent at the start of the tick, in rad.
    pub targets: JointTargets,
    /// Pelvis position (x, y, z) in m.
    pub pelvis_position: [f32; 3],
    /// Pelvis orientation as a quaternion (x, y, z, w).
    pub pelvis_orientation: [f32; 4],
    /// The torso accelerometer's two axes (x forward, y left), in m/s^2.
    pub accelerometer: [f32; 2],
    /// Each joint's angle at the end of the tick, in joint-map order, in rad
    /// (what the servo reached, which lags the target).
    pub measured: [f32; JOINT_COUNT],
    /// The ball's centre (x, y, z) in m, in a trial with a ball.
    pub ball: Option<[f32; 3]>,
}

/// Every tick of a trial.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// The ticks, in order.
    pub rows: Vec<TraceRow>,
}

/// The pelvis pose and accelerometer columns, in file order.
const POSE_COLUMNS: [&str; 9] = [
    "pelvis_x",
    "pelvis_y",
    "pelvis_z",
    "pelvis_qx",
    "pelvis_qy",
    "pelvis_qz",
    "pelvis_qw",
    "accel_x",
    "accel_y",
];

/// The ball columns, in file order.
const BALL_COLUMNS: [&str; 3] = ["ball_x", "ball_y", "ball_z"];

/// The prefix of a measured joint angle's column.
const MEASURED: &str = "measured_";

impl Trace {
    /// Whether the trial had a ball (every row then carries its position).
    pub fn has_ball(&self) -> bool {
        self.rows.first().is_some_and(|row| row.ball.is_some())
    }

    /// The CSV header of this trace (see the module docs for the columns).
    pub fn header(&self) -> String {
        Self::columns(self.has_ball()).join(",")
    }

    /// The column names, in file order.
    fn columns(with_ball: bool) -> Vec<String> {
        let mut columns = vec!["time_s".to_owned()];
        columns.extend(Joint::ALL.iter().map(|j| j.name().to_owned()));
        columns.extend(POSE_COLUMNS.map(str::to_owned));
        columns.extend(Joint::ALL.iter().map(|j| format!("{MEASURED}{}", j.name())));
        if with_ball {
            columns.extend(BALL_COLUMNS.map(str::to_owned));
        }
        columns
    }

    /// Writes the trace as CSV (shortest round-trip decimal for every value).
    pub fn write_csv(&self, mut out: impl Write) -> io::Result<()> {
        writeln!(out, "{}", self.header())?;
        let with_ball = self.has_ball();
        for row in &self.rows {
            let ball = row.ball.filter(|_| with_ball).into_iter().flatten();
            let values = std::iter::once(row.time_s)
                .chain(row.targets.as_array().iter().copied())
                .chain(row.pelvis_position)
                .chain(row.pelvis_orientation)
                .chain(row.accelerometer)
                .chain(row.measured)
                .chain(ball);
            let line: Vec<String> = values.map(|v| v.to_string()).collect();
            writeln!(out, "{}", line.join(","))?;
        }
        Ok(())
    }

    /// Reads a trace file written by [`Trace::write_csv`].
    pub fn read_csv_file(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_csv_str(&text, path)
    }

    /// Parses CSV text; `source` names it in error messages. Columns are
    /// found by name, in any order. A trace without one of the columns this
    /// robot's joint map and pose need, or with joints the joint map does
    /// not know (a trace of another robot description), is refused with the
    /// names that are missing or unknown.
    pub fn from_csv_str(text: &str, source: &Path) -> Result<Self, SimError> {
        let invalid = |message: String| SimError::Trace {
            path: source.to_owned(),
            message,
        };
        let mut lines = text.lines().enumerate();
        let Some((_, header)) = lines.next() else {
            return Err(invalid(
                "the file is empty; expected a header line".to_owned(),
            ));
        };
        let found: Vec<&str> = header.split(',').map(str::trim).collect();
        let position = |name: &str| found.iter().position(|c| *c == name);

        let required = Self::columns(false);
        let missing: Vec<&str> = required
            .iter()
            .map(String::as_str)
            .filter(|name| position(name).is_none())
            .collect();
        let unknown: Vec<&str> = found
            .iter()
            .copied()
            .filter(|c| !Self::columns(true).iter().any(|known| known == c))
            .collect();
        if !missing.is_empty() {
            let mut message = format!(
                "missing the column(s) {}; a trace needs {} columns: time_s, one per joint \
                 of the joint map (its target and `{MEASURED}<joint>`), the pelvis pose and \
                 the accelerometer",
                missing.join(", "),
                required.len()
            );
            if !unknown.is_empty() {
                message.push_str(&format!(
                    "; it has column(s) this robot does not know: {} \
                     (a trace of another robot description?)",
                    unknown.join(", ")
                ));
            }
            return Err(invalid(message));
        }
        if !unknown.is_empty() {
            return Err(invalid(format!(
                "it has column(s) this robot does not know: {} \
                 (a trace of another robot description?)",
                unknown.join(", ")
            )));
        }
        let ball_found: Vec<Option<usize>> = BALL_COLUMNS.iter().map(|c| position(c)).collect();
        let ball: Option<Vec<usize>> = ball_found.iter().copied().collect();
        if ball.is_none() && ball_found.iter().any(Option::is_some) {
            return Err(invalid(format!(
                "it has some of the ball columns but not all: expected {}",
                BALL_COLUMNS.join(", ")
            )));
        }
        let index: Vec<usize> = required.iter().filter_map(|name| position(name)).collect();

        let mut rows = Vec::new();
        for (number, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != found.len() {
                return Err(invalid(format!(
                    "line {} has {} values; the header has {} columns",
                    number + 1,
                    fields.len(),
                    found.len()
                )));
            }
            let value = |column: usize| -> Result<f32, SimError> {
                let text = fields[column].trim();
                text.parse::<f32>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        invalid(format!(
                            "line {}, column `{}`: `{text}` is not a finite number",
                            number + 1,
                            found[column]
                        ))
                    })
            };
            let values = index
                .iter()
                .map(|&column| value(column))
                .collect::<Result<Vec<f32>, _>>()?;
            let (time, rest) = values.split_at(1);
            let (targets, rest) = rest.split_at(JOINT_COUNT);
            let (pose, measured) = rest.split_at(POSE_COLUMNS.len());
            let ball = match &ball {
                Some(columns) => Some([value(columns[0])?, value(columns[1])?, value(columns[2])?]),
                None => None,
            };
            rows.push(TraceRow {
                time_s: time[0],
                targets: JointTargets::from_array(to_array(targets)),
                pelvis_position: [pose[0], pose[1], pose[2]],
                pelvis_orientation: [pose[3], pose[4], pose[5], pose[6]],
                accelerometer: [pose[7], pose[8]],
                measured: to_array(measured),
                ball,
            });
        }
        if rows.is_empty() {
            return Err(invalid(
                "there are no ticks after the header line".to_owned(),
            ));
        }
        Ok(Trace { rows })
    }
}

/// The first `N` values of a slice whose length was checked.
fn to_array<const N: usize>(values: &[f32]) -> [f32; N] {
    let mut array = [0.0; N];
    array.copy_from_slice(&values[..N]);
    array
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f32, ball: Option<[f32; 3]>) -> TraceRow {
        let mut measured = [0.0; JOINT_COUNT];
        measured[3] = -0.25 * t;
        TraceRow {
            time_s: t,
            targets: JointTargets::from_array([0.1 * t; JOINT_COUNT]),
            pelvis_position: [t, -0.5, 0.2],
            pelvis_orientation: [0.0, 0.0, 0.0, 1.0],
            accelerometer: [0.3, -9.0e-4],
            measured,
            ball,
        }
    }

    fn csv(trace: &Trace) -> String {
        let mut out = Vec::new();
        trace.write_csv(&mut out).unwrap();
        String::from_utf8(out).unwrap()
    }

    fn read(text: &str) -> Result<Trace, String> {
        Trace::from_csv_str(text, Path::new("t.csv")).map_err(|e| e.to_string())
    }

    #[test]
    fn a_trace_reads_back_bit_for_bit() {
        for ball in [None, Some([0.1, 0.0123, 0.0325])] {
            let trace = Trace {
                rows: vec![row(0.0125, ball), row(0.025, ball)],
            };
            assert_eq!(read(&csv(&trace)).unwrap(), trace);
        }
    }

    #[test]
    fn the_pose_columns_follow_the_targets_and_new_ones_are_appended() {
        let trace = Trace {
            rows: vec![row(0.0125, Some([0.0; 3]))],
        };
        let header = trace.header();
        assert!(header.starts_with("time_s,waist_roll,"), "{header}");
        assert!(
            header.contains(",pelvis_qw,accel_x,accel_y,measured_waist_roll,"),
            "{header}"
        );
        assert!(header.ends_with(",ball_x,ball_y,ball_z"), "{header}");
    }

    #[test]
    fn missing_columns_are_named() {
        let text = csv(&Trace {
            rows: vec![row(0.0125, None)],
        });
        let (header, body) = text.split_once('\n').unwrap();
        let cut: Vec<&str> = header
            .split(',')
            .filter(|c| *c != "pelvis_z" && *c != "measured_left_knee_pitch")
            .collect();
        let error = read(&format!("{}\n{body}", cut.join(","))).unwrap_err();
        assert!(
            error.contains("missing the column(s) pelvis_z, measured_left_knee_pitch"),
            "{error}"
        );
    }

    #[test]
    fn a_trace_of_another_robot_is_refused_with_the_joints_that_differ() {
        let text = csv(&Trace {
            rows: vec![row(0.0125, None)],
        })
        .replace("left_knee_pitch", "left_knee");
        let error = read(&text).unwrap_err();
        assert!(
            error.contains("left_knee_pitch, measured_left_knee_pitch"),
            "{error}"
        );
        assert!(
            error.contains("does not know: left_knee, measured_left_knee"),
            "{error}"
        );
    }

    #[test]
    fn bad_values_and_empty_files_are_refused() {
        let text = csv(&Trace {
            rows: vec![row(0.0125, None)],
        });
        let error = read(&text.replacen("0.0125", "soon", 1)).unwrap_err();
        assert!(error.contains("line 2, column `time_s`: `soon`"), "{error}");
        assert!(read("").unwrap_err().contains("empty"));
        let header = text.lines().next().unwrap();
        assert!(read(header).unwrap_err().contains("no ticks"));
        let error = read(&format!("{text}1,2\n")).unwrap_err();
        assert!(error.contains("line 3 has 2 values"), "{error}");
    }
}
