//! `gaitlab experiment plot DIR` end to end on a copy of a committed
//! experiment folder: the figures are drawn again from `comparison.json`
//! with no trial run, the data files stay byte for byte, and a folder that
//! is not an experiment's is refused by name.

use std::path::Path;

mod support;

use support::{fails, ok, scratch};

const FOLDER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../docs/experiments/walk-heavy-battery-table1"
);

#[test]
fn a_committed_experiment_is_replotted_from_its_json() {
    let dir = scratch("replot");
    for name in [
        "comparison.json",
        "README.md",
        "table.md",
        "fig7.csv",
        "learning.csv",
    ] {
        std::fs::copy(Path::new(FOLDER).join(name), dir.join(name)).unwrap();
    }
    let out = ok(&["experiment".as_ref(), "plot".as_ref(), dir.as_os_str()]);
    for name in ["fig7.png", "fig7.svg", "learning.png", "learning.svg"] {
        assert!(out.contains(name), "{out}");
        let len = std::fs::metadata(dir.join(name)).map_or(0, |m| m.len());
        assert!(len > 10_000, "{name}: {len} bytes");
    }
    for name in ["comparison.json", "table.md", "fig7.csv", "learning.csv"] {
        assert!(
            std::fs::read(dir.join(name)).unwrap()
                == std::fs::read(Path::new(FOLDER).join(name)).unwrap(),
            "{name} changed"
        );
    }
    let svg = std::fs::read_to_string(dir.join("fig7.svg")).unwrap();
    for text in [
        "Fig. 7, walk",
        "real trials spent",
        "best F_R so far [mm]",
        "interleaved (interpolating)",
        "real-only GA",
    ] {
        assert!(svg.contains(text), "fig7.svg lacks {text}");
    }
    let readme = std::fs::read_to_string(dir.join("README.md")).unwrap();
    assert!(readme.contains("Made by `./target/release/gaitlab experiment walk"));
    assert!(readme.contains("Figures drawn by `gaitlab experiment plot"));

    let empty = scratch("replot-empty");
    let error = fails(&["experiment".as_ref(), "plot".as_ref(), empty.as_os_str()]);
    assert!(error.contains("comparison.json"), "{error}");

    // Merged with itself: the same seeds twice, refused before any folder.
    let merged = dir.join("merged");
    let error = fails(&[
        "experiment".as_ref(),
        "merge".as_ref(),
        dir.as_os_str(),
        Path::new(FOLDER).as_os_str(),
        "--out".as_ref(),
        merged.as_os_str(),
    ]);
    assert!(error.contains("seed 0 is in two"), "{error}");
    assert!(!merged.exists());
    // Alone, a part is the experiment it was: the same table and data.
    ok(&[
        "experiment".as_ref(),
        "merge".as_ref(),
        Path::new(FOLDER).as_os_str(),
        "--out".as_ref(),
        merged.as_os_str(),
    ]);
    for name in ["comparison.json", "table.md", "fig7.csv", "learning.csv"] {
        assert!(
            std::fs::read(merged.join(name)).unwrap()
                == std::fs::read(Path::new(FOLDER).join(name)).unwrap(),
            "merged {name} differs"
        );
    }
    let error = fails(&[
        "experiment".as_ref(),
        "merge".as_ref(),
        empty.as_os_str(),
        "--out".as_ref(),
        dir.join("merged-empty").as_os_str(),
    ]);
    assert!(error.contains("replot-empty"), "{error}");
}

/// `ceiling` and `fidelity` spend thousands of real trials: a robot over
/// a serial link or an operator is refused before any trial or folder, and
/// a profile that does not exist is named.
#[test]
fn the_stand_in_experiments_refuse_a_real_robot_before_any_trial() {
    let dir = scratch("stand-in-refused");
    let out = dir.join("out");
    for experiment in ["ceiling", "fidelity"] {
        for real in ["serial:/dev/ttyUSB0", "operator"] {
            let args = [
                "experiment".as_ref(),
                experiment.as_ref(),
                "walk".as_ref(),
                "--real".as_ref(),
                real.as_ref(),
                "--out".as_ref(),
                out.as_os_str(),
            ];
            let err = fails(&args);
            assert!(
                err.contains("reality profile"),
                "{experiment} {real}: {err}"
            );
            assert!(!out.exists(), "{experiment} {real} created its folder");
        }
        let err = fails(&[
            "experiment",
            experiment,
            "kick",
            "--real",
            "reality:no-such-robot",
        ]);
        assert!(err.contains("no-such-robot"), "{experiment}: {err}");
    }
}

/// `experiment walk --ceiling FILE` takes the ceiling of its own robot and
/// behaviour only, refused before any trial or folder.
#[test]
fn an_experiment_refuses_the_ceiling_of_another_robot_or_behaviour() {
    let dir = scratch("ceiling-refused");
    let out = dir.join("out");
    let docs = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/experiments");
    for (ceiling, real, says) in [
        (
            "ceiling-walk-worn-servos",
            "reality:heavy-battery",
            "reality:worn-servos",
        ),
        (
            "ceiling-kick-heavy-battery",
            "reality:heavy-battery",
            "not a ceiling of walk",
        ),
    ] {
        let file = format!("{docs}/{ceiling}/ceiling.json");
        let err = fails(&[
            "experiment".as_ref(),
            "walk".as_ref(),
            "--real".as_ref(),
            real.as_ref(),
            "--ceiling".as_ref(),
            file.as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert!(err.contains(says), "{ceiling} on {real}: {err}");
        assert!(!out.exists(), "{ceiling} created the folder");
    }
}

/// `experiment ceiling --from FILE` climbs from the gait in the file, which
/// is re-measured beside the searches' finalists; a file of the other
/// behaviour is refused by name before any trial or folder.
#[test]
fn a_ceiling_searches_from_a_given_gait() {
    let dir = scratch("ceiling-from");
    let docs = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/experiments");
    let kick = format!("{docs}/ceiling-kick-heavy-battery/ceiling.toml");
    let out = dir.join("kick");
    let ceiling = |behaviour: &str, out: &Path| {
        let mut args: Vec<std::ffi::OsString> = [
            "experiment",
            "ceiling",
            behaviour,
            "--real",
            "reality:heavy-battery",
            "--trials",
            "20",
            "--sigma",
            "0.05",
            "--from",
            &kick,
            "--out",
        ]
        .map(Into::into)
        .to_vec();
        args.push(out.into());
        args
    };
    let table = ok(&ceiling("kick", &out));
    assert!(
        table.contains(&format!("from {kick} at initial step 0.05")),
        "{table}"
    );
    assert!(table.contains(&format!("| the start, {kick}: ")), "{table}");
    assert!(out.join("ceiling.toml").exists());
    // The start's 8 trials, in the table and in ceiling.json.
    let json = std::fs::read_to_string(out.join("ceiling.json")).unwrap();
    assert!(json.contains("\"origin\": \"start\""), "{json}");

    let walk = dir.join("walk");
    let err = fails(&ceiling("walk", &walk));
    assert!(
        err.contains("ceiling.toml") && err.contains("kick"),
        "{err}"
    );
    assert!(!walk.exists(), "the refused ceiling created its folder");
}
