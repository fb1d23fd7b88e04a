//! The kicking trial's pitch: ball and goal (RoboCup kid-size, 2008 rules: a
//! tennis-ball-sized orange ball, a 1.5 m wide, 0.8 m high goal). The
//! simulation builds them from these numbers and a replay draws them from
//! the same ones.

/// The ball's radius, in m.
pub const BALL_RADIUS: f32 = 0.0325;
/// The ball's mass, in kg.
pub const BALL_MASS: f32 = 0.057;
/// The gap between the right foot's toe and the ball at the start, in m.
pub const GAP_TO_BALL: f32 = 0.005;
/// How far the goal line lies beyond the ball's starting centre, in m.
pub const BALL_TO_GOAL_LINE: f32 = 0.3;
/// Half the goal's width between the posts, in m.
pub const GOAL_HALF_WIDTH: f32 = 0.75;
/// The goal's height, in m.
pub const GOAL_HEIGHT: f32 = 0.8;
/// The goal's depth behind the line, in m.
pub const GOAL_DEPTH: f32 = 0.4;
/// Half the thickness of a post or bar, in m.
pub const POST: f32 = 0.025;

/// The goal's solid parts for a goal line at `line` (x, in m): the two
/// posts, the crossbar and the back wall, each as (half extents, centre).
pub fn goal_parts(line: f32) -> [([f32; 3], [f32; 3]); 4] {
    let (w, h, d, p) = (GOAL_HALF_WIDTH, GOAL_HEIGHT, GOAL_DEPTH, POST);
    [
        ([p, p, 0.5 * h], [line + p, w + p, 0.5 * h]),
        ([p, p, 0.5 * h], [line + p, -w - p, 0.5 * h]),
        ([p, w + 2.0 * p, p], [line + p, 0.0, h + p]),
        ([p, w + 2.0 * p, 0.5 * h], [line + d, 0.0, 0.5 * h]),
    ]
}

/// Whether a ball centred at `ball` (m) has crossed the goal line at `line`
/// between the posts and under the bar: the kicking trial's goal.
pub fn is_goal(ball: [f32; 3], line: f32) -> bool {
    let [x, y, z] = ball;
    x > line + BALL_RADIUS && y.abs() < GOAL_HALF_WIDTH - BALL_RADIUS && z < GOAL_HEIGHT
}
