//! What one frame shows, in world coordinates: the robot(s) as coloured
//! boxes, the ball and goal in a kick, the torso's trail, the start line,
//! and the label's lines. [`crate::painter`] turns it into pixels.

use gaitlab_sim::pitch;

use crate::geometry::{V3, axis_aligned_box};
use crate::replay::{Ending, Replay};

/// A box to draw: its corners (numbered as in `PlacedBox::corners`), colour
/// and opacity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Solid {
    pub(crate) corners: [V3; 8],
    pub(crate) rgb: [u8; 3],
    pub(crate) alpha: u8,
    /// Whether it casts a shadow (the robots do, the goal does not).
    pub(crate) shadow: bool,
}

/// One frame's content.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Scene {
    pub(crate) solids: Vec<Solid>,
    pub(crate) ball: Option<V3>,
    /// The pelvis's path on the ground up to now, (x, y).
    pub(crate) trail: Vec<[f32; 2]>,
    /// Lines across the ground at these x (start line, goal line).
    pub(crate) ground_lines: Vec<f32>,
    /// The label, one string per line, each with its colour.
    pub(crate) label: Vec<(String, [u8; 3])>,
}

/// Opacity of the robot drawn with `--compare`.
const TRANSLUCENT: u8 = 100;
/// Colours of the links on the robot's left and right, and of the others.
const LEFT: [u8; 3] = [50, 95, 225];
const RIGHT: [u8; 3] = [225, 60, 50];
const MIDDLE: [u8; 3] = [215, 215, 220];
/// The compared robot's colour.
const OTHER: [u8; 3] = [240, 240, 120];
const GOAL: [u8; 3] = [240, 240, 240];
const TEXT: [u8; 3] = [255, 255, 255];
const WARNING: [u8; 3] = [255, 110, 90];
const OTHER_TEXT: [u8; 3] = [240, 240, 120];

impl Scene {
    /// The frame at `time_s` of `main`, with `other` drawn translucent and
    /// the label as at `label_s`, and the pelvis's `trail` so far.
    pub(crate) fn at(
        main: &Replay,
        other: Option<&Replay>,
        time_s: f32,
        label_s: f32,
        trail: &[[f32; 2]],
    ) -> Self {
        let mut solids = robot(main, time_s, None);
        if let Some(other) = other {
            solids.extend(robot(other, time_s, Some(OTHER)));
        }
        let mut ground_lines = vec![main.start()[0]];
        if let Some(line) = main.goal_line() {
            // The posts and the crossbar; not the back wall, which stops the
            // ball in the simulation but, as one box wider than the picture,
            // would hide the robot (a painter's sort orders whole faces).
            let parts = pitch::goal_parts(line);
            solids.extend(
                parts[..parts.len() - 1]
                    .iter()
                    .map(|&(half, centre)| Solid {
                        corners: axis_aligned_box(centre, half),
                        rgb: GOAL,
                        alpha: 255,
                        shadow: false,
                    }),
            );
            ground_lines.push(line);
        }
        Scene {
            solids,
            ball: main.row_at(time_s).ball,
            trail: trail.to_vec(),
            ground_lines,
            label: label(main, other, label_s),
        }
    }
}

/// A robot's boxes, in its side colours or all in `tint` (translucent).
fn robot(replay: &Replay, time_s: f32, tint: Option<[u8; 3]>) -> Vec<Solid> {
    replay
        .boxes_at(time_s)
        .into_iter()
        .map(|(placed, link)| Solid {
            corners: placed.corners,
            rgb: tint.unwrap_or(if link.starts_with("left") {
                LEFT
            } else if link.starts_with("right") {
                RIGHT
            } else {
                MIDDLE
            }),
            alpha: if tint.is_some() { TRANSLUCENT } else { 255 },
            shadow: tint.is_none(),
        })
        .collect()
}

/// The corner label: time, fitness so far, the ending once it happened,
/// and the compared trial's fitness.
fn label(main: &Replay, other: Option<&Replay>, time_s: f32) -> Vec<(String, [u8; 3])> {
    let status = main.status_at(time_s);
    let mut lines = vec![
        (format!("T {:5.2} S", status.time_s), TEXT),
        (
            format!("FITNESS {:.0} {}", status.fitness, main.unit()),
            TEXT,
        ),
    ];
    match status.ended {
        Some(Ending::Fell(at)) => lines.push((format!("FELL AT {at:.2} S"), WARNING)),
        Some(Ending::Goal(at)) => lines.push((format!("GOAL AT {at:.2} S"), TEXT)),
        _ => {}
    }
    if let Some(other) = other {
        let theirs = other.status_at(time_s);
        let fell = if matches!(theirs.ended, Some(Ending::Fell(_))) {
            " FELL"
        } else {
            ""
        };
        lines.push((
            format!("OTHER {:.0} {}{fell}", theirs.fitness, other.unit()),
            OTHER_TEXT,
        ));
    }
    lines
}
