//! Replays of short simulated trials and of made-up poses, checked by what
//! the pictures show: their size, that the robot moves, that a fallen robot
//! lies on the ground, the ball and goal of a kick, and that the same trace
//! always gives the same bytes.

use fuzzy_nostd::{KickParams, WalkParams};
use gaitlab_render::{
    Animation, Ending, Options, Replay, filmstrip, filmstrip_rows, gif, gif_on_threads,
};
use gaitlab_sim::{Environment, Gait, RobotModel, Settings, Simulator, Trace};

fn settings() -> Settings {
    Settings {
        walk_seconds: 2.0,
        kick_seconds: 1.0,
        ..Settings::default()
    }
}

fn simulator() -> Simulator {
    Simulator::robovie_m()
        .unwrap()
        .with_settings(settings())
        .unwrap()
}

fn trace_of(gait: Gait) -> Trace {
    let mut trace = Trace::default();
    simulator().run_traced(&gait, &Environment::nominal(), 0, Some(&mut trace));
    trace
}

/// The pixels of the robot's left (blue) and right (red) links.
fn is_robot(p: &[u8]) -> bool {
    let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
    (b > 140 && r < 120 && g < 150) || (r > 140 && g < 110 && b < 110)
}

/// The bounding box (x0, y0, x1, y1) of the robot's coloured pixels.
fn robot_box(rgba: &[u8], width: u32) -> (u32, u32, u32, u32) {
    let mut bounds = (u32::MAX, u32::MAX, 0, 0);
    for (i, p) in rgba.chunks_exact(4).enumerate() {
        if is_robot(p) {
            let (x, y) = (i as u32 % width, i as u32 / width);
            bounds = (
                bounds.0.min(x),
                bounds.1.min(y),
                bounds.2.max(x),
                bounds.3.max(y),
            );
        }
    }
    assert!(bounds.0 != u32::MAX, "no robot pixels in the frame");
    bounds
}

fn count(rgba: &[u8], pixel: impl Fn(&[u8]) -> bool) -> usize {
    rgba.chunks_exact(4).filter(|p| pixel(p)).count()
}

#[test]
fn frames_have_the_asked_size_and_the_robot_moves_in_them() {
    let model = simulator().model().clone();
    let replay = Replay::new(
        &model,
        trace_of(Gait::Walk(WalkParams::DEFAULT)),
        &settings(),
    )
    .unwrap();
    assert_eq!(replay.ending(), Ending::Completed);
    let options = Options::default();
    let animation = Animation::new(&replay, None, &options).unwrap();
    assert_eq!(animation.len(), 50, "2 s at 25 frames per second");
    assert!((animation.time(49) - 2.0).abs() < 1e-4);

    let first = animation.frame_rgba(0).unwrap();
    assert_eq!(first.len(), (options.width * options.height * 4) as usize);
    let (x0, y0, x1, y1) = robot_box(&first, options.width);
    // Upright: taller than wide, and a good part of the frame's height.
    assert!(y1 - y0 > x1 - x0, "{:?}", (x0, y0, x1, y1));
    assert!(y1 - y0 > options.height / 3, "{:?}", (x0, y0, x1, y1));

    // The legs move: between frames a quarter of a second apart, many robot
    // pixels change.
    let later = animation.frame_rgba(6).unwrap();
    let moved = first
        .chunks_exact(4)
        .zip(later.chunks_exact(4))
        .filter(|(a, b)| (is_robot(a) || is_robot(b)) && a != b)
        .count();
    assert!(moved > 100, "only {moved} robot pixels changed");

    let bytes = gif(&animation).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    assert_eq!(u16::from_le_bytes([bytes[6], bytes[7]]), 320);
    assert_eq!(u16::from_le_bytes([bytes[8], bytes[9]]), 240);

    let png = filmstrip(&animation).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let be = |at: usize| u32::from_be_bytes([png[at], png[at + 1], png[at + 2], png[at + 3]]);
    // 8 panels of 320 x 240, 4 to a row, 3 pixels apart.
    assert_eq!((be(16), be(20)), (4 * 320 + 3 * 3, 2 * 240 + 3));
}

/// A made-up trace: standing for half a second, then lying on its face.
fn falling_trace(model: &RobotModel) -> Trace {
    let standing = trace_of(Gait::Walk(WalkParams::DEFAULT)).rows[0];
    let half = std::f32::consts::FRAC_1_SQRT_2;
    let rows = (1..=80)
        .map(|k| {
            let mut row = standing;
            row.time_s = k as f32 / 80.0;
            if k > 40 {
                row.pelvis_position[2] = 0.03;
                row.pelvis_orientation = [0.0, half, 0.0, half];
            }
            row
        })
        .collect();
    let _ = model;
    Trace { rows }
}

#[test]
fn a_fallen_robot_is_drawn_lying_on_the_ground() {
    let model = simulator().model().clone();
    let replay = Replay::new(&model, falling_trace(&model), &settings()).unwrap();
    assert!(matches!(replay.ending(), Ending::Fell(t) if (t - 1.0).abs() < 1e-6));
    let options = Options::default();
    let animation = Animation::new(&replay, None, &options).unwrap();
    let standing = robot_box(&animation.frame_rgba(0).unwrap(), options.width);
    let lying = robot_box(
        &animation.frame_rgba(animation.len() - 1).unwrap(),
        options.width,
    );
    let (w, h) = (lying.2 - lying.0, lying.3 - lying.1);
    assert!(w > 2 * h, "lying {lying:?}: not low and wide");
    assert!(
        lying.1 > standing.1 + 60,
        "lying {lying:?}, standing {standing:?}"
    );
    assert!(
        lying.3.abs_diff(standing.3) < 25,
        "both rest on the ground: {lying:?}, {standing:?}"
    );
    // The label says so (warning red text in the top-left corner).
    let last = animation.frame_rgba(animation.len() - 1).unwrap();
    let warning = last
        .chunks_exact(4)
        .enumerate()
        .filter(|(i, _)| i % options.width as usize <= 100 && i / (options.width as usize) < 40)
        .filter(|(_, p)| p[0] > 200 && p[1] < 140 && p[2] < 120)
        .count();
    assert!(warning > 20, "{warning}");
}

#[test]
fn a_kick_shows_the_ball_and_the_goal() {
    let model = simulator().model().clone();
    let replay = Replay::new(
        &model,
        trace_of(Gait::Kick(KickParams::DEFAULT)),
        &settings(),
    )
    .unwrap();
    let options = Options {
        pixels_per_metre: 300.0,
        ..Options::default()
    };
    let animation = Animation::new(&replay, None, &options).unwrap();
    let frame = animation.frame_rgba(0).unwrap();
    let orange = count(&frame, |p| {
        p[0] > 200 && (90..200).contains(&p[1]) && p[2] < 90
    });
    let white = count(&frame, |p| p[0] > 200 && p[1] > 200 && p[2] > 200);
    assert!(orange > 30, "ball: {orange} orange pixels");
    assert!(white > 300, "goal: {white} white pixels");
}

#[test]
fn the_same_trace_renders_to_the_same_bytes() {
    let model = simulator().model().clone();
    let mut csv = Vec::new();
    trace_of(Gait::Walk(WalkParams::DEFAULT))
        .write_csv(&mut csv)
        .unwrap();
    let render = || {
        let text = String::from_utf8(csv.clone()).unwrap();
        let trace = Trace::from_csv_str(&text, "walk.csv".as_ref()).unwrap();
        let replay = Replay::new(&model, trace, &settings()).unwrap();
        let other = Replay::new(&model, falling_trace(&model), &settings()).unwrap();
        let animation = Animation::new(&replay, Some(&other), &Options::default()).unwrap();
        let one_thread = gif_on_threads(&animation, 1).unwrap();
        assert!(
            gif_on_threads(&animation, 3).unwrap() == one_thread,
            "the GIF depends on the number of threads"
        );
        (gif(&animation).unwrap(), filmstrip(&animation).unwrap())
    };
    let (gif_a, png_a) = render();
    let (gif_b, png_b) = render();
    assert!(gif_a == gif_b, "the GIFs differ");
    assert!(png_a == png_b, "the filmstrips differ");
}

#[test]
fn a_compared_trace_is_drawn_translucent_over_the_first() {
    let model = simulator().model().clone();
    let walk = Replay::new(
        &model,
        trace_of(Gait::Walk(WalkParams::DEFAULT)),
        &settings(),
    )
    .unwrap();
    let fallen = Replay::new(&model, falling_trace(&model), &settings()).unwrap();
    let options = Options::default();
    let alone = Animation::new(&walk, None, &options).unwrap();
    let compared = Animation::new(&walk, Some(&fallen), &options).unwrap();
    let last = alone.len() - 1;
    let (a, b) = (
        alone.frame_rgba(last).unwrap(),
        compared.frame_rgba(last).unwrap(),
    );
    let changed = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count();
    assert!(changed > 500, "{changed}");
    // Translucent: the ground still shows through the other robot, which
    // leaves no fully yellow pixel below the label (whose line about the
    // other trial is written in that yellow).
    let below_label = &b[(40 * options.width * 4) as usize..];
    let opaque_yellow = count(below_label, |p| p[0] == 240 && p[1] == 240 && p[2] == 120);
    assert_eq!(opaque_yellow, 0);
}

#[test]
fn options_that_make_no_picture_and_empty_traces_are_refused() {
    let model = simulator().model().clone();
    let error = Replay::new(&model, Trace::default(), &settings()).unwrap_err();
    assert!(error.to_string().contains("no ticks"), "{error}");
    let replay = Replay::new(&model, falling_trace(&model), &settings()).unwrap();
    for options in [
        Options {
            width: 0,
            ..Options::default()
        },
        Options {
            fps: 0,
            ..Options::default()
        },
        Options {
            pixels_per_metre: f32::NAN,
            ..Options::default()
        },
    ] {
        let error = Animation::new(&replay, None, &options).err().unwrap();
        assert!(error.to_string().starts_with("render options:"), "{error}");
    }
}

/// The GIF decodes (with the gif crate's own decoder) to one frame per
/// animation frame, each 4 hundredths of a second, and its composited
/// pixels are the drawn frames' up to the palette's quantisation.
#[test]
fn the_gif_decodes_to_the_drawn_frames() {
    let model = simulator().model().clone();
    let replay = Replay::new(
        &model,
        trace_of(Gait::Kick(KickParams::DEFAULT)),
        &settings(),
    )
    .unwrap();
    let options = Options::default();
    let animation = Animation::new(&replay, None, &options).unwrap();
    let bytes = gif(&animation).unwrap();
    let mut decode = gif::DecodeOptions::new();
    decode.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = decode.read_info(&bytes[..]).unwrap();
    let (w, h) = (options.width as usize, options.height as usize);
    let mut canvas = vec![0u8; 4 * w * h];
    let mut index = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 4);
        let (left, top) = (usize::from(frame.left), usize::from(frame.top));
        for (i, p) in frame.buffer.chunks_exact(4).enumerate() {
            let (x, y) = (
                left + i % usize::from(frame.width),
                top + i / usize::from(frame.width),
            );
            if p[3] != 0 {
                canvas[4 * (y * w + x)..4 * (y * w + x) + 4].copy_from_slice(p);
            }
        }
        let drawn = animation.frame_rgba(index).unwrap();
        let worst = canvas
            .iter()
            .zip(&drawn)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap();
        assert!(worst <= 40, "frame {index}: a channel off by {worst}");
        index += 1;
    }
    assert_eq!(index, animation.len());
}

#[test]
fn filmstrip_rows_put_trials_one_under_the_other_under_their_titles() {
    let sim = simulator();
    let model = sim.model().clone();
    let walk = Replay::new(
        &model,
        trace_of(Gait::Walk(WalkParams::DEFAULT)),
        &settings(),
    )
    .unwrap();
    let fall = Replay::new(&model, falling_trace(&model), &settings()).unwrap();
    let options = Options {
        width: 160,
        height: 120,
        filmstrip_frames: 3,
        ..Options::default()
    };
    let a = Animation::new(&walk, None, &options).unwrap();
    let b = Animation::new(&fall, None, &options).unwrap();
    let rows = [("nominal: 1.0 mm", &a), ("heavy-battery: fell", &b)];
    let png = filmstrip_rows(&rows).unwrap();
    assert_eq!(
        png,
        filmstrip_rows(&rows).unwrap(),
        "the same rows, other bytes"
    );
    let strip = tiny_skia::Pixmap::decode_png(&png).unwrap();
    // 3 panels of 160 x 120, 3 pixels apart; each row a 22-pixel title strip
    // (7-pixel glyphs at scale 2, 4 pixels of margin), the panels, a gap.
    let row = 22 + 120 + 3;
    assert_eq!((strip.width(), strip.height()), (3 * 160 + 2 * 3, 2 * row));
    let bright = |y0: u32, y1: u32| {
        (y0..y1)
            .flat_map(|y| (0..strip.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                strip
                    .pixel(x, y)
                    .is_some_and(|p| p.red() > 200 && p.green() > 200)
            })
            .count()
    };
    assert!(bright(0, 22) > 100, "no title over the first row");
    assert!(bright(row, row + 22) > 100, "no title over the second row");
    // The robot is in the panels of both rows.
    for top in [22, row + 22] {
        let robot = (top..top + 120)
            .flat_map(|y| (0..160).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                strip
                    .pixel(x, y)
                    .is_some_and(|p| is_robot(&[p.red(), p.green(), p.blue(), p.alpha()]))
            })
            .count();
        assert!(robot > 50, "no robot in the row at {top}");
    }

    let other = Animation::new(&walk, None, &Options::default()).unwrap();
    let error = filmstrip_rows(&[("a", &a), ("b", &other)]).unwrap_err();
    assert!(error.to_string().contains("`b`"), "{error}");
    assert!(filmstrip_rows(&[]).is_err());
}
