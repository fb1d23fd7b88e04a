//! Per-tick records of a trial, written as CSV: what the controller
//! commanded and where the robot went.

use std::io::{self, Write};

use fuzzy_nostd::{Joint, JointTargets};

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
}

/// Every tick of a trial.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// The ticks, in order.
    pub rows: Vec<TraceRow>,
}

impl Trace {
    /// The CSV header: time, one column per joint (URDF names), pelvis pose,
    /// accelerometer.
    pub fn header() -> String {
        let mut columns = vec!["time_s".to_owned()];
        columns.extend(Joint::ALL.iter().map(|j| j.name().to_owned()));
        columns.extend(
            [
                "pelvis_x",
                "pelvis_y",
                "pelvis_z",
                "pelvis_qx",
                "pelvis_qy",
                "pelvis_qz",
                "pelvis_qw",
            ]
            .map(str::to_owned),
        );
        columns.extend(["accel_x", "accel_y"].map(str::to_owned));
        columns.join(",")
    }

    /// Writes the trace as CSV (shortest round-trip decimal for every value).
    pub fn write_csv(&self, mut out: impl Write) -> io::Result<()> {
        writeln!(out, "{}", Self::header())?;
        for row in &self.rows {
            let values = std::iter::once(row.time_s)
                .chain(row.targets.as_array().iter().copied())
                .chain(row.pelvis_position)
                .chain(row.pelvis_orientation)
                .chain(row.accelerometer);
            let line: Vec<String> = values.map(|v| v.to_string()).collect();
            writeln!(out, "{}", line.join(","))?;
        }
        Ok(())
    }
}
